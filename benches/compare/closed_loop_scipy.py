#!/usr/bin/env python3
"""The paper's closed loop in Python/SciPy, for comparison with `stewart simulate`.

The same loop as `RunConfig::default()` (docs/model.md §8–9): the `davliakos2008`
hydraulic plant (the numpy right-hand side of plant_numpy.py, checked there
against the Rust plant to 1e-15) starting at rest in hydraulic equilibrium at
the neutral pose, [D&P] eq. 23 as the desired motion, and the model-based
OEJF controller with the compressible current law at 1 kHz with zero-order
hold:

  - sensors: exact leg lengths and speeds (inverse kinematics of the state);
  - forward kinematics: a numpy Newton on SE(3) with the analytic Jacobian,
    warm-started from the previous solution, tolerance 1e-12 m on the
    largest length residual (as the Rust solver);
  - twist `J⁻¹ l̇`; commanded accelerations with `Kp = ω_n²`, `Kv = 2ζω_n`,
    `ω_n = 10π`, `ζ = 1`; the wrench of the model; leg forces `J⁻ᵀ w` plus
    friction at the measured speeds;
  - saturation: the allocation QP `min ½ (F − F_d)ᵀ H (F − F_d)`,
    `H = J M⁻¹ Jᵀ`, written as a bounded least-squares problem and solved
    with `scipy.optimize.lsq_linear(method="bvls")` instead of the active-set method, with
    the same two-sided bounds as the Rust allocator — no clipping
    substitute;
  - the compressible law: eq. 20 at the valve speed `l̇ + Ḟ_cmd / k_h`.

Between controller samples the plant is integrated by
`scipy.integrate.solve_ivp` (RK45) over each 1 ms hold, restarted at each
sample (the currents change there). Tolerances: `--rtol` (default 1e-6) and an
absolute tolerance per component (1e-9 for pose and twist, 1 Pa for
pressures); `--rtol 1e-3 --atol-scale 1e3` gives solve_ivp's defaults'
looseness.

The horizon is short (`--duration`, default 1 s, from t = 0, so it holds the
saturated start-up); the wall time is reported per simulated second
(extrapolated). Next to it: the Rust run of the same horizon in-process
(`stewart.simulate(duration=...)`, if the package is importable; the
trajectories are compared sample by sample) and the criterion median of the
whole 10 s run (`closed_loop/paper_10s`) per simulated second.

Usage (after `cargo bench --bench closed_loop`):
  python benches/compare/closed_loop_scipy.py [--duration 1] [--target-dir target]
"""

import argparse
import json
import math
import pathlib
import sys
import time

import numpy as np
import scipy
from scipy.integrate import solve_ivp
from scipy.optimize import fsolve, lsq_linear
from scipy.spatial.transform import Rotation

import plant_numpy as pn

DT_CONTROL = 1e-3
WN, ZETA = 10 * math.pi, 1.0
KP, KV = WN * WN, 2 * ZETA * WN
AC = pn.A1**3 + pn.A2**3
F_EXT = pn.A1 * pn.PS - pn.A2 * pn.PT
F_RET = pn.A1 * pn.PT - pn.A2 * pn.PS
STALL_MARGIN = 1e-3 * (F_EXT - F_RET)
K_MAX = pn.K1 * pn.I_MAX + pn.K01
REACH = K_MAX * math.sqrt(pn.PS - pn.PT) / pn.A2
HOME = np.array([0.0, 0.0, 1.26])


# ---- quaternions (w, x, y, z) ----
def qmul(a, b):
    aw, ax, ay, az = a
    bw, bx, by, bz = b
    return np.array([
        aw * bw - ax * bx - ay * by - az * bz,
        aw * bx + ax * bw + ay * bz - az * by,
        aw * by - ax * bz + ay * bw + az * bx,
        aw * bz + ax * by - ay * bx + az * bw,
    ])


def qconj(q):
    return np.array([q[0], -q[1], -q[2], -q[3]])


def qexp(v):
    """Unit quaternion of the rotation vector v."""
    a = np.linalg.norm(v)
    if a < 1e-12:
        q = np.concatenate([[1.0], 0.5 * v])
        return q / np.linalg.norm(q)
    return np.concatenate([[math.cos(a / 2)], math.sin(a / 2) / a * v])


def qlog(q):
    """Rotation vector of a unit quaternion (shortest rotation)."""
    if q[0] < 0:
        q = -q
    s = np.linalg.norm(q[1:])
    if s < 1e-15:
        return 2.0 * q[1:]
    return 2.0 * math.atan2(s, q[0]) / s * q[1:]


