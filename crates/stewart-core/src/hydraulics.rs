//! Hydraulics: single-rod cylinder (docs/model.md §6.1, [D&P] eq. 9), the
//! four-orifice bridge (§6.2, [D&P] eq. 10–12) driven by a servovalve
//! current or a proportional-valve voltage with dead band (§6.3, [Bose]
//! eq. 10, 17), the supply (§6.5) and the ideal actuator that the
//! controller models (§6.4, [D&P] eq. 13, 17–20).
//!
//! Pressures are absolute [Pa]. Flows are signed [m³/s].

use crate::error::{ParameterError, non_negative, positive};

/// RK4's stability bound on the real axis: |λ dt| ≤ 2.785.
pub const RK4_REAL_STABILITY: f64 = 2.78;

/// Vapour-pressure floor of a chamber [Pa absolute].
pub const VAPOUR_PRESSURE: f64 = 0.0;

/// Single-rod, double-acting cylinder. Chamber 1 is the cap side (area
/// `A1`), chamber 2 the rod side (`A2 < A1`). Piston position
/// `s = l − l_min ∈ [0, stroke]`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Cylinder {
    /// cap-side piston area A1 [m²]
    pub cap_area: f64,
    /// rod-side annulus area A2 [m²]
    pub rod_area: f64,
    /// cap-side dead volume V01 (ports, hoses) [m³]
    pub dead_volume_cap: f64,
    /// rod-side dead volume V02 [m³]
    pub dead_volume_rod: f64,
    /// stroke [m]
    pub stroke: f64,
    /// effective bulk modulus β [Pa]
    pub bulk_modulus: f64,
    /// internal leakage conductance G_in [m³/(s Pa)]
    pub internal_leakage: f64,
    /// end-stop contact stiffness [N/m]
    pub end_stop_stiffness: f64,
    /// end-stop contact damping [N s/m]
    pub end_stop_damping: f64,
}

impl Cylinder {
    /// From bore and rod diameters [m] (areas `π D²/4` and `π (D² − d²)/4`).
    pub fn from_diameters(bore: f64, rod: f64) -> (f64, f64) {
        let a1 = std::f64::consts::PI * bore * bore / 4.0;
        (a1, a1 - std::f64::consts::PI * rod * rod / 4.0)
    }

    pub fn validate(&self) -> Result<(), ParameterError> {
        positive("cap_area", self.cap_area)?;
        positive("rod_area", self.rod_area)?;
        if self.rod_area >= self.cap_area {
            return Err(ParameterError::new(
                "rod_area",
                self.rod_area,
                format!("must be smaller than cap_area = {}", self.cap_area),
            ));
        }
        positive("dead_volume_cap", self.dead_volume_cap)?;
        positive("dead_volume_rod", self.dead_volume_rod)?;
        positive("stroke", self.stroke)?;
        positive("bulk_modulus", self.bulk_modulus)?;
        non_negative("internal_leakage", self.internal_leakage)?;
        positive("end_stop_stiffness", self.end_stop_stiffness)?;
        non_negative("end_stop_damping", self.end_stop_damping)?;
        Ok(())
    }

    /// Chamber volumes `(V1, V2)` [m³]: `V01 + A1 s`, `V02 + A2 (stroke − s)`,
    /// with `s` held inside the stroke (past it the end stop carries the load).
    #[inline]
    pub fn volumes(&self, s: f64) -> (f64, f64) {
        let s = s.clamp(0.0, self.stroke);
        (self.dead_volume_cap + self.cap_area * s, self.dead_volume_rod + self.rod_area * (self.stroke - s))
    }

    /// Piston force `A1 p1 − A2 p2` [N] (positive extends).
    #[inline]
    pub fn piston_force(&self, p1: f64, p2: f64) -> f64 {
        self.cap_area * p1 - self.rod_area * p2
    }

    /// Chamber pressure rates `(ṗ1, ṗ2)` [Pa/s], [D&P] eq. 9:
    /// `ṗ1 = β/V1 (Q1 − A1 ṡ − G_in (p1 − p2))`,
    /// `ṗ2 = β/V2 (−Q2 + A2 ṡ + G_in (p1 − p2))`,
    /// `Q1` the net flow into chamber 1, `Q2` the net flow out of chamber 2.
    #[inline]
    pub fn pressure_rates(&self, p1: f64, p2: f64, s: f64, s_dot: f64, q1: f64, q2: f64) -> (f64, f64) {
        let (v1, v2) = self.volumes(s);
        let leak = self.internal_leakage * (p1 - p2);
        let b = self.bulk_modulus;
        (b / v1 * (q1 - self.cap_area * s_dot - leak), b / v2 * (-q2 + self.rod_area * s_dot + leak))
    }

