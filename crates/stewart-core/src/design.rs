//! Design (sizing) of an electrohydraulic platform after [Bose] §III–VI:
//! inverse analysis of a motion, the sizing report with an adequacy check
//! of a chosen cylinder / valve / pump set, and a search over the layout.
//!
//! # Inverse analysis, stage by stage
//!
//! For every sample of a desired motion (pose, twist `[v; ω]`, accelerations
//! `(a, α)`, all in W):
//!
//! 1. **Kinematics** ([Bose] eq. 3–9, docs/model.md §4). Leg `i` runs from the
//!    base joint centre `B_i` to the platform joint centre `T_i = p + R b_i`;
//!    `l_i = |T_i − B_i|`, `u_i` the unit leg axis; joint angles at both
//!    ends against the neutral leg axis ([Bose] eq. 6d–6e). The platform
//!    joint moves with `v_T = v + ω × r`, `a_T = a + α × r + ω × (ω × r)`
//!    (`r = R b_i`, [Bose] eq. 9a, 13d); then
//!    `l̇ = u·v_T`, `u̇ = (v_T − l̇ u)/l`, `l̈ = u·a_T + l |u̇|²`,
//!    `ü = (a_T − l̈ u − 2 l̇ u̇)/l`.
//! 2. **Leg inertia** ([Bose] eq. 11, 13; docs/model.md §5). Each leg is a
//!    cylinder body pivoting about `B` (mass `m_c`, centre at `r_c` from `B`,
//!    transverse inertia `I_c` about its centre) and a piston body sliding in
//!    it (`m_p`, centre at `d_p` from `T`, i.e. at `r_p = l − d_p` from `B`,
//!    `I_p`). Body accelerations: `a_c = r_c ü`,
//!    `a_p = l̈ u + 2 l̇ u̇ + r_p ü`. The joints pass forces only (a
//!    spherical joint at `T`, a universal joint at `B` whose only torque is
//!    about the leg axis, where the bodies have no inertia). The moment of the
//!    whole leg about the fixed point `B`,
//!    `M_B = u × [m_c r_c (a_c + g e_z) + m_p r_p (a_p + g e_z)] + (I_c + I_p) u × ü`,
//!    must come from the platform's force at `T`: its transverse part is
//!    `R_⊥ = (M_B × u)/l`. The axial balance of the piston body gives the
//!    axial force of the leg on the platform
//!    `F_i = F_p,i − F_fr(l̇_i) − m_p (a_p·u + g u_z)` ([Bose] eq. 11 with the
//!    piston's weight added), `F_p = A1 p1 − A2 p2` the piston force.
//!    The full force of leg `i` on the platform is `F_i u_i − R_⊥,i`.
//!    [Bose] eq. 13a instead sums the lumped bodies' transverse inertia
//!    forces; that is the force balance of the leg with no share carried by
//!    the base joint, which the moment balance about `B` corrects.
//! 3. **Platform inverse dynamics** ([Bose] eq. 16, docs/model.md §5). With the
//!    required wrench `W = [m (a + g e_z); I_W α + ω × I_W ω]`
//!    ([`required_wrench`]) and the legs' transverse forces
//!    `W_⊥ = Σ [−R_⊥,i; r_i × (−R_⊥,i)]`, the axial forces are
//!    `F = J⁻ᵀ (W − W_⊥)`; the piston forces follow from step 2, the base
//!    joint reactions from the leg's force balance
//!    `R_B = Σ m (a + g e_z) + (force of the leg on the platform)`.
//! 4. **Valve and chambers** ([Bose] eq. 10, docs/model.md §6.3). Incompressible
//!    steady flows: `Q1 = A1 l̇ + G_in (p1 − p2)` into the cap chamber,
//!    `Q2 = A2 l̇ + G_in (p1 − p2)` out of the rod chamber, through the
//!    four-orifice bridge of the valve ([`Valve::flows`], dead band and
//!    leakage `c_l` included, the plant's laminar blend below `p_tr`). For a
//!    given command each chamber equation is monotone in its own pressure
//!    and is solved for it; the command is then the root of
//!    `A1 p1(e) − A2 p2(e) = F_p` ([`solve_bridge`]). Flows into and out of
//!    each cylinder and the supply flow `Σ (Q_orifice1 + Q_orifice2)`
//!    (docs/model.md §6.5) follow. [Bose]'s pump flow ([Bose] eq. 9d–9e: the flow
//!    the motion displaces, without valve leakage) is reported next to it as
//!    `Σ max(A1 l̇, −A2 l̇)`.
//!
//! The sizing report runs the six basic motions of [`Envelope`] (each from
//! neutral to `+limit` and to `−limit`, trapezoidal speed profiles),
//! summarises them per motion and overall, and checks a chosen set of
//! components with margins. [`search_geometry`] sweeps the [Bose] layout
//! (`θs`, disc height, stroke, joint radii) against the joint-angle, stroke
//! and force limits and picks a design by a stated [`Criterion`].
//!
//! Every result is a plain struct with public fields, SI units throughout.

pub use crate::dynamics::LegInertia;
use crate::dynamics::{GRAVITY, MassProperties, required_wrench};
use crate::error::{ParameterError, finite, non_negative, positive};
use crate::friction::Friction;
use crate::geometry::Geometry;
use crate::hydraulics::{BridgeFlows, Cylinder, LPM_PER_SQRT_BAR, Supply, VAPOUR_PRESSURE, Valve};
use crate::kinematics::{inverse_kinematics, joint_angles};
use crate::math::{Lu6, Vec3, Vec6};
use crate::plant::{Plant, PlantParameters};
use crate::pose::Pose;
use crate::trajectory::{Axis, BasicMotion, DesiredMotion, Envelope, Trajectory};
use serde::Serialize;
use thiserror::Error;

/// 1 L/min in m³/s.
pub const M3S_PER_LPM: f64 = 1e-3 / 60.0;

/// [Bose] §VI: the peak pump flow it reports for heave at 0.3 m/s [L/min].
pub const BOSE_REPORTED_PEAK_FLOW_LPM: f64 = 49.91;

/// The command search extends to this multiple of the valve's rated command,
/// so that a demand beyond the rating is reported with the command it would
/// need (and fails the adequacy check) rather than cut off.
pub const COMMAND_SEARCH_FACTOR: f64 = 10.0;

/// The design analysis failed.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum DesignError {
    #[error(transparent)]
    Parameter(#[from] ParameterError),
    /// The leg Jacobian is singular at a sample: no leg forces realise the motion.
    #[error("singular pose in {motion} at t = {time:.4} s: no leg forces realise the motion")]
    Singular { motion: String, time: f64 },
}

// ---------------------------------------------------------------------------
// inverse dynamics with massive legs ([`LegInertia`] lives in `dynamics`,
// next to its forward counterpart, and is re-exported here)

/// Loads of the six legs at one sample of a motion (step 1–3 of the module
/// docs). Forces in W [N]; "on the platform" means exerted by the leg on it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LegDynamics {
    /// leg lengths `l` [m]
    pub lengths: Vec6,
    /// leg speeds `l̇` [m/s]
    pub speeds: Vec6,
    /// leg accelerations `l̈` [m/s²]
    pub accelerations: Vec6,
    /// unit leg axes `u`, base → platform, in W
    pub directions: [Vec3; 6],
    /// axial force of each leg on the platform `F_i` [N] (positive pushes)
    pub axial_forces: Vec6,
    /// friction force, signed like the leg speed [N]
    pub friction_forces: Vec6,
    /// piston force the oil must deliver, `F_i + F_fr + m_p (a_p·u + g u_z)` [N]
    pub piston_forces: Vec6,
    /// transverse force of each leg on the platform (perpendicular to `u`) [N], in W
    pub transverse_forces_w: [Vec3; 6],
    /// full force of each leg on the platform, through the platform joint [N], in W
    pub platform_joint_forces_w: [Vec3; 6],
    /// force of the base on each leg, through the base joint [N], in W
    pub base_joint_forces_w: [Vec3; 6],
}

