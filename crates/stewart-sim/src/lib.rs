//! # stewart-sim
//!
//! The plant integrated by a fixed-step RK4, closed control loops,
//! scenarios, metrics and MCAP output. The `stewart` CLI lives in
//! `src/bin/stewart/`.

pub mod integrator;

pub use integrator::{rk4, run_open_loop, step};
