"""Tune the model-based controller's error dynamics with `stewart.sweep`.

Runs the paper's motion ([D&P] eq. 23) for every pair of natural frequency
ω_n (`--omega`, rad/s) and damping ratio ζ (`--zeta`) on a grid, under a
random model error of ±`--mismatch` (default 5 %, one seeded draw for all),
prints the table's best pair and writes sweep_gains.png: the RMS position
error after the start-up transient over the (ω_n, ζ) grid, failed runs
marked. The runs go to Rust threads, or with `--processes N` to a process
pool of N workers (`--dask [ADDRESS]` for a Dask cluster, as in
monte_carlo.py); `--check` runs the grid again with `simulate_many` in Rust
threads and checks that the table's metrics are the same, bit for bit.

Usage: python examples/sweep_gains.py [--out DIR] [--duration S]
           [--omega W1,W2,...] [--zeta Z1,Z2,...] [--mismatch F]
           [--processes N | --dask [ADDRESS]] [--check]
Needs matplotlib and pandas (pip install "stewart[plot,pandas]").
"""

from __future__ import annotations

import argparse
import concurrent.futures
import contextlib
import math
import multiprocessing
import pathlib
import time
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

import stewart

METRIC = "rms_position_error_after_transient_m"


def floats(text: str) -> list[float]:
    return [float(v) for v in text.split(",")]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--out", type=pathlib.Path, default=pathlib.Path("sweep-plots"), help="output directory")
    parser.add_argument("--duration", type=float, default=3.0, help="simulated time per run [s] (default 3)")
    parser.add_argument("--omega", type=floats, default=[10.0, 20.0, 31.4, 45.0, 60.0], help="ω_n values [rad/s]")
    parser.add_argument("--zeta", type=floats, default=[0.5, 0.7, 1.0, 1.4], help="ζ values")
    parser.add_argument("--mismatch", type=float, default=0.05, help="bound f of the random model error (default 0.05)")
    parser.add_argument("--processes", type=int, default=None, help="run on a process pool of N workers")
    parser.add_argument("--dask", nargs="?", const="local", metavar="ADDRESS", help="run on a Dask cluster")
    parser.add_argument("--check", action="store_true", help="check the table against simulate_many, bit for bit")
    args = parser.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)

    base: dict[str, Any] = {
        "duration": args.duration,
        "mismatch": args.mismatch,
        "mismatch_seed": 1,
        "transient": min(1.0, args.duration),
        "record_rate": 100.0,
    }
    grid = {"natural_frequency": args.omega, "damping": args.zeta}
    with contextlib.ExitStack() as stack:
        executor: Any = None
        if args.processes is not None:
            context = multiprocessing.get_context("spawn")
            executor = stack.enter_context(
                concurrent.futures.ProcessPoolExecutor(max_workers=args.processes, mp_context=context)
            )
        elif args.dask is not None:
            from monte_carlo import dask_executor

            executor = stack.enter_context(dask_executor(None if args.dask == "local" else args.dask, 2))
        started = time.perf_counter()
        table = stewart.sweep(base, grid=grid, executor=executor)
        wall = time.perf_counter() - started
    ok = table[table["status"] == "ok"]
    print(f"{len(table)} runs × {args.duration:g} s in {wall:.2f} s wall; {len(table) - len(ok)} failed")
    print(table[["natural_frequency", "damping", METRIC, "peak_current_a", "status"]].to_string(index=False))
    if len(ok):
        best = ok.loc[ok[METRIC].idxmin()]
        print(
            f"best: ω_n = {best['natural_frequency']:g} rad/s, ζ = {best['damping']:g}: "
            f"RMS position error {1e3 * best[METRIC]:.3f} mm after the transient"
        )

    if args.check:
        runs = stewart.simulate_many(
            [{**base, "natural_frequency": w, "damping": z} for w in args.omega for z in args.zeta]
        )
        same = True
        for (_, row), r in zip(table.iterrows(), runs):
            if isinstance(r, stewart.Run):
                value = r.summary()[METRIC]
                same &= row["status"] == "ok" and (
                    math.isnan(row[METRIC]) if value is None else row[METRIC] == value
                )
            else:
                same &= row["status"] == type(r).__name__
        print(f"the same as simulate_many, bit for bit: {'yes' if same else 'NO'}")
        if not same:
            raise SystemExit("the sweep differs from simulate_many")

    surface = np.full((len(args.zeta), len(args.omega)), np.nan)
    for _, row in ok.iterrows():
        surface[args.zeta.index(row["damping"]), args.omega.index(row["natural_frequency"])] = 1e3 * row[METRIC]
    fig, ax = plt.subplots(figsize=(7, 5))
    mesh = ax.pcolormesh(args.omega, args.zeta, surface, shading="nearest", cmap="viridis")
    fig.colorbar(mesh, ax=ax, label="RMS position error after the transient [mm]")
    for _, row in table[table["status"] != "ok"].iterrows():
        ax.plot(row["natural_frequency"], row["damping"], "rx", markersize=10)
    ax.set_xlabel("natural frequency ω_n [rad/s]")
    ax.set_ylabel("damping ratio ζ")
    ax.set_title(f"[D&P] eq. 23, model error within ±{100 * args.mismatch:g} %; red x: failed")
    fig.tight_layout()
    path = args.out / "sweep_gains.png"
    fig.savefig(path, dpi=120)
    plt.close(fig)
    print(f"wrote {path}")


if __name__ == "__main__":
    main()
