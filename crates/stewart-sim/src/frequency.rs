//! Frequency response by simulation: sine tests along one axis, and the
//! gain and phase of the actual motion against the desired one.
//!
//! Each test is the `sine` scenario at one frequency `f`, run for `settle`
//! seconds and then `periods` whole periods. Over the last whole periods of
//! the record (from the first record at or after `settle` to the end, cut to
//! a whole number of periods from the end) the motion along the axis, the
//! actual and the desired, is fitted by least squares with
//! `y(t) = c + a sin ωt + b cos ωt` (`ω = 2π f`): the component at the test
//! frequency, the offset `c` taking up the static error. Writing the fitted
//! sinusoid as `Y sin(ωt + φ)`, the gain is `Y_actual / Y_desired` and the
//! phase `φ_actual − φ_desired` (negative: the platform lags). Whole periods
//! make the fit reject the harmonics that a nonlinear loop adds; the settle
//! time leaves out the start from rest (the saturated start-up, the loop's
//! own transient of `6/ω_n`).
//!
//! The motion along an axis is measured as the trajectory defines it: for
//! surge, sway and heave the displacement of the platform's centre from
//! the neutral pose along W's x, y, z; for roll, pitch and yaw the
//! component along x, y, z of the rotation vector `log(R R_home^T)`.

use crate::batch::{BatchError, Job, run_many};
use crate::config::ControllerName;
use crate::config::{RunConfig, SetupError};
use crate::integrator::step;
use crate::simulate::{ControlRate, MAX_STEPS, Record, Sensors, input_of, measure};
use nalgebra::{Complex, DMatrix, DVector, Matrix3, Vector3};
use std::f64::consts::PI;
use std::sync::atomic::AtomicBool;
use stewart_core::ParameterError;
use stewart_core::control::{Controller, ModelBasedController, SplitMix64};
use stewart_core::kinematics::Pose;
use stewart_core::math::Vec3;
use stewart_core::plant::{Plant, State, perturbed_state, state_perturbation, state_scales};
use stewart_core::trajectory::Axis;
use stewart_core::trajectory::{DesiredMotion, along_axis};

/// Least-squares fit `y = offset + sin · sin ωt + cos · cos ωt`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SineFit {
    pub offset: f64,
    pub sin: f64,
    pub cos: f64,
}

impl SineFit {
    /// `Y` of `Y sin(ωt + φ)`
    pub fn amplitude(&self) -> f64 {
        self.sin.hypot(self.cos)
    }
    /// `φ` of `Y sin(ωt + φ)` [rad], in (−π, π]
    pub fn phase(&self) -> f64 {
        self.cos.atan2(self.sin)
    }
}

/// The least-squares fit of `c + a sin ωt + b cos ωt` to `(times, values)`
/// at `frequency` [Hz]; `None` when the samples cannot determine it (fewer
/// than three, a constant `sin ωt`, non-finite values).
pub fn fit_sine(times: &[f64], values: &[f64], frequency: f64) -> Option<SineFit> {
    let w = 2.0 * PI * frequency;
    let mut normal = Matrix3::<f64>::zeros();
    let mut rhs = Vector3::<f64>::zeros();
    for (&t, &y) in times.iter().zip(values) {
        let (s, c) = (w * t).sin_cos();
        let row = Vector3::new(1.0, s, c);
        normal += row * row.transpose();
        rhs += row * y;
    }
    if times.len().min(values.len()) < 3 {
        return None;
    }
    let x = normal.lu().solve(&rhs)?;
    x.iter().all(|v| v.is_finite()).then(|| SineFit { offset: x[0], sin: x[1], cos: x[2] })
}

/// W's unit vector of an axis (the trajectory's `along_axis`).
fn direction(axis: Axis) -> Vec3 {
    match axis {
        Axis::Surge | Axis::Roll => Vec3::x(),
        Axis::Sway | Axis::Pitch => Vec3::y(),
        Axis::Heave | Axis::Yaw => Vec3::z(),
    }
}

/// The motion of `pose` along `axis` from `home` [m or rad] (module docs).
pub fn axis_coordinate(axis: Axis, home: &Pose, pose: &Pose) -> f64 {
    let d = direction(axis);
    if axis.is_rotation() {
        (pose.orientation * home.orientation.inverse()).scaled_axis().dot(&d)
    } else {
        (pose.position - home.position).dot(&d)
    }
}

/// The gain and phase at one test frequency.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct ResponsePoint {
    /// test frequency [Hz]
    pub frequency_hz: f64,
    /// actual over desired amplitude at the test frequency
    pub gain: f64,
    /// actual less desired phase [rad]; unwrapped along the list of frequencies
    pub phase_rad: f64,
    /// the fitted offset of the actual motion less the desired one's [m or rad]
    pub offset: f64,
    /// start and end of the fitted window [s]
    pub window_s: [f64; 2],
}