# ---- [D&P] eq. 23 ----
def desired(t):
    """Desired position, quaternion, v, ω, a, α at t (eq. 23 about the neutral pose)."""
    w1, w2 = 2 * math.pi * 0.6, 2 * math.pi * 0.3
    s1, c1 = math.sin(w1 * t), math.cos(w1 * t)
    pos = HOME + np.array([0.2 * s1, 0.1 * c1, 0.1 * s1])
    vel = np.array([0.2 * w1 * c1, -0.1 * w1 * s1, 0.1 * w1 * c1])
    acc = -w1 * w1 * (pos - HOME)
    s2, c2 = math.sin(w2 * t), math.cos(w2 * t)
    a10, a30 = math.radians(10), math.radians(30)
    ang = np.array([a10 * c2, a30 * s2, a30 * s2])
    rate = np.array([-a10 * w2 * s2, a30 * w2 * c2, a30 * w2 * c2])
    accel = np.array([-a10 * w2 * w2 * c2, -a30 * w2 * w2 * s2, -a30 * w2 * w2 * s2])
    sp, cp = math.sin(ang[0]), math.cos(ang[0])
    sq, cq = math.sin(ang[1]), math.cos(ang[1])
    tm = np.array([[0.0, -sp, cp * sq], [0.0, cp, sp * sq], [1.0, 0.0, cq]])
    pd, qd = rate[0], rate[1]
    tdot = np.array([
        [0.0, -cp * pd, -sp * pd * sq + cp * cq * qd],
        [0.0, -sp * pd, cp * pd * sq + sp * cq * qd],
        [0.0, 0.0, -sq * qd],
    ])
    x, y, z, w = Rotation.from_euler("ZYZ", ang).as_quat()
    return pos, np.array([w, x, y, z]), vel, tm @ rate, acc, tm @ accel + tdot @ rate


# ---- kinematics ----
def legs_at(p, q):
    r = pn.quat_to_matrix(q)
    arms = pn.B_JOINTS @ r.T
    legs = p + arms - pn.A_JOINTS
    lengths = np.linalg.norm(legs, axis=1)
    u = legs / lengths[:, None]
    return lengths, u, arms, r


def jacobian(u, arms):
    return np.hstack([u, np.cross(arms, u)])


def forward_kinematics(lengths, p, q, tol=1e-12, max_iter=50):
    """Newton on SE(3) from the guess (p, q): J [δp; δθ] = −(l(p, q) − lengths), R ← exp(δθ) R."""
    p, q = p.copy(), q.copy()
    for _ in range(max_iter):
        l, u, arms, _ = legs_at(p, q)
        res = l - lengths
        if np.max(np.abs(res)) <= tol:
            return p, q
        d = np.linalg.solve(jacobian(u, arms), -res)
        p = p + d[:3]
        q = qmul(qexp(d[3:]), q)
        q /= np.linalg.norm(q)
    raise RuntimeError("forward kinematics did not converge")


