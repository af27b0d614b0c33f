"""stewart.frequency_response: sine tests, gain and phase."""

from __future__ import annotations

import math

import numpy as np
import pytest

import stewart


def test_force_loop_heave_follows_at_low_frequency_and_falls_above_the_bandwidth() -> None:
    f = np.array([0.5, 80.0])
    gain, phase = stewart.frequency_response("heave", f, 1e-3, settle=0.5, periods=2, law="force-loop")
    assert gain.shape == phase.shape == (2,) and gain.dtype == np.float64
    assert gain[0] == pytest.approx(1.0, abs=0.01)
    assert abs(phase[0]) < math.radians(0.5)
    assert gain[1] < 0.5 and phase[1] < math.radians(-10)


def _pitch(q: np.ndarray) -> np.ndarray:
    """The y component of the rotation vector of unit quaternions (w, x, y, z)
    (the neutral orientation is the identity)."""
    v = np.linalg.norm(q[:, 1:], axis=1)
    angle = 2 * np.arctan2(v, q[:, 0])
    return np.where(v > 0, angle * q[:, 2] / np.where(v > 0, v, 1.0), 0.0)


def test_the_response_is_that_of_the_records_of_the_same_sine_test() -> None:
    # the same test by hand: simulate the sine, fit c + a sin + b cos over the last whole periods
    f, settle, periods = 5.0, 0.4, 3
    gain, phase = stewart.frequency_response("pitch", [f], 0.002, settle=settle, periods=periods, threads=1)
    run = stewart.simulate(
        scenario="sine", axis="pitch", sine_amplitude=0.002, sine_frequency=f, duration=settle + periods / f
    )
    t = run.time
    keep = t >= t[-1] - periods / f - 1e-9
    w = 2 * np.pi * f
    basis = np.column_stack([np.ones(int(keep.sum())), np.sin(w * t[keep]), np.cos(w * t[keep])])
    (_, a1, b1), *_ = np.linalg.lstsq(basis, _pitch(run.quaternion[keep]), rcond=None)
    (_, a0, b0), *_ = np.linalg.lstsq(basis, _pitch(run.desired_quaternion[keep]), rcond=None)
    assert math.hypot(a0, b0) == pytest.approx(0.002, rel=1e-9)
    assert gain[0] == pytest.approx(math.hypot(a1, b1) / math.hypot(a0, b0), rel=1e-9)
    assert phase[0] == pytest.approx(math.atan2(b1, a1) - math.atan2(b0, a0), abs=1e-9)


@pytest.mark.parametrize(
    ("kwargs", "error", "match"),
    [
        ({"axis": "up"}, ValueError, "axis"),
        ({"frequencies": []}, ValueError, "frequencies"),
        ({"frequencies": [1.0, -1.0]}, ValueError, "frequencies"),
        ({"amplitude": 0.0}, ValueError, "sine_amplitude"),
        ({"periods": 0}, ValueError, "periods"),
        ({"threads": 0}, ValueError, "threads"),
        ({"duration": 3.0}, ValueError, "duration is set by the sine tests"),
        ({"law": "nope"}, ValueError, "law"),
        ({"dt": "x"}, TypeError, "dt"),
    ],
)
def test_bad_arguments(kwargs: dict[str, object], error: type[Exception], match: str) -> None:
    args: dict[str, object] = {"axis": "heave", "frequencies": [1.0], "amplitude": 1e-3, "settle": 0.1, "periods": 1}
    args.update(kwargs)
    with pytest.raises(error, match=match):
        stewart.frequency_response(**args)  # type: ignore[arg-type]


def test_the_linearised_loop_agrees_with_small_sine_tests_at_low_frequency() -> None:
    # docs/analysis.md, "The linearised closed loop": 0.1 mrad of roll, default law
    f = [1.0, 5.0]
    gain, phase = stewart.linear_frequency_response("roll", f)
    assert gain.shape == phase.shape == (2,)
    sim_gain, sim_phase = stewart.frequency_response("roll", f, 1e-4, settle=0.5, periods=4)
    np.testing.assert_allclose(sim_gain, gain, rtol=0.03)
    np.testing.assert_allclose(sim_phase, phase, atol=math.radians(2))


@pytest.mark.parametrize(
    ("kwargs", "error", "match"),
    [
        ({"axis": "up"}, ValueError, "axis"),
        ({"frequencies": []}, ValueError, "frequencies"),
        ({"sine_amplitude": 1.0}, ValueError, "sine_amplitude has no part in the linear prediction"),
        ({"controller": "pid"}, ValueError, "model-based"),
        ({"law": "compressible"}, ValueError, r"^no linear prediction: the closed loop \(law compressible"),
        ({"plant": "ideal"}, ValueError, "does not come to rest at neutral"),
    ],
)
def test_bad_linear_arguments(kwargs: dict[str, object], error: type[Exception], match: str) -> None:
    args: dict[str, object] = {"axis": "heave", "frequencies": [1.0]}
    args.update(kwargs)
    with pytest.raises(error, match=match):
        stewart.linear_frequency_response(**args)  # type: ignore[arg-type]
