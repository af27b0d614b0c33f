//! Controllers: the model-based servovalve-current law of [D&P] §4 in
//! geometric form, with the current laws of docs/model.md §8.1, the
//! saturation QP, and a per-leg PID baseline.
//!
//! - [`model_based`]: the model-based controller, its model and gains;
//! - [`observer`]: the chamber-pressure observer of the observer-force-loop law;
//! - [`pid`]: the per-leg PID baseline;
//! - [`allocation`]: the leg-force allocation QP under saturation.
//!
//! Every controller implements [`Controller`]: a periodic update from a
//! [`Measurement`] to a [`Command`].

pub mod allocation;
pub mod model_based;
pub mod observer;
pub mod pid;

pub use allocation::{Allocation, ForceAllocator, allocation_cost, clip_forces};
pub use model_based::{
    ControllerModel, CurrentLaw, DEFAULT_OBSERVER_BANDWIDTH, Gains, Mismatch, ModelBasedController, ModelBasedOptions,
    STALL_MARGIN, Saturation, Scheme, SplitMix64, allocation_metric,
};
pub use observer::{ChamberModel, ObserverSample, PressureObserver};
pub use pid::PidController;

use crate::error::FkError;
use crate::kinematics::Pose;
use crate::kinematics::Twist;
use crate::math::Vec6;
use crate::trajectory::DesiredMotion;
use thiserror::Error;

/// What the sensors report to a controller. Each scheme reads its part:
/// OEJF the leg lengths and speeds, OS the pose and twist, the force loop
/// the chamber pressures.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Measurement {
    /// leg lengths [m]
    pub lengths: Vec6,
    /// leg speeds [m/s]
    pub speeds: Vec6,
    pub pose: Pose,
    pub twist: Twist,
    /// `[cap, rod]` chamber pressures per leg [Pa]
    pub pressures: [[f64; 2]; 6],
}

/// A controller's output.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Command {
    /// valve currents [A]
    pub currents: Vec6,
    /// commanded piston forces after saturation [N]
    pub forces: Vec6,
    /// some leg's demand was beyond reach
    pub saturated: bool,
    /// the pose the law used (FK result for OEJF)
    pub pose: Pose,
}

/// A controller update failed.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum ControlError {
    #[error("forward kinematics of the measured lengths failed: {0}")]
    Fk(#[from] FkError),
    #[error("the Jacobian is singular at the controller's pose")]
    Singular,
    /// a controller outside this crate failed (e.g. a user's Python function)
    #[error("{0}")]
    External(String),
}

/// A periodic controller.
pub trait Controller {
    /// Currents for time `t` [s], the desired motion and the measurement.
    fn update(&mut self, t: f64, desired: &DesiredMotion, measured: &Measurement) -> Result<Command, ControlError>;
}