# ---- the controller ----
class Oejf:
    """Model-based OEJF controller, compressible law, allocation QP (docs/model.md §8, §8.1)."""

    def __init__(self):
        self.p, self.q = HOME.copy(), np.array([1.0, 0.0, 0.0, 0.0])
        self.previous = None
        self.force_rate = np.zeros(6)
        self.saturated = False

    def update(self, t, lengths, speeds):
        pos_d, q_d, v_d, w_d, a_d, al_d = desired(t)
        self.p, self.q = forward_kinematics(lengths, self.p, self.q)
        _, u, arms, r = legs_at(self.p, self.q)
        jac = jacobian(u, arms)
        twist = np.linalg.solve(jac, speeds)
        v, w = twist[:3], twist[3:]
        e_r = qlog(qmul(q_d, qconj(self.q)))
        acc = a_d + KV * (v_d - v) + KP * (pos_d - self.p)
        alpha = al_d + KV * (w_d - w) + KP * e_r
        # the model's wrench: m (a + g e_z), I_W α + ω × I_W ω (in P with the constant inertia)
        f = pn.MASS * (acc + np.array([0.0, 0.0, pn.GRAVITY]))
        w_p, a_p = r.T @ w, r.T @ alpha
        n = r @ (pn.INERTIA @ a_p + np.cross(w_p, pn.INERTIA @ w_p))
        demand = np.linalg.solve(jac.T, np.concatenate([f, n])) + pn.friction(speeds)

        # reachable forces at the measured speeds, inside stall by the margin
        throttle = AC * speeds**2 / K_MAX**2
        lower = np.where(speeds >= 0, -np.inf, F_RET + throttle)
        upper = np.where(speeds >= 0, F_EXT - throttle, np.inf)
        lower = np.maximum(lower, F_RET + STALL_MARGIN)
        upper = np.minimum(upper, F_EXT - STALL_MARGIN)
        self.saturated = bool(np.any((demand < lower) | (demand > upper)))
        forces = demand
        if self.saturated:
            # QP in the kinetic-energy metric: ½|A (F − F_d)|², A = Lᵀ Jᵀ with M⁻¹ = L Lᵀ
            i_w = r @ pn.INERTIA @ r.T
            m_inv = np.zeros((6, 6))
            m_inv[:3, :3] = np.eye(3) / pn.MASS
            m_inv[3:, 3:] = np.linalg.inv(i_w)
            a = np.linalg.cholesky(m_inv).T @ jac.T
            x = lsq_linear(a, a @ demand, bounds=(lower, upper), method="bvls").x
            forces = np.clip(x, lower, upper)

        if self.previous is not None and t > self.previous[0]:
            self.force_rate = (forces - self.previous[1]) / (t - self.previous[0])
        self.previous = (t, forces)

        # eq. 20 at the valve speed l̇ + Ḟ_cmd / k_h
        s = np.clip(lengths - pn.L_MIN, 0.0, pn.STROKE)
        k_h = pn.BETA * (pn.A1**2 / (pn.V01 + pn.A1 * s) + pn.A2**2 / (pn.V02 + pn.A2 * (pn.STROKE - s)))
        vs = speeds + np.clip(self.force_rate / k_h, -REACH, REACH)
        margin = np.where(vs >= 0, F_EXT - forces, forces - F_RET)
        with np.errstate(invalid="ignore", divide="ignore"):
            i = np.where(margin > 0, vs * np.sqrt(AC / margin) / pn.K1, np.copysign(pn.I_MAX, vs))
        return np.clip(i, -pn.I_MAX, pn.I_MAX)


# ---- initial state: hydraulic equilibrium at rest at the neutral pose (docs/model.md §6.6) ----
def equilibrium():
    q0 = np.array([1.0, 0.0, 0.0, 0.0])
    _, u, arms, _ = legs_at(HOME, q0)
    static = np.linalg.solve(jacobian(u, arms).T, [0.0, 0.0, pn.MASS * pn.GRAVITY, 0.0, 0.0, 0.0])
    pressures, currents = [], []
    for force in static:
        def residual(x):
            p1, p2, i = x[0] * 1e5, x[1] * 1e5, x[2] * pn.I_MAX
            opening = pn.K1 * abs(i) + pn.K01
            k13, k24 = (opening, pn.K01) if i >= 0 else (pn.K01, opening)
            q1, q2 = pn.orifice(k13, pn.PS - p1), pn.orifice(k24, pn.PS - p2)
            q3, q4 = pn.orifice(k13, p2 - pn.PT), pn.orifice(k24, p1 - pn.PT)
            leak = pn.G_IN * (p1 - p2)
            return [(q1 - q4 - leak) * 6e4, (q3 - q2 - leak) * 6e4, (pn.A1 * p1 - pn.A2 * p2 - force) * 1e-3]

        null = 0.5 * (pn.PS + pn.PT)
        x = fsolve(residual, [(force + pn.A2 * null) / pn.A1 * 1e-5, null * 1e-5, 0.0], xtol=1e-12)
        pressures.append([x[0] * 1e5, x[1] * 1e5])
        currents.append(x[2] * pn.I_MAX)
    y = np.concatenate([HOME, q0, np.zeros(6), np.ravel(pressures)])
    return y, np.array(currents)


def run(duration, rtol, atol_scale):
    y, _ = equilibrium()
    atol = np.concatenate([np.full(13, 1e-9), np.full(12, 1.0)]) * atol_scale
    ctrl = Oejf()
    n = int(round(duration / DT_CONTROL))
    times, positions, quats = [], [], []
    nfev = 0
    t0 = time.perf_counter()
    for k in range(n + 1):
        t = k * DT_CONTROL
        lengths, u, arms, _ = legs_at(y[0:3], y[3:7])
        speeds = u @ y[7:10] + np.cross(arms, u) @ y[10:13]
        if k % 2 == 0:  # the Rust run records at 500 Hz
            times.append(t)
            positions.append(y[0:3].copy())
            quats.append(y[3:7].copy())
        if k == n:
            break
        currents = ctrl.update(t, lengths, speeds)
        sol = solve_ivp(lambda _t, yy: pn.rhs(yy, currents), (t, t + DT_CONTROL), y,
                        method="RK45", rtol=rtol, atol=atol)
        if not sol.success:
            raise RuntimeError(f"solve_ivp failed at t = {t}: {sol.message}")
        nfev += sol.nfev
        y = sol.y[:, -1].copy()
        y[3:7] /= np.linalg.norm(y[3:7])
    wall = time.perf_counter() - t0
    return wall, np.array(times), np.array(positions), np.array(quats), nfev


