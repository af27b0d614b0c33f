//! Kinematics of the platform (docs/model.md §2–4): the joint layout and its
//! presets ([`geometry`]), poses, twists and the Euler-angle conversions used
//! at the edges ([`pose`]), inverse kinematics with the twist Jacobian, leg
//! rates and statics ([`ik`]), forward kinematics ([`fk`]) and the stroke and
//! joint-angle limits ([`limits`]). Nothing here knows about masses or oil.

pub mod fk;
pub mod geometry;
pub mod ik;
pub mod limits;
pub mod pose;

pub use fk::{
    FkBatchError, FkOptions, FkSolution, MAX_ITERATIONS, forward_kinematics, forward_kinematics_many, physical_assembly,
};
pub use geometry::{BOSE_COM_ABOVE_DISC, BOSE_DEFAULT_THETA_S, BoseLayout, Geometry, JointLimits, Preset};
pub use ik::{Legs, condition_number, inverse_kinematics, is_singular, jacobian, leg_lengths, leg_rates, statics};
pub use limits::{JointAngles, JointEnd, LimitError, check_limits, check_stroke, joint_angles};
pub use pose::{
    Pose, Twist, euler_zyz_from_quat, euler_zyz_rate_matrix, euler_zyz_rate_matrix_dot, quat_from_euler_zyz,
    quat_from_rpy, rpy_from_quat,
};
