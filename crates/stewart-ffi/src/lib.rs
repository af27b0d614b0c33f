//! # stewart-ffi
//!
//! The C ABI of stewart, declared in `include/stewart.h`: a plant stepped by
//! RK4 under six valve commands, forward kinematics with a warm start, a
//! controller of the run options updated by the caller, and the closed loop
//! of the run options advanced step by step.
//!
//! Every entry point returns a [`Status`]; a failure's message is kept in
//! the handle (`stewart_last_error(handle)`), or on the calling thread when
//! there is no handle (`stewart_last_error(NULL)`). Panics are caught at
//! every entry point, NULL pointers and wrong array lengths are errors, and
//! a handle of one kind passed as another is refused by its tag. Stepping,
//! updating (an unsaturated controller) and FK do not allocate.
//!
//! Arrays are doubles with their length passed beside them: a pose is
//! `x, y, z` [m] then the unit quaternion `qw, qx, qy, qz` (platform to
//! world); pressures are `cap, rod` per leg [Pa].

pub mod control;
pub mod fmi2;
pub mod handle;
pub mod plant;

pub use control::{StewartClosedLoop, StewartController};
pub use handle::{Status, stewart_last_error};
pub use plant::{StewartPlant, StewartPlantParameters};

use handle::{Failure, Kind, Outcome};
use stewart_core::kinematics::Pose;
use stewart_core::math::{Quat, Vec3};
// the simulation loop's divergence check, for the ABI's steps
use stewart_sim::simulate::state_is_finite;

/// The tags of every handle kind, for `stewart_last_error`.
const TAGS: [u64; 3] = [plant::PlantState::TAG, control::ControllerState::TAG, control::LoopState::TAG];

/// How far a quaternion's norm may be from 1 before it is refused rather
/// than normalised.
const QUATERNION_NORM_TOLERANCE: f64 = 1e-6;

/// A pose from `x, y, z, qw, qx, qy, qz`; a quaternion already of unit norm
/// (to rounding) is taken as it is, so a pose read out and passed back in
/// is bit-identical.
fn read_pose(v: &[f64], name: &str) -> Outcome<Pose> {
    let q = nalgebra::Quaternion::new(v[3], v[4], v[5], v[6]);
    let norm = q.norm();
    if (norm - 1.0).abs() > QUATERNION_NORM_TOLERANCE {
        return Err(Failure::invalid(format!(
            "{name}: the quaternion (qw, qx, qy, qz) = ({}, {}, {}, {}) has norm {norm}, expected 1",
            v[3], v[4], v[5], v[6]
        )));
    }
    let orientation =
        if (norm - 1.0).abs() <= 4.0 * f64::EPSILON { Quat::new_unchecked(q) } else { Quat::new_normalize(q) };
    Ok(Pose::new(Vec3::new(v[0], v[1], v[2]), orientation))
}

fn write_pose(p: &Pose, out: &mut [f64]) {
    out[..3].copy_from_slice(p.position.as_slice());
    let q = p.orientation.quaternion();
    out[3..7].copy_from_slice(&[q.w, q.i, q.j, q.k]);
}