/// Inverse dynamics of the platform on massive legs (module docs, steps
/// 1–3). `None` at a singular pose (the Jacobian cannot be factored).
pub fn inverse_dynamics(
    geometry: &Geometry,
    body: &MassProperties,
    friction: &Friction,
    legs: &LegInertia,
    motion: &DesiredMotion,
) -> Option<LegDynamics> {
    let kin = inverse_kinematics(geometry, &motion.pose);
    let v = motion.twist.linear;
    let w = motion.twist.angular;
    let a = motion.linear_acceleration;
    let alpha = motion.angular_acceleration;
    let g = Vec3::new(0.0, 0.0, GRAVITY);
    let mut out = LegDynamics {
        lengths: Vec6::zeros(),
        speeds: Vec6::zeros(),
        accelerations: Vec6::zeros(),
        directions: kin.directions,
        axial_forces: Vec6::zeros(),
        friction_forces: Vec6::zeros(),
        piston_forces: Vec6::zeros(),
        transverse_forces_w: [Vec3::zeros(); 6],
        platform_joint_forces_w: [Vec3::zeros(); 6],
        base_joint_forces_w: [Vec3::zeros(); 6],
    };
    let mut piston_axial = Vec6::zeros();
    let mut momentum_rate = [Vec3::zeros(); 6];
    let mut wrench_transverse = Vec6::zeros();
    for i in 0..6 {
        // kinematics of the leg from the motion of its platform joint
        let r = kin.arms_w[i];
        let top = motion.pose.position + r;
        let v_top = v + w.cross(&r);
        let a_top = a + alpha.cross(&r) + w.cross(&w.cross(&r));
        let d = top - geometry.base_joints()[i];
        let l = d.norm();
        let u = d / l;
        let ld = u.dot(&v_top);
        let ud = (v_top - ld * u) / l;
        let ldd = u.dot(&a_top) + l * ud.norm_squared();
        let udd = (a_top - ldd * u - 2.0 * ld * ud) / l;
        out.lengths[i] = l;
        out.speeds[i] = ld;
        out.accelerations[i] = ldd;
        // the two bodies: moment about the base joint, then the transverse reaction at the top
        let rc = legs.cylinder_centre;
        let rp = l - legs.piston_centre;
        let a_c = rc * udd;
        let a_p = ldd * u + 2.0 * ld * ud + rp * udd;
        let (mc, mp) = (legs.cylinder_mass, legs.piston_mass);
        let moment_b = u.cross(&(mc * rc * (a_c + g) + mp * rp * (a_p + g)))
            + (legs.cylinder_inertia + legs.piston_inertia) * u.cross(&udd);
        // the platform's force on the leg at T, perpendicular part; the leg pushes back with its negative
        let transverse = -moment_b.cross(&u) / l;
        out.transverse_forces_w[i] = transverse;
        piston_axial[i] = mp * (a_p + g).dot(&u);
        momentum_rate[i] = mc * (a_c + g) + mp * (a_p + g);
        let n = r.cross(&transverse);
        wrench_transverse += Vec6::new(transverse.x, transverse.y, transverse.z, n.x, n.y, n.z);
    }
    // platform: Jᵀ F = W − W_⊥
    let wrench = required_wrench(body, &motion.pose, &motion.twist, &a, &alpha);
    let lu = Lu6::new(&kin.jacobian())?;
    let axial = lu.solve_transpose(&(wrench - wrench_transverse));
    if !axial.iter().all(|f| f.is_finite()) {
        return None;
    }
    for i in 0..6 {
        let u = kin.directions[i];
        out.axial_forces[i] = axial[i];
        out.friction_forces[i] = friction.force(out.speeds[i]);
        out.piston_forces[i] = axial[i] + out.friction_forces[i] + piston_axial[i];
        let on_platform = axial[i] * u + out.transverse_forces_w[i];
        out.platform_joint_forces_w[i] = on_platform;
        out.base_joint_forces_w[i] = momentum_rate[i] + on_platform;
    }
    Some(out)
}

// ---------------------------------------------------------------------------
// the valve: steady bridge flows for a force and a speed

/// Steady state of one leg's valve and chambers for a piston force and speed.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct BridgeSolution {
    /// valve command [V for a proportional valve, A for a servovalve]; may
    /// exceed the rating (up to [`COMMAND_SEARCH_FACTOR`] times it)
    pub command: f64,
    /// cap-side chamber pressure [Pa absolute]
    pub cap_pressure: f64,
    /// rod-side chamber pressure [Pa absolute]
    pub rod_pressure: f64,
    /// net flow into the cap chamber [m³/s]
    pub cap_flow: f64,
    /// net flow out of the rod chamber [m³/s]
    pub rod_flow: f64,
    /// flow drawn from the supply by this valve [m³/s]
    pub supply_flow: f64,
    /// flow returned to tank by this valve [m³/s]
    pub tank_flow: f64,
    /// false when no command in the search range realises the force (it
    /// lies beyond the stall force, or the valve is closed); the other
    /// fields then describe the command at the end of the search range
    pub reachable: bool,
}

/// Pressure `p` of a chamber fed from `source` through conductance `k_in`
/// and drained to `sink` through `k_out`, with net inflow `q`:
/// `k_in f(source − p) − k_out f(p − sink) = q`, `f` the regularised orifice
/// law. The left side falls strictly with `p`, so the root is unique.
fn throttled_pressure(k_in: f64, k_out: f64, source: f64, sink: f64, q: f64, p_tr: f64) -> Option<f64> {
    let h = |p: f64| {
        crate::hydraulics::orifice_flow(k_in, source - p, p_tr)
            - crate::hydraulics::orifice_flow(k_out, p - sink, p_tr)
            - q
    };
    if k_in <= 0.0 && k_out <= 0.0 {
        return None;
    }
    let span = (source - sink).abs().max(1e5);
    let (mut lo, mut hi) = (sink.min(source), sink.max(source));
    let (mut h_lo, mut h_hi) = (h(lo), h(hi));
    let mut step = span;
    for _ in 0..200 {
        if h_lo >= 0.0 {
            break;
        }
        hi = lo;
        h_hi = h_lo;
        lo -= step;
        step *= 2.0;
        h_lo = h(lo);
    }
    step = span;
    for _ in 0..200 {
        if h_hi <= 0.0 {
            break;
        }
        lo = hi;
        h_lo = h_hi;
        hi += step;
        step *= 2.0;
        h_hi = h(hi);
    }
    if !(h_lo >= 0.0 && h_hi <= 0.0) {
        return None;
    }
    Some(brent(h, lo, hi, h_lo, h_hi, 1e-10 * span.max(hi - lo)))
}

/// Chamber pressures `(p1, p2)` [Pa] at a command and leg speed, flows
/// `A l̇` plus internal leakage (fixed-point iteration on the leakage).
fn chamber_pressures(
    valve: &Valve,
    cylinder: &Cylinder,
    supply: &Supply,
    command: f64,
    speed: f64,
) -> Option<(f64, f64)> {
    let (k13, k24) = valve.openings(command);
    let p_tr = valve.transition_pressure();
    let (ps, pt) = (supply.pressure, supply.tank_pressure);
    let iterations = if cylinder.internal_leakage > 0.0 { 8 } else { 1 };
    let mut leak = 0.0;
    let mut p = (ps, pt);
    for _ in 0..iterations {
        let q1 = cylinder.cap_area * speed + leak;
        let q2 = cylinder.rod_area * speed + leak;
        // cap: k13 f(ps − p1) − k24 f(p1 − pT) = Q1; rod: k24 f(ps − p2) − k13 f(p2 − pT) = −Q2
        let p1 = throttled_pressure(k13, k24, ps, pt, q1, p_tr)?;
        let p2 = throttled_pressure(k24, k13, ps, pt, -q2, p_tr)?;
        leak = cylinder.internal_leakage * (p1 - p2);
        p = (p1, p2);
    }
    Some(p)
}

/// The valve command, chamber pressures and flows at which one leg delivers
/// piston force `force` [N] at speed `speed` [m/s] in steady, incompressible
/// flow (module docs, step 4; docs/model.md §6.3, [Bose] eq. 10–11).
///
/// The root is sought first on the branch whose main path feeds the motion
/// (command of the speed's sign, at rest the sign that raises the force
/// towards the demand); there the force is monotone in the command. A demand
/// on the far side of the dead-band value (braking an extending leg, say)
/// is sought on the other branch. A demand equal to the dead-band value
/// returns command 0. Commands up to [`COMMAND_SEARCH_FACTOR`] × rating are
/// searched.
pub fn solve_bridge(valve: &Valve, cylinder: &Cylinder, supply: &Supply, force: f64, speed: f64) -> BridgeSolution {
    let rated = valve.rated_command();
    let limit = COMMAND_SEARCH_FACTOR * rated;
    let dead_band = match valve {
        Valve::Proportional(v) => v.dead_band,
        Valve::Servo(_) => 0.0,
    };
    let force_at =
        |e: f64| chamber_pressures(valve, cylinder, supply, e, speed).map(|(p1, p2)| cylinder.piston_force(p1, p2));
    let finish = |command: f64, reachable: bool| {
        let (p1, p2) = chamber_pressures(valve, cylinder, supply, command, speed).unwrap_or((f64::NAN, f64::NAN));
        let f: BridgeFlows = valve.flows(command, p1, p2, supply, supply.pressure);
        let ok = p1.is_finite() && p2.is_finite();
        BridgeSolution {
            command,
            cap_pressure: if ok { p1 } else { 0.0 },
            rod_pressure: if ok { p2 } else { 0.0 },
            cap_flow: if ok { f.cap_in } else { 0.0 },
            rod_flow: if ok { f.rod_out } else { 0.0 },
            supply_flow: if ok { f.supply } else { 0.0 },
            tank_flow: if ok { f.tank } else { 0.0 },
            reachable: reachable && ok,
        }
    };
    let Some(f0) = force_at(0.0) else { return finish(0.0, false) };
    let scale = cylinder.cap_area * supply.pressure;
    if (force - f0).abs() <= 1e-9 * scale {
        return finish(0.0, true);
    }
    // the main branch: the sign of the speed; at rest, the side of the demand
    let s = if speed > 0.0 || (speed == 0.0 && force > f0) { 1.0 } else { -1.0 };
    let x0 = dead_band;
    let tol = 1e-10 * rated;
    // g(x) > 0 once the command s·x has moved the force past the demand
    let beyond = |x: f64, sign: f64| force_at(sign * x).map(|f| sign * (f - force));
    if s * (force - f0) > 0.0 {
        // the main branch is monotone: bisect between the dead band and the search limit
        let (Some(g0), Some(g1)) = (beyond(x0, s), beyond(limit, s)) else { return finish(s * limit, false) };
        if g1 < 0.0 {
            return finish(s * limit, false);
        }
        let x = brent(|x| beyond(x, s).unwrap_or(f64::NAN), x0, limit, g0, g1, tol);
        return finish(s * x, true);
    }
    // the other branch (the demand lies on the far side of the dead-band value):
    // the force need not be monotone there, so scan for the first crossing
    let o = -s;
    let n = 64;
    let mut prev_x = x0;
    let Some(mut prev_g) = beyond(x0, o) else { return finish(o * limit, false) };
    for k in 1..=n {
        let x = x0 + (limit - x0) * (k as f64 / n as f64).powi(2);
        let Some(g) = beyond(x, o) else { break };
        if prev_g < 0.0 && g >= 0.0 {
            let x = brent(|x| beyond(x, o).unwrap_or(f64::NAN), prev_x, x, prev_g, g, tol);
            return finish(o * x, true);
        }
        prev_x = x;
        prev_g = g;
    }
    finish(o * limit, false)
}