/// The response of one sine test's records: the fit over the whole periods
/// of `frequency` from the end of the record back to `settle` (module docs).
pub fn response_of(
    records: &[Record],
    axis: Axis,
    home: &Pose,
    frequency: f64,
    settle: f64,
) -> Result<ResponsePoint, ParameterError> {
    let end = records.last().map_or(0.0, |r| r.time);
    let period = 1.0 / frequency;
    // a record time short of a whole period by rounding still counts it
    let whole = ((end - settle) / period + 1e-9).floor();
    if !(whole >= 1.0) {
        return Err(ParameterError::new(
            "duration",
            end,
            format!("leaves no whole period of {frequency} Hz after the settle time {settle} s"),
        ));
    }
    let start = end - whole * period;
    let window: Vec<&Record> = records.iter().filter(|r| r.time >= start - 1e-9 * period).collect();
    let times: Vec<f64> = window.iter().map(|r| r.time).collect();
    let actual: Vec<f64> = window.iter().map(|r| axis_coordinate(axis, home, &r.pose)).collect();
    let desired: Vec<f64> = window.iter().map(|r| axis_coordinate(axis, home, &r.desired)).collect();
    let fit = |values: &[f64], which: &str| {
        fit_sine(&times, values, frequency).ok_or_else(|| {
            ParameterError::new("sine_frequency", frequency, format!("the {which} motion cannot be fitted"))
        })
    };
    let (y, u) = (fit(&actual, "actual")?, fit(&desired, "desired")?);
    if u.amplitude() == 0.0 {
        return Err(ParameterError::new("sine_amplitude", 0.0, "must be nonzero for a frequency response"));
    }
    let phase = (y.phase() - u.phase() + PI).rem_euclid(2.0 * PI) - PI;
    Ok(ResponsePoint {
        frequency_hz: frequency,
        gain: y.amplitude() / u.amplitude(),
        phase_rad: phase,
        offset: y.offset - u.offset,
        window_s: [start, end],
    })
}

/// Phases shifted by whole turns, each within π of the one before: a lag
/// growing past 180° along increasing frequencies stays continuous.
pub fn unwrap_phases(points: &mut [ResponsePoint]) {
    for k in 1..points.len() {
        let previous = points[k - 1].phase_rad;
        let turns = ((points[k].phase_rad - previous) / (2.0 * PI)).round();
        points[k].phase_rad -= turns * 2.0 * PI;
    }
}

/// How the sine tests are run.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SineTests {
    /// time left out at the start of each test [s]
    pub settle: f64,
    /// whole periods fitted after it
    pub periods: u32,
    /// records per period at least (the record rate is raised to it)
    pub samples_per_period: f64,
}

impl Default for SineTests {
    fn default() -> Self {
        Self { settle: 1.0, periods: 4, samples_per_period: 20.0 }
    }
}

/// Why a frequency response has no result.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ResponseError {
    /// an option of the tests failed validation
    #[error("{0}")]
    Setup(#[from] SetupError),
    /// the sine test at one frequency stopped early
    #[error("the sine test at {frequency} Hz: {error}")]
    Run { frequency: f64, error: BatchError },
    /// the loop has no steady response for a linear model to predict: why
    #[error("no linear prediction: {0}")]
    NoPrediction(String),
}

impl From<ParameterError> for ResponseError {
    fn from(e: ParameterError) -> Self {
        Self::Setup(SetupError::Parameter(e))
    }
}

/// The run options each sine test sets for itself ([`test_config`]).
pub const SET_BY_THE_TESTS: [&str; 3] = ["scenario", "duration", "sine_frequency"];

/// Refuse options of `config` that the sine tests would replace
/// ([`SET_BY_THE_TESTS`]) when they are not at their defaults: given, they
/// would be silently ignored.
pub fn check_not_set_by_the_tests(config: &RunConfig) -> Result<(), ParameterError> {
    match config.first_set_among(&SET_BY_THE_TESTS) {
        Some((name, given)) => Err(ParameterError::new(
            name,
            given,
            "is set by each sine test (the sine scenario at the test frequency, settle time and periods long); \
             leave it out and give --settle and --periods",
        )),
        None => Ok(()),
    }
}

