//! A chamber-pressure observer from leg lengths, leg speeds and the
//! controller's own currents (docs/control.md, "The pressure observer").
//!
//! Between two controller updates the valve current is held, so the
//! controller knows the input of [D&P] eq. 9–12 exactly (up to the plant's
//! clipping, which it applies itself); the piston position and speed are
//! measured at both ends of the interval. The observer integrates
//!
//! ```text
//! dp̂1/dt = β/V1(s) (Q1(i, p̂) − A1 ṡ − G_in (p̂1 − p̂2)) + L A1 β/V1 (F_m − F̂)
//! dp̂2/dt = β/V2(s) (−Q2(i, p̂) + A2 ṡ + G_in (p̂1 − p̂2)) − L A2 β/V2 (F_m − F̂)
//! ```
//!
//! with the controller's bridge and cylinder model, `s` and `ṡ`
//! interpolated linearly over the interval, in linearly implicit
//! (Rosenbrock, ROS2) steps: the chambers are stiff, but their 2×2 Jacobian
//! is cheap, and with it the step contracts at any length, so two steps
//! per 1 kHz control period suffice. The first terms are the model; the orifice
//! flows fall with the chamber's own pressure, so two solutions of these
//! equations under the same `i` and `ṡ` approach each other (the
//! contraction of docs/control.md). The second terms are the output
//! injection: `F_m` is the piston force the measured motion implies (the
//! rigid-body wrench of the measured acceleration, mapped to the legs, plus
//! friction), `F̂ = A1 p̂1 − A2 p̂2` the estimate's; they move only the force
//! combination of the two pressures, at rate `L k_h`.

use crate::hydraulics::{Cylinder, ServoValve, Supply, VAPOUR_PRESSURE, Valve};
use crate::math::Vec6;

/// Longest step [s]. The step is stable at any length (docs/control.md), so
/// this bounds its error only: two steps per update at 1 kHz.
const MAX_STEP: f64 = 0.5e-3;
/// At most this many steps per update (a long interval is integrated with
/// longer steps rather than without end).
const MAX_SUBSTEPS: usize = 200;
/// ROS2's `γ = 1 + 1/√2`, for which the step is L-stable.
const GAMMA: f64 = 1.0 + std::f64::consts::FRAC_1_SQRT_2;

/// What the observer knows at the end of the last interval.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ObserverSample {
    /// time [s]
    pub time: f64,
    /// piston positions `l − l_min` [m]
    pub pistons: Vec6,
    /// leg speeds [m/s]
    pub speeds: Vec6,
}

/// The pressure estimate of the six legs and what it needs to advance.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct PressureObserver {
    /// `[cap, rod]` estimated pressures per leg [Pa]
    pub pressures: [[f64; 2]; 6],
    /// the currents held since the last sample [A]
    pub currents: Vec6,
    pub last: Option<ObserverSample>,
}

/// The controller's model of one leg's chambers and valve.
#[derive(Clone, Copy, Debug)]
pub struct ChamberModel<'a> {
    pub cylinder: &'a Cylinder,
    pub valve: Valve,
    pub supply: &'a Supply,
}

impl<'a> ChamberModel<'a> {
    pub fn new(cylinder: &'a Cylinder, valve: &ServoValve, supply: &'a Supply) -> Self {
        Self { cylinder, valve: Valve::Servo(*valve), supply }
    }

    /// The observer's right-hand side for one leg: `[ṗ1, ṗ2]` of [D&P]
    /// eq. 9 under current `i` at piston position `s`, speed `s_dot` (the
    /// plant's equations with the controller's values), plus the output
    /// injection of gain `L` and force `F_m` when `injection` is given.
    #[inline]
    pub fn rates(&self, p: [f64; 2], i: f64, s: f64, s_dot: f64, injection: Option<(f64, f64)>) -> [f64; 2] {
        let c = self.cylinder;
        let (p1, p2) = (p[0].max(VAPOUR_PRESSURE), p[1].max(VAPOUR_PRESSURE));
        let f = self.valve.flows(self.valve.applied(i), p1, p2, self.supply, self.supply.pressure);
        let mut r = c.pressure_rates(p[0], p[1], s, s_dot, f.cap_in, f.rod_out).pressure_rates;
        if let Some((gain, f_m)) = injection {
            let (vol1, vol2) = c.volumes(s);
            let e = gain * (f_m - c.piston_force(p[0], p[1]));
            r[0] += c.bulk_modulus / vol1 * c.cap_area * e;
            r[1] -= c.bulk_modulus / vol2 * c.rod_area * e;
        }
        r
    }

