#!/usr/bin/env python3
"""The plant's right-hand side in numpy, for comparison with the Rust `derivative`.

The `davliakos2008` hydraulic plant (docs/model.md §4–7) written the way a Python
user would write it for `scipy.integrate.solve_ivp`: a function of a flat
state vector `y` (position, unit quaternion w-x-y-z, v, ω, the 12 chamber
pressures; 25 numbers) and the six valve currents, vectorised over the six
legs with numpy:

  inverse kinematics (leg vectors, lengths, unit directions) and leg speeds
  `l̇ = u·v + (R b × u)·ω`; current saturation; the servovalve's four-orifice
  bridge with the regularised orifice `Q = K Δp / √max(|Δp|, p_tr)`;
  chamber pressure rates (docs/model.md §6.1, vapour floor at 0 Pa); the
  regularised Stribeck friction of §7; the end stops; Newton–Euler of the
  platform about its centre of mass with `q̇ = ½ [0, ω] ⊗ q`.

It computes only the 25 integrated rates (the Rust function also returns the
energy integrals' rates, flows, forces and supply flow), so the comparison
slightly favours numpy. The parameters are hard-coded from docs/model.md §2.1,
§6.6 and §7 (the values of `Plant::davliakos2008`); when the `stewart`
Python package is importable, they are checked against
`stewart.Plant.preset("davliakos2008").parameters()` and the rates against
`stewart.Plant.derivative` at random states (relative 1e-9), so the two time
the same function.

Timing: `timeit`, best of several repeats, per evaluation; at the t = 1 s
state of the paper run that `cargo bench --bench plant` writes to
target/criterion/plant/state_1s.json (or at a fixed moving state when that
file is missing). The ratios use the criterion medians of `plant/derivative`
and `plant/step` from target/criterion/**/new/estimates.json.

Usage (after `cargo bench --bench plant`):
  python benches/compare/plant_numpy.py [--target-dir target] [--checks 200]
"""

import argparse
import json
import math
import pathlib
import sys
import timeit

import numpy as np

# ---- parameters: docs/model.md §2.1 (geometry, body), §6.6 (hydraulics), §7 (friction) ----
R0, R1, D0, D1 = 1.0, 0.5, 0.3, 0.2
PHI0, PHI1 = math.asin(D0 / (2 * R0)), math.asin(D1 / (2 * R1))


def _circle(r, az):
    return np.array([r * math.cos(az), r * math.sin(az), 0.0])


A_JOINTS = np.array([_circle(R0, math.radians(120 * k) + s * PHI0) for k in range(3) for s in (-1, 1)])
B_JOINTS = np.array(
    [_circle(R1, math.radians(120 * k) + s * (math.pi / 3 - PHI1)) for k in range(3) for s in (-1, 1)]
)
L_MIN, STROKE = 1.05, 0.95
MASS = 300.0
INERTIA = np.diag([25.0, 25.0, 50.0])
INERTIA_INV = np.linalg.inv(INERTIA)
GRAVITY = 9.81
A1 = math.pi * 0.032**2 / 4
A2 = A1 - math.pi * 0.018**2 / 4
V01 = V02 = 1.5e-4
BETA = 1.2e9
G_IN = 1e-13
K_STOP, C_STOP = 1e8, 1e5
K1, K01, I_MAX = 1.50e-5, 5.13e-9, 0.040
P_TR = 0.5e5
PS, PT = 70e5, 1e5
# friction [viscous, Coulomb, breakaway] per side
EXT = (760.0, 71.0, 245.0)
RET = (945.59, 16.5, 210.0)
V_S, V_EPS = 0.010, 0.001

PARAMETERS = {
    "mass": MASS, "cap_area": A1, "rod_area": A2, "supply_pressure": PS, "tank_pressure": PT,
    "bulk_modulus": BETA, "dead_volume_cap": V01, "dead_volume_rod": V02, "min_length": L_MIN,
    "stroke": STROKE, "internal_leakage": G_IN, "end_stop_stiffness": K_STOP, "end_stop_damping": C_STOP,
    "friction_viscous_extension": EXT[0], "friction_coulomb_extension": EXT[1],
    "friction_breakaway_extension": EXT[2], "friction_viscous_retraction": RET[0],
    "friction_coulomb_retraction": RET[1], "friction_breakaway_retraction": RET[2],
    "friction_stribeck_speed": V_S, "friction_regularisation_speed": V_EPS,
    "transition_pressure": P_TR, "valve_k1": K1, "valve_k01": K01, "rated_current": I_MAX,
}


def quat_to_matrix(q):
    w, x, y, z = q
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
        [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
        [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
    ])


def orifice(k, dp):
    """Regularised turbulent orifice Q = K Δp / √max(|Δp|, p_tr)."""
    return k * dp / np.sqrt(np.maximum(np.abs(dp), P_TR))


def friction(v):
    """Regularised Stribeck friction, signed like v (docs/model.md §7)."""
    ext = v >= 0
    b = np.where(ext, EXT[0], RET[0])
    fc = np.where(ext, EXT[1], RET[1])
    fs = np.where(ext, EXT[2], RET[2])
    return b * v + (fc + (fs - fc) * np.exp(-((v / V_S) ** 2))) * np.tanh(v / V_EPS)


