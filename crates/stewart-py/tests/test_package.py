"""The package itself: version, names, exception classes, stubs."""

from __future__ import annotations

import ast
import importlib.metadata
import inspect
import pathlib
import tomllib

import pytest

import stewart

REPO = pathlib.Path(__file__).resolve().parents[3]
STUB = pathlib.Path(stewart.__file__).with_name("_stewart.pyi")
# public names defined in the package's Python modules rather than the extension
PYTHON_NAMES = {"sweep", "Report", "state_space"}


def test_version_is_the_crate_version() -> None:
    workspace = tomllib.loads((REPO / "Cargo.toml").read_text())
    assert stewart.__version__ == workspace["workspace"]["package"]["version"]
    assert importlib.metadata.version("stewart") == stewart.__version__


def test_public_names() -> None:
    # the package exports every public name of the extension, and nothing else
    from stewart import _stewart

    public = {n for n in dir(_stewart) if not n.startswith("_")} | {"__version__"}
    assert set(stewart.__all__) == public | PYTHON_NAMES
    assert len(stewart.__all__) == len(set(stewart.__all__)), "a name listed twice"
    # and the stubs declare each of them at the top level
    stubbed: set[str] = set()
    for node in ast.parse(STUB.read_text()).body:
        if isinstance(node, (ast.ClassDef, ast.FunctionDef)):
            stubbed.add(node.name)
        elif isinstance(node, ast.AnnAssign) and isinstance(node.target, ast.Name):
            stubbed.add(node.target.id)
        elif isinstance(node, ast.Assign):
            stubbed.update(t.id for t in node.targets if isinstance(t, ast.Name))
    assert public <= stubbed, public - stubbed
    for name in set(stewart.__all__) - PYTHON_NAMES:
        assert getattr(stewart, name) is getattr(_stewart, name)
    # the names written in Python are typed in their own source
    for name in PYTHON_NAMES:
        module = getattr(stewart, name).__module__
        assert module == "stewart" or module.startswith("stewart."), name


def test_exception_hierarchy() -> None:
    assert issubclass(stewart.StewartError, Exception)
    for cls in (stewart.ConvergenceError, stewart.SingularityError, stewart.LimitError, stewart.SimulationError):
        assert issubclass(cls, stewart.StewartError)
        assert cls.__module__ == "stewart"
    assert not issubclass(stewart.StewartError, ValueError)


def test_classes_live_in_stewart() -> None:
    for name in stewart.__all__:
        obj = getattr(stewart, name)
        if isinstance(obj, type):
            assert obj.__module__ == "stewart", name


def test_package_ships_stubs_and_py_typed() -> None:
    assert STUB.is_file()
    assert STUB.with_name("py.typed").is_file()


def _stub_docstrings() -> dict[str, str | None]:
    """Docstring of each class, method and property in the stub, by dotted name."""
    tree = ast.parse(STUB.read_text())
    out: dict[str, str | None] = {}
    for node in tree.body:
        # private helpers of the package's Python modules are documented where they are used
        if isinstance(node, ast.FunctionDef) and not node.name.startswith("_"):
            out[node.name] = ast.get_docstring(node)
        if isinstance(node, ast.ClassDef) and not node.name.startswith("_"):
            out[node.name] = ast.get_docstring(node)
            for item in node.body:
                if isinstance(item, ast.FunctionDef) and not item.name.startswith("__"):
                    out[f"{node.name}.{item.name}"] = ast.get_docstring(item)
    return out


def test_stub_docstrings_match_the_extension() -> None:
    stubs = _stub_docstrings()
    public = [n for n in stewart.__all__ if n != "__version__" and n not in PYTHON_NAMES]
    assert set(public) <= set(stubs)
    for dotted, stub_doc in stubs.items():
        obj = stewart
        for part in dotted.split("."):
            obj = inspect.getattr_static(obj, part) if obj is not stewart else getattr(obj, part)
        if isinstance(obj, staticmethod):
            obj = obj.__func__
        runtime_doc = inspect.cleandoc(obj.__doc__ or "")
        assert stub_doc, f"{dotted} has no docstring in the stub"
        assert runtime_doc == stub_doc, f"{dotted}: stub and Rust docs differ"


def test_help_of_simulate_is_useful() -> None:
    doc = inspect.getdoc(stewart.simulate) or ""
    assert "`duration` (float [s], default 10.0)" in doc
    assert "a callable `fn(t, lengths, speeds) ->" in doc
    assert "KeyboardInterrupt" in doc
