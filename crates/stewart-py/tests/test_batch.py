"""stewart.simulate_many: parallel runs, in order, failures in place."""

from __future__ import annotations

import numpy as np
import pytest

import stewart
from conftest import ticks_while


def test_results_in_order_and_equal_to_simulate() -> None:
    options = [{"duration": 0.3, "mismatch": 0.05, "mismatch_seed": k} for k in range(6)]
    runs = stewart.simulate_many(options, threads=2)
    assert len(runs) == 6
    for k, r in enumerate(runs):
        assert isinstance(r, stewart.Run)
        one = stewart.simulate(**options[k])  # type: ignore[arg-type]
        np.testing.assert_array_equal(r.position, one.position)
        assert r.summary()["rms_position_error_m"] == one.summary()["rms_position_error_m"]
    # different seeds, different runs
    first, second = runs[0], runs[1]
    assert isinstance(first, stewart.Run) and isinstance(second, stewart.Run)
    assert not np.array_equal(first.position, second.position)


def test_failures_do_not_lose_the_others() -> None:
    def boom(t: float, lengths: np.ndarray, speeds: np.ndarray) -> np.ndarray:
        raise KeyError("mine")

    results = stewart.simulate_many(
        [
            {"duration": 0.1},
            {"duraton": 0.1},
            {"duration": 0.1, "dt": 1.0},
            {"duration": 0.1, "controller": boom},
            {"duration": 0.2, "length_noise": 0.5},
            "not a dict",  # type: ignore[list-item]
            {"duration": 0.1, "controller": "pid"},
        ]
    )
    assert isinstance(results[0], stewart.Run)
    assert isinstance(results[1], ValueError) and "unknown option 'duraton'" in str(results[1])
    assert isinstance(results[2], ValueError) and "invalid dt" in str(results[2])
    assert isinstance(results[3], KeyError) and results[3].args == ("mine",)
    assert isinstance(results[4], stewart.SimulationError) and results[4].kind == "control"
    assert isinstance(results[5], TypeError)
    assert isinstance(results[6], stewart.Run)


def test_threads_and_empty() -> None:
    assert stewart.simulate_many([]) == []
    assert len(stewart.simulate_many(iter([{"duration": 0.05}] * 3), threads=8)) == 3
    with pytest.raises(ValueError, match="threads: is 0"):
        stewart.simulate_many([{}], threads=0)
    with pytest.raises(TypeError):
        stewart.simulate_many(5)  # type: ignore[arg-type]


def test_python_controllers_in_threads() -> None:
    counts = [0, 0]

    def make(k: int):  # type: ignore[no-untyped-def]
        def f(t: float, lengths: np.ndarray, speeds: np.ndarray) -> np.ndarray:
            counts[k] += 1
            return np.zeros(6)

        return f

    runs = stewart.simulate_many([{"duration": 0.1, "controller": make(k)} for k in range(2)], threads=2)
    assert all(isinstance(r, stewart.Run) for r in runs)
    assert counts == [101, 101]


def test_runs_release_the_gil() -> None:
    def runs() -> None:
        stewart.simulate(duration=5.0)
        stewart.simulate_many([{"duration": 2.0}] * 2, threads=2)

    ticks, elapsed = ticks_while(runs)
    # the ticker ran alongside the runs (held, the GIL would stall it for all of them)
    assert elapsed > 0.05 and ticks >= 20, (ticks, elapsed)