    /// Hydraulic stiffness `k_h = β (A1²/V1 + A2²/V2)` [N/m].
    #[inline]
    pub fn hydraulic_stiffness(&self, s: f64) -> f64 {
        let (v1, v2) = self.volumes(s);
        self.bulk_modulus * (self.cap_area.powi(2) / v1 + self.rod_area.powi(2) / v2)
    }

    /// End-stop force on the piston [N]: a stiff spring-damper once `s`
    /// leaves `[0, stroke]`, which only pushes back into the stroke (it never
    /// pulls, so the piston does not stick to a stop).
    #[inline]
    pub fn end_stop_force(&self, s: f64, s_dot: f64) -> f64 {
        if s < 0.0 {
            (-self.end_stop_stiffness * s - self.end_stop_damping * s_dot).max(0.0)
        } else if s > self.stroke {
            (-self.end_stop_stiffness * (s - self.stroke) - self.end_stop_damping * s_dot).min(0.0)
        } else {
            0.0
        }
    }
}

/// Turbulent orifice `Q = K sign(Δp) √|Δp|`, regularised by a laminar blend
/// below the transition pressure: `Q = K Δp / √max(|Δp|, p_tr)`
/// (continuous, slope `K/√p_tr` at zero instead of infinite).
#[inline]
pub fn orifice_flow(conductance: f64, dp: f64, transition_pressure: f64) -> f64 {
    let a = dp.abs();
    // one square root and no division on the turbulent side (the usual one);
    // the laminar side's division is only paid where it is used
    if a >= transition_pressure {
        (conductance * a.sqrt()).copysign(dp)
    } else {
        conductance * dp / transition_pressure.sqrt()
    }
}

/// Flows through the four orifices of a bridge, [D&P] eq. 10–12:
/// 1 supply→chamber 1, 2 supply→chamber 2, 3 chamber 2→tank, 4 chamber 1→tank.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct BridgeFlows {
    /// signed flows through orifices 1..4 [m³/s]
    pub orifice: [f64; 4],
    /// net flow into chamber 1, `Q_1 − Q_4` [m³/s]
    pub cap_in: f64,
    /// net flow out of chamber 2, `Q_3 − Q_2` [m³/s]
    pub rod_out: f64,
    /// flow drawn from the supply, `Q_1 + Q_2` [m³/s]
    pub supply: f64,
    /// flow returned to tank, `Q_3 + Q_4` [m³/s]
    pub tank: f64,
    /// power dissipated in the four orifices, `Σ Q_k Δp_k` ≥ 0 [W]
    pub loss: f64,
}

/// The bridge with orifices 1 and 3 at conductance `k13` and 2 and 4 at `k24`.
#[inline]
pub fn bridge_flows(k13: f64, k24: f64, p1: f64, p2: f64, ps: f64, pt: f64, p_tr: f64) -> BridgeFlows {
    let dp = [ps - p1, ps - p2, p2 - pt, p1 - pt];
    let k = [k13, k24, k13, k24];
    let mut q = [0.0; 4];
    let mut loss = 0.0;
    for j in 0..4 {
        q[j] = orifice_flow(k[j], dp[j], p_tr);
        loss += q[j] * dp[j];
    }
    BridgeFlows { orifice: q, cap_in: q[0] - q[3], rod_out: q[2] - q[1], supply: q[0] + q[1], tank: q[2] + q[3], loss }
}

/// Lag between the commanded and the effective valve signal.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub enum SpoolDynamics {
    /// the spool follows the command at once (default)
    #[default]
    None,
    /// first-order lag with time constant [s]
    FirstOrder { time_constant: f64 },
    /// second-order lag: natural frequency [rad/s] and damping ratio
    SecondOrder { natural_frequency: f64, damping: f64 },
}

impl SpoolDynamics {
    fn validate(&self) -> Result<(), ParameterError> {
        match *self {
            SpoolDynamics::None => Ok(()),
            SpoolDynamics::FirstOrder { time_constant } => positive("spool.time_constant", time_constant).map(|_| ()),
            SpoolDynamics::SecondOrder { natural_frequency, damping } => {
                positive("spool.natural_frequency", natural_frequency)?;
                positive("spool.damping", damping).map(|_| ())
            }
        }
    }

