"""stewart.Report: the design results' keys as attributes, the JSON layout kept."""

from __future__ import annotations

import copy
import json
import math
import pathlib
import pickle
import types
import typing
from typing import Any

import numpy as np
import pytest

import stewart
from stewart import reports


def test_design_search_report() -> None:
    r = stewart.design_search(theta_s_values_deg=[5.0, 10.0], height=[0.9], stroke=[0.35])
    assert isinstance(r, stewart.Report) and isinstance(r, dict)
    assert r.criterion == r["criterion"] == "least-pump-flow"
    first = r.candidates[0]
    assert isinstance(first, stewart.Report)
    assert first.theta_s_deg == r["candidates"][0]["theta_s_deg"] == pytest.approx(5.0)
    plain = r.to_dict()
    assert type(plain) is dict and type(plain["candidates"][0]) is dict
    # the JSON layout is unchanged
    assert json.loads(json.dumps(r)) == plain
    with pytest.raises(AttributeError, match="this result has no 'nope'; its keys are"):
        r.nope  # noqa: B018
    assert "candidates" in dir(r) and "to_dict" in dir(r)


def test_design_report_nested_and_runs() -> None:
    r = stewart.design(dt=0.01, one_direction=True)
    assert r.motions.heave.stroke_m == r["motions"]["heave"]["stroke_m"]
    assert r.checks[0].name == r["checks"][0]["name"]
    # keys that are not identifiers by item
    assert r.runs["heave+"].time.shape == r["runs"]["heave+"]["time"].shape


def test_identification_report() -> None:
    speed = [-0.2, -0.1, -0.05, -0.02, 0.02, 0.05, 0.1, 0.2]
    force = [-200.0, -110.0, -60.0, -30.0, 40.0, 70.0, 120.0, 210.0]
    fit = stewart.identify_friction(speed, force)
    assert isinstance(fit, stewart.Report) and fit.predicted_n.shape == (8,)


def _matches(value: Any, hint: Any) -> bool:
    """Whether a result's value has the type its kind declares."""
    origin = typing.get_origin(hint)
    if hint is float:
        return isinstance(value, (int, float)) and not isinstance(value, bool)
    if hint is int:
        return isinstance(value, int) and not isinstance(value, bool)
    if hint in (bool, str):
        return isinstance(value, hint)
    if origin in (types.UnionType, typing.Union):
        return any(_matches(value, h) for h in typing.get_args(hint))
    if hint is type(None):
        return value is None
    if origin is list:
        (item,) = typing.get_args(hint)
        return isinstance(value, list) and all(_matches(v, item) for v in value)
    if origin is dict:
        item = typing.get_args(hint)[1]
        return isinstance(value, dict) and all(_matches(v, item) for v in value.values())
    if origin is np.ndarray:
        (dtype,) = typing.get_args(typing.get_args(hint)[1])
        return isinstance(value, np.ndarray) and value.dtype == dtype
    if isinstance(hint, type) and issubclass(hint, stewart.Report):
        return type(value) is hint
    raise AssertionError(f"no check for the annotation {hint!r}")


def _check_kinds(value: Any, where: str, seen: set[type[stewart.Report]]) -> None:
    """Every typed result has the keys its kind declares (less the optional
    ones it lacks), no other key, and values of the declared types."""
    if isinstance(value, list):
        for i, v in enumerate(value):
            _check_kinds(v, f"{where}[{i}]", seen)
        return
    if not isinstance(value, stewart.Report):
        return
    kind = type(value)
    if kind is not stewart.Report:
        seen.add(kind)
        declared = reports.fields(kind)
        assert set(value) <= set(declared), (where, set(value) - set(declared))
        missing = set(declared) - kind.optional - set(value)
        assert not missing, (where, missing)
        for key, v in value.items():
            assert _matches(v, declared[key]), (f"{where}.{key}", type(v), declared[key])
    for key, v in value.items():
        _check_kinds(v, f"{where}.{key}", seen)


