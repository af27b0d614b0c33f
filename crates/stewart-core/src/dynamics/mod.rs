//! Dynamics of the moving body (docs/model.md §5): the rigid platform's
//! Newton–Euler equations ([`rigid_body`]), the massive legs with the
//! forward and the inverse leg dynamics side by side ([`legs`]), and the
//! paper's Euler-angle view of the same model ([`euler`]). Forces come in as
//! numbers; nothing here knows about oil or valves.

pub mod euler;
pub mod legs;
pub mod rigid_body;

pub use euler::{EulerView, euler_view};
pub use legs::{
    LegDynamics, LegInertia, LegInertiaAcceleration, inverse_dynamics, mass_matrix, platform_acceleration_with_legs,
};
pub use rigid_body::{GRAVITY, MassProperties, platform_acceleration, required_wrench};
