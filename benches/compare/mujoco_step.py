#!/usr/bin/env python3
"""Cost per RK4 step at dt = 1e-4 s: `stewart simulate --no-mcap` against MuJoCo, in one run.

Both sides run in this script's process tree, one after the other, several
rounds alternating, and are timed by CPU time (user + system):

- MuJoCo: the `davliakos2008` mechanism as a rigid multibody model built here
  (MJCF below, joint coordinates from `stewart.Geometry.preset("davliakos2008")`,
  platform mass and inertia from `stewart.Plant.preset("davliakos2008")`):
  the platform on a free joint; each leg a tree of two light bodies, a
  cylinder hung from the world at the base joint by a universal joint (two
  hinges perpendicular to the neutral leg) and a piston body on a prismatic
  (slide) joint along it; the loop is closed at each platform joint by a
  `connect` equality constraint (a ball joint: three soft equality rows per
  leg). 24 degrees of freedom, 18 constraint rows, 6 left. Each slide carries a
  position servo (stiffness 2e6 N/m, joint damping 2e4 N s/m) whose targets are
  the leg lengths of a 0.5 Hz, 5 cm heave of the platform, set at 1 kHz (in
  Python, between `mj_step(model, data, nstep=10)` calls). Integrator RK4,
  timestep 1e-4 s, 2 s (20,000 steps). No hydraulics, no friction model, no
  controller beyond the servos: MuJoCo computes only the rigid-body dynamics
  (CRBA, RNE, the constraint Jacobian and the soft-constraint solve) four
  times a step.
- stewart: the release `stewart simulate --no-mcap --duration 2 --json`, the
  reference run (hydraulic plant of 25 integrated states plus the energy
  integrals, valve bridge, friction, end stops, Newton–Euler; the 1 kHz
  model-based controller with forward kinematics and the allocation QP;
  500 Hz records and metrics). Its CPU time is the whole child process,
  start-up included; the loop alone (`wall_time_s` of its summary) is given
  beside it.

Per step = CPU time / 20,000 steps. The ratio is MuJoCo's per-step time over
stewart's.

Usage (from the repository root, after
`cargo build --release -p stewart-sim --bin stewart` and installing the
`stewart` Python package and `mujoco` in the venv):
  .venv/bin/python benches/compare/mujoco_step.py [--stewart target/release/stewart] [--rounds 5]
"""

import argparse
import json
import math
import os
import resource
import statistics
import subprocess
import sys
import time

import numpy as np

DT = 1e-4
DURATION = 2.0
STEPS = round(DURATION / DT)
CONTROL_EVERY = 10
LEG_MASS = 1.0  # [kg] per leg body: light legs, 1/300 of the platform each
# stiff loop closures: time constant 5 dt (MuJoCo asks for at least 2 dt)
SOLREF = "0.0005 1"
SOLIMP = "0.95 0.99 0.001"


def _fmt(v):
    return " ".join(f"{x:.9g}" for x in v)


def _quat_z_to(u):
    """Unit quaternion (w, x, y, z) rotating +z onto the unit vector u."""
    z = np.array([0.0, 0.0, 1.0])
    axis = np.cross(z, u)
    s = np.linalg.norm(axis)
    c = float(np.dot(z, u))
    if s < 1e-12:
        return np.array([1.0, 0.0, 0.0, 0.0])
    angle = math.atan2(s, c)
    axis = axis / s
    return np.concatenate([[math.cos(angle / 2)], math.sin(angle / 2) * axis])


def mechanism():
    """Joints, neutral pose, mass and inertia of the davliakos2008 preset."""
    import stewart

    geometry = stewart.Geometry.preset("davliakos2008")
    params = stewart.Plant.preset("davliakos2008").parameters()
    a = np.asarray(geometry.base_joints)
    b = np.asarray(geometry.platform_joints)
    neutral = geometry.neutral
    return {
        "a": a,
        "b": b,
        "position": np.asarray(neutral.position),
        "quaternion": np.asarray(neutral.quaternion),
        "mass": float(params["mass"]),
        "inertia": [float(x) for x in params["inertia"]],
        "min_length": geometry.min_length,
        "stroke": geometry.stroke,
    }


def mjcf(m):
    """The MJCF model of the mechanism `m` (see the module docstring)."""
    p0, q0 = m["position"], m["quaternion"]
    assert np.allclose(q0, [1, 0, 0, 0]), "the neutral pose is not rotated"
    legs, equalities, actuators = [], [], []
    platform_sites = "".join(f'\n      <site name="joint{i}" pos="{_fmt(m["b"][i])}"/>' for i in range(6))
    for i in range(6):
        a, b = m["a"][i], m["b"][i]
        leg = p0 + b - a
        length = float(np.linalg.norm(leg))
        u = leg / length
        q = _quat_z_to(u)
        # piston body: slide along the cylinder's z; its tip is the platform joint at slide 0
        legs.append(f"""
    <body name="cyl{i}" pos="{_fmt(a)}" quat="{_fmt(q)}">
      <joint name="u{i}a" type="hinge" axis="1 0 0"/>
      <joint name="u{i}b" type="hinge" axis="0 1 0"/>
      <geom type="capsule" fromto="0 0 0 0 0 {length / 2:.9g}" size="0.03" mass="{LEG_MASS}"/>
      <body name="rod{i}">
        <joint name="s{i}" type="slide" axis="0 0 1" damping="2e4"/>
        <geom type="capsule" fromto="0 0 {length / 2:.9g} 0 0 {length:.9g}" size="0.015" mass="{LEG_MASS}"/>
        <site name="tip{i}" pos="0 0 {length:.9g}"/>
      </body>
    </body>""")
        equalities.append(f'    <connect body1="rod{i}" body2="platform" anchor="0 0 {length:.9g}" solref="{SOLREF}" solimp="{SOLIMP}"/>')
        actuators.append(f'    <position name="a{i}" joint="s{i}" kp="2e6" ctrlrange="-0.5 0.5" ctrllimited="true"/>')
    ixx, iyy, izz = m["inertia"]
    return f"""<mujoco model="davliakos2008">
  <option timestep="{DT}" integrator="RK4" gravity="0 0 -9.81"/>
  <worldbody>
    <body name="platform" pos="{_fmt(p0)}">
      <freejoint/>
      <inertial pos="0 0 0" mass="{m["mass"]}" diaginertia="{ixx} {iyy} {izz}"/>{platform_sites}
    </body>{"".join(legs)}
  </worldbody>
  <equality>
{chr(10).join(equalities)}
  </equality>
  <actuator>
{chr(10).join(actuators)}
  </actuator>
</mujoco>
"""


