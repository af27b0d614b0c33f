"""Identification is honest: degenerate data raise ValueError naming the cause, data near the top of the
float range are fitted, residuals are those of the returned fit, and no standard error is a false 0."""

from __future__ import annotations

import math

import numpy as np
import pytest

import stewart

LPM_PER_SQRT_BAR = 1e-3 / 60 / math.sqrt(1e5)  # 1 L/min/√bar in m³/(s √Pa)


def test_one_speed_per_side_is_refused() -> None:
    v = np.array([0.1, 0.1, 0.1, -0.1, -0.1, -0.1])
    f = np.array([100.0, 101.0, 99.0, -50.0, -51.0, -49.0])
    with pytest.raises(ValueError, match=r"extension samples \(speed > 0\): speeds: 1 distinct values, need at least 3"):
        stewart.identify_friction(v, f)
    with pytest.raises(ValueError, match="1 distinct values"):
        stewart.identify_friction(v, f, stribeck_speed=0.02)


def test_identical_valve_points_are_refused() -> None:
    with pytest.raises(ValueError, match=r"command openings \(\|e\| - e0\)\+: 1 distinct values, need at least 2"):
        stewart.identify_valve([70e5] * 3, [6.0] * 3, [2e-4] * 3)


def test_flows_near_1e300_are_fitted() -> None:
    cv, cl = 1e296, 2e295
    dp, e = (g.ravel() for g in np.meshgrid([10e5, 35e5, 70e5], np.linspace(1.0, 10.0, 10)))
    q = (cv * np.maximum(e - 0.5, 0.0) + 2 * cl) * np.sqrt(dp / 2)
    assert q.max() > 1e299 and np.all(np.isfinite(q))
    fit = stewart.identify_valve(dp, e, q)
    assert fit["flow_coefficient_si"] == pytest.approx(cv, rel=1e-7)
    assert fit["leakage_coefficient_si"] == pytest.approx(cl, rel=1e-7)
    assert math.isfinite(fit["residual_rms_m3s"])


def test_residuals_and_errors_are_those_of_the_returned_fit() -> None:
    # c_v capped below the truth: the residuals are the capped fit's, and c_v on its bound has no error estimate
    cv = 0.3 * LPM_PER_SQRT_BAR
    dp, e = (g.ravel() for g in np.meshgrid([10e5, 35e5, 70e5], np.linspace(1.0, 10.0, 10)))
    q = (cv * np.maximum(e - 0.5, 0.0) + 2 * 0.1 * cv) * np.sqrt(dp / 2)
    fit = stewart.identify_valve(dp, e, q, flow_coefficient_max=0.5 * cv)
    assert fit["flow_coefficient_si"] == pytest.approx(0.5 * cv, rel=1e-12)
    model = (fit["flow_coefficient_si"] * np.maximum(e - 0.5, 0.0) + 2 * fit["leakage_coefficient_si"]) * np.sqrt(dp / 2)
    r = q - model
    assert fit["residual_rms_m3s"] == pytest.approx(np.sqrt(np.mean(r**2)), rel=1e-9)
    assert fit["residual_max_m3s"] == pytest.approx(np.max(np.abs(r)), rel=1e-9)
    assert fit["flow_coefficient_std_si"] is None  # unknown (NaN in Rust), never a false 0
