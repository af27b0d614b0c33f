"""Overhead per run of simulate_many on executors, against its Rust threads.

The same batch of short runs goes, in one process and interleaved round by
round, to `simulate_many` in Rust threads, to a `ProcessPoolExecutor`
(spawn, 2 workers) and to a Dask LocalCluster (2 worker processes, one
thread each), each started and warmed up before it is timed. Short runs make
the per-run cost of crossing a process boundary (pickling the options and
the Run, scheduling) the bulk of the difference; the overhead per run is
(wall on the executor − wall in threads) / runs. Prints a table for
BENCHMARKS.md; needs the dask extra.

Usage: python benches/compare/executor_overhead.py [--runs N] [--duration S] [--rounds R]
"""

from __future__ import annotations

import argparse
import concurrent.futures
import multiprocessing
import os
import statistics
import time
from typing import Any

import distributed

import stewart


def timed(runs: list[dict[str, Any]], **kwargs: Any) -> tuple[float, list[Any]]:
    started = time.perf_counter()
    out = stewart.simulate_many(runs, **kwargs)
    return time.perf_counter() - started, out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--runs", type=int, default=200)
    parser.add_argument("--duration", type=float, default=0.02, help="simulated time per run [s]")
    parser.add_argument("--rounds", type=int, default=3)
    args = parser.parse_args()
    runs = [{"duration": args.duration, "mismatch": 0.05, "mismatch_seed": k} for k in range(args.runs)]
    samples = len(stewart.simulate(**runs[0]))
    walls: dict[str, list[float]] = {"Rust threads": [], "ProcessPoolExecutor": [], "Dask LocalCluster": []}
    context = multiprocessing.get_context("spawn")
    with (
        concurrent.futures.ProcessPoolExecutor(max_workers=2, mp_context=context) as pool,
        distributed.LocalCluster(  # type: ignore[no-untyped-call]
            n_workers=2, processes=True, threads_per_worker=1, host="127.0.0.1", dashboard_address=None
        ) as cluster,
        distributed.Client(cluster) as client,  # type: ignore[no-untyped-call]
    ):
        dask = client.get_executor()
        # warm up: workers started, stewart imported on each
        for executor in (pool, dask):
            stewart.simulate_many(runs[:8], executor=executor)
        for _ in range(args.rounds):
            wall, local = timed(runs, threads=2)
            walls["Rust threads"].append(wall)
            for name, executor in (("ProcessPoolExecutor", pool), ("Dask LocalCluster", dask)):
                wall, remote = timed(runs, executor=executor)
                walls[name].append(wall)
                assert all(a == b for a, b in zip(local, remote)), f"{name}: runs differ from the threads'"
    base = statistics.median(walls["Rust threads"])
    print(f"{args.runs} runs × {args.duration:g} s ({samples} samples each), 2 workers, "
          f"median of {args.rounds} rounds; load average {os.getloadavg()[0]:.1f}")
    print("| where | wall [s] | per run [ms] | overhead per run over threads [ms] | ratio |")
    print("|---|---|---|---|---|")
    for name, w in walls.items():
        m = statistics.median(w)
        print(f"| {name} | {m:.3f} | {1e3 * m / args.runs:.2f} | {1e3 * (m - base) / args.runs:.2f} | {m / base:.1f}× |")


if __name__ == "__main__":
    main()