    /// `(ẋ, ẍ)` of the effective signal `x` with rate `x_dot` under `command`.
    #[inline]
    pub fn rates(&self, command: f64, x: f64, x_dot: f64) -> (f64, f64) {
        match *self {
            SpoolDynamics::None => (0.0, 0.0),
            SpoolDynamics::FirstOrder { time_constant } => ((command - x) / time_constant, 0.0),
            SpoolDynamics::SecondOrder { natural_frequency: w, damping: z } => {
                (x_dot, w * w * (command - x) - 2.0 * z * w * x_dot)
            }
        }
    }
}

/// Flow-control valve of a leg: which signal it takes and how its four
/// orifices open.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Valve {
    /// servovalve as a Wheatstone bridge, command = current [A] (docs/model.md §6.2)
    Servo(ServoValve),
    /// proportional valve with dead band, command = voltage [V] (docs/model.md §6.3)
    Proportional(ProportionalValve),
}

/// Servovalve: for `i ≥ 0` orifices 1 and 3 open as `K1 i + K01` and 2 and 4
/// stay at the leakage `K01`; for `i < 0` the roles swap.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ServoValve {
    /// flow gain K1 [m^3.5/(A kg^0.5)]
    pub k1: f64,
    /// leakage conductance K01 [m^3.5/kg^0.5]
    pub k01: f64,
    /// rated current i_max [A]
    pub rated_current: f64,
    /// clip the current to ±i_max in the plant
    pub saturate: bool,
    /// laminar–turbulent transition pressure p_tr [Pa]
    pub transition_pressure: f64,
    pub spool: SpoolDynamics,
}

impl ServoValve {
    /// [D&P] values, `i_max = 40 mA`, `p_tr = 0.5 bar` (docs/model.md §6.2, §6.6).
    pub fn davliakos2008() -> Self {
        Self {
            k1: 1.50e-5,
            k01: 5.13e-9,
            rated_current: 0.040,
            saturate: true,
            transition_pressure: 0.5e5,
            spool: SpoolDynamics::None,
        }
    }
}

/// Proportional valve ([Bose] eq. 10): beyond the dead band `±e0` the metered
/// pair opens as `c_v (|e| − e0) + c_l`, the other pair leaks with `c_l`;
/// inside the band all four leak with `c_l`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ProportionalValve {
    /// valve coefficient c_v [m³/(s V √Pa)]
    pub flow_coefficient: f64,
    /// leakage coefficient c_l [m³/(s √Pa)]
    pub leakage_coefficient: f64,
    /// rated command e_max [V]
    pub max_command: f64,
    /// dead band e0 [V]
    pub dead_band: f64,
    /// clip the command to ±e_max in the plant
    pub saturate: bool,
    /// laminar–turbulent transition pressure p_tr [Pa]
    pub transition_pressure: f64,
    pub spool: SpoolDynamics,
}

/// 1 L/min per √bar in m³/s per √Pa.
pub const LPM_PER_SQRT_BAR: f64 = 1e-3 / 60.0 / 316.227_766_016_837_94;

impl ProportionalValve {
    /// `c_l` from a leakage fraction `f` of rated flow ([Bose] eq. 17):
    /// `c_l = f c_v (e_max − e0) / (2 (1 − f))`.
    pub fn leakage_from_fraction(flow_coefficient: f64, max_command: f64, dead_band: f64, fraction: f64) -> f64 {
        fraction * flow_coefficient * (max_command - dead_band) / (2.0 * (1.0 - fraction))
    }

    /// [Bose] §VI: `c_v = 0.27` L/min/V/√bar, `e_max = 10 V`, `e0 = 0.5 V`,
    /// leakage 20 % of rated flow.
    pub fn bose() -> Self {
        let cv = 0.27 * LPM_PER_SQRT_BAR;
        Self {
            flow_coefficient: cv,
            leakage_coefficient: Self::leakage_from_fraction(cv, 10.0, 0.5, 0.2),
            max_command: 10.0,
            dead_band: 0.5,
            saturate: true,
            transition_pressure: 0.5e5,
            spool: SpoolDynamics::None,
        }
    }
}