/// Brent's root finder on a bracket `[a, b]` with `f(a)`, `f(b)` of
/// opposite signs (or one zero); returns within `xtol`.
fn brent(f: impl Fn(f64) -> f64, a: f64, b: f64, fa: f64, fb: f64, xtol: f64) -> f64 {
    let (mut a, mut b, mut fa, mut fb) = (a, b, fa, fb);
    if fa == 0.0 {
        return a;
    }
    if fb == 0.0 {
        return b;
    }
    let (mut c, mut fc) = (a, fa);
    let mut d = b - a;
    let mut e = d;
    for _ in 0..200 {
        if (fb > 0.0) == (fc > 0.0) {
            c = a;
            fc = fa;
            d = b - a;
            e = d;
        }
        if fc.abs() < fb.abs() {
            a = b;
            b = c;
            c = a;
            fa = fb;
            fb = fc;
            fc = fa;
        }
        let tol = 2.0 * f64::EPSILON * b.abs() + 0.5 * xtol;
        let m = 0.5 * (c - b);
        if m.abs() <= tol || fb == 0.0 {
            return b;
        }
        if e.abs() >= tol && fa.abs() > fb.abs() {
            // inverse quadratic interpolation or secant
            let s = fb / fa;
            let (mut p, mut q);
            if a == c {
                p = 2.0 * m * s;
                q = 1.0 - s;
            } else {
                let qa = fa / fc;
                let r = fb / fc;
                p = s * (2.0 * m * qa * (qa - r) - (b - a) * (r - 1.0));
                q = (qa - 1.0) * (r - 1.0) * (s - 1.0);
            }
            if p > 0.0 {
                q = -q;
            } else {
                p = -p;
            }
            if 2.0 * p < (3.0 * m * q - (tol * q).abs()).min((e * q).abs()) {
                e = d;
                d = p / q;
            } else {
                d = m;
                e = m;
            }
        } else {
            d = m;
            e = m;
        }
        a = b;
        fa = fb;
        b += if d.abs() > tol { d } else { tol.copysign(m) };
        fb = f(b);
        if !fb.is_finite() {
            // fall back to bisection towards c
            b = 0.5 * (a + c);
            fb = f(b);
            if !fb.is_finite() {
                return a;
            }
        }
    }
    b
}

// ---------------------------------------------------------------------------
// inverse analysis of a motion

/// Everything the inverse analysis computes at one sample. Arrays are per
/// leg (0..5); forces are those of the leg on the platform unless named
/// otherwise; pressures absolute.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct InverseSample {
    /// time [s]
    pub time: f64,
    /// desired centre-of-mass position in W [m]
    pub position: [f64; 3],
    /// desired orientation, quaternion (w, x, y, z)
    pub orientation_wxyz: [f64; 4],
    /// leg lengths between the joint centres [m]
    pub lengths: [f64; 6],
    /// piston positions `l − l_min` [m] (0 fully retracted, stroke fully extended)
    pub piston_positions: [f64; 6],
    /// base joint angles against the neutral leg axis [rad]
    pub base_joint_angles: [f64; 6],
    /// platform joint angles against the neutral leg axis (moving with R) [rad]
    pub platform_joint_angles: [f64; 6],
    /// leg speeds `l̇` [m/s]
    pub leg_speeds: [f64; 6],
    /// leg accelerations `l̈` [m/s²]
    pub leg_accelerations: [f64; 6],
    /// axial force of each leg on the platform [N]
    pub leg_forces: [f64; 6],
    /// friction force, signed like the speed [N]
    pub friction_forces: [f64; 6],
    /// piston force `A1 p1 − A2 p2` the oil must deliver [N]
    pub piston_forces: [f64; 6],
    /// magnitude of the transverse force through the platform joint [N]
    pub transverse_forces: [f64; 6],
    /// magnitude of the full platform joint force [N]
    pub platform_joint_forces: [f64; 6],
    /// magnitude of the full base joint force [N]
    pub base_joint_forces: [f64; 6],
    /// cap-side chamber pressures [Pa absolute]
    pub cap_pressures: [f64; 6],
    /// rod-side chamber pressures [Pa absolute]
    pub rod_pressures: [f64; 6],
    /// valve commands [V or A]
    pub commands: [f64; 6],
    /// whether each leg's force is reachable by its valve
    pub reachable: [bool; 6],
    /// net flow into each cap chamber [m³/s]
    pub cap_flows: [f64; 6],
    /// net flow out of each rod chamber [m³/s]
    pub rod_flows: [f64; 6],
    /// flow each valve draws from the supply (leakage included) [m³/s]
    pub valve_supply_flows: [f64; 6],
    /// flow each valve returns to tank [m³/s]
    pub valve_tank_flows: [f64; 6],
    /// total flow the power pack delivers, `Σ (Q_1 + Q_2)` [m³/s]
    pub supply_flow: f64,
    /// total flow the motion displaces from the supply side, without valve
    /// leakage, `Σ max(A1 l̇, −A2 l̇)` ([Bose]'s pump flow, eq. 9d–9e) [m³/s]
    pub displaced_flow: f64,
    /// power pack pressure [Pa absolute]
    pub supply_pressure: f64,
    /// hydraulic power `(ps − pT) Q_s` [W]
    pub hydraulic_power: f64,
}

/// The inverse analysis of one motion, sample by sample.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct InverseAnalysis {
    /// name of the motion, e.g. `heave+`
    pub name: String,
    pub samples: Vec<InverseSample>,
    /// false when the valve step was skipped: pressures, commands and
    /// valve flows are then zero
    pub valve_solved: bool,
}

/// How an inverse analysis is run.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct InverseOptions {
    /// solve the valve and chamber equations (step 4); off, only the
    /// mechanics and the displaced flow are computed
    pub solve_valve: bool,
}

impl Default for InverseOptions {
    fn default() -> Self {
        Self { solve_valve: true }
    }
}

/// Uniform sample times over `[start, end]` with step `dt` (the end
/// included).
pub fn uniform_times(start: f64, end: f64, dt: f64) -> Result<Vec<f64>, ParameterError> {
    finite("start", start)?;
    finite("end", end)?;
    positive("dt", dt)?;
    if end < start {
        return Err(ParameterError::new("end", end, format!("must not precede start = {start}")));
    }
    let n = ((end - start) / dt).ceil() as usize;
    if n > 10_000_000 {
        return Err(ParameterError::new("dt", dt, "gives more than 1e7 samples"));
    }
    let mut t: Vec<f64> = (0..n).map(|k| start + k as f64 * dt).collect();
    t.push(end);
    Ok(t)
}

/// Sample times of a basic motion: uniform with step `dt`, plus the instants
/// where the trapezoid changes phase and their left limits, so that the
/// peaks of speed and acceleration are sampled exactly.
pub fn basic_motion_times(motion: &BasicMotion, dt: f64) -> Result<Vec<f64>, ParameterError> {
    let p = motion.profile;
    let duration = p.duration();
    let mut t = uniform_times(motion.start, motion.start + duration, dt)?;
    let peak = p.max_speed.min((p.distance.abs() * p.acceleration).sqrt());
    let ramp = peak / p.acceleration;
    for b in [ramp, duration - ramp] {
        let tb = motion.start + b;
        t.push(tb);
        t.push(tb - 1e-9 * tb.abs().max(1.0));
    }
    t.retain(|x| *x >= motion.start && *x <= motion.start + duration);
    t.sort_by(f64::total_cmp);
    t.dedup();
    Ok(t)
}

fn arr(v: &Vec6) -> [f64; 6] {
    [v[0], v[1], v[2], v[3], v[4], v[5]]
}

