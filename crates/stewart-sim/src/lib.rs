//! # stewart-sim
//!
//! The plant integrated by a fixed-step RK4, closed control loops,
//! scenarios, metrics and MCAP output. The `stewart` CLI lives in
//! `src/bin/stewart/`.

pub mod adaptive;
pub mod batch;
pub mod config;
pub mod design_options;
pub mod design_report;
pub mod fmu;
pub mod frequency;
pub mod input;
pub mod integrator;
pub mod live;
pub mod mcap_out;
pub mod metrics;
pub mod options;
pub mod run;
pub mod simulate;

pub use integrator::{rk4, rk4_state, run_open_loop, step};
pub use simulate::{
    ControlRate, Integrator, Record, Run, Sensors, SimOptions, SimulationError, simulate, simulate_with,
};
