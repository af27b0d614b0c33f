//! `stewart.simulate`, `stewart.simulate_many`, `stewart.default_options`
//! and `stewart.Run`: closed-loop runs configured like `stewart simulate`
//! (`stewart_sim::config::RunConfig`), run and summarised by
//! `stewart_sim::run::run_setup` with the GIL released (Ctrl-C is polled
//! from its progress hook), and written after the fact by
//! `stewart_sim::mcap_out::McapSink`.
//!
//! Keyword arguments become a `RunConfig` through its serde form, so the
//! keys, defaults and validation are those of the CLI and the TOML file.

use crate::control::{CallbackController, ErrorSlot, PyModelBasedController, PyPidController};
use crate::convert;
use crate::errors::Error;
use crate::plant::PyState;
use crate::trajectory::PyTrajectory;
use numpy::{PyArray1, PyArray2, PyArray3};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyString};
use serde_json::{Map, Value};
use std::collections::BTreeMap;
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};
use stewart_core::control::{Controller, ModelBasedController};
use stewart_core::plant::Plant;
use stewart_sim::config::{RunConfig, Setup};
use stewart_sim::metrics::Metrics;
use stewart_sim::run::{Outcome, run_setup, write_run};
use stewart_sim::{Record, Run, SimulationError};

/// How often a run polls for Ctrl-C (wall time).
const SIGNAL_POLL: Duration = Duration::from_millis(20);

/// A configured run, ready to go without the GIL.
struct Job {
    config: RunConfig,
    setup: Setup,
    /// a Python controller's exception, if it raised one
    callback_error: Option<ErrorSlot>,
    /// what replaced the configured controller or scenario, for the MCAP parameters
    notes: BTreeMap<String, String>,
}

/// A finished run's data.
struct Finished {
    config: RunConfig,
    plant: Plant,
    run: Run,
    metrics: Metrics,
    notes: BTreeMap<String, String>,
}

/// How a job ended, before the GIL is taken back.
enum Ended {
    Done(Box<Finished>),
    Failed(SimulationError, Option<ErrorSlot>),
    Panicked(String),
}

fn json_value(key: &str, v: &Bound<'_, PyAny>) -> Result<Value, Error> {
    let bad = |what: String| Error::Python(PyTypeError::new_err(format!("{key}: {what}")));
    if v.is_none() {
        return Ok(Value::Null);
    }
    if let Ok(b) = v.cast::<PyBool>() {
        return Ok(Value::Bool(b.is_true()));
    }
    if let Ok(s) = v.cast::<PyString>() {
        return Ok(Value::String(s.to_str()?.to_owned()));
    }
    let number = if v.is_instance_of::<PyFloat>() {
        None
    } else if v.is_instance_of::<PyInt>() {
        let n = if let Ok(i) = v.extract::<i64>() { Value::from(i) } else { Value::from(v.extract::<u64>()?) };
        Some(n)
    } else {
        v.extract::<i64>().ok().map(Value::from)
    };
    let number = match number {
        Some(n) => n,
        None => {
            let f = v.extract::<f64>().map_err(|_| {
                let t = v.get_type().name().map(|n| n.to_string()).unwrap_or_default();
                bad(format!("expected a number, a string or None, got {t}"))
            })?;
            Value::from(
                serde_json::Number::from_f64(f)
                    .ok_or_else(|| Error::Parameter(stewart_core::ParameterError::new(key, f, "must be finite")))?,
            )
        }
    };
    // the CLI's control rate is text ("1000" or "continuous"); accept a number too
    if key == "control_rate" {
        return Ok(Value::String(match number.as_f64() {
            Some(f) if f.fract() == 0.0 && f.abs() < 1e15 => format!("{}", f as i64),
            _ => number.to_string(),
        }));
    }
    Ok(number)
}

fn default_map() -> Map<String, Value> {
    match serde_json::to_value(RunConfig::default()) {
        Ok(Value::Object(m)) => m,
        _ => unreachable!("RunConfig serialises to an object"),
    }
}

/// What a `controller=` or `scenario=` object stands for.
enum Replacement {
    /// reset to the run's start before it runs
    ModelBased(Box<ModelBasedController>),
    Controller(Box<dyn Controller + Send>, Option<ErrorSlot>, String),
    Scenario(PyTrajectory),
}