impl Valve {
    pub fn validate(&self) -> Result<(), ParameterError> {
        match self {
            Valve::Servo(v) => {
                positive("valve_k1", v.k1)?;
                non_negative("valve_k01", v.k01)?;
                positive("rated_current", v.rated_current)?;
                positive("transition_pressure", v.transition_pressure)?;
                v.spool.validate()
            }
            Valve::Proportional(v) => {
                positive("valve_cv", v.flow_coefficient)?;
                non_negative("valve_cl", v.leakage_coefficient)?;
                positive("max_command", v.max_command)?;
                non_negative("dead_band", v.dead_band)?;
                if v.dead_band >= v.max_command {
                    return Err(ParameterError::new("dead_band", v.dead_band, "must be below max_command"));
                }
                positive("transition_pressure", v.transition_pressure)?;
                v.spool.validate()
            }
        }
    }

    /// rated command (current [A] or voltage [V])
    pub fn rated_command(&self) -> f64 {
        match self {
            Valve::Servo(v) => v.rated_current,
            Valve::Proportional(v) => v.max_command,
        }
    }

    pub fn transition_pressure(&self) -> f64 {
        match self {
            Valve::Servo(v) => v.transition_pressure,
            Valve::Proportional(v) => v.transition_pressure,
        }
    }

    pub fn spool(&self) -> SpoolDynamics {
        match self {
            Valve::Servo(v) => v.spool,
            Valve::Proportional(v) => v.spool,
        }
    }

    /// The command as the plant applies it (clipped when `saturate` is on).
    #[inline]
    pub fn applied(&self, command: f64) -> f64 {
        let (limit, on) = match self {
            Valve::Servo(v) => (v.rated_current, v.saturate),
            Valve::Proportional(v) => (v.max_command, v.saturate),
        };
        if on { command.clamp(-limit, limit) } else { command }
    }

    /// Orifice conductances `(k13, k24)` [m³/(s √Pa)] for a command.
    #[inline]
    pub fn openings(&self, command: f64) -> (f64, f64) {
        match self {
            Valve::Servo(v) => {
                let open = v.k1 * command.abs() + v.k01;
                if command >= 0.0 { (open, v.k01) } else { (v.k01, open) }
            }
            Valve::Proportional(v) => {
                let excess = (command.abs() - v.dead_band).max(0.0);
                let open = v.flow_coefficient * excess + v.leakage_coefficient;
                if command >= 0.0 { (open, v.leakage_coefficient) } else { (v.leakage_coefficient, open) }
            }
        }
    }

    /// Largest orifice conductance at the rated command [m³/(s √Pa)].
    pub fn max_opening(&self) -> f64 {
        let r = self.rated_command();
        let (a, b) = self.openings(r);
        a.max(b)
    }

    /// Flows of the bridge at a command and chamber pressures.
    #[inline]
    pub fn flows(&self, command: f64, p1: f64, p2: f64, supply: &Supply, ps: f64) -> BridgeFlows {
        let (k13, k24) = self.openings(command);
        bridge_flows(k13, k24, p1, p2, ps, supply.tank_pressure, self.transition_pressure())
    }
}

/// Pressure-compensated pump charging an accumulator (optional supply dynamics).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Accumulator {
    /// hydraulic capacitance of accumulator and lines [m³/Pa]
    pub capacitance: f64,
    /// pump flow limit [m³/s]
    pub pump_max_flow: f64,
    /// the pump delivers its full flow below `ps` and none above `ps + band` [Pa]
    pub regulation_band: f64,
}

/// Constant-pressure supply with relief (`ps`), optionally with an
/// accumulator and pump flow limit, in which case the supply pressure is a
/// state (docs/model.md §6.5).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Supply {
    /// supply pressure ps [Pa absolute]
    pub pressure: f64,
    /// tank pressure pT [Pa absolute]
    pub tank_pressure: f64,
    pub accumulator: Option<Accumulator>,
}

impl Supply {
    pub fn validate(&self) -> Result<(), ParameterError> {
        positive("supply_pressure", self.pressure)?;
        non_negative("tank_pressure", self.tank_pressure)?;
        if self.tank_pressure >= self.pressure {
            return Err(ParameterError::new(
                "supply_pressure",
                self.pressure,
                format!("must exceed tank_pressure = {}", self.tank_pressure),
            ));
        }
        if let Some(a) = self.accumulator {
            positive("accumulator.capacitance", a.capacitance)?;
            positive("accumulator.pump_max_flow", a.pump_max_flow)?;
            positive("accumulator.regulation_band", a.regulation_band)?;
        }
        Ok(())
    }

    /// Pump flow at supply pressure `ps` [m³/s] (accumulator model only).
    #[inline]
    pub fn pump_flow(&self, ps: f64) -> f64 {
        match self.accumulator {
            None => 0.0,
            Some(a) => a.pump_max_flow * ((self.pressure + a.regulation_band - ps) / a.regulation_band).clamp(0.0, 1.0),
        }
    }
}

