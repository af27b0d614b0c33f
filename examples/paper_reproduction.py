"""Reproduce the reference run of Davliakos & Papadopoulos (2008) [D&P].

Runs `stewart.simulate()` (the paper's platform, OEJF scheme, 10 s of [D&P]
eq. 23 from rest at the neutral pose) and writes PNG plots like the panels of
[D&P] Figs. 8-11:

- fig08_motion.png: desired and actual platform motion (x, y, z and the
  Z-Y-Z angles p, q, r);
- fig09_errors.png: position and orientation errors;
- fig10_leg.png: one leg's length, force, current, and the total hydraulic
  power;
- fig11_mismatch.png: the errors again with a +5 % and a -5 % model error
  in the controller (mass, inertia and joint vectors), each as it truly is
  and as the controller sees it through FK of its own joint vectors (the
  one [D&P] plot; docs/control.md).

Usage: python examples/paper_reproduction.py [--out DIR] [--duration S] [--leg I]
Needs matplotlib (pip install "stewart[plot]").
"""

from __future__ import annotations

import argparse
import pathlib
import time

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

import stewart


def euler_zyz(quaternions: np.ndarray, near: np.ndarray | None = None) -> np.ndarray:
    """Z-Y-Z angles [rad] of each quaternion: continuous along the series,
    or, with `near`, on the branch closest to `near[k]` at each sample (the
    angles are singular at q = 0, which the paper's trajectory crosses, so a
    measured orientation is best read against the desired one)."""
    out = np.empty((len(quaternions), 3))
    previous = None
    for k, q in enumerate(quaternions):
        reference = near[k] if near is not None else previous
        angles = stewart.Pose([0.0, 0.0, 0.0], q).to_euler_zyz(reference)
        out[k] = angles
        previous = angles
    return out


