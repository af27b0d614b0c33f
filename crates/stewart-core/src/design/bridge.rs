//! The valve and chambers of one leg in steady state: the bridge flows for
//! a piston force and speed ([Bose] eq. 10, docs/model.md §6.3), solved for
//! the chamber pressures and the command.

use crate::hydraulics::{BridgeFlows, Cylinder, Supply, Valve};
use serde::Serialize;

/// The command search extends to this multiple of the valve's rated command,
/// so that a demand beyond the rating is reported with the command it would
/// need (and fails the adequacy check) rather than cut off.
pub const COMMAND_SEARCH_FACTOR: f64 = 10.0;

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
pub(super) fn brent(f: impl Fn(f64) -> f64, a: f64, b: f64, fa: f64, fb: f64, xtol: f64) -> f64 {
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::hydraulics::ProportionalValve;

    #[test]
    fn bridge_solution_satisfies_the_flow_equations() {
        let valve = Valve::Proportional(ProportionalValve::bose());
        let cyl = Cylinder::bose();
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
