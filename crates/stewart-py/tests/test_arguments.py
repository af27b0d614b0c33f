"""Every numeric argument of every public callable names itself when it is refused.

The callables and their parameters are read from the stubs (`_stewart.pyi`),
so a new function or parameter is covered without being listed here: None
for a number is a TypeError "name: expected a number, got None", a bool is
not a number, an integer far out of range is an error naming the argument,
and None for a required array is a TypeError naming it. The option-table
keywords of `simulate`, `design` and `design_search` go through the same
checks.
"""

from __future__ import annotations

import ast
import math
import pathlib
import re
from collections.abc import Callable, Iterator
from typing import Any

import pytest

import stewart

STUBS = pathlib.Path(stewart.__file__).with_name("_stewart.pyi")

NUMBER = {"float", "int"}


def _literal_aliases(tree: ast.Module) -> dict[str, str]:
    """`_Axis = Literal["surge", ...]` → {"_Axis": "surge"}: a valid value of each alias."""
    out = {}
    for node in tree.body:
        if isinstance(node, ast.Assign) and isinstance(node.value, ast.Subscript):
            sub = node.value
            if isinstance(sub.value, ast.Name) and sub.value.id == "Literal":
                first = sub.slice.elts[0] if isinstance(sub.slice, ast.Tuple) else sub.slice
                assert isinstance(first, ast.Constant) and isinstance(first.value, str)
                for target in node.targets:
                    assert isinstance(target, ast.Name)
                    out[target.id] = first.value
    return out


def _signatures() -> Iterator[tuple[str, bool, list[ast.arg], list[ast.expr | None]]]:
    """(qualified name, static or not, parameters, their defaults) of every public def in the stubs."""
    tree = ast.parse(STUBS.read_text())

    def params(f: ast.FunctionDef) -> tuple[list[ast.arg], list[ast.expr | None]]:
        a = f.args
        positional = a.posonlyargs + a.args
        defaults: list[ast.expr | None] = [None] * (len(positional) - len(a.defaults)) + list(a.defaults)
        return positional + a.kwonlyargs, defaults + list(a.kw_defaults)

    def decorated(f: ast.FunctionDef, name: str) -> bool:
        return any(isinstance(d, ast.Name) and d.id == name for d in f.decorator_list)

    for node in tree.body:
        if isinstance(node, ast.FunctionDef) and not node.name.startswith("_"):
            yield (node.name, True, *params(node))
        if isinstance(node, ast.ClassDef) and not node.name.startswith("_"):
            for f in node.body:
                if not isinstance(f, ast.FunctionDef) or decorated(f, "property"):
                    continue
                if f.name == "__new__" or not f.name.startswith("_"):
                    yield (f"{node.name}.{f.name}", f.name == "__new__" or decorated(f, "staticmethod"), *params(f))


@pytest.fixture(scope="module")
def world() -> dict[str, Any]:
    plant = stewart.Plant.preset("davliakos2008")
    geometry = plant.geometry
    state = plant.initial_state()
    neutral = geometry.neutral
    hold = stewart.Trajectory.hold(neutral)
    return {
        "Plant": plant,
        "Geometry": geometry,
        "State": state,
        "Pose": neutral,
        "Trajectory": hold,
        "DesiredMotion": hold.sample(0.0),
        "Measurement": plant.measure(state),
        "ModelBasedController": stewart.ModelBasedController(plant),
        "PidController": stewart.PidController(plant),
    }


# a valid array for each array parameter, by name
ARRAYS: dict[str, Callable[[dict[str, Any]], Any]] = {
    "position": lambda w: [0.0, 0.0, 1.26],
    "quaternion": lambda w: [1.0, 0.0, 0.0, 0.0],
    "angles": lambda w: [0.0, 0.0, 0.0],
    "previous": lambda w: [0.0, 0.0, 0.0],
    "lengths": lambda w: [1.4387] * 6,
    "speeds": lambda w: [0.0] * 6,
    "twist": lambda w: [0.0] * 6,
    "forces": lambda w: [0.0] * 6,
    "commands": lambda w: [0.0] * 6,
    "at_rest_forces": lambda w: [0.0] * 6,
    "pressures": lambda w: w["State"].pressures,
    "base_joints": lambda w: w["Geometry"].base_joints,
    "platform_joints": lambda w: w["Geometry"].platform_joints,
    "joint_limits": lambda w: [1.0, 1.0],
    "times": lambda w: [0.0, 1.0],
    "positions": lambda w: [[0.0, 0.0, 1.26]] * 2,
    "quaternions": lambda w: [[1.0, 0.0, 0.0, 0.0]] * 2,
    "pressure_drop": lambda w: [1e5, 2e5, 3e5],
    "command": lambda w: [1.0, 2.0, 3.0],
    "frequencies": lambda w: [1.0, 2.0],
    "flow": lambda w: [1e-4, 2e-4, 3e-4],
    "speed": lambda w: [-0.2, -0.1, -0.05, 0.05, 0.1, 0.2],
    "force": lambda w: [-30.0, -20.0, -10.0, 10.0, 20.0, 30.0],
}

# valid values of other parameters, by name
VALUES = {"name": "davliakos2008", "min_length": 1.05, "stroke": 0.95, "dt": 1e-5, "path": "nope.csv", "runs": []}


def _annotation(a: ast.arg) -> str:
    return ast.unparse(a.annotation) if a.annotation is not None else ""


def _valid(a: ast.arg, world: dict[str, Any], aliases: dict[str, str]) -> Any:
    kind = _annotation(a)
    if a.arg in VALUES:
        return VALUES[a.arg]
    if kind.removesuffix(" | None") in NUMBER:
        return 1 if kind.startswith("int") else 0.5
    if kind.startswith("bool"):
        return False
    if kind.removesuffix(" | None") in aliases:
        return aliases[kind.removesuffix(" | None")]
    if kind.removesuffix(" | None") in world:
        return world[kind.removesuffix(" | None")]
    if "ArrayLike" in kind:
        return ARRAYS[a.arg](world)
    raise AssertionError(f"no sample value for {a.arg}: {kind}")


