//! # stewart-core
//!
//! Geometry, kinematics, dynamics, hydraulics and control of
//! electrohydraulic Stewart–Gough platforms. SI units throughout; the
//! conventions and equations are those of docs/model.md, citing
//! Davliakos & Papadopoulos (2008) as [D&P] and Bose et al. as [Bose].
//!
//! Quaternions are given and returned in (w, x, y, z) order in every public
//! API.

pub mod allocation;
pub mod control;
pub mod design;
pub mod dynamics;
pub mod error;
pub mod fk;
pub mod friction;
pub mod geometry;
pub mod hydraulics;
pub mod identify;
pub mod kinematics;
pub mod math;
pub mod plant;
pub mod pose;
pub mod trajectory;

pub use error::{FkError, ParameterError};
pub use fk::{FkOptions, FkSolution, forward_kinematics};
pub use geometry::{BOSE_COM_ABOVE_DISC, BOSE_DEFAULT_THETA_S, Geometry, JointLimits};
pub use kinematics::{
    JointAngles, JointEnd, Legs, LimitError, check_limits, check_stroke, condition_number, inverse_kinematics,
    jacobian, joint_angles, leg_lengths, leg_rates, statics,
};
pub use pose::{Pose, Twist};
