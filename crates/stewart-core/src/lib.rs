//! # stewart-core
//!
//! Geometry, kinematics, dynamics, hydraulics and control of
//! electrohydraulic Stewart–Gough platforms. SI units throughout; the
//! conventions and equations are those of docs/model.md, citing
//! Davliakos & Papadopoulos (2008) as [D&P] and Bose et al. as [Bose].
//!
//! Quaternions are given and returned in (w, x, y, z) order in every public
//! API.
//!
//! The modules by concern, each depending only on those before it:
//!
//! ```text
//! kinematics → dynamics → hydraulics → plant → control → design
//! ```
//!
//! - [`kinematics`]: geometry and presets, poses, inverse and forward
//!   kinematics, limits;
//! - [`dynamics`]: the rigid platform and the massive legs (forward and
//!   inverse), the Euler-angle view;
//! - [`hydraulics`]: cylinder, valve, supply, ideal actuator, friction;
//! - [`plant`]: parameters and presets, state, derivative, equilibrium;
//! - [`control`]: the controller trait, the model-based controller, PID,
//!   force allocation;
//! - [`design`]: inverse analysis, bridge solve, sizing, layout search,
//!   identification.
//!
//! Below them all: [`math`] (aliases and small numerical helpers),
//! [`error`] and [`cancel`] (stopping a long computation); [`trajectory`]
//! (desired motions) uses only [`kinematics`].

pub mod cancel;
pub mod control;
pub mod design;
pub mod dynamics;
pub mod error;
pub mod hydraulics;
pub mod kinematics;
pub mod math;
pub mod plant;
pub mod trajectory;

pub use error::{DataError, FkError, ParameterError};
pub use kinematics::{
    BOSE_COM_ABOVE_DISC, BOSE_DEFAULT_THETA_S, FkOptions, FkSolution, Geometry, JointAngles, JointEnd, JointLimits,
    Legs, LimitError, Pose, Twist, check_limits, check_stroke, condition_number, forward_kinematics,
    inverse_kinematics, jacobian, joint_angles, leg_lengths, leg_rates, statics,
};