/// The options as a RunConfig, and the Python objects given in place of names.
fn parse(options: Option<&Bound<'_, PyDict>>) -> Result<(RunConfig, Vec<Replacement>), Error> {
    let defaults = default_map();
    let mut all = defaults.clone();
    let mut replacements = Vec::new();
    if let Some(options) = options {
        for (k, v) in options.iter() {
            let key: String = k.extract().map_err(|_| Error::argument("options", "keys must be strings"))?;
            if !defaults.contains_key(&key) {
                let valid: Vec<&str> = defaults.keys().map(String::as_str).collect();
                return Err(Error::Python(PyValueError::new_err(format!(
                    "unknown option '{key}'; expected one of {}",
                    valid.join(", ")
                ))));
            }
            if key == "controller" && !v.is_instance_of::<PyString>() {
                replacements.push(controller_object(&v)?);
                continue;
            }
            if key == "scenario" && !v.is_instance_of::<PyString>() {
                let t = v.extract::<PyTrajectory>().map_err(|_| {
                    Error::Python(PyTypeError::new_err(
                        "scenario: expected a scenario name (str) or a stewart.Trajectory",
                    ))
                })?;
                replacements.push(Replacement::Scenario(t));
                continue;
            }
            let value = json_value(&key, &v)?;
            // one key at a time, so that an error names its option
            let mut one = defaults.clone();
            one.insert(key.clone(), value.clone());
            serde_json::from_value::<RunConfig>(Value::Object(one)).map_err(|e| {
                let text = format!("{key}: {e}");
                if text.contains("invalid type") {
                    Error::Python(PyTypeError::new_err(text))
                } else {
                    Error::Parameter(stewart_core::ParameterError::new(key.clone(), value.clone(), e.to_string()))
                }
            })?;
            all.insert(key, value);
        }
    }
    let config = serde_json::from_value::<RunConfig>(Value::Object(all))
        .map_err(|e| Error::Parameter(stewart_core::ParameterError::new("options", "", e.to_string())))?;
    Ok((config, replacements))
}

fn controller_object(v: &Bound<'_, PyAny>) -> Result<Replacement, Error> {
    if let Ok(c) = v.cast::<PyModelBasedController>() {
        return Ok(Replacement::ModelBased(Box::new(c.borrow().inner.clone())));
    }
    if let Ok(c) = v.cast::<PyPidController>() {
        let inner = c.borrow().inner.clone();
        return Ok(Replacement::Controller(Box::new(inner), None, "PidController object".into()));
    }
    if v.is_callable() {
        let slot: ErrorSlot = Arc::new(Mutex::new(None));
        let name = v
            .getattr("__qualname__")
            .or_else(|_| v.get_type().getattr("__qualname__"))
            .and_then(|n| n.extract::<String>())
            .unwrap_or_else(|_| "callable".into());
        let c = CallbackController { function: v.clone().unbind(), error: slot.clone() };
        return Ok(Replacement::Controller(Box::new(c), Some(slot), format!("Python callable {name}")));
    }
    Err(Error::Python(PyTypeError::new_err(
        "controller: expected a controller name (\"model-based\" or \"pid\"), a ModelBasedController, a PidController \
         or a callable fn(t, lengths, speeds) -> currents",
    )))
}

/// Options → a built run.
fn prepare(options: Option<&Bound<'_, PyDict>>) -> Result<Job, Error> {
    let (mut config, replacements) = parse(options)?;
    let mut setup = config.build()?;
    let mut callback_error = None;
    let mut notes = BTreeMap::new();
    for r in replacements {
        match r {
            Replacement::ModelBased(mut c) => {
                // the copy starts its FK warm start at the run's start
                c.reset(setup.initial.pose);
                setup.controller = c;
                notes.insert("python.controller".into(), "ModelBasedController object".into());
            }
            Replacement::Controller(c, slot, what) => {
                setup.controller = c;
                callback_error = slot;
                notes.insert("python.controller".into(), what);
            }
            Replacement::Scenario(t) => {
                notes.insert("python.scenario".into(), t.__repr__());
                config.scenario = "python".into();
                setup.trajectory = t.inner;
            }
        }
    }
    Ok(Job { config, setup, callback_error, notes })
}

