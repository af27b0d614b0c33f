//! The ideal actuator (docs/model.md §6.4, [D&P] eq. 13, 17–20): the
//! incompressible two-orifice model of a leg that the controller inverts.

use super::cylinder::Cylinder;

/// The ideal actuator of docs/model.md §6.4: leakage orifices and compressibility
/// neglected, only the bridge's main path, flows `A l̇`. The controller's
/// model, and the `ideal` plant.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct IdealActuator {
    /// `Ac = A1³ + A2³` [m⁶]
    pub ac: f64,
    /// extension stall force `A1 ps − A2 pT` [N]
    pub stall_extend: f64,
    /// retraction stall force `A1 pT − A2 ps` [N] (negative)
    pub stall_retract: f64,
    /// K1 [m^3.5/(A kg^0.5)]
    pub k1: f64,
    /// K01 [m^3.5/kg^0.5]
    pub k01: f64,
}

impl IdealActuator {
    pub fn new(cylinder: &Cylinder, supply_pressure: f64, tank_pressure: f64, k1: f64, k01: f64) -> Self {
        let (a1, a2) = (cylinder.cap_area, cylinder.rod_area);
        Self {
            ac: a1.powi(3) + a2.powi(3),
            stall_extend: a1 * supply_pressure - a2 * tank_pressure,
            stall_retract: a1 * tank_pressure - a2 * supply_pressure,
            k1,
            k01,
        }
    }

    /// Width of the stall band `F_ext − F_ret` [N]; the ideal model's force
    /// is kept within one band width beyond it, where the incompressible
    /// model loses meaning (a chamber would cavitate) and a closed valve
    /// would otherwise give an unbounded force.
    #[inline]
    fn band(&self) -> f64 {
        self.stall_extend - self.stall_retract
    }

    /// Force [N] at current `i` [A] and leg speed `l̇` [m/s]: extending
    /// (`l̇ ≥ 0`) `F_ext − Ac l̇²/k²` with `k = max(K1 i + K01, 0)`;
    /// retracting `F_ret + Ac l̇²/k²` with `k = max(K01 − K1 i, 0)`. At a
    /// closed valve and rest (0/0) the force is `at_rest` (the continuous
    /// extension along the controller's inverse: the force it commanded).
    #[inline]
    pub fn force(&self, current: f64, speed: f64, at_rest: f64) -> f64 {
        let band = self.band();
        if speed >= 0.0 {
            let k = (self.k1 * current + self.k01).max(0.0);
            // closed to rounding (the inverse's i = −K01/K1 rarely cancels exactly)
            if speed == 0.0 && k <= 1e-9 * self.k01 {
                return at_rest;
            }
            let drop = if k > 0.0 { self.ac * speed * speed / (k * k) } else { f64::INFINITY };
            (self.stall_extend - drop.min(2.0 * band)).max(self.stall_retract - band)
        } else {
            let k = (self.k01 - self.k1 * current).max(0.0);
            let rise = if k > 0.0 { self.ac * speed * speed / (k * k) } else { f64::INFINITY };
            (self.stall_retract + rise.min(2.0 * band)).min(self.stall_extend + band)
        }
    }

    /// Current [A] that realises force `F` [N] at leg speed `l̇` ([D&P] eq. 20
    /// and its mirror, docs/model.md §6.4), or `None` beyond stall. Near `l̇ = 0`
    /// the small wrong-sign current (|i| < K01/K1) is kept: clamping it to
    /// zero makes the null leakage deliver nearly the stall force.
    #[inline]
    pub fn current(&self, force: f64, speed: f64) -> Option<f64> {
        if speed >= 0.0 {
            let margin = self.stall_extend - force;
            (margin > 0.0).then(|| (speed * (self.ac / margin).sqrt() - self.k01) / self.k1)
        } else {
            let margin = force - self.stall_retract;
            (margin > 0.0).then(|| -(-speed * (self.ac / margin).sqrt() - self.k01) / self.k1)
        }
    }

    /// Forces reachable at `|i| ≤ i_max` and speed `l̇`: `(lower, upper)` [N],
    /// one side infinite. Extending: `F ≤ F_ext − Ac l̇²/(K1 i_max + K01)²`;
    /// retracting: `F ≥ F_ret + Ac l̇²/(K1 i_max + K01)²`.
    #[inline]
    pub fn force_bounds(&self, speed: f64, max_current: f64) -> (f64, f64) {
        let k = self.k1 * max_current + self.k01;
        let throttle = self.ac * speed * speed / (k * k);
        if speed >= 0.0 {
            (f64::NEG_INFINITY, self.stall_extend - throttle)
        } else {
            (self.stall_retract + throttle, f64::INFINITY)
        }
    }
}
