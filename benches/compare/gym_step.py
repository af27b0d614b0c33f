"""Cost of `StewartEnv.step` at a 1 kHz control period, and its Python part.

Times, side by side and interleaved round by round, one control period
(10 RK4 steps of 0.1 ms) through the environment's `step` (action
clipping and scaling, reward, info dict) and through its Rust core
`_Episode.step` alone (the RK4 steps, sensors and errors, plus the call
and the observation array); their difference is the Python overhead of the
environment over the Rust simulation. A third row gives the core with a
10 kHz control period (one RK4 step per call), whose time is nearly all the
boundary. Prints a table for BENCHMARKS.md; needs the gym extra.

Usage: python benches/compare/gym_step.py [--steps N] [--rounds R]
"""

from __future__ import annotations

import argparse
import os
import statistics
import time
from collections.abc import Callable

import numpy as np

import stewart
from stewart.gym import StewartEnv


def per_call(step: Callable[[], object], reset: Callable[[], object], n: int) -> float:
    reset()
    started = time.perf_counter()
    for _ in range(n):
        step()
    return (time.perf_counter() - started) / n


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--steps", type=int, default=2000, help="steps per measurement")
    parser.add_argument("--rounds", type=int, default=5)
    args = parser.parse_args()
    env = StewartEnv({"duration": 10.0})
    core = stewart._stewart._Episode(duration=10.0)
    fine = stewart._stewart._Episode(duration=10.0, control_rate=10000.0)
    action = np.full(6, 0.01)
    commands = action * core.rated_command
    rows: dict[str, list[float]] = {"env.step (1 kHz)": [], "_Episode.step (1 kHz)": [], "_Episode.step (10 kHz)": []}
    for _ in range(args.rounds):
        rows["env.step (1 kHz)"].append(per_call(lambda: env.step(action), lambda: env.reset(seed=0), args.steps))
        rows["_Episode.step (1 kHz)"].append(per_call(lambda: core.step(commands), lambda: core.reset(0), args.steps))
        rows["_Episode.step (10 kHz)"].append(per_call(lambda: fine.step(commands), lambda: fine.reset(0), args.steps))
    med = {k: statistics.median(v) for k, v in rows.items()}
    print(f"{args.steps} steps × {args.rounds} rounds, median per step; load average {os.getloadavg()[0]:.1f}")
    print("| what | per step [µs] |")
    print("|---|---|")
    for k, v in med.items():
        print(f"| {k} | {1e6 * v:.1f} |")
    print(f"| Python overhead of the environment (first − second) | {1e6 * (med['env.step (1 kHz)'] - med['_Episode.step (1 kHz)']):.1f} |")


if __name__ == "__main__":
    main()