def criterion_median(target: pathlib.Path, full_id: str):
    for est in (target / "criterion").glob("**/new/estimates.json"):
        bench = est.parent / "benchmark.json"
        if bench.exists() and json.loads(bench.read_text())["full_id"] == full_id:
            return json.loads(est.read_text())["median"]["point_estimate"]
    return None


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--duration", type=float, default=1.0, help="simulated horizon from t = 0 [s] (default 1)")
    ap.add_argument("--rtol", type=float, default=1e-6, help="solve_ivp rtol (default 1e-6)")
    ap.add_argument("--atol-scale", type=float, default=1.0,
                    help="multiplies the absolute tolerances 1e-9 (pose, twist) and 1 Pa (default 1)")
    ap.add_argument("--target-dir", default="target", help="cargo target directory (default target)")
    args = ap.parse_args()
    target = pathlib.Path(args.target_dir)
    print(f"numpy {np.__version__}, scipy {scipy.__version__}, python {sys.version.split()[0]}")
    print(f"horizon {args.duration} s from rest; solve_ivp RK45 rtol {args.rtol:g}, "
          f"atol {1e-9 * args.atol_scale:g} (pose, twist) / {args.atol_scale:g} Pa")

    wall, times, pos, quats, nfev = run(args.duration, args.rtol, args.atol_scale)
    per_s = wall / args.duration
    err = np.array([np.linalg.norm(desired(t)[0] - p) for t, p in zip(times, pos)])
    print(f"SciPy: wall {wall:.2f} s for {args.duration} s simulated = {per_s:.2f} s per simulated second "
          f"(real-time factor {1 / per_s:.3f}); {nfev / args.duration:.0f} rhs evaluations per simulated second")
    print(f"       position error: rms {np.sqrt(np.mean(err**2)) * 1e3:.3f} mm, max {err.max() * 1e3:.3f} mm")

    rust_rows = []
    try:
        import stewart
    except ImportError:
        stewart = None
    if stewart is not None:
        plant = stewart.Plant.preset("davliakos2008")
        y0, i0 = equilibrium()
        s0 = plant.initial_state()
        print(f"initial equilibrium vs stewart: max |Δp| {np.max(np.abs(np.ravel(s0.pressures) - y0[13:])):.1e} Pa, "
              f"max |Δi| {np.max(np.abs(plant.holding_commands(s0) - i0)):.1e} A")
        best, rec = math.inf, None
        for _ in range(5):
            r = stewart.simulate(duration=args.duration)
            best = min(best, r.wall_time)
            rec = r
        n = min(len(rec.time), len(times))
        assert np.allclose(rec.time[:n], times[:n]), "record times differ"
        dp = np.max(np.linalg.norm(rec.position[:n] - pos[:n], axis=1))
        da = max(
            float(np.linalg.norm(qlog(qmul(a, qconj(b))))) for a, b in zip(rec.quaternion[:n], quats[:n])
        )
        print(f"Rust, same horizon (stewart.simulate, best of 5): {best * 1e3:.1f} ms; "
              f"SciPy vs Rust trajectory over {n} samples: max |Δp| {dp:.2e} m, max angle {da:.2e} rad")
        rust_rows.append((f"stewart.simulate(duration={args.duration})", best / args.duration))
    ns = criterion_median(target, "closed_loop/paper_10s")
    if ns is not None:
        rust_rows.append(("criterion closed_loop/paper_10s", ns * 1e-9 / 10.0))
    print()
    print(f"{'wall time per simulated second':42s} {'':>10s} {'SciPy is slower by':>19s}")
    print(f"{'SciPy solve_ivp (this run)':42s} {per_s * 1e3:8.1f} ms")
    for name, s in rust_rows:
        print(f"{name:42s} {s * 1e3:8.2f} ms {per_s / s:17.0f}x")
    if ns is None:
        print("(no criterion estimate for closed_loop/paper_10s: run `cargo bench --bench closed_loop`)")


if __name__ == "__main__":
    main()