/// The run options of the sine test at `frequency` [Hz] on the options of
/// `base` (its `axis` and `sine_amplitude`): the `sine` scenario, the
/// duration of the settle time and the periods (up to whole steps of
/// `base.dt`), a record rate of at least
/// `samples_per_period` per period, and no records kept past the run.
pub fn test_config(base: &RunConfig, frequency: f64, tests: &SineTests) -> Result<RunConfig, ParameterError> {
    if !(frequency.is_finite() && frequency > 0.0) {
        return Err(ParameterError::new("frequencies", frequency, "each must be finite and > 0"));
    }
    if !(tests.settle.is_finite() && tests.settle >= 0.0) {
        return Err(ParameterError::new("settle", tests.settle, "must be finite and >= 0"));
    }
    if tests.periods == 0 {
        return Err(ParameterError::new("periods", tests.periods, "must be at least 1"));
    }
    if base.sine_amplitude == 0.0 {
        return Err(ParameterError::new(
            "sine_amplitude",
            base.sine_amplitude,
            "must be nonzero for a frequency response",
        ));
    }
    // the caller's own options by their own names; what fails after is the frequency's doing
    base.validate()?;
    let config = RunConfig {
        scenario: "sine".into(),
        sine_frequency: frequency,
        // the settle time and the periods, rounded up to whole RK4 steps
        duration: ((tests.settle + f64::from(tests.periods) / frequency) / base.dt - 1e-9).ceil().max(1.0) * base.dt,
        record_rate: base.record_rate.max(tests.samples_per_period * frequency),
        ..base.clone()
    };
    // the two limits of a run that the frequency sets: its length, and its record rate
    let steps = config.duration / config.dt;
    if steps > MAX_STEPS {
        return Err(ParameterError::new(
            "frequencies",
            frequency,
            format!(
                "needs a sine test of {:.3e} s ({} s settle and {} periods), {steps:.3e} RK4 steps at dt = {} s, \
                 more than the limit {MAX_STEPS:e}",
                config.duration, tests.settle, tests.periods, config.dt
            ),
        ));
    }
    if config.record_rate * config.dt > 1.0 + 1e-9 {
        return Err(ParameterError::new(
            "frequencies",
            frequency,
            format!(
                "needs {} samples per period, {} Hz, faster than the plant step: at most {} Hz at dt = {} s",
                tests.samples_per_period,
                config.record_rate,
                1.0 / (config.dt * tests.samples_per_period),
                config.dt
            ),
        ));
    }
    Ok(config)
}

/// The frequency response of `base`'s axis at `frequencies` [Hz]: one sine
/// test per frequency, on up to `threads` threads; the phases unwrapped in
/// the order given. `cancel` stops every test (the first interrupted one is
/// the error).
pub fn frequency_response(
    base: &RunConfig,
    frequencies: &[f64],
    tests: &SineTests,
    threads: usize,
    cancel: &AtomicBool,
    watch: &mut dyn FnMut(),
) -> Result<Vec<ResponsePoint>, ResponseError> {
    if frequencies.is_empty() {
        return Err(ParameterError::new("frequencies", "[]", "give at least one").into());
    }
    let mut jobs = Vec::with_capacity(frequencies.len());
    for &f in frequencies {
        let config = test_config(base, f, tests)?;
        let setup = config.build()?;
        jobs.push(Job { config, setup });
    }
    let axis = Axis::from_name(&base.axis)
        .ok_or_else(|| ParameterError::new("axis", &base.axis, "expected surge, sway, heave, roll, pitch or yaw"))?;
    let home = *base.base_plant()?.geometry().neutral();
    let mut points = Vec::with_capacity(frequencies.len());
    for (ended, &frequency) in run_many(jobs, threads, cancel, watch).into_iter().zip(frequencies) {
        let outcome = ended.map_err(|error| ResponseError::Run { frequency, error })?;
        points.push(response_of(&outcome.run.records, axis, &home, frequency, tests.settle)?);
    }
    unwrap_phases(&mut points);
    Ok(points)
}

/// The linearised closed loop's prediction at one frequency.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct LinearPoint {
    /// [Hz]
    pub frequency_hz: f64,
    /// `|H(e^{jωT})|`
    pub gain: f64,
    /// `arg H(e^{jωT})` [rad]; unwrapped along the list of frequencies
    pub phase_rad: f64,
}

/// The closed loop linearised over one control period `T` about its rest
/// at neutral: `x_{k+1} = Φ x_k + Γ r_k`, `y_k = C x_k` (docs/analysis.md).
///
/// `x` is the plant's perturbation in [`stewart_core::plant::linearize`]'s
/// layout followed by the controller's state that carries from one update
/// to the next: the previous commanded forces and their rate, the pressure
/// observer's estimate, the currents it holds and its last sample of the
/// pistons and speeds, and the previous measured twist (their time stamps
/// and FK's warm start, which moves only the starting guess of a converged
/// iteration, are not states). `r = (x_d, ẋ_d, ẍ_d)` is the desired motion
/// along the axis as the sine scenario gives it, held at the update at the
/// start of the period; `y` the axis coordinate of the platform's pose.
#[derive(Clone, Debug, PartialEq)]
pub struct LinearLoop {
    pub phi: DMatrix<f64>,
    pub gamma: DMatrix<f64>,
    /// the row picking `y` out of `x`
    pub c: DMatrix<f64>,
    /// the control period [s]
    pub period: f64,
    /// entries of `x` that belong to the plant (the rest are the controller's)
    pub plant_states: usize,
    /// how fast the state linearised about still moves: the largest rate
    /// of a plant state over the period after it, in units of that state's
    /// scale per second (0 at an exact rest)
    pub rest_drift: f64,
}