def rhs(y, currents):
    """dy/dt of y = [p (3), q (4, w x y z), v (3), ω (3), pressures (6×2 cap, rod)]."""
    p, q, v, w = y[0:3], y[3:7], y[7:10], y[10:13]
    pr = y[13:25].reshape(6, 2)
    q = q / np.linalg.norm(q)
    r = quat_to_matrix(q)

    # inverse kinematics and leg speeds
    arms = B_JOINTS @ r.T
    legs = p + arms - A_JOINTS
    lengths = np.linalg.norm(legs, axis=1)
    u = legs / lengths[:, None]
    speeds = u @ v + np.cross(arms, u) @ w

    # servovalve bridge (orifices 1 S→cap, 2 S→rod, 3 rod→T, 4 cap→T) and chambers
    i = np.clip(currents, -I_MAX, I_MAX)
    opening = K1 * np.abs(i) + K01
    k13 = np.where(i >= 0, opening, K01)
    k24 = np.where(i >= 0, K01, opening)
    p1 = np.maximum(pr[:, 0], 0.0)
    p2 = np.maximum(pr[:, 1], 0.0)
    q1 = orifice(k13, PS - p1)
    q2 = orifice(k24, PS - p2)
    q3 = orifice(k13, p2 - PT)
    q4 = orifice(k24, p1 - PT)
    s = lengths - L_MIN
    sc = np.clip(s, 0.0, STROKE)
    vol1 = V01 + A1 * sc
    vol2 = V02 + A2 * (STROKE - sc)
    leak = G_IN * (p1 - p2)
    n1 = (q1 - q4) - A1 * speeds - leak
    n2 = -(q3 - q2) + A2 * speeds + leak
    n1 = np.where((pr[:, 0] <= 0.0) & (n1 < 0.0), 0.0, n1)
    n2 = np.where((pr[:, 1] <= 0.0) & (n2 < 0.0), 0.0, n2)
    dpr = np.stack([BETA * n1 / vol1, BETA * n2 / vol2], axis=1)

    # leg forces: piston − friction + end stops
    stop = np.where(
        s < 0.0,
        np.maximum(-K_STOP * s - C_STOP * speeds, 0.0),
        np.where(s > STROKE, np.minimum(-K_STOP * (s - STROKE) - C_STOP * speeds, 0.0), 0.0),
    )
    force = A1 * p1 - A2 * p2 - friction(speeds) + stop

    # Newton–Euler about the centre of mass
    fi = force[:, None] * u
    f = fi.sum(axis=0)
    n = np.cross(arms, fi).sum(axis=0)
    dv = f / MASS - np.array([0.0, 0.0, GRAVITY])
    w_p = r.T @ w
    dw = r @ (INERTIA_INV @ (r.T @ n - np.cross(w_p, INERTIA @ w_p)))
    dq = 0.5 * np.array([
        -w[0] * q[1] - w[1] * q[2] - w[2] * q[3],
        w[0] * q[0] + w[1] * q[3] - w[2] * q[2],
        -w[0] * q[3] + w[1] * q[0] + w[2] * q[1],
        w[0] * q[2] - w[1] * q[1] + w[2] * q[0],
    ])
    return np.concatenate([v, dq, dv, dw, dpr.ravel()])


def rk4_step(y, currents, dt):
    k1 = rhs(y, currents)
    k2 = rhs(y + 0.5 * dt * k1, currents)
    k3 = rhs(y + 0.5 * dt * k2, currents)
    k4 = rhs(y + dt * k3, currents)
    y = y + dt / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
    y[3:7] /= np.linalg.norm(y[3:7])
    return y


def criterion_medians(target: pathlib.Path) -> dict:
    """Median [ns] of every benchmark, keyed by its full id (e.g. plant/derivative)."""
    out = {}
    for est in sorted((target / "criterion").glob("**/new/estimates.json")):
        bench = est.parent / "benchmark.json"
        name = json.loads(bench.read_text())["full_id"] if bench.exists() else str(est.parent.parent)
        out[name] = json.loads(est.read_text())["median"]["point_estimate"]
    return out


def bench_state(target: pathlib.Path):
    path = target / "criterion" / "plant" / "state_1s.json"
    if path.exists():
        d = json.loads(path.read_text())
        y = np.concatenate([d["position_m"], d["quaternion_wxyz"], d["twist"], np.ravel(d["pressures_pa"])])
        return y, np.asarray(d["currents_a"]), f"paper run at t = {d['time_s']:.3f} s ({path})"
    y = np.concatenate([[0.05, -0.02, 1.25], [0.99, 0.05, 0.1, 0.05], [0.2, -0.1, 0.15], [0.1, -0.2, 0.3],
                        np.tile([30e5, 45e5], 6)])
    y[3:7] /= np.linalg.norm(y[3:7])
    return y, np.array([0.01, -0.005, 0.02, -0.015, 0.0, 0.03]), "a fixed moving state (no state_1s.json)"


