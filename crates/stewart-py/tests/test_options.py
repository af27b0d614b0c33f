"""The option tables: keywords, defaults, docstrings and stubs are one set."""

from __future__ import annotations

import ast
import inspect
import pathlib
import re
from typing import Any

import pytest

import stewart

STUB = pathlib.Path(stewart.__file__).with_name("_stewart.pyi")


def _bullet(row: dict[str, Any], default: object) -> str:
    """The docstring line of one option, as the docstrings write it."""
    kind = row["type"]
    t = "str" if isinstance(kind, list) else kind
    if row["optional"]:
        t += " or None"
    unit = f" [{row['unit']}]" if row["unit"] not in ("", "-") else ""
    names = ": " + ", ".join(kind) if isinstance(kind, list) else ""
    return f"`{row['name']}` ({t}{unit}, default {default!r}): {row['doc']}{names};"


def _bullets(doc: str) -> list[str]:
    """The `- ` items of a docstring, each joined onto one line."""
    items: list[str] = []
    for line in inspect.cleandoc(doc).splitlines():
        if line.startswith("- "):
            items.append(line[2:])
        elif line.startswith("  ") and items:
            items[-1] += " " + line.strip()
    return items


def _stub_class_fields(name: str) -> dict[str, str]:
    tree = ast.parse(STUB.read_text())
    for node in tree.body:
        if isinstance(node, ast.ClassDef) and node.name == name:
            return {
                a.target.id: ast.unparse(a.annotation)
                for a in node.body
                if isinstance(a, ast.AnnAssign) and isinstance(a.target, ast.Name)
            }
    raise AssertionError(f"{name} not in the stub")


def _stub_aliases() -> dict[str, str]:
    tree = ast.parse(STUB.read_text())
    out = {}
    for node in tree.body:
        if isinstance(node, ast.Assign) and len(node.targets) == 1 and isinstance(node.targets[0], ast.Name):
            out[node.targets[0].id] = ast.unparse(node.value)
    return out


def test_default_options_are_the_table() -> None:
    table = stewart.option_table("simulate")
    defaults = stewart.default_options()
    assert sorted(r["name"] for r in table) == sorted(defaults)
    assert len({r["name"] for r in table}) == len(table)
    for r in table:
        d = defaults[r["name"]]
        typed = "none" if d is None else d if isinstance(d, str) else repr(d)
        assert r["default"] == typed, r


def test_simulate_docstring_lists_the_table() -> None:
    # the stub's docstrings are the extension's (test_package.py)
    doc = stewart.simulate.__doc__
    assert doc is not None
    defaults = stewart.default_options()
    want = [_bullet(r, defaults[r["name"]]) for r in stewart.option_table("simulate")]
    got = _bullets(doc)
    assert got == want


def test_stub_options_are_the_table() -> None:
    fields = _stub_class_fields("_Options")
    aliases = _stub_aliases()
    table = stewart.option_table("simulate")
    assert list(fields) == [r["name"] for r in table]
    for r in table:
        annotation = fields[r["name"]]
        first = annotation.split(" | ")[0]
        first = aliases.get(first, first)
        kind = r["type"]
        if isinstance(kind, list):
            literal = re.fullmatch(r"Literal\[(.*)\]", first)
            assert literal is not None, (r["name"], annotation)
            assert [ast.literal_eval(x) for x in literal.group(1).split(", ")] == kind
        else:
            want = {"float": "float", "int": "int", "str": "str", "float or str": "float | str"}[kind]
            if r["optional"]:
                want += " | None"
            assert annotation == want or (kind == "str" and (first == "str" or first.startswith("Literal["))), (
                r["name"],
                annotation,
            )


def test_every_default_is_accepted_back() -> None:
    options = {**stewart.default_options(), "duration": 0.01}
    run = stewart.simulate(**options)
    assert run.options() == options


def test_option_table_of_an_unknown_function() -> None:
    with pytest.raises(ValueError, match="function"):
        stewart.option_table("nope")
