"""Ctrl-C during a long run: a prompt, clean KeyboardInterrupt (SIGINT to a subprocess)."""

from __future__ import annotations

import signal
import subprocess
import sys
import textwrap
import time

import pytest

CASES = {
    "simulate": "stewart.simulate(duration=1e5, record_rate=1.0)",
    "simulate_many": "stewart.simulate_many([dict(duration=1e5, record_rate=1.0)] * 3, threads=2)",
    "python_controller": "stewart.simulate(duration=1e5, record_rate=1.0, controller=lambda t, l, v: np.zeros(6))",
    # the live view waiting for a client, and pacing (a record due every 1000 s)
    "live_waiting": "stewart.simulate(duration=1e5, record_rate=1.0, live={'port': 0, 'wait_for_client': True})",
    "live_paced": "stewart.simulate(duration=1e5, record_rate=1.0, live={'port': 0, 'speed': 1e-3})",
}


@pytest.mark.parametrize("case", sorted(CASES))
def test_sigint_raises_keyboard_interrupt(case: str) -> None:
    script = textwrap.dedent(
        f"""
        import signal, sys, time
        import numpy as np
        import stewart
        # a shell may start us with SIGINT ignored; Python's handler is what we test
        signal.signal(signal.SIGINT, signal.default_int_handler)
        print("running", flush=True)
        start = time.perf_counter()
        try:
            {CASES[case]}
        except KeyboardInterrupt:
            print(f"KeyboardInterrupt after {{time.perf_counter() - start:.3f}} s", flush=True)
            sys.exit(42)
        print("finished?", flush=True)
        """
    )
    p = subprocess.Popen([sys.executable, "-c", script], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        assert p.stdout is not None
        assert p.stdout.readline().strip() == "running"
        time.sleep(0.5)
        sent = time.perf_counter()
        p.send_signal(signal.SIGINT)
        out, err = p.communicate(timeout=10)
        latency = time.perf_counter() - sent
    finally:
        p.kill()
    assert p.returncode == 42, (out, err)
    assert "KeyboardInterrupt after" in out
    assert latency < 2.0, f"took {latency:.2f} s to stop"