/// Inverse analysis of `trajectory` at the given times (module docs).
pub fn inverse_analysis(
    plant: &Plant,
    legs: &LegInertia,
    name: &str,
    trajectory: &Trajectory,
    times: &[f64],
    options: &InverseOptions,
) -> Result<InverseAnalysis, DesignError> {
    legs.validate()?;
    let p = plant.params();
    let g = &p.geometry;
    let cyl = &p.cylinder;
    let (ps, pt) = (p.supply.pressure, p.supply.tank_pressure);
    let mut samples = Vec::with_capacity(times.len());
    for (k, &t) in times.iter().enumerate() {
        finite(&format!("times[{k}]"), t)?;
        let m = trajectory.sample(t);
        let dynamics = inverse_dynamics(g, &p.body, &p.friction, legs, &m)
            .ok_or_else(|| DesignError::Singular { motion: name.to_string(), time: t })?;
        let ja = joint_angles(g, &m.pose);
        let mut s = InverseSample {
            time: t,
            position: [m.pose.position.x, m.pose.position.y, m.pose.position.z],
            orientation_wxyz: m.pose.quaternion_wxyz(),
            lengths: arr(&dynamics.lengths),
            piston_positions: arr(&dynamics.lengths.add_scalar(-g.min_length())),
            base_joint_angles: ja.base,
            platform_joint_angles: ja.platform,
            leg_speeds: arr(&dynamics.speeds),
            leg_accelerations: arr(&dynamics.accelerations),
            leg_forces: arr(&dynamics.axial_forces),
            friction_forces: arr(&dynamics.friction_forces),
            piston_forces: arr(&dynamics.piston_forces),
            transverse_forces: [0.0; 6],
            platform_joint_forces: [0.0; 6],
            base_joint_forces: [0.0; 6],
            cap_pressures: [0.0; 6],
            rod_pressures: [0.0; 6],
            commands: [0.0; 6],
            reachable: [false; 6],
            cap_flows: [0.0; 6],
            rod_flows: [0.0; 6],
            valve_supply_flows: [0.0; 6],
            valve_tank_flows: [0.0; 6],
            supply_flow: 0.0,
            displaced_flow: 0.0,
            supply_pressure: ps,
            hydraulic_power: 0.0,
        };
        for i in 0..6 {
            s.transverse_forces[i] = dynamics.transverse_forces_w[i].norm();
            s.platform_joint_forces[i] = dynamics.platform_joint_forces_w[i].norm();
            s.base_joint_forces[i] = dynamics.base_joint_forces_w[i].norm();
            let v = dynamics.speeds[i];
            s.displaced_flow += (cyl.cap_area * v).max(-cyl.rod_area * v);
            if options.solve_valve {
                let b = solve_bridge(&p.valve, cyl, &p.supply, dynamics.piston_forces[i], v);
                s.cap_pressures[i] = b.cap_pressure;
                s.rod_pressures[i] = b.rod_pressure;
                s.commands[i] = b.command;
                s.reachable[i] = b.reachable;
                s.cap_flows[i] = b.cap_flow;
                s.rod_flows[i] = b.rod_flow;
                s.valve_supply_flows[i] = b.supply_flow;
                s.valve_tank_flows[i] = b.tank_flow;
                s.supply_flow += b.supply_flow;
            } else {
                // the incompressible chamber flows are known without the valve
                s.cap_flows[i] = cyl.cap_area * v;
                s.rod_flows[i] = cyl.rod_area * v;
            }
        }
        s.hydraulic_power = (ps - pt) * s.supply_flow;
        samples.push(s);
    }
    Ok(InverseAnalysis { name: name.to_string(), samples, valve_solved: options.solve_valve })
}

// ---------------------------------------------------------------------------
// sizing report

/// Peak values of one motion (or of all of them), SI units.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct MotionSizing {
    /// `surge`, …, `yaw`, or `overall`
    pub name: String,
    /// analysed time, summed over the runs [s]
    pub duration_s: f64,
    /// stroke the motion uses: the largest range of one leg's length [m]
    pub stroke_m: f64,
    /// shortest and longest leg length [m]
    pub min_length_m: f64,
    pub max_length_m: f64,
    /// smallest clearance to either end of the stroke [m] (negative: beyond it)
    pub min_clearance_m: f64,
    /// largest joint angle at either end [rad]
    pub max_joint_angle_rad: f64,
    pub max_base_joint_angle_rad: f64,
    pub max_platform_joint_angle_rad: f64,
    /// largest |axial leg force| over the legs [N]
    pub peak_leg_force_n: f64,
    /// largest |axial force| of each leg [N]
    pub peak_leg_forces_n: [f64; 6],
    /// signed extremes of the axial leg forces [N]
    pub min_leg_force_n: f64,
    pub max_leg_force_n: f64,
    /// largest |piston force| (with friction and piston inertia) [N]
    pub peak_piston_force_n: f64,
    /// largest transverse force through a platform joint [N]
    pub peak_transverse_force_n: f64,
    /// largest force through a platform / base joint [N]
    pub peak_platform_joint_force_n: f64,
    pub peak_base_joint_force_n: f64,
    /// largest |leg speed| [m/s] and |leg acceleration| [m/s²]
    pub peak_leg_speed_m_s: f64,
    pub peak_leg_acceleration_m_s2: f64,
    /// highest and lowest chamber pressure [Pa absolute]
    pub peak_pressure_pa: f64,
    pub min_pressure_pa: f64,
    /// largest |valve command| [V or A]
    pub peak_valve_command: f64,
    /// largest flow into / out of one cylinder chamber [m³/s]
    pub peak_cylinder_flow_m3s: f64,
    /// peak power pack flow, valve leakage included [m³/s] and [L/min]
    pub peak_supply_flow_m3s: f64,
    pub peak_supply_flow_lpm: f64,
    /// peak flow displaced by the motion, no leakage ([Bose]'s figure) [m³/s], [L/min]
    pub peak_displaced_flow_m3s: f64,
    pub peak_displaced_flow_lpm: f64,
    /// peak hydraulic power `(ps − pT) Q_s` [W]
    pub peak_hydraulic_power_w: f64,
    /// whether every leg force of every sample was reachable by its valve
    pub all_reachable: bool,
}

/// Summarise runs of a motion; `geometry` gives the stroke ends.
pub fn summarise(name: &str, runs: &[&InverseAnalysis], geometry: &Geometry) -> MotionSizing {
    let (lmin, lmax) = (geometry.min_length(), geometry.max_length());
    let mut lo = [f64::INFINITY; 6];
    let mut hi = [f64::NEG_INFINITY; 6];
    let mut m = MotionSizing {
        name: name.to_string(),
        duration_s: 0.0,
        stroke_m: 0.0,
        min_length_m: f64::INFINITY,
        max_length_m: f64::NEG_INFINITY,
        min_clearance_m: f64::INFINITY,
        max_joint_angle_rad: 0.0,
        max_base_joint_angle_rad: 0.0,
        max_platform_joint_angle_rad: 0.0,
        peak_leg_force_n: 0.0,
        peak_leg_forces_n: [0.0; 6],
        min_leg_force_n: f64::INFINITY,
        max_leg_force_n: f64::NEG_INFINITY,
        peak_piston_force_n: 0.0,
        peak_transverse_force_n: 0.0,
        peak_platform_joint_force_n: 0.0,
        peak_base_joint_force_n: 0.0,
        peak_leg_speed_m_s: 0.0,
        peak_leg_acceleration_m_s2: 0.0,
        peak_pressure_pa: f64::NEG_INFINITY,
        min_pressure_pa: f64::INFINITY,
        peak_valve_command: 0.0,
        peak_cylinder_flow_m3s: 0.0,
        peak_supply_flow_m3s: 0.0,
        peak_supply_flow_lpm: 0.0,
        peak_displaced_flow_m3s: 0.0,
        peak_displaced_flow_lpm: 0.0,
        peak_hydraulic_power_w: 0.0,
        all_reachable: true,
    };
    let mut any_valve = false;
    for run in runs {
        if let (Some(a), Some(b)) = (run.samples.first(), run.samples.last()) {
            m.duration_s += b.time - a.time;
        }
        any_valve |= run.valve_solved;
        for s in &run.samples {
            for i in 0..6 {
                let l = s.lengths[i];
                lo[i] = lo[i].min(l);
                hi[i] = hi[i].max(l);
                m.min_clearance_m = m.min_clearance_m.min(l - lmin).min(lmax - l);
                m.max_base_joint_angle_rad = m.max_base_joint_angle_rad.max(s.base_joint_angles[i]);
                m.max_platform_joint_angle_rad = m.max_platform_joint_angle_rad.max(s.platform_joint_angles[i]);
                let f = s.leg_forces[i];
                m.peak_leg_forces_n[i] = m.peak_leg_forces_n[i].max(f.abs());
                m.min_leg_force_n = m.min_leg_force_n.min(f);
                m.max_leg_force_n = m.max_leg_force_n.max(f);
                m.peak_piston_force_n = m.peak_piston_force_n.max(s.piston_forces[i].abs());
                m.peak_transverse_force_n = m.peak_transverse_force_n.max(s.transverse_forces[i]);
                m.peak_platform_joint_force_n = m.peak_platform_joint_force_n.max(s.platform_joint_forces[i]);
                m.peak_base_joint_force_n = m.peak_base_joint_force_n.max(s.base_joint_forces[i]);
                m.peak_leg_speed_m_s = m.peak_leg_speed_m_s.max(s.leg_speeds[i].abs());
                m.peak_leg_acceleration_m_s2 = m.peak_leg_acceleration_m_s2.max(s.leg_accelerations[i].abs());
                m.peak_cylinder_flow_m3s = m.peak_cylinder_flow_m3s.max(s.cap_flows[i].abs()).max(s.rod_flows[i].abs());
                if run.valve_solved {
                    m.peak_pressure_pa = m.peak_pressure_pa.max(s.cap_pressures[i]).max(s.rod_pressures[i]);
                    m.min_pressure_pa = m.min_pressure_pa.min(s.cap_pressures[i]).min(s.rod_pressures[i]);
                    m.peak_valve_command = m.peak_valve_command.max(s.commands[i].abs());
                    m.all_reachable &= s.reachable[i];
                }
            }
            m.peak_supply_flow_m3s = m.peak_supply_flow_m3s.max(s.supply_flow);
            m.peak_displaced_flow_m3s = m.peak_displaced_flow_m3s.max(s.displaced_flow);
            m.peak_hydraulic_power_w = m.peak_hydraulic_power_w.max(s.hydraulic_power);
        }
    }
    for i in 0..6 {
        if lo[i] <= hi[i] {
            m.stroke_m = m.stroke_m.max(hi[i] - lo[i]);
            m.min_length_m = m.min_length_m.min(lo[i]);
            m.max_length_m = m.max_length_m.max(hi[i]);
        }
    }
    if !any_valve {
        m.peak_pressure_pa = 0.0;
        m.min_pressure_pa = 0.0;
        m.all_reachable = false;
    }
    for v in [
        &mut m.min_length_m,
        &mut m.max_length_m,
        &mut m.min_clearance_m,
        &mut m.min_leg_force_n,
        &mut m.max_leg_force_n,
    ] {
        if !v.is_finite() {
            *v = 0.0;
        }
    }
    m.max_joint_angle_rad = m.max_base_joint_angle_rad.max(m.max_platform_joint_angle_rad);
    m.peak_leg_force_n = m.peak_leg_forces_n.iter().fold(0.0, |a, b| a.max(*b));
    m.peak_supply_flow_lpm = m.peak_supply_flow_m3s / M3S_PER_LPM;
    m.peak_displaced_flow_lpm = m.peak_displaced_flow_m3s / M3S_PER_LPM;
    m
}

