//! The valve of a leg: the four-orifice bridge (docs/model.md §6.2, [D&P]
//! eq. 10–12) driven by a servovalve current or a proportional-valve voltage
//! with dead band (§6.3, [Bose] eq. 10, 17), and the spool's lag.
//!
//! Pressures are absolute [Pa]. Flows are signed [m³/s].

use super::cylinder::{Cylinder, RK4_REAL_STABILITY};
use super::supply::Supply;
use crate::error::{ParameterError, non_negative, positive};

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

/// `∂q/∂Δp` of [`orifice_flow`] [m³/(s Pa)]: `K/(2√|Δp|)` on the turbulent
/// side, `K/√p_tr` on the laminar one; never negative, at most `K/√p_tr`.
#[inline]
pub fn orifice_slope(conductance: f64, dp: f64, transition_pressure: f64) -> f64 {
    let a = dp.abs();
    if a >= transition_pressure { 0.5 * conductance / a.sqrt() } else { conductance / transition_pressure.sqrt() }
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
#[derive(Clone, Copy, Debug, PartialEq, Default, serde::Serialize, serde::Deserialize)]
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
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub enum Valve {
    /// servovalve as a Wheatstone bridge, command = current [A] (docs/model.md §6.2)
    Servo(ServoValve),
    /// proportional valve with dead band, command = voltage [V] (docs/model.md §6.3)
    Proportional(ProportionalValve),
}

/// Servovalve: for `i ≥ 0` orifices 1 and 3 open as `K1 i + K01` and 2 and 4
/// stay at the leakage `K01`; for `i < 0` the roles swap.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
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
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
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

impl Valve {
    /// How the bridge's flows move with the chamber pressures:
    /// `[−∂Q1/∂p1, ∂Q2/∂p2]` [m³/(s Pa)], `Q1` the net flow into chamber 1
    /// and `Q2` the net flow out of chamber 2 (each depends on its own
    /// chamber's pressure alone, and both slopes are ≥ 0).
    #[inline]
    pub fn chamber_slopes(&self, command: f64, p1: f64, p2: f64, supply: &Supply, ps: f64) -> [f64; 2] {
        let (k13, k24) = self.openings(command);
        let (pt, p_tr) = (supply.tank_pressure, self.transition_pressure());
        [
            orifice_slope(k13, ps - p1, p_tr) + orifice_slope(k24, p1 - pt, p_tr),
            orifice_slope(k13, p2 - pt, p_tr) + orifice_slope(k24, ps - p2, p_tr),
        ]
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