def _cases(world: dict[str, Any]) -> Iterator[tuple[str, Callable[..., Any], dict[str, Any], ast.arg]]:
    """(callable name, callable, valid keywords, one parameter) for every parameter of every callable."""
    aliases = _literal_aliases(ast.parse(STUBS.read_text()))
    for qualname, static, args, defaults in _signatures():
        params = [(a, d) for a, d in zip(args, defaults) if a.arg not in ("self", "cls")]
        tested = [a for a, _ in params if _tested(a)]
        if not tested:
            continue
        owner, _, method = qualname.rpartition(".")
        if not owner:
            fn = getattr(stewart, method)
        elif method == "__new__":
            fn = getattr(stewart, owner)
        else:
            assert static or owner in world, f"no instance of {owner} to call {method} on"
            fn = getattr(getattr(stewart, owner) if static else world[owner], method)
        valid = {a.arg: _valid(a, world, aliases) for a, d in params if d is None}
        for a in tested:
            yield qualname, fn, valid, a


def _tested(a: ast.arg) -> bool:
    """A number, or a required array."""
    kind = _annotation(a)
    return kind.removesuffix(" | None") in NUMBER or kind == "ArrayLike"


def _call(fn: Callable[..., Any], valid: dict[str, Any], name: str, value: Any) -> BaseException:
    with pytest.raises(Exception) as info:
        fn(**{**valid, name: value})
    return info.value


def test_every_numeric_argument_names_itself(world: dict[str, Any]) -> None:
    checked = 0
    cases = list(_cases(world))
    # the stubs hold about fifty numeric and array parameters: a walk that finds few is broken
    assert len(cases) > 40, len(cases)
    for qualname, fn, valid, a in cases:
        kind = _annotation(a)
        optional = kind.endswith("| None")
        base = kind.removesuffix(" | None")
        where = f"{qualname}({a.arg})"
        if base in NUMBER:
            what = "a number" if base == "float" else "an integer"
            if not optional:
                e = _call(fn, valid, a.arg, None)
                assert isinstance(e, TypeError) and str(e) == f"{a.arg}: expected {what}, got None", f"{where}: {e!r}"
                checked += 1
            e = _call(fn, valid, a.arg, True)
            assert isinstance(e, TypeError) and str(e).startswith(f"{a.arg}: expected {what}"), f"{where}: {e!r}"
            e = _call(fn, valid, a.arg, "1")
            assert isinstance(e, TypeError) and str(e).startswith(f"{a.arg}: expected {what}"), f"{where}: {e!r}"
            checked += 2
            if base == "int":
                e = _call(fn, valid, a.arg, 2**200)
                assert isinstance(e, (ValueError, OverflowError)) and str(e).startswith(a.arg), f"{where}: {e!r}"
                checked += 1
        elif "ArrayLike" in kind and not optional:
            e = _call(fn, valid, a.arg, None)
            assert isinstance(e, TypeError) and str(e).startswith(f"{a.arg}: expected"), f"{where}: {e!r}"
            assert "None" in str(e), f"{where}: {e!r}"
            checked += 1
    assert checked >= len(cases), checked


@pytest.mark.parametrize("function", ["simulate", "design", "design_search"])
def test_every_numeric_option_names_itself(function: str) -> None:
    fn = getattr(stewart, function)
    rows = [r for r in stewart.option_table(function) if r["type"] in ("float", "int")]
    assert rows, function
    for r in rows:
        what = "a number" if r["type"] == "float" else "an integer"
        bad = [True, "1"] if r["optional"] else [None, True, "1"]
        for value in bad:
            with pytest.raises(TypeError) as info:
                fn(**{r["name"]: value})
            assert str(info.value).startswith(f"{r['name']}: expected {what}"), (r["name"], value, info.value)


def test_plant_step_refuses_unstable_and_non_finite_steps() -> None:
    plant = stewart.Plant.preset("davliakos2008")
    state = plant.initial_state()
    bound = plant.max_stable_dt()
    for dt in [1e308, 2 * bound, math.inf, math.nan, 0.0, -1e-5]:
        with pytest.raises(ValueError, match="^dt: "):
            plant.step(state, [0.0] * 6, dt)
    plant.step(state, [0.0] * 6, bound)


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"pressures": [[-1.0, 30e5]] + [[30e5, 30e5]] * 5}, "pressures[0][0]"),
        ({"pressures": [[30e5, 30e5]] * 5 + [[30e5, -1.0]]}, "pressures[5][1]"),
        ({"pose": stewart.Pose([0.0, 0.0, 100.0])}, "pose"),
        ({"pose": stewart.Pose([0.0, 0.0, 100.0]), "pressures": [[30e5, 30e5]] * 6}, "pose"),
    ],
)
def test_initial_states_outside_physics_are_refused(kwargs: dict[str, Any], field: str) -> None:
    plant = stewart.Plant.preset("davliakos2008")
    with pytest.raises(ValueError, match="^invalid " + re.escape(field) + " = "):
        plant.initial_state(**kwargs)


def test_a_huge_unknown_keyword_is_cut() -> None:
    with pytest.raises(ValueError) as info:
        stewart.simulate(**{"x" * 1_000_000: 1.0})  # type: ignore[arg-type]
    assert len(str(info.value)) < 2000
    with pytest.raises(ValueError) as info:
        stewart.simulate(scenario="y" * 50_000_000)
    assert len(str(info.value)) < 500
