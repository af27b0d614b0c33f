//! The plant: a rigid platform on six hydraulic legs (docs/model.md §5–7).
//!
//! [`Plant`] holds validated, immutable parameters; [`State`] holds what
//! changes; [`derivative()`] computes the state's rate in stages (and
//! [`stage_rate`] the same rates without the intermediates, for the
//! integrator):
//! kinematics of the pose → leg speeds → valve signals → valve flows and
//! chamber pressure rates → leg forces (with friction and end stops) →
//! platform acceleration, then the energy balance's rates.
//! Nothing here allocates.
//!
//! The legs are massless unless [`PlantParameters::legs`] gives them mass
//! (docs/model.md §5). Massive legs change only the last stage: the slide force of
//! each leg (piston force minus friction plus end stop) drives the platform
//! and the legs together through the full joint reactions
//! ([`platform_acceleration_with_legs`](crate::dynamics::platform_acceleration_with_legs),
//! the forward counterpart of [`crate::dynamics::inverse_dynamics`]); the leg forces reported are then
//! the axial forces of the legs on the platform. Both friction models work
//! with massive legs (neither depends on the accelerations).
//!
//! - [`parameters`]: [`PlantParameters`], the validated [`Plant`] and its presets;
//! - [`state`]: [`State`], [`Input`], [`StateRate`] and the [`Energy`] integrals;
//! - [`derivative`](mod@derivative): the state's rate, stage by stage;
//! - [`equilibrium`]: the static leg forces and the hydraulic equilibrium at rest;
//! - [`linear`]: linear models `(A, B, C, D)` about any state, by central differences;
//! - [`modes`]: the hydraulic stiffness, the mass matrix and the undamped natural frequencies.

pub mod derivative;
pub mod equilibrium;
pub mod linear;
pub mod modes;
pub mod parameters;
pub mod state;

pub use derivative::{derivative, stage_rate};
pub use equilibrium::{EquilibriumError, leg_equilibrium};
pub use linear::{LinearModel, Output, linear_names, linearize, perturbed_state, state_perturbation, state_scales};
pub use modes::{DOF_NAMES, Modes};
pub use parameters::{Actuation, Plant, PlantParameters};
pub use state::{CORE_STATE_LEN, Energy, Input, OptionalStates, STATE_LEN, StageRate, State, StateRate};