/// The components whose adequacy is checked, beyond those in the plant
/// (cylinder stroke and areas, valve rating, supply pressure).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Components {
    /// the pump's rated flow [m³/s]
    pub pump_max_flow: f64,
    /// the cylinders' rated pressure [Pa absolute]
    pub cylinder_rated_pressure: f64,
}

impl Components {
    /// The project's choice for the [Bose] set (the paper names no pump
    /// size and no cylinder rating): a 100 L/min pump, which covers the
    /// valve leakage of 20 % of rated flow on top of [Bose]'s 49.91 L/min,
    /// and cylinders of a 160 bar series.
    pub fn bose() -> Self {
        Self { pump_max_flow: 100.0 * M3S_PER_LPM, cylinder_rated_pressure: 160e5 }
    }

    pub fn validate(&self) -> Result<(), ParameterError> {
        positive("components.pump_max_flow", self.pump_max_flow)?;
        positive("components.cylinder_rated_pressure", self.cylinder_rated_pressure)?;
        Ok(())
    }
}

/// How the sizing report is produced.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct DesignOptions {
    pub envelope: Envelope,
    pub legs: LegInertia,
    /// sample step [s]
    pub dt: f64,
    /// analyse each basic motion towards both envelope limits (`+` and `−`);
    /// off, only towards `+limit` as [Bose] §VI describes
    pub both_directions: bool,
    pub components: Components,
}

impl DesignOptions {
    /// [Bose] envelope, the [Bose] leg estimate, 1 ms samples, both
    /// directions, [`Components::bose`].
    pub fn bose() -> Self {
        Self {
            envelope: Envelope::default(),
            legs: LegInertia::bose(),
            dt: 1e-3,
            both_directions: true,
            components: Components::bose(),
        }
    }

    pub fn validate(&self) -> Result<(), ParameterError> {
        self.envelope.validate()?;
        self.legs.validate()?;
        positive("dt", self.dt)?;
        if self.dt > 0.1 {
            return Err(ParameterError::new("dt", self.dt, "must be at most 0.1 s to resolve the speed ramps"));
        }
        self.components.validate()
    }
}

/// One adequacy check: a required value against what the chosen component offers.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Check {
    /// what is checked
    pub name: String,
    /// the quantity's SI unit (`m`, `rad`, `V`, `A`, `Pa`, `m3/s`, `N`)
    pub unit: String,
    /// the required value
    pub required: f64,
    /// the limit the component offers
    pub available: f64,
    /// `true`: required must not exceed available; `false`: must not fall below it
    pub upper_limit: bool,
    /// distance to the limit in `unit`, positive when inside
    pub margin: f64,
    /// margin as a fraction of the limit's scale
    pub relative_margin: f64,
    pub ok: bool,
}

impl Check {
    fn upper(name: &str, unit: &str, required: f64, available: f64) -> Self {
        let margin = available - required;
        let scale = available.abs().max(1e-300);
        Self {
            name: name.to_string(),
            unit: unit.to_string(),
            required,
            available,
            upper_limit: true,
            margin,
            relative_margin: margin / scale,
            ok: margin >= 0.0,
        }
    }
    fn lower(name: &str, unit: &str, required: f64, available: f64, scale: f64) -> Self {
        let margin = required - available;
        Self {
            name: name.to_string(),
            unit: unit.to_string(),
            required,
            available,
            upper_limit: false,
            margin,
            relative_margin: margin / scale.abs().max(1e-300),
            ok: margin >= 0.0,
        }
    }
}

/// One analysed run of a basic motion.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct MotionRun {
    pub axis: String,
    /// +1 towards `+limit`, −1 towards `−limit`
    pub direction: f64,
    pub analysis: InverseAnalysis,
}

/// The sizing report ([Bose] §VI): per motion, overall, and the adequacy
/// of the chosen set.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SizingReport {
    /// per basic motion, in the order surge, sway, heave, roll, pitch, yaw
    pub motions: Vec<MotionSizing>,
    /// over all motions
    pub overall: MotionSizing,
    /// the adequacy checks of the chosen set, with margins
    pub checks: Vec<Check>,
    /// all checks passed
    pub adequate: bool,
    /// unit of the valve command: `V` (proportional valve) or `A` (servovalve)
    pub command_unit: String,
    /// power pack pressure and tank pressure [Pa absolute]
    pub supply_pressure_pa: f64,
    pub tank_pressure_pa: f64,
    /// the options the report was made with
    pub options: DesignOptions,
    /// every assumption behind the numbers, in words
    pub assumptions: Vec<String>,
    /// the time series of every run (two per motion with `both_directions`)
    pub runs: Vec<MotionRun>,
}

impl SizingReport {
    /// The summary of a motion by name (`surge`, …, `yaw`, `overall`).
    pub fn motion(&self, name: &str) -> Option<&MotionSizing> {
        if name == "overall" { Some(&self.overall) } else { self.motions.iter().find(|m| m.name == name) }
    }
}

/// The sizing report for `plant` (module docs): the six basic motions of the
/// envelope, summarised, and the adequacy checks.
pub fn size_design(plant: &Plant, options: &DesignOptions) -> Result<SizingReport, DesignError> {
    options.validate()?;
    let p = plant.params();
    let g = &p.geometry;
    let home = *g.neutral();
    let mut runs = Vec::new();
    let directions: &[f64] = if options.both_directions { &[1.0, -1.0] } else { &[1.0] };
    for axis in Axis::ALL {
        for &dir in directions {
            let mut env = options.envelope;
            for a in env.amplitude.iter_mut() {
                *a *= dir;
            }
            let motion = env.basic_motion(home, axis, 0.0);
            let times = basic_motion_times(&motion, options.dt)?;
            let name = format!("{}{}", axis.name(), if dir > 0.0 { "+" } else { "-" });
            let analysis = inverse_analysis(
                plant,
                &options.legs,
                &name,
                &Trajectory::Basic(motion),
                &times,
                &InverseOptions::default(),
            )?;
            runs.push(MotionRun { axis: axis.name().to_string(), direction: dir, analysis });
        }
    }
    let motions: Vec<MotionSizing> = Axis::ALL
        .iter()
        .map(|axis| {
            let of_axis: Vec<&InverseAnalysis> =
                runs.iter().filter(|r| r.axis == axis.name()).map(|r| &r.analysis).collect();
            summarise(axis.name(), &of_axis, g)
        })
        .collect();
    let all: Vec<&InverseAnalysis> = runs.iter().map(|r| &r.analysis).collect();
    let overall = summarise("overall", &all, g);
    let checks = adequacy_checks(plant, &overall, &options.components);
    let adequate = checks.iter().all(|c| c.ok);
    let command_unit = match p.valve {
        Valve::Proportional(_) => "V",
        Valve::Servo(_) => "A",
    };
    Ok(SizingReport {
        motions,
        overall,
        adequate,
        checks,
        command_unit: command_unit.to_string(),
        supply_pressure_pa: p.supply.pressure,
        tank_pressure_pa: p.supply.tank_pressure,
        options: *options,
        assumptions: assumptions(plant, options),
        runs,
    })
}