def leg_targets(m, t):
    """Slide targets (length change from neutral) of a 0.5 Hz, 5 cm heave at time t."""
    p = m["position"] + np.array([0.0, 0.0, 0.05 * math.sin(math.pi * t)])
    neutral = np.linalg.norm(m["position"] + m["b"] - m["a"], axis=1)
    return np.linalg.norm(p + m["b"] - m["a"], axis=1) - neutral


def run_mujoco(model_xml, m, samples):
    """One 2 s run; CPU seconds of the stepping loop and the platform's final height."""
    import mujoco

    model = mujoco.MjModel.from_xml_string(model_xml)
    data = mujoco.MjData(model)
    assert model.opt.integrator == mujoco.mjtIntegrator.mjINT_RK4
    assert (model.nv, model.neq) == (24, 6), (model.nv, model.neq)
    mujoco.mj_forward(model, data)
    start = time.process_time()
    for k in range(0, STEPS, CONTROL_EVERY):
        data.ctrl[:] = samples[k // CONTROL_EVERY]
        mujoco.mj_step(model, data, nstep=CONTROL_EVERY)
    cpu = time.process_time() - start
    assert np.all(np.isfinite(data.qpos)), "MuJoCo diverged"
    return cpu, float(data.qpos[2]), data


def run_stewart(binary):
    """One `stewart simulate --no-mcap --duration 2 --json`: child CPU seconds and its summary."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    out = subprocess.run(
        [binary, "simulate", "--no-mcap", "--duration", str(DURATION), "--json"],
        check=True,
        capture_output=True,
        text=True,
    )
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    summary = json.loads(out.stdout)
    assert summary["steps"] == STEPS, summary["steps"]
    return cpu, summary


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--stewart", default="target/release/stewart", help="the release CLI")
    ap.add_argument("--rounds", type=int, default=5, help="alternating rounds of both sides")
    ap.add_argument("--print-mjcf", action="store_true", help="print the MJCF model and exit")
    args = ap.parse_args()

    import mujoco

    m = mechanism()
    xml = mjcf(m)
    if args.print_mjcf:
        print(xml)
        return
    samples = [leg_targets(m, k * DT) for k in range(0, STEPS, CONTROL_EVERY)]

    # the model closes its loops: the platform joints stay on the piston tips
    _, z, data = run_mujoco(xml, m, samples)
    gap = max(float(np.linalg.norm(data.site(f"tip{i}").xpos - data.site(f"joint{i}").xpos)) for i in range(6))
    print(f"mujoco {mujoco.__version__}; {os.path.basename(args.stewart)} at {args.stewart}; "
          f"load average {os.getloadavg()[0]:.2f}")
    print(f"MuJoCo model: nq {data.model.nq}, nv {data.model.nv}, equality rows {int(np.sum(data.efc_type == mujoco.mjtConstraint.mjCNSTR_EQUALITY))}; "
          f"after 2 s the platform is at z = {z:.4f} m (heave target {m['position'][2]:.3f} m "
          f"+ 0.05 sin(pi t)); loop-closure residual {gap:.2e} m")

    mj, st, st_loop = [], [], []
    for r in range(args.rounds):
        cpu, _, _ = run_mujoco(xml, m, samples)
        mj.append(cpu / STEPS)
        cpu, summary = run_stewart(args.stewart)
        st.append(cpu / STEPS)
        st_loop.append(summary["wall_time_s"] / STEPS)
        print(f"round {r + 1}: MuJoCo {mj[-1] * 1e6:.2f} µs/step, stewart {st[-1] * 1e6:.3f} µs/step "
              f"(process CPU; its loop's wall time {st_loop[-1] * 1e6:.3f} µs/step), ratio {mj[-1] / st[-1]:.1f}")
    mj_med, st_med = statistics.median(mj), statistics.median(st)
    # CPU time against CPU time: the loop's wall time also counts waiting for a CPU on a busy machine
    print(f"median of {args.rounds}: MuJoCo RK4 {mj_med * 1e6:.2f} µs/step (CPU); "
          f"stewart {st_med * 1e6:.3f} µs/step (CPU, whole process); MuJoCo / stewart = {mj_med / st_med:.1f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
