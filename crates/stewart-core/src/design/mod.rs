//! Design (sizing) of an electrohydraulic platform after [Bose] §III–VI:
//! inverse analysis of a motion, the sizing report with an adequacy check
//! of a chosen cylinder / valve / pump set, and a search over the layout.
//!
//! # Inverse analysis, stage by stage
//!
//! For every sample of a desired motion (pose, twist `[v; ω]`, accelerations
//! `(a, α)`, all in W):
//!
//! 1. **Kinematics**, 2. **leg inertia** and 3. **platform inverse dynamics**
//!    ([Bose] eq. 3–9, 11, 13, 16; docs/model.md §4–5): the leg forces from
//!    [`inverse_dynamics`] (module docs of [`crate::dynamics::legs`]).
//! 4. **Valve and chambers** ([Bose] eq. 10, docs/model.md §6.3). Incompressible
//!    steady flows: `Q1 = A1 l̇ + G_in (p1 − p2)` into the cap chamber,
//!    `Q2 = A2 l̇ + G_in (p1 − p2)` out of the rod chamber, through the
//!    four-orifice bridge of the valve
//!    ([`Valve::flows`](crate::hydraulics::Valve::flows), dead band and
//!    leakage `c_l` included, the plant's laminar blend below `p_tr`). For a
//!    given command each chamber equation is monotone in its own pressure
//!    and is solved for it; the command is then the root of
//!    `A1 p1(e) − A2 p2(e) = F_p` ([`solve_bridge`]). Flows into and out of
//!    each cylinder and the supply flow `Σ (Q_orifice1 + Q_orifice2)`
//!    (docs/model.md §6.5) follow. [Bose]'s pump flow ([Bose] eq. 9d–9e: the flow
//!    the motion displaces, without valve leakage) is reported next to it as
//!    `Σ max(A1 l̇, −A2 l̇)`.
//!
//! The sizing report runs the six basic motions of
//! [`Envelope`](crate::trajectory::Envelope) (each from neutral to `+limit`
//! and to `−limit`, trapezoidal speed profiles), summarises them per motion
//! and overall, and checks a chosen set of components with margins. [`search_geometry`] sweeps the [Bose] layout
//! (`θs`, disc height, stroke, joint radii) against the joint-angle, stroke
//! and force limits and picks a design by a stated [`Criterion`].
//!
//! Every result is a plain struct with public fields, SI units throughout.
//!
//! - [`inverse`]: the inverse analysis of a motion, sample by sample;
//! - [`bridge`]: the steady valve and chambers for a force and a speed;
//! - [`sizing`]: the sizing report and its adequacy checks (in SI; the
//!   report's prose and edge units are the sim crate's `design_report`);
//! - [`search`]: the layout search;
//! - [`identify`]: parameter identification from data.

pub mod bridge;
pub mod identify;
pub mod inverse;
pub mod search;
pub mod sizing;

pub use bridge::{BridgeSolution, COMMAND_SEARCH_FACTOR, solve_bridge};
pub use identify::{
    FrictionFit, FrictionFitOptions, FrictionSample, IdentifyError, LeakageModel, ValveFit, ValveFitOptions,
    ValvePoint, identify_friction, identify_valve,
};
pub use inverse::{
    InverseAnalysis, InverseOptions, InverseSample, basic_motion_times, inverse_analysis, uniform_times,
};
pub use search::{
    Candidate, Criterion, SearchOptions, SearchResult, SearchSpace, evaluate_layout, min_leg_distance, pick_best,
    search_geometry, theta_s_for_heave_flow,
};
pub use sizing::{
    Check, Components, DesignOptions, EnvelopeModes, MAX_REPORT_SAMPLES, MODE_POSES_PER_RUN, MotionRun, MotionSizing,
    SizingReport, Unit, adequacy_checks, size_design, summarise,
};

use crate::cancel::Interrupted;
#[cfg(doc)]
use crate::dynamics::inverse_dynamics;
use crate::error::ParameterError;
use thiserror::Error;

/// 1 L/min in m³/s.
pub const M3S_PER_LPM: f64 = 1e-3 / 60.0;

/// [Bose] §VI: the peak pump flow it reports for heave at 0.3 m/s [L/min].
pub const BOSE_REPORTED_PEAK_FLOW_LPM: f64 = 49.91;

/// The design analysis failed.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum DesignError {
    #[error(transparent)]
    Parameter(#[from] ParameterError),
    /// The leg Jacobian is singular at a sample: no leg forces realise the motion.
    #[error("singular pose in {motion} at t = {time:.4} s: no leg forces realise the motion")]
    Singular { motion: String, time: f64 },
    /// The caller's [`Cancel`](crate::cancel::Cancel) hook asked to stop.
    #[error(transparent)]
    Interrupted(#[from] Interrupted),
}