/// Run a job without the GIL. `progress(t)` is called at every recorded
/// sample; storing true in `cancel` stops the run there.
fn execute(job: Job, cancel: &AtomicBool, progress: &mut dyn FnMut(f64)) -> Ended {
    let Job { config, setup, callback_error, notes } = job;
    // the Run keeps the plant for its MCAP export
    let plant = setup.plant.clone();
    let outcome = catch_unwind(AssertUnwindSafe(|| run_setup(&config, setup, None, Some(cancel), progress)));
    match outcome {
        Ok(Ok(Outcome { run, metrics, .. })) => Ended::Done(Box::new(Finished { config, plant, run, metrics, notes })),
        Ok(Err(failure)) => Ended::Failed(failure.error, callback_error),
        Err(panic) => Ended::Panicked(panic_text(panic)),
    }
}

fn panic_text(p: Box<dyn std::any::Any + Send>) -> String {
    p.downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| p.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "panic".into())
}

/// The Run, or the exception that says why there is none.
fn conclude(ended: Ended) -> Result<PyRun, PyErr> {
    match ended {
        Ended::Done(f) => Ok(PyRun { data: Arc::new(*f) }),
        Ended::Failed(e, slot) => {
            let kept = slot.and_then(|s| s.lock().ok().and_then(|mut g| g.take()));
            Err(kept.unwrap_or_else(|| Error::from(e).into()))
        }
        Ended::Panicked(message) => Err(Error::Internal(message).into()),
    }
}

/// Run a closed loop, configured like `stewart simulate`, and return a Run.
///
/// Every keyword is optional; `simulate()` is the paper's reference run
/// ([D&P] §5: davliakos2008, OEJF scheme, compressible law, hydraulic plant,
/// 10 s of eq. 23 from rest at the neutral pose). The keywords are the CLI's
/// flags with underscores and the TOML keys (`default_options()` lists them
/// with their defaults):
///
/// - `preset` (str, "davliakos2008"): "davliakos2008" or "bose";
/// - `theta_s_deg` (float [deg], None): design angle θs of the bose preset;
/// - `duration` (float [s], 10.0): simulated time;
/// - `dt` (float [s], 1e-4): RK4 step (at most the plant's
///   `max_stable_dt()`);
/// - `control_rate` (float [Hz] or "continuous", "1000"): controller rate
///   with zero-order hold, or the law at every RK4 stage;
/// - `record_rate` (float [Hz], 500.0): samples per second in the Run;
/// - `scene_rate` (float [Hz], 50.0): 3D scene messages per second in the
///   MCAP file;
/// - `scenario` (str or Trajectory, "paper"): "paper", "surge", "sway",
///   "heave", "roll", "pitch", "yaw" (a [Bose] basic motion), "step",
///   "sine", "csv:PATH" (timed poses `t,x,y,z,qw,qx,qy,qz`), or a
///   stewart.Trajectory;
/// - `axis` (str, "heave"): axis of "step" and "sine";
/// - `step_size` (float [m or rad], 0.05) and `step_time` (float [s], 0.5);
/// - `sine_amplitude` (float [m or rad], 0.05) and `sine_frequency`
///   (float [Hz], 0.5);
/// - `controller` ("model-based"): "model-based", "pid", a
///   ModelBasedController or PidController (a copy runs), or a callable
///   `fn(t, lengths, speeds) -> currents`: `t` [s] and the measured leg
///   lengths [m] and speeds [m/s] as (6,) float arrays in, six valve
///   commands [A] (V for bose) out, called at `control_rate`. An exception
///   it raises stops the run and propagates; a return value that is not six
///   finite numbers raises ValueError. Each call costs a few µs on top of
///   the function's own work (README, "Python");
/// - `scheme` (str, "oejf"): "oejf", "js" or "os";
/// - `law` (str, "compressible"): "compressible", "paper" or "force-loop";
/// - `plant` (str, "hydraulic"): "hydraulic" or "ideal" (the controller's
///   incompressible actuator model);
/// - `saturation` (str, "qp"): "qp" (allocation QP) or "clip";
/// - `mismatch` (float, 0.0): model error f of the controller's copy (mass,
///   inertia and joint vectors × (1 + f); [D&P] Fig. 11 uses ±0.05);
/// - `mismatch_seed` (int, None): draw the mismatch at random within ±f
///   with this seed (f in [0, 1));
/// - `natural_frequency` (float [rad/s], 10π) and `damping` (float, 1.0):
///   ω_n and ζ of the error dynamics;
/// - `force_loop_bandwidth` (float [1/s], 300.0): λ_F of "force-loop";
/// - `transient` (float [s], 1.0): start of the after-transient window of
///   the metrics;
/// - `pid_kp` [A/m], `pid_ki` [A/(m s)], `pid_kd` [A s/m] (float, None:
///   the plant's defaults): PID gains;
/// - `length_resolution` [m], `length_noise` [m], `speed_resolution`
///   [m/s], `speed_noise` [m/s] (float, 0.0): leg sensor quantisation and
///   noise σ; `sensor_seed` (int, 0): seed of the noise.
///
/// The run releases the GIL and stops with KeyboardInterrupt on Ctrl-C
/// (checked at each recorded sample, at most every 20 ms of wall time). An
/// unknown keyword or a bad value raises ValueError naming it (TypeError
/// for a wrong type); a run that stops early raises SimulationError
/// (`time`, `reason`, `kind`).
#[pyfunction]
#[pyo3(signature = (**options))]
pub fn simulate(py: Python<'_>, options: Option<&Bound<'_, PyDict>>) -> PyResult<PyRun> {
    let job = prepare(options)?;
    let cancel = AtomicBool::new(false);
    let (ended, signal) = py.detach(|| {
        // Ctrl-C: Python's handler only flags the signal; run it at most every SIGNAL_POLL
        let mut last = Instant::now();
        let mut signal: Option<PyErr> = None;
        let ended = execute(job, &cancel, &mut |_| {
            if signal.is_some() || last.elapsed() < SIGNAL_POLL {
                return;
            }
            last = Instant::now();
            if let Err(e) = Python::attach(|py| py.check_signals()) {
                signal = Some(e);
                cancel.store(true, Ordering::Relaxed);
            }
        });
        (ended, signal)
    });
    if let Some(e) = signal {
        return Err(e);
    }
    conclude(ended)
}

