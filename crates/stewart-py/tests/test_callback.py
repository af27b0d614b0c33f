"""A Python function as the controller of a run."""

from __future__ import annotations

import time

import numpy as np
import pytest

import stewart


class Boom(RuntimeError):
    pass


def test_called_at_the_control_rate() -> None:
    calls: list[tuple[float, np.ndarray, np.ndarray]] = []

    def hold(t: float, lengths: np.ndarray, speeds: np.ndarray) -> np.ndarray:
        calls.append((t, lengths.copy(), speeds.copy()))
        return np.full(6, -2.8e-5)

    run = stewart.simulate(duration=0.1, controller=hold)
    assert len(calls) == 101  # 1 kHz, both ends
    np.testing.assert_allclose([c[0] for c in calls], np.arange(101) * 1e-3, atol=1e-12)
    t0, lengths, speeds = calls[0]
    assert lengths.shape == (6,) and speeds.shape == (6,) and lengths.dtype == np.float64
    np.testing.assert_allclose(lengths, stewart.Geometry.preset("davliakos2008").inverse_kinematics(run.final_state.pose), atol=1e-4)
    np.testing.assert_allclose(run.currents, -2.8e-5)
    calls.clear()
    stewart.simulate(duration=0.1, controller=hold, control_rate=200)
    assert len(calls) == 21


def test_a_pd_law_in_python_holds_a_step() -> None:
    home = stewart.Geometry.preset("davliakos2008").neutral
    target = stewart.Geometry.preset("davliakos2008").inverse_kinematics(stewart.Pose([0.0, 0.0, 1.27]))

    def pd(t: float, lengths: np.ndarray, speeds: np.ndarray) -> list[float]:
        return list(np.clip(2.0 * (target - lengths) - 0.02 * speeds, -0.04, 0.04))

    run = stewart.simulate(duration=1.0, controller=pd, scenario=stewart.Trajectory.hold(home))
    assert run.position[-1, 2] == pytest.approx(1.27, abs=2e-3)


def test_exceptions_propagate() -> None:
    def boom(t: float, lengths: np.ndarray, speeds: np.ndarray) -> np.ndarray:
        if t >= 0.05:
            raise Boom(f"at {t}")
        return np.zeros(6)

    with pytest.raises(Boom, match="at 0.05"):
        stewart.simulate(duration=0.2, controller=boom)


@pytest.mark.parametrize(
    ("value", "error", "match"),
    [
        (np.zeros(5), ValueError, r"controller return value: expected shape \(6,\), got \(5,\)"),
        (np.zeros((6, 1)), ValueError, r"controller return value: expected shape \(6,\)"),
        ([0.0] * 5 + [float("nan")], ValueError, "controller return value: element 5 is NaN"),
        (None, TypeError, "controller return value: expected an array of numbers, got None"),
        ("abcdef", ValueError, "controller return value"),
    ],
)
def test_bad_return_values(value: object, error: type[Exception], match: str) -> None:
    with pytest.raises(error, match=match):
        stewart.simulate(duration=0.05, controller=lambda t, l, v: value)  # type: ignore[arg-type, return-value]


def test_callable_objects() -> None:
    class Zero:
        def __call__(self, t: float, lengths: np.ndarray, speeds: np.ndarray) -> tuple[float, ...]:
            return (0,) * 6

    run = stewart.simulate(duration=0.05, controller=Zero())
    assert np.all(run.currents == 0.0)


def test_overhead_per_call() -> None:
    """Documented overhead: a few microseconds per call (README); checked loosely here."""
    zeros = np.zeros(6)

    def f(t: float, lengths: np.ndarray, speeds: np.ndarray) -> np.ndarray:
        return zeros

    def best(controller: object) -> float:
        times = []
        for _ in range(3):
            start = time.perf_counter()
            stewart.simulate(duration=2.0, controller=controller)  # type: ignore[arg-type]
            times.append(time.perf_counter() - start)
        return min(times)

    per_call = (best(f) - best("pid")) / 2001
    assert per_call < 100e-6, f"{per_call * 1e6:.1f} µs per call"
