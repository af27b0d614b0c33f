"""The current laws side by side, as Markdown tables.

Runs the `stewart` CLI (`--bin`, default target/release/stewart) on the
paper's 10 s reference run and on the six basic motions of the
davliakos2008 platform (surge, sway, heave, roll, pitch, yaw: rest to rest,
2 s runs, errors over the whole run since they start at rest on the desired
pose), for the laws `paper`, `compressible`, `observer-force-loop` and
`force-loop`, with the controller's model exact and with the errors of
CASES: mass and inertia ±5 %, bulk modulus ±20 %, dead volumes ±20 %, and
10 µm of leg-length noise. Prints three tables: the reference run per case
and law; the basic motions with the exact model; the worst basic motion per
case and law.

Usage: python examples/law_comparison.py [--bin PATH] [--jobs N] [--cases NAME,...]
"""

from __future__ import annotations

import argparse
import json
import math
import pathlib
import subprocess
from concurrent.futures import ThreadPoolExecutor
from typing import Any

LAWS = ["paper", "compressible", "observer-force-loop", "force-loop"]
MOTIONS = ["surge", "sway", "heave", "roll", "pitch", "yaw"]
# case name -> extra simulate flags
CASES: dict[str, list[str]] = {
    "exact model": [],
    "mass and inertia +5 %": ["--dynamic-mismatch", "0.05"],
    "mass and inertia −5 %": ["--dynamic-mismatch", "-0.05"],
    "β +20 %": ["--bulk-modulus-mismatch", "0.2"],
    "β −20 %": ["--bulk-modulus-mismatch", "-0.2"],
    "dead volume +20 %": ["--dead-volume-mismatch", "0.2"],
    "dead volume −20 %": ["--dead-volume-mismatch", "-0.2"],
    "length noise σ = 10 µm": ["--length-noise", "1e-5"],
}
MOTION_FLAGS = ["--duration", "2", "--transient", "0"]


def run(binary: str, flags: list[str]) -> dict[str, Any]:
    out = subprocess.run(
        [binary, "simulate", "--no-mcap", "--json", "--no-progress", *flags],
        check=True,
        capture_output=True,
        text=True,
    )
    result: dict[str, Any] = json.loads(out.stdout)
    return result


def errors(d: dict[str, Any]) -> str:
    p = d["rms_position_error_after_transient_m"] * 1e3
    pm = d["max_position_error_after_transient_m"] * 1e3
    o = math.degrees(d["rms_orientation_error_after_transient_rad"])
    om = math.degrees(d["max_orientation_error_after_transient_rad"])
    return f"{p:.3f} / {pm:.3f} mm | {o:.3f} / {om:.3f}°"


def settling(d: dict[str, Any]) -> str:
    s = d["settling_time_s"]
    return "never" if s is None else f"{s:.3f} s"


def main() -> None:
    root = pathlib.Path(__file__).resolve().parent.parent
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--bin", default=str(root / "target" / "release" / "stewart"))
    parser.add_argument("--jobs", type=int, default=2)
    parser.add_argument("--cases", default=",".join(CASES), help="comma-separated case names")
    args = parser.parse_args()
    cases = [c for c in args.cases.split(",") if c]
    unknown = [c for c in cases if c not in CASES]
    if unknown:
        parser.error(f"unknown cases {unknown}; known: {list(CASES)}")

    jobs: dict[tuple[str, str, str], list[str]] = {}
    for case in cases:
        for law in LAWS:
            jobs[(case, law, "paper")] = ["--law", law, *CASES[case]]
            for motion in MOTIONS:
                jobs[(case, law, motion)] = ["--law", law, "--scenario", motion, *MOTION_FLAGS, *CASES[case]]
    with ThreadPoolExecutor(max_workers=args.jobs) as pool:
        futures = {key: pool.submit(run, args.bin, flags) for key, flags in jobs.items()}
        results = {key: f.result() for key, f in futures.items()}

    print("Reference run (10 s of [D&P] eq. 23, errors after 1 s):\n")
    print("| case | law | position RMS / max | orientation RMS / max | settling | peak current |")
    print("|---|---|---|---|---|---|")
    for case in cases:
        for law in LAWS:
            d = results[(case, law, "paper")]
            print(f"| {case} | `{law}` | {errors(d)} | {settling(d)} | {d['peak_current_a'] * 1e3:.1f} mA |")

    if "exact model" in cases:
        print("\nBasic motions, exact model (2 s, errors over the whole run; position RMS / orientation RMS):\n")
        print("| motion | " + " | ".join(f"`{law}`" for law in LAWS) + " |")
        print("|---|" + "---|" * len(LAWS))
        for motion in MOTIONS:
            cells = []
            for law in LAWS:
                d = results[("exact model", law, motion)]
                p = d["rms_position_error_after_transient_m"] * 1e3
                o = math.degrees(d["rms_orientation_error_after_transient_rad"])
                cells.append(f"{p:.3f} mm / {o:.3f}°")
            print(f"| {motion} | " + " | ".join(cells) + " |")

    print("\nWorst of the six basic motions (largest position RMS / largest orientation RMS, largest peak current):\n")
    print("| case | " + " | ".join(f"`{law}`" for law in LAWS) + " |")
    print("|---|" + "---|" * len(LAWS))
    for case in cases:
        cells = []
        for law in LAWS:
            ds = [results[(case, law, m)] for m in MOTIONS]
            p = max(d["rms_position_error_after_transient_m"] for d in ds) * 1e3
            o = math.degrees(max(d["rms_orientation_error_after_transient_rad"] for d in ds))
            i = max(d["peak_current_a"] for d in ds) * 1e3
            cells.append(f"{p:.3f} mm / {o:.3f}°, {i:.1f} mA")
        print(f"| {case} | " + " | ".join(cells) + " |")


if __name__ == "__main__":
    main()