/// Run many closed loops in parallel Rust threads with the GIL released.
///
/// `runs` is a sequence of option dicts, each taking the keywords of
/// `simulate`; `threads` (int ≥ 1, None: the number of CPUs) bounds the
/// threads. Returns a list in the order of `runs`: a Run for each run that
/// finished, and in place of each one that did not, the exception instance
/// `simulate` would have raised (ValueError, TypeError, SimulationError,
/// or the exception of a Python controller) — nothing is raised for it, so
/// one failure loses no other result. Test with `isinstance(r,
/// BaseException)`. Ctrl-C stops every run and raises KeyboardInterrupt.
/// Python controllers work but share the GIL, so they run one at a time.
#[pyfunction]
#[pyo3(signature = (runs, threads = None))]
pub fn simulate_many(py: Python<'_>, runs: &Bound<'_, PyAny>, threads: Option<usize>) -> PyResult<Vec<Py<PyAny>>> {
    if threads == Some(0) {
        return Err(Error::argument("threads", "is 0; must be >= 1 or None").into());
    }
    let mut jobs: Vec<Result<Job, PyErr>> = Vec::new();
    for item in runs.try_iter()? {
        let item = item?;
        let job = match item.cast::<PyDict>() {
            Ok(d) => prepare(Some(d)).map_err(PyErr::from),
            Err(_) => Err(PyTypeError::new_err("each run must be a dict of simulate() options")),
        };
        jobs.push(job);
    }
    let n = jobs.len();
    let mut failures: Vec<Option<PyErr>> = Vec::with_capacity(n);
    let queue: Vec<Mutex<Option<Job>>> = jobs
        .into_iter()
        .map(|j| match j {
            Ok(job) => {
                failures.push(None);
                Mutex::new(Some(job))
            }
            Err(e) => {
                failures.push(Some(e));
                Mutex::new(None)
            }
        })
        .collect();
    let workers = threads
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |p| p.get()))
        .min(queue.iter().filter(|j| j.lock().is_ok_and(|g| g.is_some())).count())
        .max(1);
    let cancel = AtomicBool::new(false);
    let next = AtomicUsize::new(0);
    let finished = AtomicUsize::new(0);
    let results: Vec<Mutex<Option<Ended>>> = (0..n).map(|_| Mutex::new(None)).collect();

    let signal = py.detach(|| {
        std::thread::scope(|scope| {
            for _ in 0..workers {
                scope.spawn(|| {
                    loop {
                        let k = next.fetch_add(1, Ordering::SeqCst);
                        if k >= n {
                            break;
                        }
                        let job = queue[k].lock().ok().and_then(|mut g| g.take());
                        if let Some(job) = job {
                            let ended = execute(job, &cancel, &mut |_| {});
                            if let Ok(mut slot) = results[k].lock() {
                                *slot = Some(ended);
                            }
                        }
                    }
                    finished.fetch_add(1, Ordering::SeqCst);
                });
            }
            // the calling thread watches for Ctrl-C while the workers run
            let mut signal = None;
            while finished.load(Ordering::SeqCst) < workers {
                std::thread::sleep(SIGNAL_POLL);
                if signal.is_none()
                    && let Err(e) = Python::attach(|py| py.check_signals())
                {
                    cancel.store(true, Ordering::Relaxed);
                    signal = Some(e);
                }
            }
            signal
        })
    });
    if let Some(e) = signal {
        return Err(e);
    }
    let mut out = Vec::with_capacity(n);
    for (k, failure) in failures.into_iter().enumerate() {
        let ended = results[k].lock().ok().and_then(|mut g| g.take());
        let item: Py<PyAny> = match (failure, ended) {
            (Some(e), _) => e.into_value(py).into_any(),
            (None, Some(ended)) => match conclude(ended) {
                Ok(run) => Py::new(py, run)?.into_any(),
                Err(e) => e.into_value(py).into_any(),
            },
            (None, None) => {
                PyErr::from(Error::Internal(format!("run {k} produced no result"))).into_value(py).into_any()
            }
        };
        out.push(item);
    }
    Ok(out)
}

