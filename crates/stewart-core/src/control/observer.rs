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
//! interpolated linearly over the interval, in RK4 sub-steps inside the
//! chambers' stability bound. The first terms are the model; the orifice
//! flows fall with the chamber's own pressure, so two solutions of these
//! equations under the same `i` and `ṡ` approach each other (the
//! contraction of docs/control.md). The second terms are the output
//! injection: `F_m` is the piston force the measured motion implies (the
//! rigid-body wrench of the measured acceleration, mapped to the legs, plus
//! friction), `F̂ = A1 p̂1 − A2 p̂2` the estimate's; they move only the force
//! combination of the two pressures, at rate `L k_h`.

use crate::hydraulics::{Cylinder, ServoValve, Supply, VAPOUR_PRESSURE, Valve, max_stable_dt};
use crate::math::Vec6;

/// Sub-steps stay this fraction of the chambers' RK4 stability bound.
const STEP_FRACTION: f64 = 0.5;
/// At most this many sub-steps per update (a long interval is integrated
/// with longer steps rather than without end).
const MAX_SUBSTEPS: usize = 200;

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

    /// `[ṗ1, ṗ2]` of [D&P] eq. 9 under current `i` at piston position `s`,
    /// speed `s_dot` (the plant's equations, with the controller's values).
    #[inline]
    pub fn rates(&self, p: [f64; 2], i: f64, s: f64, s_dot: f64) -> [f64; 2] {
        let (p1, p2) = (p[0].max(VAPOUR_PRESSURE), p[1].max(VAPOUR_PRESSURE));
        let f = self.valve.flows(self.valve.applied(i), p1, p2, self.supply, self.supply.pressure);
        self.cylinder.pressure_rates(p[0], p[1], s, s_dot, f.cap_in, f.rod_out).pressure_rates
    }

    /// The longest sub-step inside the chambers' stability bound.
    pub fn max_step(&self) -> f64 {
        STEP_FRACTION * max_stable_dt(self.cylinder, &self.valve)
    }
}

impl PressureObserver {
    /// An observer starting from `pressures`, with no interval behind it.
    pub fn new(pressures: [[f64; 2]; 6]) -> Self {
        Self { pressures, currents: Vec6::zeros(), last: None }
    }

    /// Advance the estimate to the sample `now`: RK4 over the interval since
    /// the last sample under the held currents, with the piston position and
    /// speed linear in between, and the force injection: `injection` is the
    /// gain `L` [m/(N s)] and the piston forces `F_m` [N] the measured motion
    /// implies over the interval, `None` for the chamber model alone. A
    /// sample at or before the last one is ignored (the law evaluated again
    /// at the stages of one step).
    pub fn advance(&mut self, model: &ChamberModel, now: ObserverSample, injection: Option<(f64, &Vec6)>) {
        let Some(last) = self.last.filter(|l| now.time > l.time) else {
            if self.last.is_none_or(|l| now.time > l.time) {
                self.last = Some(now);
            }
            return;
        };
        let span = now.time - last.time;
        let n = ((span / model.max_step()).ceil() as usize).clamp(1, MAX_SUBSTEPS);
        let h = span / n as f64;
        let c = model.cylinder;
        for leg in 0..6 {
            let (s0, s1) = (last.pistons[leg], now.pistons[leg]);
            let (v0, v1) = (last.speeds[leg], now.speeds[leg]);
            let i = self.currents[leg];
            let inject = injection.map(|(gain, f)| (gain, f[leg]));
            let rate = |p: [f64; 2], tau: f64| {
                let s = s0 + (s1 - s0) * tau;
                let mut r = model.rates(p, i, s, v0 + (v1 - v0) * tau);
                if let Some((gain, f_m)) = inject {
                    let (vol1, vol2) = c.volumes(s);
                    let e = gain * (f_m - c.piston_force(p[0], p[1]));
                    r[0] += c.bulk_modulus * c.cap_area / vol1 * e;
                    r[1] -= c.bulk_modulus * c.rod_area / vol2 * e;
                }
                r
            };
            let mut p = self.pressures[leg];
            for k in 0..n {
                let tau = k as f64 / n as f64;
                let dtau = 1.0 / n as f64;
                let add = |p: [f64; 2], r: [f64; 2], f: f64| [p[0] + f * h * r[0], p[1] + f * h * r[1]];
                let k1 = rate(p, tau);
                let k2 = rate(add(p, k1, 0.5), tau + 0.5 * dtau);
                let k3 = rate(add(p, k2, 0.5), tau + 0.5 * dtau);
                let k4 = rate(add(p, k3, 1.0), tau + dtau);
                for j in 0..2 {
                    p[j] += h / 6.0 * (k1[j] + 2.0 * k2[j] + 2.0 * k3[j] + k4[j]);
                    p[j] = p[j].max(VAPOUR_PRESSURE);
                }
            }
            self.pressures[leg] = p;
        }
        self.last = Some(now);
    }
}