impl LinearLoop {
    /// `H(e^{jωT}) = C (e^{jωT} I − Φ)⁻¹ Γ (1, jω, −ω²)ᵀ` at `frequency` [Hz]:
    /// the response of `y` to the desired sinusoid `A sin ωt`.
    pub fn response(&self, frequency: f64) -> Complex<f64> {
        let w = 2.0 * PI * frequency;
        let n = self.phi.nrows();
        let z = Complex::from_polar(1.0, w * self.period);
        let m = DMatrix::<Complex<f64>>::from_fn(n, n, |i, j| {
            let d = if i == j { z } else { Complex::new(0.0, 0.0) };
            d - Complex::new(self.phi[(i, j)], 0.0)
        });
        let u = [Complex::new(1.0, 0.0), Complex::new(0.0, w), Complex::new(-w * w, 0.0)];
        let rhs = DVector::<Complex<f64>>::from_fn(n, |i, _| (0..3).map(|k| self.gamma[(i, k)] * u[k]).sum());
        let Some(x) = m.lu().solve(&rhs) else { return Complex::new(f64::NAN, f64::NAN) };
        (0..n).map(|i| x[i] * self.c[(0, i)]).sum()
    }

    /// The largest modulus of `Φ`'s eigenvalues, below 1 for a stable loop;
    /// `None` when the Schur iteration does not converge.
    pub fn spectral_radius(&self) -> Option<f64> {
        let schur = balanced(&self.phi).try_schur(1e-12, 100_000)?;
        Some(schur.complex_eigenvalues().iter().map(|l| l.norm()).fold(0.0, f64::max))
    }
}

/// `D⁻¹ M D` with `D` diagonal of powers of two chosen so that each row and
/// column have about the same norm (Parlett and Reinsch's balancing): the
/// same eigenvalues, exactly, but computable. `Φ` mixes metres, pascals and
/// newtons (entries from 1e-12 to 1e9), and the Schur iteration on it as it
/// stands returns eigenvalues that are wrong by far more than rounding.
fn balanced(m: &DMatrix<f64>) -> DMatrix<f64> {
    let mut b = m.clone();
    let n = b.nrows();
    let mut changed = true;
    // each sweep scales by powers of two and converges in a few; the cap
    // only guards against an input it was not made for
    for _ in 0..200 {
        if !changed {
            break;
        }
        changed = false;
        for i in 0..n {
            let off = |v: f64, k: usize| if k == i { 0.0 } else { v.abs() };
            let column: f64 = (0..n).map(|k| off(b[(k, i)], k)).sum();
            let row: f64 = (0..n).map(|k| off(b[(i, k)], k)).sum();
            if !(column > 0.0 && row > 0.0 && column.is_finite() && row.is_finite()) {
                continue;
            }
            let mut f = 1.0;
            let (mut c, r) = (column, row);
            while c < r / 2.0 {
                c *= 4.0;
                f *= 2.0;
            }
            while c > r * 2.0 {
                c /= 4.0;
                f /= 2.0;
            }
            // scale only where it lowers the row and column norms' sum clearly
            if (column * f + row / f) < 0.95 * (column + row) {
                changed = true;
                b.row_mut(i).unscale_mut(f);
                b.column_mut(i).scale_mut(f);
            }
        }
    }
    b
}

/// The numeric leaves of the controller's serialised state that are states
/// of the loop (see [`LinearLoop`]), with the scale of each.
fn controller_leaves(value: &serde_json::Value, plant: &Plant, out: &mut Vec<(Vec<PathStep>, f64)>) {
    let p = plant.valve().transition_pressure();
    let c = 0.01 * plant.valve().rated_command();
    let f = plant.friction();
    let v = f.regularisation_speed.min(f.stribeck_speed);
    let mut walk = |key: &str, path: Vec<PathStep>, scale: f64, skip_first: bool| {
        let mut at = value.get(key);
        let mut full = vec![PathStep::Key(key.into())];
        for step in &path {
            at = at.and_then(|x| step.get(x));
            full.push(step.clone());
        }
        if let Some(node) = at {
            leaves(node, &mut full, skip_first, scale, out);
        }
    };
    walk("force_rate", vec![], 1e4, false);
    walk("previous_forces", vec![PathStep::Index(1)], 1e2, false);
    walk("previous_twist", vec![PathStep::Index(1)], v, false);
    walk("observer", vec![PathStep::Key("pressures".into())], p, false);
    walk("observer", vec![PathStep::Key("currents".into())], c, false);
    walk("observer", vec![PathStep::Key("last".into()), PathStep::Key("pistons".into())], 0.1, false);
    walk("observer", vec![PathStep::Key("last".into()), PathStep::Key("speeds".into())], v, false);
}

#[derive(Clone, Debug)]
enum PathStep {
    Key(String),
    Index(usize),
}