/// The default of every `simulate` option, by name (the paper's run).
#[pyfunction]
pub fn default_options(py: Python<'_>) -> PyResult<Bound<'_, PyAny>> {
    convert::json(py, &Value::Object(default_map()))
}

/// A finished closed-loop run: its samples at the record rate as numpy
/// arrays (each access makes a new array; N samples, the last at the end of
/// the run), its summary, and its MCAP export.
#[pyclass(module = "stewart", name = "Run", frozen)]
pub struct PyRun {
    data: Arc<Finished>,
}

impl PyRun {
    fn records(&self) -> &[Record] {
        &self.data.run.records
    }
    fn series1<'py>(&self, py: Python<'py>, f: impl Fn(&Record) -> f64) -> Bound<'py, PyArray1<f64>> {
        let v: Vec<f64> = self.records().iter().map(f).collect();
        convert::array1(py, &v)
    }
    fn series2<'py, const N: usize>(
        &self,
        py: Python<'py>,
        f: impl Fn(&Record) -> [f64; N],
    ) -> Bound<'py, PyArray2<f64>> {
        let v: Vec<f64> = self.records().iter().flat_map(f).collect();
        convert::array2(py, self.records().len(), N, v)
    }
    fn series_pairs<'py>(&self, py: Python<'py>, f: impl Fn(&Record) -> [[f64; 2]; 6]) -> Bound<'py, PyArray3<f64>> {
        let v: Vec<f64> = self.records().iter().flat_map(|r| f(r).into_iter().flatten()).collect();
        convert::array3(py, self.records().len(), 6, 2, v)
    }
}

fn v6(v: &stewart_core::math::Vec6) -> [f64; 6] {
    [v[0], v[1], v[2], v[3], v[4], v[5]]
}

fn v3(v: &stewart_core::math::Vec3) -> [f64; 3] {
    [v.x, v.y, v.z]
}

