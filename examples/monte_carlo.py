"""Monte Carlo of the paper's run under random model errors.

Runs `--runs` closed loops (default 200 × 3 s) with `stewart.simulate_many`,
each with the controller's joint coordinates and mass drawn at random within
±`--mismatch` (default 5 %, `mismatch_seed = k` for run k), in parallel Rust
threads, or with `--dask` on a Dask cluster (the scheduler at ADDRESS, or a
LocalCluster of `--workers` processes on this machine when no address is
given), prints the wall time, and writes monte_carlo.png: histograms of the
RMS position and orientation errors after the start-up transient, and the
spread of the position error over time. `--check` runs the sweep again in
Rust threads and checks that every run is the same, bit for bit.

Usage: python examples/monte_carlo.py [--out DIR] [--runs N] [--duration S]
                                      [--mismatch F] [--threads T]
                                      [--dask [ADDRESS]] [--workers W] [--check]
Needs matplotlib (pip install "stewart[plot]"), and for --dask the dask
extra (pip install "stewart[dask]"); the workers must have stewart installed.
"""

from __future__ import annotations

import argparse
import contextlib
import os
import pathlib
import time
from collections.abc import Iterator
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

import stewart


@contextlib.contextmanager
def dask_executor(address: str | None, workers: int) -> Iterator[Any]:
    """An executor on the Dask scheduler at `address`, or on a LocalCluster
    of `workers` processes (one thread each) when `address` is None."""
    import distributed

    with contextlib.ExitStack() as stack:
        if address is None:
            cluster = stack.enter_context(
                distributed.LocalCluster(  # type: ignore[no-untyped-call]
                    n_workers=workers, processes=True, threads_per_worker=1, host="127.0.0.1", dashboard_address=None
                )
            )
            client = stack.enter_context(distributed.Client(cluster))  # type: ignore[no-untyped-call]
        else:
            client = stack.enter_context(distributed.Client(address))  # type: ignore[no-untyped-call]
        print(f"Dask: {len(client.scheduler_info()['workers'])} workers at {client.scheduler.address}")
        yield client.get_executor()


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--out", type=pathlib.Path, default=pathlib.Path("monte-carlo-plots"), help="output directory")
    parser.add_argument("--runs", type=int, default=200, help="number of runs (default 200)")
    parser.add_argument("--duration", type=float, default=3.0, help="simulated time per run [s] (default 3)")
    parser.add_argument("--mismatch", type=float, default=0.05, help="bound f of the random model error (default 0.05)")
    parser.add_argument("--threads", type=int, default=None, help="threads (default: one per CPU)")
    parser.add_argument("--transient", type=float, default=1.0, help="start of the metrics window [s] (default 1)")
    parser.add_argument(
        "--dask",
        nargs="?",
        const="local",
        metavar="ADDRESS",
        help="run on the Dask scheduler at ADDRESS (tcp://host:port), or on a LocalCluster when no address is given",
    )
    parser.add_argument("--workers", type=int, default=os.cpu_count() or 1, help="LocalCluster workers (default: CPUs)")
    parser.add_argument("--check", action="store_true", help="check the runs against Rust threads, bit for bit")
    args = parser.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)

    options = [
        {
            "duration": args.duration,
            "mismatch": args.mismatch,
            "mismatch_seed": k,
            "transient": min(args.transient, args.duration),
            "record_rate": 100.0,
        }
        for k in range(args.runs)
    ]
    where = "Rust threads"
    with contextlib.ExitStack() as stack:
        executor = None
        if args.dask is not None:
            address = None if args.dask == "local" else args.dask
            executor = stack.enter_context(dask_executor(address, args.workers))
            where = "Dask"
        started = time.perf_counter()
        if executor is None:
            results = stewart.simulate_many(options, threads=args.threads)
        else:
            results = stewart.simulate_many(options, executor=executor)
        wall = time.perf_counter() - started
    print(f"ran on {where}")
    if args.check:
        again = stewart.simulate_many(options, threads=args.threads)
        same = all(
            (a == b) if isinstance(a, stewart.Run) else (type(a) is type(b) and str(a) == str(b))
            for a, b in zip(results, again)
        )
        print(f"the same as in Rust threads, bit for bit: {'yes' if same else 'NO'}")
        if not same:
            raise SystemExit("the runs differ")
    runs = [r for r in results if isinstance(r, stewart.Run)]
    failed = [(k, r) for k, r in enumerate(results) if isinstance(r, BaseException)]
    simulated = args.runs * args.duration
    print(
        f"{args.runs} runs × {args.duration:g} s ({simulated:g} s simulated) in {wall:.2f} s wall "
        f"({simulated / wall:.0f}× real time); {len(failed)} failed"
    )
    for k, e in failed[:5]:
        print(f"  run {k}: {type(e).__name__}: {e}")
    if not runs:
        raise SystemExit("no run finished")

    summaries = [r.summary() for r in runs]
    rms_p = 1e3 * np.array([s["rms_position_error_after_transient_m"] for s in summaries])
    rms_o = np.degrees([s["rms_orientation_error_after_transient_rad"] for s in summaries])
    for name, v, unit in (("position", rms_p, "mm"), ("orientation", rms_o, "deg")):
        p5, p50, p95 = np.percentile(v, [5, 50, 95])
        print(f"RMS {name} error after the transient: median {p50:.3f} {unit}, 5-95 % {p5:.3f}-{p95:.3f} {unit}")

    fig, axes = plt.subplots(1, 3, figsize=(15, 4.5))
    axes[0].hist(rms_p, bins=30, color="tab:blue")
    axes[0].set_xlabel(f"RMS position error after {args.transient:g} s [mm]")
    axes[0].set_ylabel("runs")
    axes[1].hist(rms_o, bins=30, color="tab:orange")
    axes[1].set_xlabel(f"RMS orientation error after {args.transient:g} s [deg]")
    t = runs[0].time
    errors = np.array([1e3 * np.linalg.norm(r.position_error, axis=1) for r in runs])
    lo, mid, hi = np.percentile(errors, [5, 50, 95], axis=0)
    axes[2].fill_between(t, lo, hi, alpha=0.3, label="5-95 %")
    axes[2].plot(t, mid, label="median")
    axes[2].set_yscale("log")
    axes[2].set_xlabel("time [s]")
    axes[2].set_ylabel("|position error| [mm]")
    axes[2].legend()
    for ax in axes:
        ax.grid(alpha=0.3)
    fig.suptitle(
        f"{len(runs)} runs of [D&P] eq. 23, controller model drawn within ±{100 * args.mismatch:g} % "
        f"(joint coordinates and mass); {wall:.1f} s wall"
    )
    fig.tight_layout()
    path = args.out / "monte_carlo.png"
    fig.savefig(path, dpi=120)
    plt.close(fig)
    print(f"wrote {path}")


if __name__ == "__main__":
    main()