/// The ideal actuator of docs/model.md §6.4: leakage orifices and compressibility
/// neglected, only the bridge's main path, flows `A l̇`. The controller's
/// model, and the `ideal` plant.
#[derive(Clone, Copy, Debug, PartialEq)]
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

/// Largest RK4 step for which an open orifice at zero pressure drop keeps a
/// chamber inside RK4's stability bound: `(β/V) ∂Q/∂Δp = β K/(V √p_tr)`
/// must stay below 2.78/dt, with `K` the valve's largest opening and `V`
/// the smallest chamber volume (a dead volume) (docs/model.md §6.2).
pub fn max_stable_dt(cylinder: &Cylinder, valve: &Valve) -> f64 {
    let k = valve.max_opening();
    let v = cylinder.dead_volume_cap.min(cylinder.dead_volume_rod);
    // two orifices of a chamber may both be open to a zero drop (one main, one leakage)
    let (k13, k24) = valve.openings(valve.rated_command());
    let slope = (k13 + k24).max(k) / valve.transition_pressure().sqrt();
    RK4_REAL_STABILITY * v / (cylinder.bulk_modulus * slope)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// the davliakos2008 cylinder (docs/model.md §6.6)
    fn cyl() -> Cylinder {
        *crate::plant::Plant::davliakos2008().cylinder()
    }

    #[test]
    fn orifice_is_sqrt_above_transition_and_linear_below() {
        let k = 2e-7;
        assert!((orifice_flow(k, 4e5, 0.5e5) - k * 4e5f64.sqrt()).abs() < 1e-15);
        assert!((orifice_flow(k, -4e5, 0.5e5) + k * 4e5f64.sqrt()).abs() < 1e-15);
        assert!((orifice_flow(k, 1e4, 0.5e5) - k * 1e4 / 0.5e5f64.sqrt()).abs() < 1e-18);
        // continuous at the transition
        let p = 0.5e5;
        assert!((orifice_flow(k, p * (1.0 + 1e-12), p) - orifice_flow(k, p * (1.0 - 1e-12), p)).abs() < 1e-15);
    }

    #[test]
    fn valve_mirror_symmetry() {
        let v = Valve::Servo(ServoValve::davliakos2008());
        let s = Supply { pressure: 70e5, tank_pressure: 1e5, accumulator: None };
        let (p1, p2) = (30e5, 45e5);
        for i in [0.005, 0.02, 0.04] {
            let a = v.flows(i, p1, p2, &s, s.pressure);
            // mirror: swap the chambers and the current sign
            let b = v.flows(-i, p2, p1, &s, s.pressure);
            assert!((a.cap_in + b.rod_out).abs() < 1e-15, "i={i}");
            assert!((a.rod_out + b.cap_in).abs() < 1e-15);
            assert!((a.supply - b.supply).abs() < 1e-15);
        }
    }

    #[test]
    fn blocked_ports_settle_at_bridge_null() {
        // with no flow to the chambers, Q_1 = Q_4 and Q_2 = Q_3 set the null pressures
        let v = Valve::Servo(ServoValve::davliakos2008());
        let s = Supply { pressure: 70e5, tank_pressure: 1e5, accumulator: None };
        let i = 0.002;
        let (k13, k24) = v.openings(i);
        // analytic: k13 √(ps − p1) = k24 √(p1 − pT) → p1 = (k13² ps + k24² pT)/(k13² + k24²)
        let p1 = (k13 * k13 * 70e5 + k24 * k24 * 1e5) / (k13 * k13 + k24 * k24);
        let p2 = (k24 * k24 * 70e5 + k13 * k13 * 1e5) / (k13 * k13 + k24 * k24);
        let f = v.flows(i, p1, p2, &s, s.pressure);
        assert!(f.cap_in.abs() < 1e-15 && f.rod_out.abs() < 1e-15);
        let f0 = v.flows(0.0, 35.5e5, 35.5e5, &s, s.pressure);
        assert!(f0.cap_in.abs() < 1e-18 && f0.rod_out.abs() < 1e-18);
    }

    #[test]
    fn ideal_inverse_recovers_current() {
        let c = cyl();
        let a = IdealActuator::new(&c, 70e5, 1e5, 1.5e-5, 5.13e-9);
        for &(i, v) in &[(0.02, 0.3), (0.001, 0.05), (-0.015, -0.4), (0.03, 1.0), (-0.0001, -0.001)] {
            let f = a.force(i, v, f64::NAN);
            let back = a.current(f, v).unwrap();
            assert!((back - i).abs() < 1e-12, "i={i} v={v} back={back}");
        }
        assert!(a.current(a.stall_extend + 1.0, 0.1).is_none());
        assert!(a.current(a.stall_retract - 1.0, -0.1).is_none());
        // stall forces +5.6 kN / −3.8 kN with the davliakos2008 defaults (docs/model.md §6.4)
        assert!((a.stall_extend - 5.6e3).abs() < 0.1e3 && (a.stall_retract + 3.8e3).abs() < 0.1e3);
        // bounds: the force at i_max sits on the bound
        let (lo, hi) = a.force_bounds(0.3, 0.04);
        assert!(lo == f64::NEG_INFINITY && (hi - a.force(0.04, 0.3, 0.0)).abs() < 1e-9);
        let (lo, hi) = a.force_bounds(-0.3, 0.04);
        assert!(hi == f64::INFINITY && (lo - a.force(-0.04, -0.3, 0.0)).abs() < 1e-9);
        // 0/0 at rest with a closed valve returns the given force; never NaN elsewhere
        assert_eq!(a.force(-5.13e-9 / 1.5e-5, 0.0, 123.0), 123.0);
        assert_eq!(a.force(a.current(1000.0, 0.0).unwrap(), 0.0, 1000.0), 1000.0);
        assert!(a.force(-1.0, 0.5, 0.0).is_finite() && a.force(1.0, -0.5, 0.0).is_finite());
    }

    #[test]
    fn proportional_valve_dead_band_and_leakage() {
        let v = ProportionalValve::bose();
        // c_l from 20 %: leakage flow is 20 % of the rated (metered + leak) flow pair
        let cl = v.leakage_coefficient;
        let rated = v.flow_coefficient * 9.5 + cl;
        // [Bose] eq. 17 by hand: 0.2 · c_v · 9.5 V / (2 · 0.8)
        assert!((cl - 1.1875 * v.flow_coefficient).abs() < 1e-22);
        assert!(rated > cl);
        let pv = Valve::Proportional(v);
        assert_eq!(pv.openings(0.3), (cl, cl));
        assert_eq!(pv.openings(-0.49), (cl, cl));
        let (a, b) = pv.openings(2.5);
        assert!((a - (v.flow_coefficient * 2.0 + cl)).abs() < 1e-20 && b == cl);
        let (a, b) = pv.openings(-2.5);
        assert!((b - (v.flow_coefficient * 2.0 + cl)).abs() < 1e-20 && a == cl);
        // 0.27 L/min/V/√bar: at 4 V beyond the band and 9 bar, 0.27·4·3 = 3.24 L/min through the metered orifice
        let q = orifice_flow(v.flow_coefficient * 4.0, 9e5, 0.5e5) * 60e3;
        assert!((q - 3.24).abs() < 1e-9);
    }

    #[test]
    fn stability_bound_of_default_dead_volume() {
        // docs/model.md §6.2: about 2.2/dt at dt = 1e-4 with 1.5e-4 m³; not with 5e-5 m³
        let v = Valve::Servo(ServoValve::davliakos2008());
        assert!(max_stable_dt(&cyl(), &v) > 1e-4);
        let small = Cylinder { dead_volume_cap: 5e-5, dead_volume_rod: 5e-5, ..cyl() };
        assert!(max_stable_dt(&small, &v) < 1e-4);
    }

    #[test]
    fn end_stops_push_back_only() {
        let c = cyl();
        assert!(c.end_stop_force(-1e-3, 0.0) > 0.0);
        assert_eq!(c.end_stop_force(-1e-3, 10.0), 0.0);
        assert!(c.end_stop_force(c.stroke + 1e-3, 0.0) < 0.0);
        assert_eq!(c.end_stop_force(0.5, -3.0), 0.0);
    }

    #[test]
    fn rejects_bad_cylinder() {
        let c = Cylinder { rod_area: 1.0, ..cyl() };
        assert_eq!(c.validate().unwrap_err().field, "rod_area");
        let c = Cylinder { bulk_modulus: 0.0, ..cyl() };
        assert_eq!(c.validate().unwrap_err().field, "bulk_modulus");
        let s = Supply { pressure: 1e5, tank_pressure: 2e5, accumulator: None };
        assert_eq!(s.validate().unwrap_err().field, "supply_pressure");
    }
}