def plot_motion(run: stewart.Run, path: pathlib.Path) -> None:
    t = run.time
    fig, axes = plt.subplots(3, 2, figsize=(10, 8), sharex=True)
    desired = euler_zyz(run.desired_quaternion)
    actual = euler_zyz(run.quaternion, near=desired)
    for i, name in enumerate("xyz"):
        ax = axes[i, 0]
        ax.plot(t, run.desired_position[:, i], "k--", lw=1, label="desired")
        ax.plot(t, run.position[:, i], lw=1.2, label="actual")
        ax.set_ylabel(f"{name} [m]")
    for i, name in enumerate("pqr"):
        ax = axes[i, 1]
        ax.plot(t, np.degrees(desired[:, i]), "k--", lw=1, label="desired")
        ax.plot(t, np.degrees(actual[:, i]), lw=1.2, label="actual")
        ax.set_ylabel(f"{name} [deg]")
    axes[0, 0].legend(loc="upper right")
    for ax in axes[-1]:
        ax.set_xlabel("time [s]")
    fig.suptitle(
        "Platform motion ([D&P] Fig. 8): centre of mass and Z-Y-Z angles\n"
        "(the spikes in p and r at q = 0 are the Z-Y-Z singularity, not motion: only p + r is defined there)",
        fontsize=10,
    )
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def plot_errors(run: stewart.Run, path: pathlib.Path) -> None:
    t = run.time
    fig, (a, b) = plt.subplots(2, 1, figsize=(10, 7), sharex=True)
    for i, name in enumerate("xyz"):
        a.plot(t, 1e3 * run.position_error[:, i], lw=1, label=f"e_{name}")
        b.plot(t, np.degrees(run.orientation_error[:, i]), lw=1, label=f"e_θ{name}")
    a.set_ylabel("position error [mm]")
    b.set_ylabel("orientation error [deg]\n(rotation vector, W)")
    b.set_xlabel("time [s]")
    for ax, limit in ((a, 5.0), (b, 1.0)):
        ax.set_ylim(-limit, limit)
        ax.legend(loc="upper right", ncol=3)
        ax.grid(alpha=0.3)
    s = run.summary()
    fig.suptitle(
        "Tracking errors ([D&P] Fig. 9), axes clipped to show the steady state; "
        f"after {s['transient_s']:g} s: RMS {1e3 * s['rms_position_error_after_transient_m']:.2f} mm, "
        f"{np.degrees(s['rms_orientation_error_after_transient_rad']):.3f}°",
        fontsize=10,
    )
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def plot_leg(run: stewart.Run, leg: int, path: pathlib.Path) -> None:
    t = run.time
    fig, axes = plt.subplots(2, 2, figsize=(10, 7), sharex=True)
    axes[0, 0].plot(t, run.leg_lengths[:, leg])
    axes[0, 0].set_ylabel(f"leg {leg} length [m]")
    axes[0, 1].plot(t, 1e-3 * run.leg_forces[:, leg])
    axes[0, 1].set_ylabel(f"leg {leg} force [kN]")
    axes[1, 0].plot(t, 1e3 * run.currents[:, leg])
    axes[1, 0].set_ylabel(f"leg {leg} servovalve current [mA]")
    axes[1, 1].plot(t, 1e-3 * run.power)
    axes[1, 1].set_ylabel("total hydraulic power [kW]")
    for ax in axes.flat:
        ax.grid(alpha=0.3)
    for ax in axes[-1]:
        ax.set_xlabel("time [s]")
    fig.suptitle(f"Leg {leg} and the power pack ([D&P] Fig. 10)")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def plot_mismatch(runs: dict[str, stewart.Run], path: pathlib.Path) -> None:
    """Both errors of each run: the true one (solid) and the one the
    controller sees through FK of its own joint vectors (dashed), which is
    what [D&P] Fig. 11 shows (docs/control.md)."""
    fig, (a, b) = plt.subplots(2, 1, figsize=(10, 7), sharex=True)
    for k, (label, run) in enumerate(runs.items()):
        colour = f"C{k}"
        a.plot(run.time, 1e3 * np.linalg.norm(run.position_error, axis=1), lw=1, color=colour, label=f"{label}: true")
        b.plot(run.time, np.degrees(np.linalg.norm(run.orientation_error, axis=1)), lw=1, color=colour)
        if label != "exact model":
            seen = f"{label}: as the controller sees it"
            a.plot(run.time, 1e3 * np.linalg.norm(run.estimated_position_error, axis=1), "--", lw=1, color=colour, label=seen)
            b.plot(run.time, np.degrees(np.linalg.norm(run.estimated_orientation_error, axis=1)), "--", lw=1, color=colour)
    a.set_ylabel("|position error| [mm]")
    b.set_ylabel("|orientation error| [deg]")
    b.set_xlabel("time [s]")
    for ax in (a, b):
        ax.set_yscale("log")
        ax.grid(alpha=0.3, which="both")
    a.legend(loc="lower right", ncol=2, fontsize="small")
    a.set_ylim(0.05, 200)
    b.set_ylim(0.01, 20)
    fig.suptitle(
        "Model error in the controller ([D&P] Fig. 11): mass, inertia and joint vectors × (1 ± 5 %)\n"
        "solid: true error; dashed: the error the controller estimates (what the paper plots)"
    )
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--out", type=pathlib.Path, default=pathlib.Path("paper-plots"), help="output directory")
    parser.add_argument("--duration", type=float, default=10.0, help="simulated time [s] (default 10)")
    parser.add_argument("--leg", type=int, default=0, help="leg shown in fig10 (0..5)")
    args = parser.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)

    started = time.perf_counter()
    # the reference run and the two mismatched ones, in parallel
    labels = ["exact model", "+5 % model error", "-5 % model error"]
    runs = stewart.simulate_many(
        [
            {"duration": args.duration},
            {"duration": args.duration, "mismatch": 0.05},
            {"duration": args.duration, "mismatch": -0.05},
        ]
    )
    results: dict[str, stewart.Run] = {}
    for label, run in zip(labels, runs):
        if isinstance(run, BaseException):
            raise SystemExit(f"{label}: {run}")
        results[label] = run
    reference = results["exact model"]
    print(f"simulated 3 × {args.duration:g} s in {time.perf_counter() - started:.2f} s")
    for label, run in results.items():
        s = run.summary()
        print(
            f"{label:>18}: RMS after {s['transient_s']:g} s {1e3 * s['rms_position_error_after_transient_m']:.3f} mm, "
            f"{np.degrees(s['rms_orientation_error_after_transient_rad']):.4f}° "
            f"(as the controller sees it: {1e3 * s['rms_estimated_position_error_after_transient_m']:.3f} mm, "
            f"{np.degrees(s['rms_estimated_orientation_error_after_transient_rad']):.4f}°); "
            f"peak supply flow {s['peak_supply_flow_lpm']:.0f} L/min"
        )

    plot_motion(reference, args.out / "fig08_motion.png")
    plot_errors(reference, args.out / "fig09_errors.png")
    plot_leg(reference, args.leg, args.out / "fig10_leg.png")
    plot_mismatch(results, args.out / "fig11_mismatch.png")
    print(f"wrote 4 plots to {args.out} in {time.perf_counter() - started:.2f} s")


if __name__ == "__main__":
    main()