impl PathStep {
    fn get<'a>(&self, v: &'a serde_json::Value) -> Option<&'a serde_json::Value> {
        match self {
            PathStep::Key(k) => v.get(k),
            PathStep::Index(i) => v.get(i),
        }
    }
    fn get_mut<'a>(&self, v: &'a mut serde_json::Value) -> Option<&'a mut serde_json::Value> {
        match self {
            PathStep::Key(k) => v.get_mut(k),
            PathStep::Index(i) => v.get_mut(i),
        }
    }
}

fn leaves(
    node: &serde_json::Value,
    path: &mut Vec<PathStep>,
    skip_first: bool,
    scale: f64,
    out: &mut Vec<(Vec<PathStep>, f64)>,
) {
    match node {
        serde_json::Value::Number(_) => out.push((path.clone(), scale)),
        serde_json::Value::Array(items) => {
            for (i, item) in items.iter().enumerate().skip(usize::from(skip_first)) {
                path.push(PathStep::Index(i));
                leaves(item, path, false, scale, out);
                path.pop();
            }
        }
        serde_json::Value::Object(map) => {
            for (k, item) in map {
                path.push(PathStep::Key(k.clone()));
                leaves(item, path, false, scale, out);
                path.pop();
            }
        }
        _ => {}
    }
}

fn leaf<'a>(v: &'a mut serde_json::Value, path: &[PathStep]) -> &'a mut serde_json::Value {
    path.iter().fold(v, |at, step| step.get_mut(at).expect("a leaf found by `leaves`"))
}

/// One control period of the closed loop: the controller's update at `t`
/// on the exact measurement of `state` and `desired`, then the RK4 steps
/// of the period under the held command.
fn one_period(
    plant: &Plant,
    controller: &mut ModelBasedController,
    state: &State,
    t: f64,
    desired: &DesiredMotion,
    dt: f64,
    steps: u64,
) -> Result<State, ParameterError> {
    let m = measure(plant, state, &Sensors::default(), &mut SplitMix64(0));
    let command = controller
        .update(t, desired, &m)
        .map_err(|e| ParameterError::new("controller", t, format!("failed in the linearisation: {e}")))?;
    let input = input_of(plant, &command);
    let mut s = *state;
    for _ in 0..steps {
        s = step(plant, &s, &input, dt);
    }
    Ok(s)
}

/// Time run at rest before the linearisation [s], so that the controller's
/// memory (previous forces, twist, the observer's estimates, whose time
/// constant is some 8 ms at 20 Hz) has settled: 50 periods at 1 kHz, 500
/// at 10 kHz.
const WARM_TIME: f64 = 0.05;

/// The closed loop of `base` (its plant, model-based controller, law,
/// scheme and gains, `dt` and control rate) linearised along `base.axis`
/// about the rest at neutral reached after [`WARM_TIME`] at zero desired
/// motion: central differences of one period ([`LinearLoop`]), each
/// step `ε^⅓` times the entry's scale (the plant's as
/// [`stewart_core::plant::linearize`] takes them).
pub fn linearize_loop(base: &RunConfig) -> Result<LinearLoop, ResponseError> {
    linearize_loop_with_step(base, LOOP_STEP)
}

/// The relative difference step of [`linearize_loop`] at a 1 kHz control
/// rate: larger than the plant's `ε^⅓` because the controller's FK and
/// force allocation converge to a tolerance, whose noise a step of `ε^⅓`
/// of the scale would amplify.
pub const LOOP_STEP: f64 = 1e-4;

/// The control period at which the relative step is taken as given [s]. A
/// position step `h` is seen by the controller as a speed of about `h/T`
/// over one period `T`, which must stay below the friction's
/// regularisation speed (1 mm/s), where the loop is linear: at shorter
/// periods the step shrinks with `T`.
const STEP_PERIOD: f64 = 1e-3;

/// [`linearize_loop`] with the relative step `relative_step` at a 1 kHz
/// control rate (each entry's step is it times the entry's scale, and
/// times `T / 1 ms` at a shorter control period `T`): the result changes
/// little with it where the loop is smooth.
pub fn linearize_loop_with_step(base: &RunConfig, relative_step: f64) -> Result<LinearLoop, ResponseError> {
    linearize_loop_around(base, &base.base_plant()?, relative_step)
}

