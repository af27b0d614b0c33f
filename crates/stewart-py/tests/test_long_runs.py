"""Long and fine runs: record memory refused up front, absurd step counts
refused, Ctrl-C on a wall-time budget."""

from __future__ import annotations

import _thread
import threading
import time

import pytest

import stewart

RECORD_BYTES = 624  # one sample of a Run, as the message states it


def test_a_run_whose_samples_exceed_the_limit_is_refused_before_it_starts() -> None:
    # 1e6 s at 500 Hz: 5e8 + 1 samples, 312 GB; this used to abort the interpreter
    start = time.perf_counter()
    with pytest.raises(ValueError, match=r"records would need 312\.0 GB \(5\.0e8 samples × 624 B\)") as info:
        stewart.simulate(duration=1e6)
    assert "lower record_rate or duration, or raise max_record_bytes" in str(info.value)
    assert "limit 4.3 GB" in str(info.value)
    # refused, not run: far below the time of even one simulated second (generous bound)
    assert time.perf_counter() - start < 1.0


def test_max_record_bytes_sets_the_limit() -> None:
    samples = 51  # 0.1 s at 500 Hz, both ends
    need = samples * RECORD_BYTES
    with pytest.raises(ValueError, match=r"31\.8 kB \(5\.1e1 samples × 624 B\), more than the limit 31\.8 kB"):
        stewart.simulate(duration=0.1, max_record_bytes=need - 1)
    run = stewart.simulate(duration=0.1, max_record_bytes=need)
    assert len(run) == samples


def test_simulate_many_bounds_all_runs_together() -> None:
    need = 51 * RECORD_BYTES
    runs = [{"duration": 0.1}, {"duration": 0.1}]
    with pytest.raises(ValueError, match=r"1\.0e2 samples"):
        stewart.simulate_many(runs, max_record_bytes=2 * need - 1)
    assert all(isinstance(r, stewart.Run) for r in stewart.simulate_many(runs, max_record_bytes=2 * need))
    with pytest.raises(ValueError, match="312.0 GB"):
        stewart.simulate_many([{"duration": 1e6}])


@pytest.mark.parametrize(
    ("options", "match"),
    [
        # ran for ever before
        ({"dt": 1e-300}, r"invalid dt = 1e-300: with duration 10 s gives 1\.000e301 RK4 steps, more than the limit 1e10"),
        ({"duration": 1e7}, r"invalid dt = 0\.0001: with duration 10000000 s gives 1\.000e11 RK4 steps"),
        # silently rounded to 2 steps before
        ({"duration": 1.5e-4}, r"invalid duration = 0\.00015: is 1\.5 steps of dt = 0\.0001 s; it must be a whole"),
        # silently capped at 1/dt before
        ({"record_rate": 1e5}, r"invalid record_rate = 100000: is faster than the plant step: at most 1/dt = 10000 Hz"),
    ],
)
def test_step_counts_and_rates_that_cannot_be_run_as_asked_are_refused(options: dict[str, float], match: str) -> None:
    with pytest.raises(ValueError, match=match):
        stewart.simulate(**options)  # type: ignore[arg-type]


def _interrupt_after(seconds: float) -> list[float]:
    """Raise KeyboardInterrupt in the main thread after `seconds`, as Ctrl-C
    would; the list receives the time it was raised."""
    sent: list[float] = []

    def fire() -> None:
        sent.append(time.perf_counter())
        _thread.interrupt_main()

    threading.Timer(seconds, fire).start()
    return sent


# A fine step: at the default 500 Hz records the run used to look for Ctrl-C
# once every 2·10⁶ RK4 steps (seconds of wall time). The bound is generous
# (the budget is 20 ms) because the machine may be busy with other builds.
GENEROUS = 1.0


def test_ctrl_c_stops_a_fine_run_promptly() -> None:
    sent = _interrupt_after(0.3)
    with pytest.raises(KeyboardInterrupt):
        stewart.simulate(dt=1e-9, duration=1.0)
    latency = time.perf_counter() - sent[0]
    assert latency < GENEROUS, f"{latency:.3f} s"


def test_ctrl_c_stops_a_fine_batch_promptly() -> None:
    sent = _interrupt_after(0.3)
    with pytest.raises(KeyboardInterrupt):
        stewart.simulate_many([{"dt": 1e-9, "duration": 1.0}] * 3, threads=2)
    latency = time.perf_counter() - sent[0]
    assert latency < GENEROUS, f"{latency:.3f} s"