/// The adequacy checks of the chosen set against the overall peaks.
pub fn adequacy_checks(plant: &Plant, overall: &MotionSizing, components: &Components) -> Vec<Check> {
    let p = plant.params();
    let g = &p.geometry;
    let cyl = &p.cylinder;
    let (ps, pt) = (p.supply.pressure, p.supply.tank_pressure);
    let mut checks = vec![
        Check::upper("stroke used", "m", overall.stroke_m, g.stroke()),
        Check::upper("longest leg", "m", overall.max_length_m, g.max_length()),
        Check::lower("shortest leg", "m", overall.min_length_m, g.min_length(), g.stroke()),
    ];
    if let Some(lim) = g.joint_limits() {
        checks.push(Check::upper("base joint angle", "rad", overall.max_base_joint_angle_rad, lim.base));
        checks.push(Check::upper("platform joint angle", "rad", overall.max_platform_joint_angle_rad, lim.platform));
    }
    let unit = match p.valve {
        Valve::Proportional(_) => "V",
        Valve::Servo(_) => "A",
    };
    checks.push(Check::upper("valve command", unit, overall.peak_valve_command, p.valve.rated_command()));
    checks.push(Check::upper("extending force (stall A1 ps - A2 pT)", "N", overall.max_leg_force_n.max(0.0), {
        cyl.cap_area * ps - cyl.rod_area * pt
    }));
    checks.push(Check::upper(
        "retracting force (stall A2 ps - A1 pT)",
        "N",
        (-overall.min_leg_force_n).max(0.0),
        cyl.rod_area * ps - cyl.cap_area * pt,
    ));
    checks.push(Check::upper("chamber pressure", "Pa", overall.peak_pressure_pa, components.cylinder_rated_pressure));
    checks.push(Check::lower("no cavitation (lowest pressure)", "Pa", overall.min_pressure_pa, VAPOUR_PRESSURE, ps));
    checks.push(Check::upper("pump flow", "m3/s", overall.peak_supply_flow_m3s, components.pump_max_flow));
    let mut reach = Check::upper("all forces reachable by the valves", "-", 0.0, 1.0);
    reach.ok = overall.all_reachable;
    reach.required = if overall.all_reachable { 0.0 } else { 1.0 };
    reach.margin = if overall.all_reachable { 1.0 } else { -1.0 };
    reach.relative_margin = reach.margin;
    checks.push(reach);
    checks
}

/// The assumptions behind a report, in words, with the values used.
pub fn assumptions(plant: &Plant, options: &DesignOptions) -> Vec<String> {
    let p = plant.params();
    let g = &p.geometry;
    let c = &p.cylinder;
    let l = &options.legs;
    let f = &p.friction;
    let e = &options.envelope;
    let mut a = vec![
        format!(
            "basic motions from neutral to the {} (surge/sway/heave {:.3}/{:.3}/{:.3} m, roll/pitch/yaw {:.1}/{:.1}/{:.1} deg), trapezoidal speed profiles at {:.2} m/s, {:.1} m/s^2, {:.1} deg/s, {:.0} deg/s^2",
            if options.both_directions { "+ and - envelope limits" } else { "+ envelope limit" },
            e.amplitude[0],
            e.amplitude[1],
            e.amplitude[2],
            e.amplitude[3].to_degrees(),
            e.amplitude[4].to_degrees(),
            e.amplitude[5].to_degrees(),
            e.max_speed,
            e.max_acceleration,
            e.max_angular_speed.to_degrees(),
            e.max_angular_acceleration.to_degrees()
        ),
        format!("samples every {:.1} ms plus the instants where the speed profile changes phase", options.dt * 1e3),
        format!(
            "legs: cylinder body {:.2} kg at {:.3} m from the base joint (I {:.4} kg m^2), piston body {:.2} kg at {:.3} m from the platform joint (I {:.4} kg m^2)",
            l.cylinder_mass, l.cylinder_centre, l.cylinder_inertia, l.piston_mass, l.piston_centre, l.piston_inertia
        ),
        "full joint reactions: the transverse force at the platform joint from the leg's moment balance about the base joint (not [Bose] eq. 13a's force sum); the axial force from the piston's balance ([Bose] eq. 11 plus the piston's weight)".to_string(),
        format!(
            "friction per leg (regularised Stribeck curve, docs/model.md §7): extension b {:.1} N s/m, Fc {:.1} N, Fs {:.1} N; retraction b {:.2} N s/m, Fc {:.1} N, Fs {:.1} N; v_s {:.1} mm/s, v_eps {:.1} mm/s",
            f.extension.viscous,
            f.extension.coulomb,
            f.extension.breakaway,
            f.retraction.viscous,
            f.retraction.coulomb,
            f.retraction.breakaway,
            f.stribeck_speed * 1e3,
            f.regularisation_speed * 1e3
        ),
        format!(
            "cylinder A1 {:.4e} m^2, A2 {:.4e} m^2, stroke {:.3} m (legs {:.4}-{:.4} m, mid-stroke at neutral), internal leakage {:.1e} m^3/(s Pa)",
            c.cap_area,
            c.rod_area,
            g.stroke(),
            g.min_length(),
            g.max_length(),
            c.internal_leakage
        ),
        "steady, incompressible chamber flows (the areas times the leg speed, plus internal leakage): compressibility and the dead volumes play no part in the inverse analysis".to_string(),
        format!(
            "supply at constant {:.1} bar, tank {:.1} bar (absolute); the pump flow counts every valve's leakage; the displaced flow (no leakage) is [Bose]'s pump flow",
            p.supply.pressure * 1e-5,
            p.supply.tank_pressure * 1e-5
        ),
        format!(
            "pump rated flow {:.1} L/min and cylinder rated pressure {:.0} bar for the adequacy checks",
            options.components.pump_max_flow / M3S_PER_LPM,
            options.components.cylinder_rated_pressure * 1e-5
        ),
        format!("gravity {GRAVITY} m/s^2 along -z"),
    ];
    match p.valve {
        Valve::Proportional(v) => a.push(format!(
            "proportional valve ([Bose] eq. 10, 17): c_v {:.4} L/min/V/sqrt(bar), c_l {:.4} L/min/sqrt(bar), e_max {:.1} V, dead band {:.2} V, laminar blend below {:.2} bar; commands solved beyond e_max up to {:.0}x (then flagged)",
            v.flow_coefficient / LPM_PER_SQRT_BAR,
            v.leakage_coefficient / LPM_PER_SQRT_BAR,
            v.max_command,
            v.dead_band,
            v.transition_pressure * 1e-5,
            COMMAND_SEARCH_FACTOR
        )),
        Valve::Servo(v) => a.push(format!(
            "servovalve bridge (docs/model.md §6.2): K1 {:.3e}, K01 {:.3e}, i_max {:.1} mA, laminar blend below {:.2} bar",
            v.k1,
            v.k01,
            v.rated_current * 1e3,
            v.transition_pressure * 1e-5
        )),
    }
    match g.joint_limits() {
        Some(lim) => a.push(format!(
            "joint limits {:.1} deg (base), {:.1} deg (platform), angles measured from the neutral leg axis ([Bose] eq. 6d-6e)",
            lim.base.to_degrees(),
            lim.platform.to_degrees()
        )),
        None => a.push("no joint-angle limits in this geometry".to_string()),
    }
    a
}

/// The assumptions specific to the [Bose] preset, with the `θs` used.
pub fn bose_assumptions(theta_s: f64) -> Vec<String> {
    vec![
        format!(
            "theta_s = {:.2} deg: [Bose] does not state it; {:.2} deg is the default, inferred from [Bose]'s 49.91 L/min (the displaced heave flow, no leakage, equals it there); any theta_s in (0, 30) deg gives 49.1-52.1 L/min",
            theta_s.to_degrees(),
            crate::geometry::BOSE_DEFAULT_THETA_S.to_degrees()
        ),
        "[Bose]'s 49.91 L/min counts no valve leakage: with the 20 % leakage of its valve the pump delivers about 20 L/min more".to_string(),
        "moving mass 340 kg (payload 250 kg, plate 60 kg, joint frame 30 kg), inertia from the shapes (docs/model.md §2.2)".to_string(),
        "joint-angle limits 30 deg and the [D&P] friction values: [Bose] names both but gives no values".to_string(),
        "angular amplitudes 10 deg: [Bose] gives none".to_string(),
    ]
}

// ---------------------------------------------------------------------------
// geometry search

pub use crate::geometry::BoseLayout;

/// The values a search tries; each list is one axis of the grid.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SearchSpace {
    /// design angles θs [rad]
    pub theta_s: Vec<f64>,
    /// disc heights [m]
    pub height: Vec<f64>,
    /// strokes [m]
    pub stroke: Vec<f64>,
    /// base circle radii [m]
    pub base_radius: Vec<f64>,
    /// disc circle radii [m]
    pub platform_radius: Vec<f64>,
}

fn grid(from: f64, to: f64, step: f64) -> Vec<f64> {
    let n = ((to - from) / step + 1e-9).floor().max(0.0) as usize;
    (0..=n).map(|k| from + k as f64 * step).collect()
}

