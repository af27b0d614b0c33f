//! Python bindings of stewart (import package `stewart`).
//!
//! A thin layer: conversions and wrappers of `stewart-core`, no physics.
//!
//! - [`errors`]: the one mapping from Rust errors to Python exceptions;
//! - [`convert`]: numpy arrays in and out;
//! - [`options`]: keywords through the option tables, `stewart.option_table`;
//! - [`pose`]: the `stewart.Pose` class;
//! - [`kinematics`]: `stewart.Geometry` with inverse and forward kinematics,
//!   and `stewart.FkSolution`;
//! - [`plant`]: `stewart.Plant`, `State`, `StateRate`, `Measurement`;
//! - [`trajectory`]: `stewart.Trajectory`, `DesiredMotion`;
//! - [`control`]: `stewart.ModelBasedController`, `PidController`,
//!   `Command`, and the adapter for Python controllers;
//! - [`sim`]: `stewart.simulate`, `simulate_many`, `default_options`, `Run`;
//! - [`design`]: `stewart.design`, `design_search`, `identify_valve`,
//!   `identify_friction` and their `_csv` forms;
//! - [`interrupt`]: long calls with the GIL released that Ctrl-C stops;
//! - [`pickle`]: `__reduce__` of every class from its serialised parameters;
//! - [`gym`]: the episode core of `stewart.gym.StewartEnv`.
//!
//! A new group of classes goes in a new module with its own `register`,
//! called from [`_stewart`] below.

mod control;
mod convert;
mod design;
mod errors;
mod gym;
mod interrupt;
mod kinematics;
mod options;
mod pickle;
mod plant;
mod pose;
mod sim;
mod trajectory;

use pyo3::prelude::*;

/// Native extension of the `stewart` package; import `stewart` instead.
#[pymodule]
fn _stewart(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    errors::register(m)?;
    m.add_class::<pose::PyPose>()?;
    kinematics::register(m)?;
    plant::register(m)?;
    trajectory::register(m)?;
    control::register(m)?;
    sim::register(m)?;
    m.add_function(wrap_pyfunction!(options::option_table, m)?)?;
    design::register(m)?;
    m.add_class::<gym::PyEpisode>()?;
    Ok(())
}
