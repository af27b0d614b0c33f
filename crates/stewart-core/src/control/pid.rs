//! The per-leg PID baseline.

use super::{Command, ControlError, Controller, Measurement};
use crate::error::{ParameterError, positive};
use crate::kinematics::{Geometry, inverse_kinematics};
use crate::math::Vec6;
use crate::plant::Plant;
use crate::trajectory::DesiredMotion;

/// Per-leg PID on leg-length error (the industrial baseline):
/// `i = Kp e + Ki ∫e + Kd ė`, `e = l_des − l`, with the integrator frozen
/// while the output saturates (anti-windup).
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
#[serde(into = "PidState", try_from = "PidState")]
pub struct PidController {
    geometry: Geometry,
    /// proportional gain [A/m]
    pub kp: f64,
    /// integral gain [A/(m s)]
    pub ki: f64,
    /// derivative gain [A s/m]
    pub kd: f64,
    /// output limit [A or V]
    pub limit: f64,
    integral: Vec6,
    previous_time: Option<f64>,
}

/// What a [`PidController`] is serialised as: the arguments of
/// [`PidController::new`] (validated again) and the running state.
#[derive(serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct PidState {
    geometry: Geometry,
    kp: f64,
    ki: f64,
    kd: f64,
    limit: f64,
    integral: Vec6,
    previous_time: Option<f64>,
}

impl From<PidController> for PidState {
    fn from(c: PidController) -> Self {
        let PidController { geometry, kp, ki, kd, limit, integral, previous_time } = c;
        Self { geometry, kp, ki, kd, limit, integral, previous_time }
    }
}

impl TryFrom<PidState> for PidController {
    type Error = ParameterError;
    fn try_from(s: PidState) -> Result<Self, ParameterError> {
        let mut c = PidController::new(s.geometry, s.kp, s.ki, s.kd, s.limit)?;
        c.integral = s.integral;
        c.previous_time = s.previous_time;
        Ok(c)
    }
}

impl PidController {
    /// Default gains for the davliakos2008 servovalve legs: 1 mA per mm
    /// (a leg velocity loop near 35 rad/s), integral 20 mA/(mm s), no D.
    pub fn new(geometry: Geometry, kp: f64, ki: f64, kd: f64, limit: f64) -> Result<Self, ParameterError> {
        crate::error::non_negative("pid.kp", kp)?;
        crate::error::non_negative("pid.ki", ki)?;
        crate::error::non_negative("pid.kd", kd)?;
        positive("pid.limit", limit)?;
        Ok(Self { geometry, kp, ki, kd, limit, integral: Vec6::zeros(), previous_time: None })
    }

    /// Gains suited to `plant` (scaled to its valve's rated command).
    pub fn for_plant(plant: &Plant) -> Self {
        let r = plant.valve().rated_command();
        // 1 mA/mm on a 40 mA valve
        let scale = r / 0.040;
        Self::new(plant.geometry().clone(), 1.0 * scale, 20.0 * scale, 0.0, r).expect("valid defaults")
    }
}

impl Controller for PidController {
    fn update(&mut self, t: f64, desired: &DesiredMotion, m: &Measurement) -> Result<Command, ControlError> {
        let legs = inverse_kinematics(&self.geometry, &desired.pose);
        let e = legs.lengths - m.lengths;
        let e_dot = legs.rates(&desired.twist) - m.speeds;
        let dt = self.previous_time.map_or(0.0, |t0| (t - t0).max(0.0));
        self.previous_time = Some(t);
        let mut currents = Vec6::zeros();
        let mut saturated = false;
        for i in 0..6 {
            let candidate = self.integral[i] + e[i] * dt;
            let u = self.kp * e[i] + self.ki * candidate + self.kd * e_dot[i];
            if u.abs() <= self.limit {
                self.integral[i] = candidate;
            } else {
                saturated = true;
            }
            currents[i] =
                (self.kp * e[i] + self.ki * self.integral[i] + self.kd * e_dot[i]).clamp(-self.limit, self.limit);
        }
        Ok(Command { currents, forces: Vec6::repeat(f64::NAN), saturated, pose: m.pose })
    }
}
