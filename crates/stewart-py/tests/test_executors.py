"""simulate_many on executors: each run sent as its options and built on a
worker, results in order and bit-identical to the Rust threads, failures in
place, Ctrl-C cancelling what has not started, and the progress line."""

from __future__ import annotations

import concurrent.futures
import multiprocessing
import signal
import subprocess
import sys
import textwrap
import time
from typing import Any

import numpy as np
import pytest

import stewart

OPTIONS: list[Any] = [{"duration": 0.2, "mismatch": 0.05, "mismatch_seed": k} for k in range(4)] + [
    {"duration": 0.1, "controller": "pid", "length_noise": 1e-5, "sensor_seed": 3},
    {"duraton": 0.1},
    {"duration": 0.1, "dt": 1.0},
    {"duration": 0.2, "length_noise": 0.5},
    "not a dict",
]


def assert_same_results(a: list[Any], b: list[Any]) -> None:
    assert len(a) == len(b)
    for x, y in zip(a, b):
        assert type(x) is type(y)
        if isinstance(x, stewart.Run):
            # equal: every sample bit for bit, the final state, options and plant
            assert x == y
            np.testing.assert_array_equal(x.pressures, y.pressures)
        else:
            assert str(x) == str(y)


def test_process_pool_equals_rust_threads() -> None:
    local = stewart.simulate_many(OPTIONS, threads=2)
    assert isinstance(local[0], stewart.Run) and isinstance(local[5], ValueError)
    context = multiprocessing.get_context("spawn")
    with concurrent.futures.ProcessPoolExecutor(max_workers=2, mp_context=context) as pool:
        remote = stewart.simulate_many(OPTIONS, executor=pool)
    assert_same_results(local, remote)
    # and the runs differ from one another, so equality can fail
    assert local[0] != local[1]


def test_objects_in_the_options_travel() -> None:
    plant = stewart.Plant.preset("davliakos2008")
    runs = [
        {"duration": 0.1, "controller": stewart.ModelBasedController(plant, mismatch=0.1, mismatch_seed=5)},
        {"duration": 0.1, "scenario": stewart.Trajectory.sine(plant.geometry.neutral, "yaw", 0.02, 1.0)},
        {"duration": 0.1, "controller": lambda t, lengths, speeds: np.zeros(6)},
    ]
    local = stewart.simulate_many(runs)
    context = multiprocessing.get_context("spawn")
    with concurrent.futures.ProcessPoolExecutor(max_workers=1, mp_context=context) as pool:
        remote = stewart.simulate_many(runs, executor=pool)
    assert_same_results(local[:2], remote[:2])
    assert isinstance(local[2], stewart.Run)
    # a lambda cannot be pickled: that run alone fails, with the pickling error
    assert isinstance(remote[2], Exception) and "pickle" in str(remote[2]).lower()


def test_thread_pool_and_empty() -> None:
    with concurrent.futures.ThreadPoolExecutor(max_workers=2) as pool:
        assert stewart.simulate_many([], executor=pool) == []
        assert_same_results(stewart.simulate_many(OPTIONS, executor=pool), stewart.simulate_many(OPTIONS))
        with pytest.raises(ValueError, match="threads: is given with an executor"):
            stewart.simulate_many(OPTIONS, executor=pool, threads=2)


@pytest.mark.parametrize("tqdm", [True, False], ids=["tqdm", "plain"])
@pytest.mark.parametrize("where", ["threads", "executor"])
def test_progress(capfd: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch, tqdm: bool, where: str) -> None:
    if not tqdm:
        # as if tqdm were not installed
        monkeypatch.setitem(sys.modules, "tqdm", None)
    runs: list[dict[str, Any]] = [{"duration": 0.1}] * 3 + [{"duraton": 1.0}]
    with concurrent.futures.ThreadPoolExecutor(max_workers=2) as pool:
        if where == "threads":
            results = stewart.simulate_many(runs, threads=2, progress=True)
        else:
            results = stewart.simulate_many(runs, executor=pool, progress=True)
    assert [isinstance(r, stewart.Run) for r in results] == [True, True, True, False]
    err = capfd.readouterr().err
    if tqdm:
        assert "4/4" in err and "run" in err, err
    else:
        assert err.startswith("\rstewart: 0/4 runs") and err.endswith("\rstewart: 4/4 runs\n"), repr(err)


def test_ctrl_c_cancels_what_has_not_started() -> None:
    script = textwrap.dedent(
        """
        import concurrent.futures, signal, sys
        import stewart
        signal.signal(signal.SIGINT, signal.default_int_handler)
        submitted = []

        class Recording(concurrent.futures.ThreadPoolExecutor):
            def submit(self, *args, **kwargs):
                f = super().submit(*args, **kwargs)
                submitted.append(f)
                return f

        pool = Recording(max_workers=1)
        print("running", flush=True)
        try:
            stewart.simulate_many([dict(duration=60.0, record_rate=10.0)] * 6, executor=pool)
        except KeyboardInterrupt:
            cancelled = sum(f.cancelled() for f in submitted)
            print(f"interrupted {len(submitted)} {cancelled}", flush=True)
            pool.shutdown(wait=True)
            sys.exit(42)
        print("finished?", flush=True)
        """
    )
    p = subprocess.Popen([sys.executable, "-c", script], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        assert p.stdout is not None
        assert p.stdout.readline().strip() == "running"
        time.sleep(0.5)
        p.send_signal(signal.SIGINT)
        out, err = p.communicate(timeout=60)
    finally:
        p.kill()
    assert p.returncode == 42, (out, err)
    words = out.split()
    submitted, cancelled = int(words[1]), int(words[2])
    # one worker: one run had started, the other five had not and were cancelled
    assert (submitted, cancelled) == (6, 5), out


def test_design_search_on_an_executor_equals_one_search() -> None:
    grid = {"theta_s_values_deg": [4.0, 8.0, 12.0, 16.0], "height": [0.8, 1.0], "stroke": [0.3, 0.4]}
    for criterion in ("least-pump-flow", "largest-joint-margin"):
        one = stewart.design_search(criterion=criterion, search_dt=0.01, **grid)  # type: ignore[arg-type]
        context = multiprocessing.get_context("spawn")
        with concurrent.futures.ProcessPoolExecutor(max_workers=2, mp_context=context) as pool:
            parts = stewart.design_search(
                criterion=criterion, search_dt=0.01, executor=pool, progress=True, **grid  # type: ignore[arg-type]
            )
        # the same candidates, best and Pareto set, bit for bit
        assert parts.to_dict() == one.to_dict()
        assert one.best_index is not None and len(one.candidates) == 16
    with concurrent.futures.ThreadPoolExecutor(max_workers=2) as pool:
        # a part that fails raises its exception
        with pytest.raises(ValueError, match="search_dt"):
            stewart.design_search(search_dt=-1.0, executor=pool)