def test_every_kind_declares_the_results_layout() -> None:
    # the kinds are written beside the Rust layout, so each is checked
    # against real results of every function that returns one
    examples = pathlib.Path(__file__).resolve().parents[3] / "examples" / "data"
    speed = [-0.2, -0.1, -0.05, -0.02, 0.02, 0.05, 0.1, 0.2]
    force = [-200.0, -110.0, -60.0, -30.0, 40.0, 70.0, 120.0, 210.0]
    results: dict[str, stewart.Report] = {
        "design bose": stewart.design(dt=0.01),
        "design davliakos2008": stewart.design(preset="davliakos2008", dt=0.01, one_direction=True),
        "design_search": stewart.design_search(theta_s_values_deg=[5.0, 10.0], height=[0.9], stroke=[0.35]),
        "identify_valve_csv": stewart.identify_valve_csv(examples / "valve_catalogue.csv"),
        "identify_valve": stewart.identify_valve([1e6, 2e6, 3e6], [2.0, 5.0, 10.0], [1e-4, 3e-4, 8e-4]),
        "identify_friction": stewart.identify_friction(speed, force),
        "identify_friction_csv": stewart.identify_friction_csv(examples / "friction_samples.csv"),
    }
    seen: set[type[stewart.Report]] = set()
    for name, result in results.items():
        _check_kinds(result, name, seen)
    assert seen == set(reports.KINDS), set(reports.KINDS) - seen
    assert isinstance(results["design bose"], reports.DesignReport)
    assert type(results["design bose"].runs["heave+"]) is reports.DesignRun
    # the optional keys are each present in some result, absent in another
    for kind in reports.KINDS:
        for key in kind.optional:
            assert any(key in r for r in _instances(results.values(), kind)), (kind, key)


def _instances(values: Any, kind: type[stewart.Report]) -> list[stewart.Report]:
    out: list[stewart.Report] = []
    for v in values:
        if isinstance(v, list):
            out += _instances(v, kind)
        elif isinstance(v, dict):
            if type(v) is kind:
                out.append(v)
            out += _instances(v.values(), kind)
    return out


def test_typed_attributes_for_type_checkers() -> None:
    r = stewart.design(preset="davliakos2008", dt=0.01, one_direction=True)
    # mypy --strict checks these in the test script; at run time they hold too
    typing.assert_type(r.motions.heave.stroke_m, float)
    typing.assert_type(r.checks[0].ok, bool)
    typing.assert_type(r.runs["heave+"].lengths, reports.FloatArray)
    assert r.motions.heave.peak_valve_command_a > 0.0
    s = stewart.design_search(theta_s_values_deg=[5.0], height=[0.9], stroke=[0.35])
    typing.assert_type(s.best, reports.Candidate | None)
    assert s.best is not None and s.best.feasible


def test_reports_with_arrays_equal_their_pickled_copies() -> None:
    examples = pathlib.Path(__file__).resolve().parents[3] / "examples" / "data"
    for r in (
        stewart.design(dt=0.01, one_direction=True),
        stewart.identify_valve_csv(examples / "valve_catalogue.csv"),
        stewart.identify_friction_csv(examples / "friction_samples.csv"),
    ):
        back = pickle.loads(pickle.dumps(r))
        assert back == r and not (back != r), type(r).__name__
        assert copy.deepcopy(r) == r
    # a changed array or value is a difference; NaN equals NaN
    fit = stewart.identify_valve_csv(examples / "valve_catalogue.csv")
    changed = copy.deepcopy(fit)
    changed["predicted_m3s"] = changed["predicted_m3s"] * 2.0
    assert changed != fit and not (changed == fit)
    assert stewart.Report(a=np.array([math.nan, 1.0])) == stewart.Report(a=np.array([math.nan, 1.0]))
    assert stewart.Report(a=np.array([1.0, 2.0])) != stewart.Report(a=np.array([1.0]))
    assert stewart.Report(x=1.0) != {"x": 2.0}


def test_kinds_pickle_as_themselves() -> None:
    r = stewart.design_search(theta_s_values_deg=[5.0, 10.0], height=[0.9], stroke=[0.35])
    back = pickle.loads(pickle.dumps(r))
    assert type(back) is reports.SearchReport and type(back.candidates[0]) is reports.Candidate
    assert back == r