impl SearchSpace {
    /// Only θs varies (2° to 28° every 2°), the rest as in `layout`. The
    /// layout at `60° − θs` is the mirror image of the one at `θs` (same
    /// leg lengths, angles, forces and flows), and `θs = 30°` is singular
    /// (every leg in a radial plane), so `(0, 30°)` covers all layouts.
    pub fn theta_sweep(layout: &BoseLayout) -> Self {
        Self {
            theta_s: grid(2.0, 28.0, 2.0).into_iter().map(f64::to_radians).collect(),
            height: vec![layout.height],
            stroke: vec![layout.stroke],
            base_radius: vec![layout.base_radius],
            platform_radius: vec![layout.platform_radius],
        }
    }

    /// θs 2°–28° every 2°, height 0.7–1.1 m every 0.1 m, stroke 0.25–0.45 m
    /// every 0.05 m; joint radii as in `layout` (add values to search them).
    pub fn bose(layout: &BoseLayout) -> Self {
        Self {
            theta_s: grid(2.0, 28.0, 2.0).into_iter().map(f64::to_radians).collect(),
            height: grid(0.7, 1.1, 0.1),
            stroke: grid(0.25, 0.45, 0.05),
            base_radius: vec![layout.base_radius],
            platform_radius: vec![layout.platform_radius],
        }
    }

    /// number of candidates
    pub fn len(&self) -> usize {
        self.theta_s.len() * self.height.len() * self.stroke.len() * self.base_radius.len() * self.platform_radius.len()
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

/// What "best" means among the feasible candidates.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
pub enum Criterion {
    /// least peak displaced pump flow (no leakage)
    LeastPumpFlow,
    /// least stroke (ties: least pump flow)
    LeastStroke,
    /// least peak piston force
    LeastForce,
    /// largest margin to the joint-angle limits
    LargestJointMargin,
}

impl Criterion {
    pub const ALL: [Criterion; 4] =
        [Criterion::LeastPumpFlow, Criterion::LeastStroke, Criterion::LeastForce, Criterion::LargestJointMargin];

    pub fn name(self) -> &'static str {
        match self {
            Criterion::LeastPumpFlow => "least-pump-flow",
            Criterion::LeastStroke => "least-stroke",
            Criterion::LeastForce => "least-force",
            Criterion::LargestJointMargin => "largest-joint-margin",
        }
    }

    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|c| c.name() == name)
    }

    /// the value minimised, compared lexicographically (the second breaks ties)
    pub fn cost(self, c: &Candidate) -> (f64, f64) {
        match self {
            Criterion::LeastPumpFlow => (c.peak_displaced_flow_m3s, 0.0),
            Criterion::LeastStroke => (c.layout.stroke, c.peak_displaced_flow_m3s),
            Criterion::LeastForce => (c.peak_piston_force_n, 0.0),
            Criterion::LargestJointMargin => (-c.joint_margin_rad, 0.0),
        }
    }
}

/// How a geometry search is run.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SearchOptions {
    pub space: SearchSpace,
    pub criterion: Criterion,
    pub envelope: Envelope,
    pub legs: LegInertia,
    /// sample step of the basic motions [s] (coarser than the report's)
    pub dt: f64,
    /// smallest retracted length a cylinder needs beyond its stroke (heads,
    /// piston, joint clevises) [m]: `l_min ≥ stroke + dead_length`
    pub dead_length: f64,
    /// legs whose axes come closer than this collide [m] (the barrel's
    /// outer diameter): checked at neutral and at the envelope's extremes
    pub leg_diameter: f64,
}

impl SearchOptions {
    /// [`SearchSpace::bose`] around `layout`, least pump flow, the [Bose]
    /// envelope and legs, 10 ms samples (plus the profile's phase changes),
    /// 0.15 m dead length (heads, piston and clevises of a 25 mm cylinder:
    /// an estimate) and 0.04 m leg diameter (a 25 mm bore barrel, 35 mm
    /// outside, plus clearance).
    pub fn bose(layout: &BoseLayout) -> Self {
        Self {
            space: SearchSpace::bose(layout),
            criterion: Criterion::LeastPumpFlow,
            envelope: Envelope::default(),
            legs: LegInertia::bose(),
            dt: 1e-2,
            dead_length: 0.15,
            leg_diameter: 0.04,
        }
    }
}

/// One evaluated layout.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Candidate {
    pub layout: BoseLayout,
    /// every constraint met
    pub feasible: bool,
    /// the constraints it breaks, in words
    pub violations: Vec<String>,
    /// stroke the envelope uses [m]
    pub stroke_used_m: f64,
    /// smallest clearance to either stroke end [m]
    pub min_clearance_m: f64,
    /// retracted leg length `l_min` [m]
    pub retracted_length_m: f64,
    pub max_base_joint_angle_rad: f64,
    pub max_platform_joint_angle_rad: f64,
    /// smallest margin to a joint-angle limit [rad]
    pub joint_margin_rad: f64,
    /// peak displaced pump flow, no leakage [m³/s]
    pub peak_displaced_flow_m3s: f64,
    /// peak |piston force| [N]
    pub peak_piston_force_n: f64,
    /// smallest distance between two leg axes, at neutral and at the
    /// envelope's extremes [m]
    pub min_leg_distance_m: f64,
}

/// The result of a geometry search.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SearchResult {
    pub candidates: Vec<Candidate>,
    /// index of the chosen candidate, if any is feasible
    pub best: Option<usize>,
    pub criterion: Criterion,
}

/// Evaluate one layout on the envelope (both directions of every basic
/// motion, mechanics only): stroke, joint angles, retracted length and the
/// stall band of `template`'s cylinder and supply.
pub fn evaluate_layout(template: &Plant, layout: &BoseLayout, options: &SearchOptions) -> Candidate {
    let mut cand = Candidate {
        layout: *layout,
        feasible: false,
        violations: Vec::new(),
        stroke_used_m: 0.0,
        min_clearance_m: 0.0,
        retracted_length_m: layout.neutral_length() - 0.5 * layout.stroke,
        max_base_joint_angle_rad: 0.0,
        max_platform_joint_angle_rad: 0.0,
        joint_margin_rad: 0.0,
        peak_displaced_flow_m3s: 0.0,
        peak_piston_force_n: 0.0,
        min_leg_distance_m: 0.0,
    };
    let plant = layout.geometry().and_then(|geometry| {
        let mut p: PlantParameters = template.params().clone();
        p.cylinder.stroke = geometry.stroke();
        p.geometry = geometry;
        Plant::new(p)
    });
    let plant = match plant {
        Ok(p) => p,
        Err(e) => {
            cand.violations.push(format!("invalid layout: {e}"));
            return cand;
        }
    };
    let g = plant.geometry();
    let home = *g.neutral();
    let mut runs = Vec::new();
    for axis in Axis::ALL {
        for dir in [1.0, -1.0] {
            let mut env = options.envelope;
            for a in env.amplitude.iter_mut() {
                *a *= dir;
            }
            let motion = env.basic_motion(home, axis, 0.0);
            let run = basic_motion_times(&motion, options.dt).map_err(DesignError::from).and_then(|t| {
                inverse_analysis(
                    &plant,
                    &options.legs,
                    axis.name(),
                    &Trajectory::Basic(motion),
                    &t,
                    &InverseOptions { solve_valve: false },
                )
            });
            match run {
                Ok(r) => runs.push(r),
                Err(e) => {
                    cand.violations.push(format!("{e}"));
                    return cand;
                }
            }
        }
    }
    let refs: Vec<&InverseAnalysis> = runs.iter().collect();
    let s = summarise("overall", &refs, g);
    let lim = layout.joint_limits;
    let cyl = plant.cylinder();
    let (ps, pt) = (plant.supply().pressure, plant.supply().tank_pressure);
    cand.stroke_used_m = s.stroke_m;
    cand.min_clearance_m = s.min_clearance_m;
    cand.max_base_joint_angle_rad = s.max_base_joint_angle_rad;
    cand.max_platform_joint_angle_rad = s.max_platform_joint_angle_rad;
    cand.joint_margin_rad = (lim.base - s.max_base_joint_angle_rad).min(lim.platform - s.max_platform_joint_angle_rad);
    cand.peak_displaced_flow_m3s = s.peak_displaced_flow_m3s;
    cand.peak_piston_force_n = s.peak_piston_force_n;
    if s.min_clearance_m < 0.0 {
        cand.violations.push(format!("stroke: {:.1} mm beyond an end", -s.min_clearance_m * 1e3));
    }
    if cand.joint_margin_rad < 0.0 {
        cand.violations.push(format!("joint angle: {:.2} deg beyond the limit", -cand.joint_margin_rad.to_degrees()));
    }
    if cand.retracted_length_m < layout.stroke + options.dead_length {
        cand.violations.push(format!(
            "retracted length {:.3} m < stroke + dead length {:.3} m",
            cand.retracted_length_m,
            layout.stroke + options.dead_length
        ));
    }
    // the piston forces the mechanics demand, against the stall band of the supply
    let (f_ext, f_ret) = (cyl.cap_area * ps - cyl.rod_area * pt, cyl.cap_area * pt - cyl.rod_area * ps);
    let (mut f_hi, mut f_lo) = (f64::NEG_INFINITY, f64::INFINITY);
    for r in &runs {
        for smp in &r.samples {
            for f in smp.piston_forces {
                f_hi = f_hi.max(f);
                f_lo = f_lo.min(f);
            }
        }
    }
    // leg interference at neutral and at the end of every run (the envelope's extremes)
    let mut poses = vec![home];
    for r in &runs {
        if let Some(last) = r.samples.last() {
            let q = crate::math::Quat::from_quaternion(nalgebra::Quaternion::new(
                last.orientation_wxyz[0],
                last.orientation_wxyz[1],
                last.orientation_wxyz[2],
                last.orientation_wxyz[3],
            ));
            poses.push(Pose::new(Vec3::from(last.position), q));
        }
    }
    cand.min_leg_distance_m = poses.iter().map(|p| min_leg_distance(g, p, layout.arm)).fold(f64::INFINITY, f64::min);
    if cand.min_leg_distance_m < options.leg_diameter {
        cand.violations.push(format!(
            "legs {:.1} mm apart, closer than the leg diameter {:.1} mm",
            cand.min_leg_distance_m * 1e3,
            options.leg_diameter * 1e3
        ));
    }
    if f_hi >= f_ext || f_lo <= f_ret {
        cand.violations.push(format!(
            "piston force {:.0}..{:.0} N outside the stall band {:.0}..{:.0} N",
            f_lo, f_hi, f_ret, f_ext
        ));
    }
    cand.feasible = cand.violations.is_empty();
    cand
}

