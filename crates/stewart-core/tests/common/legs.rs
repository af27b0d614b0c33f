//! Massive legs and a pose for the leg-dynamics tests of stewart-core and
//! stewart-sim.

use stewart_core::dynamics::LegInertia;
use stewart_core::kinematics::{Geometry, Pose};
use stewart_core::math::{Quat, Vec3};

/// Legs heavier than the [Bose] estimate, with inertia about both centres,
/// so that their share of the dynamics is large.
pub fn heavy_legs() -> LegInertia {
    LegInertia {
        cylinder_mass: 12.0,
        cylinder_centre: 0.3,
        cylinder_inertia: 0.2,
        piston_mass: 5.0,
        piston_centre: 0.35,
        piston_inertia: 0.1,
    }
}

/// A pose off the neutral one in every coordinate.
pub fn off_neutral(g: &Geometry) -> Pose {
    Pose::new(
        g.neutral().position + Vec3::new(0.02, -0.015, 0.03),
        Quat::from_scaled_axis(Vec3::new(0.04, -0.03, 0.05)),
    )
}