#[pymethods]
impl PyRun {
    /// Sample times [s], shape (N,).
    #[getter]
    fn time<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.series1(py, |r| r.time)
    }

    /// Centre-of-mass position in W [m], shape (N, 3).
    #[getter]
    fn position<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        self.series2(py, |r| v3(&r.pose.position))
    }

    /// Desired position in W [m], shape (N, 3).
    #[getter]
    fn desired_position<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        self.series2(py, |r| v3(&r.desired.position))
    }

    /// `p_des − p` [m], shape (N, 3).
    #[getter]
    fn position_error<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        self.series2(py, |r| v3(&r.position_error))
    }

    /// Orientation as unit quaternions (w, x, y, z), shape (N, 4).
    #[getter]
    fn quaternion<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        self.series2(py, |r| r.pose.quaternion_wxyz())
    }

    /// Desired orientation (w, x, y, z), shape (N, 4).
    #[getter]
    fn desired_quaternion<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        self.series2(py, |r| r.desired.quaternion_wxyz())
    }

    /// Orientation error `log(R_des Rᵀ)^∨` as a rotation vector in W [rad],
    /// shape (N, 3).
    #[getter]
    fn orientation_error<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        self.series2(py, |r| v3(&r.orientation_error))
    }

    /// Leg lengths [m], shape (N, 6).
    #[getter]
    fn leg_lengths<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        self.series2(py, |r| v6(&r.leg_lengths))
    }

    /// Leg speeds [m/s], shape (N, 6).
    #[getter]
    fn leg_speeds<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        self.series2(py, |r| v6(&r.leg_speeds))
    }

    /// Valve commands applied [A] (V for bose), shape (N, 6).
    #[getter]
    fn currents<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        self.series2(py, |r| v6(&r.currents))
    }

    /// Net axial leg forces on the platform after friction [N], shape (N, 6).
    #[getter]
    fn leg_forces<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        self.series2(py, |r| v6(&r.leg_forces))
    }

    /// Chamber pressures `[cap, rod]` per leg [Pa absolute], shape (N, 6, 2).
    #[getter]
    fn pressures<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray3<f64>> {
        self.series_pairs(py, |r| r.pressures)
    }

    /// `[net flow into the cap chamber, net flow out of the rod chamber]`
    /// per leg [m³/s], shape (N, 6, 2).
    #[getter]
    fn valve_flows<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray3<f64>> {
        self.series_pairs(py, |r| r.valve_flows)
    }

    /// Flow drawn from the supply [m³/s], shape (N,).
    #[getter]
    fn supply_flow<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.series1(py, |r| r.supply_flow)
    }

    /// Hydraulic power `(ps − pT) Q_s` [W], shape (N,).
    #[getter]
    fn power<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.series1(py, |r| r.power)
    }

    /// Whether the controller saturated at the last update, shape (N,) bool.
    #[getter]
    fn saturated<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<bool>> {
        convert::bools(py, self.records().iter().map(|r| r.saturated).collect())
    }

    /// The plant state at the end of the run.
    #[getter]
    fn final_state(&self) -> PyState {
        PyState { inner: self.data.run.final_state }
    }

    /// Simulated time [s].
    #[getter]
    fn duration(&self) -> f64 {
        self.data.run.duration
    }

    /// Wall time of the loop [s].
    #[getter]
    fn wall_time(&self) -> f64 {
        self.data.run.wall_time
    }

    /// The run's metrics as a dict with the keys of `stewart simulate
    /// --json` (errors in m and rad, `settling_time_s` None when the errors
    /// never settle, peaks, energy, timing).
    fn summary<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let v = serde_json::to_value(&self.data.metrics).map_err(|e| Error::Internal(e.to_string()))?;
        convert::json(py, &v)
    }

    /// The options of the run, every key of `default_options()` (a Python
    /// controller or Trajectory shows as its configured default, and
    /// scenario "python").
    fn options<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let v = serde_json::to_value(&self.data.config).map_err(|e| Error::Internal(e.to_string()))?;
        convert::json(py, &v)
    }

    /// Write the run as an MCAP file for Foxglove, as `stewart simulate`
    /// does: `/tf` (foxglove.FrameTransforms) and `/state` (stewart.State)
    /// at the record rate, `/scene` (foxglove.SceneUpdate) at the scene
    /// rate, and the metadata records `parameters` (every option and plant
    /// parameter) and `summary`. Written to `<path>.partial` and renamed
    /// when complete; the GIL is released. Raises OSError if the file
    /// cannot be written.
    fn write_mcap(&self, py: Python<'_>, path: PathBuf) -> Result<(), Error> {
        let data = self.data.clone();
        py.detach(move || write_mcap(&data, &path)).map_err(Error::Output)
    }

    fn __len__(&self) -> usize {
        self.records().len()
    }

    fn __repr__(&self) -> String {
        let m = &self.data.metrics;
        format!(
            "Run(samples={}, duration={:?}, rms_position_error_m={:e}, rms_orientation_error_rad={:e})",
            self.records().len(),
            self.data.run.duration,
            m.rms_position_error_m,
            m.rms_orientation_error_rad
        )
    }
}

fn write_mcap(data: &Finished, path: &std::path::Path) -> Result<(), stewart_sim::mcap_out::OutputError> {
    write_run(path, &data.config, &data.plant, &data.run.records, &data.metrics, data.notes.clone()).map(|_| ())
}

/// Register the functions and classes on the module.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyRun>()?;
    m.add_function(wrap_pyfunction!(simulate, m)?)?;
    m.add_function(wrap_pyfunction!(simulate_many, m)?)?;
    m.add_function(wrap_pyfunction!(default_options, m)?)?;
    Ok(())
}