    /// The right-hand side ([`Self::rates`]) and its Jacobian in the
    /// pressures: `(ṗ, J)`. `J = −D G` with `D = diag(β/V1, β/V2)` and the
    /// symmetric, positive semi-definite conductance matrix
    /// `G = diag(g1, g2) + G_in [1 −1; −1 1] + L a aᵀ`, `a = [A1, −A2]`, `g_k`
    /// the bridge's slopes ([`Valve::chamber_slopes`]); the vapour floor's
    /// hold is left out of `J`.
    #[inline]
    pub fn linearised(
        &self,
        p: [f64; 2],
        i: f64,
        s: f64,
        s_dot: f64,
        injection: Option<(f64, f64)>,
    ) -> ([f64; 2], [[f64; 2]; 2]) {
        let c = self.cylinder;
        let r = self.rates(p, i, s, s_dot, injection);
        let (p1, p2) = (p[0].max(VAPOUR_PRESSURE), p[1].max(VAPOUR_PRESSURE));
        let g = self.valve.chamber_slopes(self.valve.applied(i), p1, p2, self.supply, self.supply.pressure);
        let (vol1, vol2) = c.volumes(s);
        let (d1, d2) = (c.bulk_modulus / vol1, c.bulk_modulus / vol2);
        let (a1, a2) = (c.cap_area, c.rod_area);
        let gain = injection.map_or(0.0, |(gain, _)| gain);
        let off = c.internal_leakage + gain * a1 * a2;
        let g11 = g[0] + c.internal_leakage + gain * a1 * a1;
        let g22 = g[1] + c.internal_leakage + gain * a2 * a2;
        (r, [[-d1 * g11, d1 * off], [d2 * off, -d2 * g22]])
    }
}

impl PressureObserver {
    /// An observer starting from `pressures`, with no interval behind it.
    pub fn new(pressures: [[f64; 2]; 6]) -> Self {
        Self { pressures, currents: Vec6::zeros(), last: None }
    }

