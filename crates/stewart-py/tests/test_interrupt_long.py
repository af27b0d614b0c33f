"""Ctrl-C stops the long design, identification and batch-FK calls: a timer thread interrupts the main
thread (as a SIGINT would) during a call that takes seconds to minutes, and KeyboardInterrupt follows
within a poll (each call checks Python's signal handlers every 20 ms with the GIL released)."""

from __future__ import annotations

import subprocess
import sys
import textwrap

import pytest

import stewart

FRICTION = """
v = np.random.default_rng(1).uniform(-0.3, 0.3, 1_000_000)
friction_force = 500 * v + 40 * np.tanh(v / 1e-3)
"""
VALVE = """
rng = np.random.default_rng(1)
e = rng.uniform(0.0, 10.0, 5_000_000)
dp = rng.uniform(1e5, 1e7, e.size)
flow = (1e-8 * np.maximum(e - 0.5, 0.0) + 1e-10) * np.sqrt(dp / 2)
"""
FK = """
lengths = 1.4387 + np.random.default_rng(1).uniform(-0.05, 0.05, (2_000_000, 6))
geometry = stewart.Geometry.preset("davliakos2008")
"""

# (data, call): each call takes 3 s to a minute uninterrupted in a release build (far longer in a debug one)
CASES = {
    "design": ("", "stewart.design(dt=3e-5)"),
    "design_search": ("", "stewart.design_search()"),
    "identify_friction": (FRICTION, "stewart.identify_friction(v, friction_force)"),
    "identify_valve": (VALVE, "stewart.identify_valve(dp, e, flow)"),
    "forward_kinematics_many": (FK, "geometry.forward_kinematics_many(lengths, warm_start=False)"),
}


@pytest.mark.parametrize("case", sorted(CASES))
def test_a_timer_thread_interrupts_the_call(case: str) -> None:
    data, call = CASES[case]
    script = textwrap.dedent(
        """
        import _thread, signal, sys, threading, time
        import numpy as np
        import stewart
        signal.signal(signal.SIGINT, signal.default_int_handler)
        """
    ) + data + textwrap.dedent(
        f"""
        fired = []
        def interrupt():
            fired.append(time.perf_counter())
            _thread.interrupt_main()
        threading.Timer(0.3, interrupt).start()
        try:
            {call}
        except KeyboardInterrupt:
            print(f"KeyboardInterrupt {{time.perf_counter() - fired[0]:.3f}} s after the signal", flush=True)
            sys.exit(42)
        print("finished before the signal?", fired, flush=True)
        """
    )
    p = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=120)
    assert p.returncode == 42, (p.stdout, p.stderr)
    latency = float(p.stdout.split()[1])
    # generous: the hook runs every 20 ms; before, these calls ran to the end (seconds to minutes)
    assert latency < 2.0, p.stdout


def test_an_absurd_iteration_cap_is_refused() -> None:
    geometry = stewart.Geometry.preset("davliakos2008")
    # it ran for 12 minutes per row that did not converge
    with pytest.raises(ValueError, match="invalid max_iterations = 4294967295: must be at most 10000"):
        geometry.forward_kinematics_many([[1.4387] * 6], max_iterations=2**32 - 1)


def test_a_report_too_fine_to_keep_is_refused() -> None:
    with pytest.raises(ValueError, match=r"invalid dt = 0.00001: gives 5\.867e5 samples over the 12 runs"):
        stewart.design(dt=1e-5)