/// [`linearize_loop_with_step`] of the loop [`RunConfig::build_around`]
/// makes about the hydraulic plant `hydraulic` instead of the preset's.
pub fn linearize_loop_around(
    base: &RunConfig,
    hydraulic: &Plant,
    relative_step: f64,
) -> Result<LinearLoop, ResponseError> {
    if base.controller != ControllerName::ModelBased {
        return Err(ParameterError::new(
            "controller",
            "pid",
            "the linearised closed loop needs the model-based controller",
        )
        .into());
    }
    let axis = Axis::from_name(&base.axis)
        .ok_or_else(|| ParameterError::new("axis", &base.axis, "expected surge, sway, heave, roll, pitch or yaw"))?;
    let setup = base.build_around(hydraulic.clone())?;
    let plant = setup.plant;
    let options = setup.options;
    let ControlRate::Hz(rate) = options.control_rate else {
        return Err(
            ParameterError::new("control_rate", "continuous", "the linearised closed loop needs a rate in Hz").into()
        );
    };
    // the warm-up is whole periods, and each of Φ's columns two periods
    if rate * WARM_TIME < 1.0 {
        return Err(ParameterError::new(
            "control_rate",
            rate,
            format!("is too slow for the linearised closed loop: it needs a rate of at least {} Hz", 1.0 / WARM_TIME),
        )
        .into());
    }
    let every = options.control_every();
    let dt = options.dt;
    let period = every as f64 * dt;
    let home = *plant.geometry().neutral();
    let mut controller = base.model_based_controller(hydraulic, &plant)?;
    let rest = along_axis(&home, axis, 0.0, 0.0, 0.0);
    let mut x0 = setup.initial;
    // whole periods, not one more for the rounding of 0.05 / 0.001
    let warm = (WARM_TIME / period - 1e-6).ceil().max(1.0) as u32;
    for k in 0..warm {
        x0 = one_period(&plant, &mut controller, &x0, f64::from(k) * period, &rest, dt, every)?;
    }
    let t0 = f64::from(warm) * period;
    let c0 =
        serde_json::to_value(&controller).map_err(|e| ParameterError::new("controller", "state", e.to_string()))?;
    let mut found = Vec::new();
    controller_leaves(&c0, &plant, &mut found);
    let number = |v: &serde_json::Value| v.as_f64().unwrap_or(0.0);
    let n_plant = state_scales(&plant).len();
    let n = n_plant + found.len();
    // the map from (x, r) to x one period on, as a vector relative to the reference's image
    let image = |z: &[f64], r: [f64; 3]| -> Result<Vec<f64>, ResponseError> {
        let state = perturbed_state(&plant, &x0, &z[..n_plant]);
        let mut cv = c0.clone();
        for (k, (path, _)) in found.iter().enumerate() {
            let target = leaf(&mut cv, path);
            *target = serde_json::json!(number(target) + z[n_plant + k]);
        }
        let mut c: ModelBasedController =
            serde_json::from_value(cv).map_err(|e| ParameterError::new("controller", "state", e.to_string()))?;
        let next = one_period(&plant, &mut c, &state, t0, &along_axis(&home, axis, r[0], r[1], r[2]), dt, every)?;
        let mut out = state_perturbation(&plant, &x0, &next);
        let cn = serde_json::to_value(&c).map_err(|e| ParameterError::new("controller", "state", e.to_string()))?;
        let mut cn = cn;
        for (path, _) in &found {
            out.push(number(leaf(&mut cn, path)));
        }
        Ok(out)
    };
    let cube_root_eps = relative_step * (period / STEP_PERIOD).min(1.0);
    let mut scales = state_scales(&plant);
    // how far the reference moves in one period, in the plant's scales per second
    let drift = image(&vec![0.0; n], [0.0; 3])?;
    let rest_drift = (0..n_plant).map(|i| drift[i].abs() / scales[i]).fold(0.0, f64::max) / period;
    scales.extend(found.iter().map(|(path, s)| {
        let mut c = c0.clone();
        number(leaf(&mut c, path)).abs().max(*s)
    }));
    let mut phi = DMatrix::zeros(n, n);
    for j in 0..n {
        let h = cube_root_eps * scales[j];
        let mut z = vec![0.0; n];
        z[j] = h;
        let up = image(&z, [0.0; 3])?;
        z[j] = -h;
        let down = image(&z, [0.0; 3])?;
        for i in 0..n {
            phi[(i, j)] = (up[i] - down[i]) / (2.0 * h);
        }
    }
    // the desired motion's scales: 1 mm or mrad, and that over 0.1 s and 0.01 s²
    let r_scales = [1e-3, 1e-2, 1e-1];
    let mut gamma = DMatrix::zeros(n, 3);
    let zero = vec![0.0; n];
    for (k, s) in r_scales.into_iter().enumerate() {
        let h = cube_root_eps * s;
        let mut r = [0.0; 3];
        r[k] = h;
        let up = image(&zero, r)?;
        r[k] = -h;
        let down = image(&zero, r)?;
        for i in 0..n {
            gamma[(i, k)] = (up[i] - down[i]) / (2.0 * h);
        }
    }
    let mut c = DMatrix::zeros(1, n);
    let d = direction(axis);
    let offset = if axis.is_rotation() { 3 } else { 0 };
    for i in 0..3 {
        c[(0, offset + i)] = d[i];
    }
    Ok(LinearLoop { phi, gamma, c, period, plant_states: n_plant, rest_drift })
}