    /// Advance the estimate to the sample `now`: ROS2 steps over the interval
    /// since the last sample under the held currents, with the piston
    /// position and speed linear in between, and the force injection:
    /// `injection` is the gain `L` [m/(N s)] and the piston forces `F_m` [N]
    /// the measured motion implies over the interval, `None` for the chamber
    /// model alone. A sample at or before the last one is ignored (the law
    /// evaluated again at the stages of one step).
    pub fn advance(&mut self, model: &ChamberModel, now: ObserverSample, injection: Option<(f64, &Vec6)>) {
        let Some(last) = self.last.filter(|l| now.time > l.time) else {
            if self.last.is_none_or(|l| now.time > l.time) {
                self.last = Some(now);
            }
            return;
        };
        let span = now.time - last.time;
        let n = ((span / MAX_STEP).ceil() as usize).clamp(1, MAX_SUBSTEPS);
        let h = span / n as f64;
        for leg in 0..6 {
            let (s0, s1) = (last.pistons[leg], now.pistons[leg]);
            let (v0, v1) = (last.speeds[leg], now.speeds[leg]);
            let i = self.currents[leg];
            let inject = injection.map(|(gain, f)| (gain, f[leg]));
            let (s_at, v_at) = (|tau: f64| s0 + (s1 - s0) * tau, |tau: f64| v0 + (v1 - v0) * tau);
            let mut p = self.pressures[leg];
            for k in 0..n {
                let tau = k as f64 / n as f64;
                let (r1, j) = model.linearised(p, i, s_at(tau), v_at(tau), inject);
                // W = I − γ h J, solved by Cramer's rule (det W ≥ 1: J = −D G)
                let (w11, w12, w21, w22) =
                    (1.0 - GAMMA * h * j[0][0], -GAMMA * h * j[0][1], -GAMMA * h * j[1][0], 1.0 - GAMMA * h * j[1][1]);
                let det = w11 * w22 - w12 * w21;
                let solve = |b: [f64; 2]| [(w22 * b[0] - w12 * b[1]) / det, (w11 * b[1] - w21 * b[0]) / det];
                let k1 = solve(r1);
                let tau = tau + 1.0 / n as f64;
                let r2 = model.rates([p[0] + h * k1[0], p[1] + h * k1[1]], i, s_at(tau), v_at(tau), inject);
                let k2 = solve([r2[0] - 2.0 * k1[0], r2[1] - 2.0 * k1[1]]);
                for m in 0..2 {
                    p[m] = (p[m] + h * (1.5 * k1[m] + 0.5 * k2[m])).max(VAPOUR_PRESSURE);
                }
            }
            self.pressures[leg] = p;
        }
        self.last = Some(now);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::hydraulics::max_stable_dt;

    fn parts() -> (Cylinder, ServoValve, Supply) {
        let v = ServoValve::davliakos2008();
        (Cylinder::davliakos2008(), v, Supply { pressure: 70e5, tank_pressure: 1e5, accumulator: None })
    }

    #[test]
    fn jacobian_matches_central_differences_of_the_rates() {
        let (c, v, sup) = parts();
        let m = ChamberModel::new(&c, &v, &sup);
        let gain = 20.0 / c.hydraulic_stiffness(0.5 * c.stroke);
        for inject in [None, Some((gain, 3e3)), Some((gain, -8e3))] {
            for (p, i, s, sd) in [
                ([30e5, 45e5], 0.01, 0.2, 0.1),
                ([60e5, 5e5], -0.04, 0.05, -0.3),
                ([35e5, 35.1e5], 0.0, 0.7 * c.stroke, 0.0),
                ([2e5, 69e5], 0.05, c.stroke, 0.2),
            ] {
                let (_, j) = m.linearised(p, i, s, sd, inject);
                for col in 0..2 {
                    let d = 1.0;
                    let (mut hi, mut lo) = (p, p);
                    hi[col] += d;
                    lo[col] -= d;
                    let (rh, rl) = (m.linearised(hi, i, s, sd, inject).0, m.linearised(lo, i, s, sd, inject).0);
                    for row in 0..2 {
                        let fd = (rh[row] - rl[row]) / (2.0 * d);
                        let scale = j[0][0].abs().max(j[1][1].abs());
                        assert!(
                            (j[row][col] - fd).abs() <= 1e-6 * scale,
                            "{p:?} {i}: J[{row}][{col}] {} vs {fd}",
                            j[row][col]
                        );
                    }
                }
                // J = −D G: the diagonal falls, the coupling has one sign, and D⁻¹ J is symmetric
                let (v1, v2) = c.volumes(s);
                assert!(j[0][0] < 0.0 && j[1][1] < 0.0 && j[0][1] >= 0.0 && j[1][0] >= 0.0);
                assert!((v1 * j[0][1] - v2 * j[1][0]).abs() <= 1e-12 * (v1 * j[0][1]).abs().max(1e-300));
            }
        }
    }

    #[test]
    fn steps_far_past_the_rk4_bound_contract_two_nearby_estimates() {
        // every step is over 3.5× the chambers' RK4 stability bound (an
        // explicit step there multiplies the fast mode's error where an open
        // orifice sees a small drop); the linearly implicit steps must shrink
        // the error energy V1 e1² + V2 e2²
        let (c, v, sup) = parts();
        let m = ChamberModel::new(&c, &v, &sup);
        let bound = max_stable_dt(&c, &Valve::Servo(v));
        let span = 2.0 * MAX_STEP;
        assert!(span / ((span / MAX_STEP).ceil()) > 3.5 * bound);
        let gain = 20.0 / c.hydraulic_stiffness(0.5 * c.stroke);
        for inject in [None, Some((gain, 1e4))] {
            for i in [-0.04, -0.002, 0.0, 0.01, 0.04] {
                for (p, e) in [
                    ([35e5, 35e5], [2e3, -1e3]),
                    ([50e5, 20e5], [-1e3, -3e3]),
                    ([4e5, 66e5], [1e3, 1e3]),
                    ([69.9e5, 1.1e5], [-1e3, 1e3]),
                    ([1.1e5, 69.9e5], [1e3, -1e3]),
                ] {
                    let s = 0.1 * c.stroke;
                    let sample =
                        |t: f64| ObserverSample { time: t, pistons: Vec6::repeat(s), speeds: Vec6::repeat(0.05) };
                    let run = |p0: [f64; 2]| {
                        let mut o = PressureObserver::new([p0; 6]);
                        o.currents = Vec6::repeat(i);
                        o.advance(&m, sample(0.0), None);
                        let f = Vec6::repeat(inject.map_or(0.0, |x: (f64, f64)| x.1));
                        o.advance(&m, sample(span), inject.map(|(g, _)| (g, &f)));
                        o.pressures[0]
                    };
                    let (a, b) = (run(p), run([p[0] + e[0], p[1] + e[1]]));
                    let (v1, v2) = c.volumes(s);
                    let energy = |x: [f64; 2]| v1 * x[0] * x[0] + v2 * x[1] * x[1];
                    let after = energy([b[0] - a[0], b[1] - a[1]]);
                    assert!(after < energy(e), "i = {i}, p = {p:?}: {after} vs {}", energy(e));
                }
            }
        }
    }
}