/// Smallest distance between two legs at `pose` [m], each leg the polyline
/// mounting point → base joint centre → platform joint centre → mounting
/// point: the joint arms of length `arm` point along the neutral leg axis,
/// fixed in W at the base and moving with the platform at the top.
pub fn min_leg_distance(geometry: &Geometry, pose: &Pose, arm: f64) -> f64 {
    let r = pose.orientation.to_rotation_matrix();
    let r_rel = pose.orientation * geometry.neutral().orientation.inverse();
    let u0 = geometry.neutral_directions();
    let mut legs = [[Vec3::zeros(); 4]; 6];
    for (i, leg) in legs.iter_mut().enumerate() {
        let base = geometry.base_joints()[i];
        let top = pose.position + r * geometry.platform_joints()[i];
        *leg = [base - arm * u0[i], base, top, top + arm * (r_rel * u0[i])];
    }
    let mut d = f64::INFINITY;
    for i in 0..6 {
        for j in i + 1..6 {
            for a in 0..3 {
                for b in 0..3 {
                    d = d.min(segment_distance(&legs[i][a], &legs[i][a + 1], &legs[j][b], &legs[j][b + 1]));
                }
            }
        }
    }
    d
}

/// Distance between segments `[p1, q1]` and `[p2, q2]` (closest points by
/// clamped parameters, Ericson's *Real-Time Collision Detection* §5.1.9).
fn segment_distance(p1: &Vec3, q1: &Vec3, p2: &Vec3, q2: &Vec3) -> f64 {
    let (d1, d2, r) = (q1 - p1, q2 - p2, p1 - p2);
    let (a, e, f) = (d1.norm_squared(), d2.norm_squared(), d2.dot(&r));
    let eps = 1e-18;
    let (s, t) = if a <= eps && e <= eps {
        (0.0, 0.0)
    } else if a <= eps {
        (0.0, (f / e).clamp(0.0, 1.0))
    } else {
        let c = d1.dot(&r);
        if e <= eps {
            ((-c / a).clamp(0.0, 1.0), 0.0)
        } else {
            let b = d1.dot(&d2);
            let denom = a * e - b * b;
            let mut s = if denom > eps { ((b * f - c * e) / denom).clamp(0.0, 1.0) } else { 0.0 };
            let mut t = (b * s + f) / e;
            if t < 0.0 {
                t = 0.0;
                s = (-c / a).clamp(0.0, 1.0);
            } else if t > 1.0 {
                t = 1.0;
                s = ((b - c) / a).clamp(0.0, 1.0);
            }
            (s, t)
        }
    };
    ((p1 + s * d1) - (p2 + t * d2)).norm()
}

/// Search the layouts of `options.space` (module docs) and pick the best
/// feasible one by `options.criterion`. `template` supplies the body,
/// cylinder areas, valve, supply and friction.
pub fn search_geometry(
    template: &Plant,
    base: &BoseLayout,
    options: &SearchOptions,
) -> Result<SearchResult, DesignError> {
    options.envelope.validate()?;
    options.legs.validate()?;
    positive("dt", options.dt)?;
    non_negative("dead_length", options.dead_length)?;
    non_negative("leg_diameter", options.leg_diameter)?;
    let sp = &options.space;
    if sp.is_empty() {
        return Err(ParameterError::new("space", 0, "the search space has no candidates").into());
    }
    let mut candidates = Vec::with_capacity(sp.len());
    for &theta_s in &sp.theta_s {
        for &height in &sp.height {
            for &stroke in &sp.stroke {
                for &base_radius in &sp.base_radius {
                    for &platform_radius in &sp.platform_radius {
                        let layout = BoseLayout { theta_s, height, stroke, base_radius, platform_radius, ..*base };
                        candidates.push(evaluate_layout(template, &layout, options));
                    }
                }
            }
        }
    }
    let best = candidates
        .iter()
        .enumerate()
        .filter(|(_, c)| c.feasible)
        .min_by(|(_, a), (_, b)| {
            let (ca, cb) = (options.criterion.cost(a), options.criterion.cost(b));
            ca.0.total_cmp(&cb.0).then(ca.1.total_cmp(&cb.1))
        })
        .map(|(k, _)| k);
    Ok(SearchResult { candidates, best, criterion: options.criterion })
}

/// The [Bose] default θs from its reported pump flow: the angle in
/// `(0.5°, 29.5°)` at which the peak displaced heave flow (no leakage,
/// upward heave at the envelope's speed, cylinders of cap area `cap_area`
/// [m²]) equals `target` [m³/s]; `None` if no angle there gives it. Uses
/// only kinematics (sampling every `dt`).
pub fn theta_s_for_heave_flow(
    layout: &BoseLayout,
    envelope: &Envelope,
    cap_area: f64,
    target: f64,
    dt: f64,
) -> Option<f64> {
    let a1 = cap_area;
    let flow = |ts: f64| -> Option<f64> {
        let g = BoseLayout { theta_s: ts, ..*layout }.geometry().ok()?;
        let m = envelope.basic_motion(*g.neutral(), Axis::Heave, 0.0);
        let times = basic_motion_times(&m, dt).ok()?;
        let mut peak: f64 = 0.0;
        for t in times {
            let d = m.sample(t);
            let legs = inverse_kinematics(&g, &d.pose);
            let q: f64 = legs.rates(&d.twist).iter().map(|v| (a1 * v).max(0.0)).sum();
            peak = peak.max(q);
        }
        Some(peak)
    };
    let (lo, hi) = (0.5f64.to_radians(), 29.5f64.to_radians());
    let (f_lo, f_hi) = (flow(lo)? - target, flow(hi)? - target);
    if f_lo.signum() == f_hi.signum() {
        return None;
    }
    Some(brent(|t| flow(t).map_or(f64::NAN, |q| q - target), lo, hi, f_lo, f_hi, 1e-8))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::hydraulics::ProportionalValve;

    #[test]
    fn layout_reproduces_the_bose_preset() {
        for deg in [5.0f64, 10.0, 17.0] {
            let ts = deg.to_radians();
            let a = BoseLayout::bose(ts).geometry().unwrap();
            let b = Geometry::bose(ts).unwrap();
            for i in 0..6 {
                assert!((a.base_joints()[i] - b.base_joints()[i]).norm() < 1e-14);
                assert!((a.platform_joints()[i] - b.platform_joints()[i]).norm() < 1e-14);
            }
            assert!((a.min_length() - b.min_length()).abs() < 1e-14);
            assert!((BoseLayout::bose(ts).neutral_length() - (b.min_length() + 0.2)).abs() < 1e-12);
        }
    }

    #[test]
    fn bridge_solution_satisfies_the_flow_equations() {
        let valve = Valve::Proportional(ProportionalValve::bose());
        // the bose cylinder (docs/model.md §2.2)
        let cyl = *Plant::bose(0.1).unwrap().cylinder();
        let (a1, a2) = (cyl.cap_area, cyl.rod_area);
        let supply = Supply { pressure: 50e5, tank_pressure: 1e5, accumulator: None };
        for &(f, v) in &[(900.0, 0.28), (500.0, -0.25), (600.0, 0.0), (-300.0, 0.1), (1500.0, -0.02), (100.0, 0.3)] {
            let b = solve_bridge(&valve, &cyl, &supply, f, v);
            assert!(b.reachable, "f={f} v={v}: {b:?}");
            assert!((cyl.piston_force(b.cap_pressure, b.rod_pressure) - f).abs() < 1e-4, "f={f} v={v}: {b:?}");
            assert!((b.cap_flow - a1 * v).abs() < 1e-12 && (b.rod_flow - a2 * v).abs() < 1e-12, "{b:?}");
        }
        // beyond the extending stall force no command will do
        let b = solve_bridge(&valve, &cyl, &supply, a1 * 50e5, 0.1);
        assert!(!b.reachable);
    }
}
