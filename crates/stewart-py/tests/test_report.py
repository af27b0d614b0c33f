"""stewart.Report: the design results' keys as attributes, the JSON layout kept."""

from __future__ import annotations

import json

import pytest

import stewart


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