/// The largest rate at which the state linearised about may still move
/// ([`LinearLoop::rest_drift`], scales per second): a loop at rest moves at
/// 1e-13 or less, one that creeps or sinks at 100 or more.
const REST_DRIFT: f64 = 1e-6;

/// How far outside the unit circle an eigenvalue of `Φ` may lie and count
/// as on it: the modes a law leaves alone (the observer's estimates under
/// the force-loop law) sit at 1 to within rounding.
const UNIT_CIRCLE: f64 = 1e-9;

/// The linearised closed loop's gain and phase along `base.axis` at
/// `frequencies` [Hz] ([`linearize_loop`]), the phases unwrapped in the
/// order given. A loop that does not come to rest at neutral, or is
/// unstable about its rest, has no steady response to predict:
/// [`ResponseError::NoPrediction`].
pub fn linear_response(base: &RunConfig, frequencies: &[f64]) -> Result<Vec<LinearPoint>, ResponseError> {
    if frequencies.is_empty() {
        return Err(ParameterError::new("frequencies", "[]", "give at least one").into());
    }
    if let Some(&f) = frequencies.iter().find(|f| !(f.is_finite() && **f > 0.0)) {
        return Err(ParameterError::new("frequencies", f, "each must be finite and > 0").into());
    }
    let lin = linearize_loop(base)?;
    let nyquist = 0.5 / lin.period;
    if let Some(&f) = frequencies.iter().find(|f| **f > nyquist) {
        return Err(ParameterError::new(
            "frequencies",
            f,
            format!("is above the Nyquist frequency of the control rate, {nyquist} Hz, where the sampled loop has no response of its own"),
        )
        .into());
    }
    let law = base.law.name();
    if !(lin.rest_drift <= REST_DRIFT) {
        return Err(ResponseError::NoPrediction(format!(
            "the closed loop (law {law}, plant {}) does not come to rest at neutral: after {WARM_TIME} s its state \
             still moves at {:.3e} of its scales per second, so there is no rest to linearise about",
            base.plant.name(),
            lin.rest_drift
        )));
    }
    match lin.spectral_radius() {
        Some(radius) if radius <= 1.0 + UNIT_CIRCLE => {}
        radius => {
            let radius = radius.map_or("not computable".to_string(), |r| format!("{r:.6}"));
            return Err(ResponseError::NoPrediction(format!(
                "the closed loop (law {law}, natural_frequency {} rad/s, damping {}) linearised about its rest is \
                 unstable (spectral radius of its one-period map {radius}, above 1), so a sine test has no steady \
                 response to predict",
                base.natural_frequency, base.damping
            )));
        }
    }
    let mut points: Vec<LinearPoint> = frequencies
        .iter()
        .map(|&f| {
            let h = lin.response(f);
            LinearPoint { frequency_hz: f, gain: h.norm(), phase_rad: h.arg() }
        })
        .collect();
    for k in 1..points.len() {
        let turns = ((points[k].phase_rad - points[k - 1].phase_rad) / (2.0 * PI)).round();
        points[k].phase_rad -= turns * 2.0 * PI;
    }
    Ok(points)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Balancing keeps the eigenvalues: a matrix of known eigenvalues,
    /// rescaled by `D⁻¹ A D` with `D` from 1e-9 to 1e9 as `Φ`'s units do,
    /// gives them back to 1e-9 through [`LinearLoop::spectral_radius`].
    #[test]
    fn balancing_keeps_the_eigenvalues_of_a_badly_scaled_matrix() {
        let n = 8;
        let lambda = [0.99, -0.5, 0.3, 0.1, 0.75, -0.2, 0.6, 0.05];
        // S = I + a strictly upper triangle: invertible, far from diagonal
        let s = DMatrix::from_fn(n, n, |i, j| {
            if i == j {
                1.0
            } else if j > i {
                0.7 - 0.1 * (i + j) as f64
            } else {
                0.0
            }
        });
        let a = &s * DMatrix::from_diagonal(&DVector::from_column_slice(&lambda)) * s.clone().try_inverse().unwrap();
        let d = DVector::from_fn(n, |i, _| 10f64.powi(-9 + (18 * i / (n - 1)) as i32));
        let wild = DMatrix::from_fn(n, n, |i, j| a[(i, j)] * d[j] / d[i]);
        let lin = LinearLoop {
            phi: wild.clone(),
            gamma: DMatrix::zeros(n, 3),
            c: DMatrix::zeros(1, n),
            period: 1e-3,
            plant_states: n,
            rest_drift: 0.0,
        };
        assert!((lin.spectral_radius().unwrap() - 0.99).abs() < 1e-9);
        let mut got: Vec<f64> =
            balanced(&wild).try_schur(1e-12, 100_000).unwrap().complex_eigenvalues().iter().map(|l| l.re).collect();
        got.sort_by(f64::total_cmp);
        let mut want = lambda.to_vec();
        want.sort_by(f64::total_cmp);
        for (g, w) in got.iter().zip(&want) {
            assert!((g - w).abs() < 1e-9, "{got:?}");
        }
    }

    /// A sinusoid of known amplitude and phase on an offset, with a third
    /// harmonic, over whole periods: the fit gives them exactly (to rounding).
    #[test]
    fn the_fit_recovers_a_known_sinusoid() {
        for (f, amp, phase, offset) in [(0.7, 0.013, -0.4, 1.2), (13.0, 2e-4, 2.9, -0.01), (2.0, 1.0, -3.0, 0.0)] {
            let w = 2.0 * PI * f;
            let n = 400;
            let dt = 3.0 / f / n as f64;
            let times: Vec<f64> = (0..n).map(|k| 0.37 + k as f64 * dt).collect();
            let y: Vec<f64> =
                times.iter().map(|t| offset + amp * (w * t + phase).sin() + 0.3 * amp * (3.0 * w * t).cos()).collect();
            let fit = fit_sine(&times, &y, f).unwrap();
            assert!((fit.amplitude() - amp).abs() < 1e-12 * amp.max(1.0), "{fit:?}");
            assert!((fit.phase() - phase).abs() < 1e-10, "{fit:?}");
            assert!((fit.offset - offset).abs() < 1e-12, "{fit:?}");
        }
        assert_eq!(fit_sine(&[0.0, 1.0], &[1.0, 2.0], 1.0), None);
    }

    fn record(time: f64, home: &Pose, actual: f64, desired: f64, axis: Axis) -> Record {
        let at = |x: f64| {
            let d = direction(axis);
            if axis.is_rotation() {
                Pose::new(home.position, stewart_core::math::Quat::from_scaled_axis(d * x) * home.orientation)
            } else {
                Pose::new(home.position + d * x, home.orientation)
            }
        };
        let zero = stewart_core::math::Vec6::zeros();
        Record {
            time,
            pose: at(actual),
            desired: at(desired),
            position_error: Vec3::zeros(),
            orientation_error: Vec3::zeros(),
            estimated_position_error: Vec3::zeros(),
            estimated_orientation_error: Vec3::zeros(),
            leg_lengths: zero,
            leg_speeds: zero,
            currents: zero,
            leg_forces: zero,
            pressures: [[0.0; 2]; 6],
            valve_flows: [[0.0; 2]; 6],
            supply_flow: 0.0,
            power: 0.0,
            saturated: false,
        }
    }

    /// Records of a known gain, phase and offset along each axis, with a
    /// transient before the settle time that the window leaves out.
    #[test]
    fn gain_and_phase_of_synthetic_records() {
        let home = Pose::new(Vec3::new(0.1, -0.2, 1.3), stewart_core::math::so3_exp(&Vec3::new(0.1, 0.2, -0.3)));
        for axis in Axis::ALL {
            let (f, a, gain, phase, offset) = (3.0, 0.02, 0.8, -1.1, 1e-3);
            let w = 2.0 * PI * f;
            let records: Vec<Record> = (0..=1500)
                .map(|k| {
                    let t = k as f64 * 1e-3;
                    let transient = if t < 0.5 { 0.05 * (-t / 0.05).exp() } else { 0.0 };
                    let actual = offset + gain * a * (w * t + phase).sin() + transient;
                    record(t, &home, actual, a * (w * t).sin(), axis)
                })
                .collect();
            let p = response_of(&records, axis, &home, f, 0.5).unwrap();
            assert!((p.gain - gain).abs() < 1e-9, "{axis:?}: {p:?}");
            assert!((p.phase_rad - phase).abs() < 1e-9, "{axis:?}: {p:?}");
            assert!((p.offset - offset).abs() < 1e-9, "{axis:?}: {p:?}");
            // three whole periods from the end, after the settle time
            assert!((p.window_s[0] - (1.5 - 3.0 / f)).abs() < 1e-12 && p.window_s[0] >= 0.5, "{p:?}");
        }
        let short: Vec<Record> = (0..10).map(|k| record(k as f64 * 1e-3, &home, 0.0, 0.0, Axis::Heave)).collect();
        assert_eq!(response_of(&short, Axis::Heave, &home, 1.0, 0.0).unwrap_err().field, "duration");
    }

    #[test]
    fn phases_unwrap_along_the_list() {
        let point =
            |phase_rad| ResponsePoint { frequency_hz: 1.0, gain: 1.0, phase_rad, offset: 0.0, window_s: [0.0; 2] };
        let mut points: Vec<ResponsePoint> = [-0.1, -2.0, 3.0, 1.0, -2.5].into_iter().map(point).collect();
        unwrap_phases(&mut points);
        let want = [-0.1, -2.0, 3.0 - 2.0 * PI, 1.0 - 2.0 * PI, -2.5];
        for (p, w) in points.iter().zip(want) {
            assert!((p.phase_rad - w).abs() < 1e-12, "{points:?}");
        }
    }
}
