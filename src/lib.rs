//! # stewart
//!
//! Simulator and controller toolkit for electrohydraulic Stewart–Gough
//! platforms: `stewart::core` (geometry, kinematics, dynamics, hydraulics,
//! control) and `stewart::sim` (plant simulation, closed loops, scenarios).

pub use stewart_core as core;
pub use stewart_sim as sim;
