"""Frequency response of the closed loop, all six axes, by sine tests.

For each axis (surge, sway, heave, roll, pitch, yaw) and each of two current
laws (the run's default, observer-force-loop on leg lengths alone, and the
force loop on measured pressures), runs one sine test per frequency through
`stewart.frequency_response` (Rust threads) and writes bode.png: the gain
[dB] and phase [deg] of the actual motion against the desired one along the
axis, fitted over whole periods after a settle time, with the platform's
lowest hydraulic natural frequency at neutral marked (`Plant.natural_frequencies`),
and the linearised closed loop's prediction beside each law (dashed,
`stewart.linear_frequency_response`; it holds at small amplitude, where the
legs' friction stays in its linear region, docs/analysis.md). It prints the
table of the sine tests too.

Usage: python examples/bode.py [--out DIR] [--frequencies F1,F2,...]
                               [--amplitude-m A] [--amplitude-rad A]
                               [--settle S] [--periods N] [--threads T]
Needs matplotlib (pip install "stewart[plot]").
"""

from __future__ import annotations

import argparse
import pathlib
import time
from typing import Literal

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

import stewart

Axis = Literal["surge", "sway", "heave", "roll", "pitch", "yaw"]
AXES: list[Axis] = ["surge", "sway", "heave", "roll", "pitch", "yaw"]
Law = Literal["observer-force-loop", "compressible", "paper", "force-loop"]
# the run's default law (lengths only) and the force loop on measured pressures
LAWS: list[Law] = [stewart.default_options()["law"], "force-loop"]


def floats(text: str) -> list[float]:
    return [float(v) for v in text.split(",")]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--out", type=pathlib.Path, default=pathlib.Path("bode-plots"), help="output directory")
    parser.add_argument(
        "--frequencies", type=floats, default=[0.2, 0.5, 1.0, 2.0, 5.0, 10.0, 20.0, 30.0, 50.0], help="test frequencies [Hz]"
    )
    parser.add_argument("--amplitude-m", type=float, default=1e-3, help="amplitude of surge, sway, heave [m] (1 mm)")
    parser.add_argument("--amplitude-rad", type=float, default=2e-3, help="amplitude of roll, pitch, yaw [rad]")
    parser.add_argument("--settle", type=float, default=1.0, help="time left out at each test's start [s]")
    parser.add_argument("--periods", type=int, default=4, help="whole periods fitted after it")
    parser.add_argument("--threads", type=int, default=None, help="threads (default: one per CPU)")
    args = parser.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)

    started = time.perf_counter()
    f = np.asarray(args.frequencies, dtype=float)
    dense = np.geomspace(f.min(), f.max(), 40)
    modes = stewart.Plant.preset("davliakos2008").natural_frequencies()
    lowest, lowest_dof = float(modes["frequencies_hz"][0]), str(modes["dominant"][0])
    print(f"lowest hydraulic natural frequency at neutral: {lowest:.2f} Hz ({lowest_dof})")
    fig, axes = plt.subplots(2, 6, figsize=(20, 6), sharex=True)
    print(f"{'axis':>6} {'law':>13} " + " ".join(f"{v:>13g}" for v in f) + "   [Hz]: gain dB / phase deg")
    for k, axis in enumerate(AXES):
        amplitude = args.amplitude_rad if axis in ("roll", "pitch", "yaw") else args.amplitude_m
        for law in LAWS:
            gain, phase = stewart.frequency_response(
                axis, f, amplitude, settle=args.settle, periods=args.periods, threads=args.threads, law=law
            )
            db, deg = 20 * np.log10(gain), np.degrees(phase)
            print(f"{axis:>6} {law:>13} " + " ".join(f"{g:6.2f}/{p:6.1f}" for g, p in zip(db, deg)))
            (line,) = axes[0, k].semilogx(f, db, "o-", ms=3, label=law)
            axes[1, k].semilogx(f, deg, "o-", ms=3, label=law)
            lin_gain, lin_phase = stewart.linear_frequency_response(axis, dense, law=law)
            style = {"color": line.get_color(), "ls": "--", "lw": 1}
            axes[0, k].semilogx(dense, 20 * np.log10(lin_gain), label=f"{law}, linear", **style)
            axes[1, k].semilogx(dense, np.degrees(lin_phase), **style)
        for row in (0, 1):
            axes[row, k].axvline(lowest, color="grey", ls=":", lw=1, label=f"f1 = {lowest:.1f} Hz" if row == 0 else None)
        unit = "rad" if axis in ("roll", "pitch", "yaw") else "m"
        axes[0, k].set_title(f"{axis} ({amplitude:g} {unit})")
        axes[1, k].set_xlabel("frequency [Hz]")
    axes[0, 0].set_ylabel("gain [dB]")
    axes[1, 0].set_ylabel("phase [deg]")
    axes[0, 0].legend(fontsize="small")
    for ax in axes.flat:
        ax.grid(alpha=0.3, which="both")
    fig.suptitle(
        f"Closed-loop frequency response by sine tests (davliakos2008, OEJF; {args.settle:g} s settle, "
        f"{args.periods} periods fitted)"
    )
    fig.tight_layout()
    path = args.out / "bode.png"
    fig.savefig(path, dpi=110)
    plt.close(fig)
    print(f"{len(AXES) * len(LAWS) * len(f)} sine tests in {time.perf_counter() - started:.1f} s; wrote {path}")


if __name__ == "__main__":
    main()
