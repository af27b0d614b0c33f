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
# each function with a table, and the TypedDict of its keywords in the stub
TABLES = {
    "simulate": "_Options",
    "design": "_DesignOptions",
    "design_search": "_SearchOptions",
    "identify_valve": "_ValveFitOptions",
    "identify_friction": "_FrictionFitOptions",
}


def _value(row: dict[str, Any]) -> object:
    """A row's default as the Python value it stands for."""
    kind, text = row["type"], row["default"]
    if text == "none":
        return None
    if kind == "float":
        return float(text)
    if kind == "int":
        return int(text)
    if kind == "bool":
        return text == "true"
    return text


def _bullet(row: dict[str, Any]) -> str:
    """The docstring line of one option, as the docstrings write it."""
    kind = row["type"]
    t = "str" if isinstance(kind, list) else kind
    if row["optional"]:
        t += " or None"
    unit = f" [{row['unit']}]" if row["unit"] not in ("", "-") else ""
    names = ": " + ", ".join(kind) if isinstance(kind, list) else ""
    return f"`{row['name']}` ({t}{unit}, default {_value(row)!r}): {row['doc']}{names};"


def _option_bullets(doc: str, marker: str = "option_table(") -> list[str]:
    """The `- ` items of the list that follows the first line with `marker`."""
    lines = inspect.cleandoc(doc).splitlines()
    start = next(k for k, line in enumerate(lines) if marker in line)
    items: list[str] = []
    for line in lines[start + 1 :]:
        if line.startswith("- "):
            items.append(line[2:])
        elif line.startswith("  ") and items:
            items[-1] += " " + line.strip()
        elif items:
            break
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
    for r in table:
        assert _value(r) == defaults[r["name"]], r


@pytest.mark.parametrize("function", sorted(TABLES))
def test_each_name_once(function: str) -> None:
    names = [r["name"] for r in stewart.option_table(function)]
    assert names and len(set(names)) == len(names)


@pytest.mark.parametrize("function", sorted(TABLES))
def test_docstring_lists_the_table(function: str) -> None:
    # the stub's docstrings are the extension's (test_package.py)
    doc = getattr(stewart, function).__doc__
    assert doc is not None
    assert _option_bullets(doc) == [_bullet(r) for r in stewart.option_table(function)]


@pytest.mark.parametrize("function", sorted(TABLES))
def test_stub_keywords_are_the_table(function: str) -> None:
    _check_stub_fields(TABLES[function], stewart.option_table(function))


def test_live_keys_are_the_table() -> None:
    table = stewart.option_table("live")
    assert [r["name"] for r in table] == ["port", "host", "speed", "wait_for_client"]
    # simulate's docstring lists them after the line naming the table
    doc = stewart.simulate.__doc__
    assert doc is not None
    assert _option_bullets(doc, 'option_table("live")') == [_bullet(r) for r in table]
    _check_stub_fields("_LiveOptions", table)


def _check_stub_fields(typed_dict: str, table: list[dict[str, Any]]) -> None:
    """The stub's TypedDict has the table's names, in order, with its types."""
    fields = _stub_class_fields(typed_dict)
    aliases = _stub_aliases()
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
            continue
        want = {"float": "float", "int": "int", "str": "str", "bool": "bool", "float or str": "float | str"}[kind]
        if r["optional"]:
            want += " | None"
        text_like = kind == "str" and (first == "str" or first.startswith("Literal["))
        assert annotation == want or text_like, (r["name"], annotation)


def test_every_default_is_accepted_back() -> None:
    options = {**stewart.default_options(), "duration": 0.01}
    run = stewart.simulate(**options)
    assert run.options() == options
    design: dict[str, Any] = {r["name"]: _value(r) for r in stewart.option_table("design")}
    assert stewart.design(**{**design, "dt": 0.05})["preset"] == "bose"


# the keywords of design_search outside its table: the grid axes (arrays are
# not a table kind) and two of the design table, as its docstring says
SEARCH_ARRAY_AXES = ["theta_s_values_deg", "height", "stroke", "base_radius", "platform_radius"]
SEARCH_DESIGN_KEYWORDS = ["theta_s_deg", "massless_legs"]
# where the search runs, as in simulate_many
SEARCH_EXECUTOR_KEYWORDS = ["executor", "progress"]


def test_search_keywords_are_the_table_and_the_documented_others() -> None:
    table = [r["name"] for r in stewart.option_table("design_search")]
    design = {r["name"]: r for r in stewart.option_table("design")}
    params = inspect.signature(stewart.design_search).parameters
    named = [n for n, p in params.items() if p.kind is not inspect.Parameter.VAR_KEYWORD]
    assert sorted(named) == sorted(SEARCH_ARRAY_AXES + SEARCH_DESIGN_KEYWORDS + SEARCH_EXECUTOR_KEYWORDS)
    assert not set(table) & set(named)
    for name in SEARCH_DESIGN_KEYWORDS:
        assert params[name].default == _value(design[name]), name
    # the stub's signature names the same keywords, the rest through the table's TypedDict
    tree = ast.parse(STUB.read_text())
    stub = next(n for n in tree.body if isinstance(n, ast.FunctionDef) and n.name == "design_search")
    assert [a.arg for a in stub.args.args + stub.args.kwonlyargs] == named
    kwarg = stub.args.kwarg
    assert kwarg is not None and kwarg.annotation is not None
    assert ast.unparse(kwarg.annotation) == "Unpack[_SearchOptions]"
    doc = stewart.design_search.__doc__
    assert doc is not None and all(f"`{n}`" in doc for n in SEARCH_ARRAY_AXES + SEARCH_DESIGN_KEYWORDS)
    assert all(f"{n}=" in doc for n in SEARCH_EXECUTOR_KEYWORDS)


def test_a_bad_criterion_names_the_accepted_ones() -> None:
    names = next(r["type"] for r in stewart.option_table("design_search") if r["name"] == "criterion")
    with pytest.raises(ValueError, match="criterion = cheapest: expected one of " + ", ".join(names)):
        stewart.design_search(criterion="cheapest")  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="unknown option .dt.; expected one of criterion"):
        stewart.design_search(dt=0.01)  # type: ignore[call-arg]


def test_option_table_of_an_unknown_function() -> None:
    with pytest.raises(ValueError, match="function"):
        stewart.option_table("nope")


def test_controller_defaults_are_the_run_defaults() -> None:
    # the controller's keywords that are also run options take the same defaults
    defaults = stewart.default_options()
    shared = 0
    for name, p in inspect.signature(stewart.ModelBasedController).parameters.items():
        if name in defaults and name != "plant":
            assert p.default == defaults[name], name
            shared += 1
    # scheme, law, the gains, saturation, the two bandwidths, and the six model error options
    assert shared == 13


def test_sine_test_keywords_are_the_simulate_table_less_what_the_tests_set() -> None:
    set_by_tests = {"axis", "scenario", "duration", "sine_amplitude", "sine_frequency"}
    table = [r for r in stewart.option_table("simulate") if r["name"] not in set_by_tests]
    _check_stub_fields("_SineTestOptions", table)
    for key in set_by_tests - {"axis"}:  # axis is an argument of its own
        with pytest.raises(ValueError, match=f"{key} is set by the sine tests"):
            stewart.frequency_response("heave", [1.0], 1e-3, **{key: 1.0})  # type: ignore[arg-type]
