#!/usr/bin/env python3
"""Forward kinematics with SciPy, for comparison with the Rust solver.

Solves the FK problems of `cargo bench --bench kinematics` (the bench writes
them to target/criterion/kinematics/fk_problems.json: the davliakos2008
geometry and 1024 random workspace poses with their leg lengths) with
`scipy.optimize.least_squares`, the way a Python user would: a numpy
residual function of the pose, parameterised by position and rotation vector,
started at the neutral pose. It then reads the criterion medians from
target/criterion/**/new/estimates.json and prints the speed ratio.

Three SciPy set-ups are timed:
  default      least_squares(residual, x0) (finite-difference Jacobian, default tolerances)
  tight        the same with ftol = xtol = gtol = 1e-12, nearer the Rust tolerance
  analytic     tight tolerances and the analytic Jacobian of docs/model.md §4

Usage (after the bench):
  python3 benches/compare/fk_scipy.py [--problems N] [--target-dir target]
"""

import argparse
import json
import math
import pathlib
import statistics
import sys
import time

import numpy as np
import scipy
from scipy.optimize import least_squares
from scipy.spatial.transform import Rotation


def load_problems(target: pathlib.Path) -> dict:
    path = target / "criterion" / "kinematics" / "fk_problems.json"
    if not path.exists():
        sys.exit(f"{path} not found: run `cargo bench --bench kinematics` first")
    return json.loads(path.read_text())


def criterion_medians(target: pathlib.Path) -> dict:
    """Median [ns] of every benchmark, keyed by its full id (e.g. kinematics/fk_cold)."""
    out = {}
    for est in sorted((target / "criterion").glob("**/new/estimates.json")):
        bench = est.parent.parent / "new" / "benchmark.json"
        name = json.loads(bench.read_text())["full_id"] if bench.exists() else str(est.parent.parent)
        out[name] = json.loads(est.read_text())["median"]["point_estimate"]
    return out


class Problem:
    def __init__(self, base, platform, lengths):
        self.a = np.asarray(base)  # (6, 3) base joints in W [m]
        self.b = np.asarray(platform)  # (6, 3) platform joints in P [m]
        self.l = np.asarray(lengths)  # (6,) measured lengths [m]

    def residual(self, x):
        """Leg length residuals at the pose x = (position, rotation vector)."""
        r = Rotation.from_rotvec(x[3:]).as_matrix()
        legs = x[:3] + self.b @ r.T - self.a
        return np.linalg.norm(legs, axis=1) - self.l

    def jacobian(self, x):
        """d residual / d x: rows [u_i, ((R b_i) × u_i) J_l(φ)], the twist Jacobian of
        docs/model.md §4 with the SO(3) left Jacobian J_l (δω = J_l(φ) δφ for R = exp([φ]×))."""
        r = Rotation.from_rotvec(x[3:]).as_matrix()
        arms = self.b @ r.T
        legs = x[:3] + arms - self.a
        u = legs / np.linalg.norm(legs, axis=1)[:, None]
        return np.hstack([u, np.cross(arms, u) @ left_jacobian(x[3:])])


def left_jacobian(phi):
    """SO(3) left Jacobian: ω = J_l(φ) φ̇ for R = exp([φ]×)."""
    theta = np.linalg.norm(phi)
    k = np.array([[0.0, -phi[2], phi[1]], [phi[2], 0.0, -phi[0]], [-phi[1], phi[0], 0.0]])
    if theta < 1e-8:
        return np.eye(3) + 0.5 * k
    return (
        np.eye(3)
        + (1.0 - math.cos(theta)) / theta**2 * k
        + (theta - math.sin(theta)) / theta**3 * (k @ k)
    )


SETUPS = {
    "default": {},
    "tight": {"ftol": 1e-12, "xtol": 1e-12, "gtol": 1e-12},
    "analytic": {"ftol": 1e-12, "xtol": 1e-12, "gtol": 1e-12, "jac": "analytic"},
}


def solve_all(data: dict, n: int, setup: str):
    x0 = np.concatenate([np.asarray(data["neutral_position_m"]), np.zeros(3)])
    opts = dict(SETUPS[setup])
    times, pos_err, ang_err, nfev, ok = [], [], [], [], 0
    for k in range(n):
        prob = Problem(data["base_joints_m"], data["platform_joints_m"], data["lengths_m"][k])
        kw = dict(opts)
        if kw.pop("jac", None) == "analytic":
            kw["jac"] = prob.jacobian
        t0 = time.perf_counter()
        sol = least_squares(prob.residual, x0, **kw)
        times.append(time.perf_counter() - t0)
        want_p = np.asarray(data["position_m"][k])
        w, qx, qy, qz = data["quaternion_wxyz"][k]
        want_r = Rotation.from_quat([qx, qy, qz, w])  # scipy order is (x, y, z, w)
        dp = float(np.linalg.norm(sol.x[:3] - want_p))
        da = float((Rotation.from_rotvec(sol.x[3:]) * want_r.inv()).magnitude())
        pos_err.append(dp)
        ang_err.append(da)
        nfev.append(sol.nfev)
        ok += sol.success and dp < 1e-6 and da < 1e-6
    return {
        "median_s": statistics.median(times),
        "mean_s": statistics.fmean(times),
        "converged": ok,
        "n": n,
        "max_pos_err_m": max(pos_err),
        "max_ang_err_rad": max(ang_err),
        "mean_nfev": statistics.fmean(nfev),
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--problems", type=int, default=300, help="FK problems to solve per set-up (default 300)")
    ap.add_argument("--target-dir", default="target", help="cargo target directory (default target)")
    args = ap.parse_args()
    target = pathlib.Path(args.target_dir)
    data = load_problems(target)
    n = min(args.problems, len(data["lengths_m"]))
    medians = criterion_medians(target)
    print(f"numpy {np.__version__}, scipy {scipy.__version__}, python {sys.version.split()[0]}")
    print(f"{n} FK problems from {target}/criterion/kinematics/fk_problems.json (seed {data['seed']})")
    print()
    print("criterion medians:")
    for name, ns in sorted(medians.items()):
        if name.startswith("kinematics/"):
            print(f"  {name:28s} {ns:10.1f} ns")
    cold = medians.get("kinematics/fk_cold")
    warm = medians.get("kinematics/fk_warm")
    print()
    print(f"{'scipy set-up':12s} {'median/solve':>14s} {'mean/solve':>12s} {'converged':>10s} "
          f"{'max |dp| m':>11s} {'max angle':>10s} {'nfev':>6s} {'vs fk_cold':>11s}")
    for setup in SETUPS:
        r = solve_all(data, n, setup)
        ratio = f"{r['median_s'] * 1e9 / cold:9.0f}x" if cold else "n/a"
        print(f"{setup:12s} {r['median_s'] * 1e3:11.3f} ms {r['mean_s'] * 1e3:9.3f} ms "
              f"{r['converged']:4d}/{r['n']:<5d} {r['max_pos_err_m']:11.1e} {r['max_ang_err_rad']:10.1e} "
              f"{r['mean_nfev']:6.1f} {ratio:>11s}")
    if cold:
        print()
        print(f"Rust fk_cold median {cold:.1f} ns" + (f", fk_warm median {warm:.1f} ns" if warm else ""))
    else:
        print("\nno criterion estimates for kinematics/fk_cold: run `cargo bench --bench kinematics` first")


if __name__ == "__main__":
    main()