def check_against_rust(n: int, seed: int = 3):
    """Compare rhs with stewart.Plant.derivative at n random states; return the worst relative errors."""
    try:
        import stewart
    except ImportError:
        return None
    plant = stewart.Plant.preset("davliakos2008")
    params = plant.parameters()
    for k, want in PARAMETERS.items():
        got = params[k]
        assert abs(got - want) <= 1e-15 * abs(want), f"parameter {k}: stewart {got!r}, here {want!r}"
    assert np.allclose(params["base_joints"], A_JOINTS, rtol=0, atol=1e-15)
    assert np.allclose(params["platform_joints"], B_JOINTS, rtol=0, atol=1e-15)
    assert np.allclose(params["inertia_matrix"], INERTIA, rtol=0, atol=0)
    rng = np.random.default_rng(seed)
    worst = {"linear acceleration": 0.0, "angular acceleration": 0.0, "pressure rates": 0.0, "leg speeds": 0.0}
    for j in range(n):
        axis = rng.normal(size=3)
        axis /= np.linalg.norm(axis)
        angle = rng.uniform(0, math.radians(30))
        q = np.concatenate([[math.cos(angle / 2)], math.sin(angle / 2) * axis])
        pos = np.array([rng.uniform(-0.2, 0.2), rng.uniform(-0.2, 0.2), 1.26 + rng.uniform(-0.1, 0.1)])
        # every third state nearly at rest, so the friction's Stribeck and tanh parts matter
        scale = 0.003 if j % 3 == 0 else 0.5
        twist = rng.uniform(-scale, scale, size=6)
        pressures = rng.uniform(2e5, 68e5, size=(6, 2))
        if j % 10 == 1:
            pressures[rng.integers(6), rng.integers(2)] = 0.0  # a chamber at the vapour floor
        currents = rng.uniform(-0.05, 0.05, size=6)  # some beyond ±40 mA: saturation
        pose = stewart.Pose(pos, q)
        state = plant.initial_state(pose, twist, pressures)
        rate = plant.derivative(state, currents)
        y = np.concatenate([pos, q, twist, pressures.ravel()])
        d = rhs(y, currents)
        for key, mine, ref in [
            ("linear acceleration", d[7:10], rate.linear_acceleration),
            ("angular acceleration", d[10:13], rate.angular_acceleration),
            ("pressure rates", d[13:25], np.ravel(rate.pressure_rates)),
            ("leg speeds", None, rate.leg_speeds),
        ]:
            if mine is None:
                r = quat_to_matrix(q)
                arms = B_JOINTS @ r.T
                legs = pos + arms - A_JOINTS
                u = legs / np.linalg.norm(legs, axis=1)[:, None]
                mine = u @ twist[:3] + np.cross(arms, u) @ twist[3:]
            err = np.max(np.abs(mine - ref)) / max(np.max(np.abs(ref)), 1e-300)
            worst[key] = max(worst[key], float(err))
    return worst


def best_per_call(stmt, number: int, repeat: int) -> float:
    return min(timeit.repeat(stmt, number=number, repeat=repeat)) / number


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--target-dir", default="target", help="cargo target directory (default target)")
    ap.add_argument("--checks", type=int, default=200, help="random states checked against stewart (default 200)")
    ap.add_argument("--repeat", type=int, default=7, help="timeit repeats; the best is kept (default 7)")
    args = ap.parse_args()
    target = pathlib.Path(args.target_dir)
    print(f"numpy {np.__version__}, python {sys.version.split()[0]}")

    worst = check_against_rust(args.checks)
    if worst is None:
        print("stewart not importable: rates not checked against the Rust plant")
    else:
        print(f"checked against stewart.Plant.derivative at {args.checks} random states; worst relative error:")
        for k, e in worst.items():
            print(f"  {k:22s} {e:.1e}")
        bad = {k: e for k, e in worst.items() if e > 1e-9}
        if bad:
            sys.exit(f"numpy and Rust disagree beyond 1e-9: {bad}")

    y, currents, where = bench_state(target)
    print(f"timing at {where}")
    t_rhs = best_per_call(lambda: rhs(y, currents), 2000, args.repeat)
    t_step = best_per_call(lambda: rk4_step(y, currents, 1e-4), 500, args.repeat)
    medians = criterion_medians(target)
    d_ns, s_ns = medians.get("plant/derivative"), medians.get("plant/step")
    print()
    print(f"{'':26s} {'numpy':>12s} {'Rust median':>12s} {'ratio':>8s}")
    for name, t, ns in [("derivative (one eval)", t_rhs, d_ns), ("RK4 step (four evals)", t_step, s_ns)]:
        rust = f"{ns:9.1f} ns" if ns else "n/a"
        ratio = f"{t * 1e9 / ns:7.0f}x" if ns else "n/a"
        print(f"{name:26s} {t * 1e6:9.1f} µs {rust:>12s} {ratio:>8s}")
    if d_ns is None:
        print("\nno criterion estimates for plant/*: run `cargo bench --bench plant` first")


if __name__ == "__main__":
    main()
