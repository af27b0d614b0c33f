//! `stewart.simulate`, `stewart.simulate_many`, `stewart.default_options`
//! and `stewart.Run`: closed-loop runs configured like `stewart simulate`
//! (`stewart_sim::config::RunConfig`), run and summarised by
//! `stewart_sim::run::run_setup` with the GIL released (Ctrl-C is polled
//! from its progress hook), and written after the fact by
//! `stewart_sim::mcap_out::McapSink`.
//!
//! Keyword arguments go through the run table (`crate::options`): each is
//! converted by its declared type and set on a `RunConfig`, so the names,
//! defaults and validation are those of the CLI and the TOML file. Many
//! runs go to `stewart_sim::batch::run_many_watched`, or to an executor's
//! workers through `stewart._distribute`; this module only converts.

use crate::control::{CallbackController, ErrorSlot, PyModelBasedController, PyPidController};
use crate::convert::{self, Real, Whole};
use crate::errors::Error;
use crate::interrupt::detach_interruptible;
use crate::options::{given, set_all};
use crate::plant::PyState;
use crate::trajectory::PyTrajectory;
use numpy::{PyArray1, PyArray2, PyArray3};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyBytes, PyDict, PyInt, PyString};
use std::collections::BTreeMap;
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use stewart_core::control::{Controller, ModelBasedController};
use stewart_core::plant::Plant;
use stewart_sim::batch::{self, BatchError, run_job, run_many_watched};
use stewart_sim::config::RunConfig;
use stewart_sim::frequency::{self, ResponseError, SineTests};
use stewart_sim::live::{LiveConfig, LiveServer};
use stewart_sim::mcap_out::Existing;
use stewart_sim::metrics::Metrics;
use stewart_sim::options::Options;
use stewart_sim::run::{Outcome, Output, write_run};
use stewart_sim::{Record, Run};

/// A configured run, ready to go without the GIL, and what only Python knows of it.
struct Job {
    run: batch::Job,
    extras: Extras,
}

/// A Python controller's exception slot and the notes for the MCAP parameters.
struct Extras {
    /// a Python controller's exception, if it raised one
    callback_error: Option<ErrorSlot>,
    /// what replaced the configured controller or scenario
    notes: BTreeMap<String, String>,
    /// the plant, kept for the MCAP export
    plant: Plant,
    config: RunConfig,
}

/// A finished run's data.
struct Finished {
    config: RunConfig,
    plant: Plant,
    run: Run,
    metrics: Metrics,
    notes: BTreeMap<String, String>,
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
    let mut config = RunConfig::default();
    let mut replacements = Vec::new();
    set_all(&mut config, options, |key, v| {
        if v.is_instance_of::<PyString>() {
            return Ok(false);
        }
        match key {
            "controller" => replacements.push(controller_object(v)?),
            "scenario" => {
                let t = v.extract::<PyTrajectory>().map_err(|_| Error::ArgumentType {
                    name: "scenario",
                    message: "expected a scenario name (str) or a stewart.Trajectory".into(),
                })?;
                replacements.push(Replacement::Scenario(t));
            }
            _ => return Ok(false),
        }
        Ok(true)
    })?;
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
    for r in &replacements {
        let what = match r {
            Replacement::ModelBased(_) => "ModelBasedController object",
            Replacement::Controller(_, _, what) => what.as_str(),
            Replacement::Scenario(_) => continue,
        };
        config.check_replaced_controller(what)?;
    }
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
    let plant = setup.plant.clone();
    let extras = Extras { callback_error, notes, plant, config: config.clone() };
    Ok(Job { run: batch::Job { config, setup }, extras })
}

/// The options and setup `simulate(**options)` would run, for a caller
/// that is its own controller (the Gymnasium environment).
pub(crate) fn prepare_setup(
    options: Option<&Bound<'_, PyDict>>,
) -> Result<(stewart_sim::config::RunConfig, stewart_sim::config::Setup), Error> {
    let job = prepare(options)?;
    Ok((job.run.config, job.run.setup))
}

/// `bytes` in the largest decimal unit that keeps it ≥ 1.
fn bytes_text(bytes: f64) -> String {
    match [(1e9, "GB"), (1e6, "MB"), (1e3, "kB")].into_iter().find(|(unit, _)| bytes >= *unit) {
        Some((unit, name)) => format!("{:.1} {name}", bytes / unit),
        None => format!("{bytes} B"),
    }
}

/// Refuse, before they start, runs whose records would need more than
/// `limit` bytes together (a Run keeps every record; its arrays are made
/// from them). Runs whose options fail validation count for nothing: they
/// fail on their own.
/// The default bound on a Python run's samples [B]: 2**32, 4 GiB (the
/// docstrings and text signatures say it as written here).
const MAX_RECORD_BYTES: i128 = 1 << 32;

fn check_record_memory<'a>(jobs: impl IntoIterator<Item = &'a batch::Job>, limit: u64) -> Result<(), Error> {
    let samples: u64 = jobs
        .into_iter()
        .filter(|j| j.setup.options.validate(&j.setup.plant).is_ok())
        .map(|j| j.setup.options.record_count())
        .fold(0, u64::saturating_add);
    let size = std::mem::size_of::<Record>();
    let bytes = samples as f64 * size as f64;
    if bytes <= limit as f64 {
        return Ok(());
    }
    Err(Error::argument(
        "max_record_bytes",
        format!(
            "the records would need {} ({:.1e} samples × {size} B), more than the limit {}; lower record_rate or \
             duration, or raise max_record_bytes",
            bytes_text(bytes),
            samples as f64,
            bytes_text(limit as f64)
        ),
    ))
}

/// The Run, or the exception that says why there is none.
fn conclude(ended: Result<Outcome, BatchError>, extras: Extras) -> Result<PyRun, PyErr> {
    let Extras { callback_error, notes, plant, config } = extras;
    match ended {
        Ok(Outcome { run, metrics, .. }) => {
            Ok(PyRun { data: Arc::new(Finished { config, plant, run, metrics, notes }) })
        }
        Err(BatchError::Failed(failure)) => {
            let kept = callback_error.and_then(|s| s.lock().ok().and_then(|mut g| g.take()));
            Err(kept.unwrap_or_else(|| Error::from(failure.error).into()))
        }
        Err(BatchError::Panicked(message)) => Err(Error::Internal(message).into()),
    }
}

/// Run a closed loop, configured like `stewart simulate`, and return a Run.
///
/// Every keyword is optional; `simulate()` is the paper's reference run
/// ([D&P] §5: davliakos2008, OEJF scheme, observer-force-loop law, hydraulic plant,
/// 10 s of eq. 23 from rest at the neutral pose). The keywords are the
/// flags of `stewart simulate` with underscores and the keys of its TOML
/// file: one table for all three (`option_table("simulate")`;
/// `default_options()` gives the defaults):
///
/// - `preset` (str, default 'davliakos2008'): platform preset:
///   davliakos2008 or bose;
/// - `theta_s_deg` (float or None [deg], default None): [Bose] design angle
///   θs of the bose preset; 5° when not given;
/// - `duration` (float [s], default 10.0): simulated time;
/// - `dt` (float [s], default 0.0001): RK4 step, at most the plant's
///   stability bound (for bs3 only the grid of control ticks and records);
/// - `integrator` (str, default 'rk4'): integrator: fixed-step RK4, or the
///   error-controlled Bogacki–Shampine 3(2) pair: rk4, bs3;
/// - `rtol` (float, default 1e-05): relative tolerance of bs3;
/// - `atol` (float, default 1e-07): absolute tolerance of bs3, per nominal
///   magnitude (1 m, 1 m/s, 1 rad/s, the supply pressure);
/// - `control_rate` (float or str [Hz], default '1000'): controller rate
///   with zero-order hold, or "continuous" (the law at every RK4 stage);
/// - `record_rate` (float [Hz], default 500.0): state and transform samples
///   per second;
/// - `scene_rate` (float [Hz], default 50.0): 3D scene messages per second
///   in the MCAP file;
/// - `scenario` (str, default 'paper'): desired motion: paper, surge, sway,
///   heave, roll, pitch, yaw, step, sine or csv:PATH;
/// - `axis` (str, default 'heave'): axis of the step and sine scenarios:
///   surge, sway, heave, roll, pitch or yaw;
/// - `step_size` (float [m or rad], default 0.05): step size (m for surge,
///   sway, heave; rad for roll, pitch, yaw);
/// - `step_time` (float [s], default 0.5): time of the step;
/// - `sine_amplitude` (float [m or rad], default 0.05): sine amplitude (m
///   for surge, sway, heave; rad for roll, pitch, yaw);
/// - `sine_frequency` (float [Hz], default 0.5): sine frequency;
/// - `scheme` (str, default 'oejf'): feedback scheme of the model-based
///   controller: oejf, js, os;
/// - `controller` (str, default 'model-based'): controller: model-based,
///   pid;
/// - `law` (str, default 'observer-force-loop'): current law of the model-based
///   controller: compressible, paper, force-loop, observer-force-loop;
/// - `plant` (str, default 'hydraulic'): plant: the hydraulic model or the
///   controller's ideal actuator: hydraulic, ideal;
/// - `saturation` (str, default 'qp'): saturation handling: allocation QP
///   or per-leg clipping: qp, clip;
/// - `mismatch` (float, default 0.0): model mismatch fraction f of the
///   controller's copy, dynamic and kinematic together (docs/model.md §8);
/// - `dynamic_mismatch` (float or None, default None): mass and inertia
///   mismatch fraction of the controller's copy; not together with a
///   nonzero mismatch;
/// - `kinematic_mismatch` (float or None, default None): joint-vector
///   mismatch fraction of the controller's copy; not together with a
///   nonzero mismatch;
/// - `mismatch_seed` (int or None, default None): draw the dynamic and
///   kinematic mismatch at random within ±f with this seed; f for every
///   parameter when not given;
/// - `bulk_modulus_mismatch` (float, default 0.0): bulk modulus mismatch
///   fraction of the controller's copy (its β × (1 + f));
/// - `dead_volume_mismatch` (float, default 0.0): dead volume mismatch
///   fraction of the controller's copy (both chambers × (1 + f));
/// - `natural_frequency` (float [rad/s], default 31.41592653589793):
///   natural frequency ω_n of the error dynamics;
/// - `damping` (float, default 1.0): damping ratio ζ of the error dynamics;
/// - `force_loop_bandwidth` (float [1/s], default 300.0): force-loop
///   bandwidth λ_F of the force-loop law;
/// - `observer_bandwidth` (float [1/s], default 20.0): bandwidth λ_o of
///   the pressure observer's force injection (observer-force-loop law; 0:
///   none);
/// - `transient` (float [s], default 1.0): start of the after-transient
///   window of the metrics;
/// - `pid_kp` (float or None [A/m], default None): PID proportional gain;
///   the plant's default when not given;
/// - `pid_ki` (float or None [A/(m s)], default None): PID integral gain;
///   the plant's default when not given;
/// - `pid_kd` (float or None [A s/m], default None): PID derivative gain;
///   the plant's default when not given;
/// - `length_resolution` (float [m], default 0.0): leg-length sensor
///   resolution (0: exact);
/// - `length_noise` (float [m], default 0.0): leg-length sensor noise σ;
/// - `speed_resolution` (float [m/s], default 0.0): leg-speed sensor
///   resolution (0: exact);
/// - `speed_noise` (float [m/s], default 0.0): leg-speed sensor noise σ;
/// - `sensor_seed` (int, default 0): seed of the sensor noise;
///
/// Python objects may stand for two of them: `scenario` may be a
/// stewart.Trajectory, and `controller` a ModelBasedController or
/// PidController (a copy runs) or a callable `fn(t, lengths, speeds) ->
/// commands`: `t` [s] and the measured leg lengths [m] and speeds [m/s] as
/// (6,) float arrays in, six valve commands [A] (V for bose) out, called at
/// `control_rate`. An exception it raises stops the run and propagates; a
/// return value that is not six finite numbers raises ValueError. Each call
/// costs a few µs on top of the function's own work (README, "Python").
/// Beside a controller object, the options that configure the run's own
/// controller (scheme, law, gains, saturation, bandwidths, model errors,
/// PID gains) raise ValueError: the object carries its own.
///
/// `live` also serves the run over the Foxglove WebSocket protocol while
/// it is computed (Foxglove: Open connection), as `stewart simulate --live`
/// does: None or False (no server), True (the defaults), a port (int), or
/// a dict of these keys (`option_table("live")`):
///
/// - `port` (int, default 8765): port of the live server (0: any free port,
///   printed on stderr);
/// - `host` (str, default '127.0.0.1'): address the live server binds to;
/// - `speed` (float, default 1.0): live pacing: simulated seconds per
///   wall-clock second (0: as fast as possible);
/// - `wait_for_client` (bool, default False): hold the run until a client
///   has subscribed to /tf;
///
/// The address is written to sys.stderr. The server stops when the run
/// ends, however it ends (the clients see the channels close); a port in
/// use raises OSError.
///
/// The run releases the GIL and stops with KeyboardInterrupt on Ctrl-C
/// (checked every 20 ms of wall time, whatever `dt` and `record_rate`). A
/// Run keeps every sample, 624 B each: `max_record_bytes` (int, default
/// 2**32, 4 GiB) bounds them, and a run whose samples would need more
/// raises ValueError before it starts, with the estimate. So do more than
/// 1e10 RK4 steps (`duration / dt`), a `duration` that is not a whole
/// number of steps `dt`, and a `record_rate` above 1/dt. An unknown keyword
/// or a bad value raises ValueError naming it (TypeError for a wrong type);
/// a run that stops early raises SimulationError (`time`, `reason`,
/// `kind`).
#[pyfunction]
#[pyo3(signature = (*, max_record_bytes = Whole::of(MAX_RECORD_BYTES), live = None, **options),
       text_signature = "(*, max_record_bytes=4294967296, live=None, **options)")]
pub fn simulate(
    py: Python<'_>,
    max_record_bytes: Whole,
    live: Option<&Bound<'_, PyAny>>,
    options: Option<&Bound<'_, PyDict>>,
) -> PyResult<PyRun> {
    let max_record_bytes = max_record_bytes.get("max_record_bytes", 0, u64::MAX)?;
    let live = live_options(live)?;
    let Job { run, extras } = prepare(options)?;
    run.setup.options.validate(&run.setup.plant).map_err(Error::Parameter)?;
    check_record_memory([&run], max_record_bytes)?;
    let mut server = match live {
        Some(o) => {
            let server = LiveServer::start(&o).map_err(Error::Live)?;
            let line = format!("live view on ws://{}:{} (Foxglove: Open connection)\n", o.host, server.port());
            py.import("sys")?.getattr("stderr")?.call_method1("write", (line,))?;
            Some(server)
        }
        None => None,
    };
    let cancel = AtomicBool::new(false);
    // Ctrl-C: Python's handler only flags the signal; the progress hook runs it on the run's poll
    let ended = detach_interruptible(py, |stop| {
        run_job(run, server.as_mut(), &cancel, &mut |_| {
            if stop.check().is_err() {
                cancel.store(true, Ordering::Relaxed);
            }
        })
    });
    // the clients see the channels close, whatever the run's end
    drop(server);
    conclude(ended?, extras)
}

/// The live server's options from `simulate`'s `live` argument: None or
/// False (no server), True (the defaults), a port, or a dict of the "live"
/// option table's keys.
fn live_options(live: Option<&Bound<'_, PyAny>>) -> Result<Option<LiveConfig>, Error> {
    let Some(v) = live.filter(|v| !v.is_none()) else { return Ok(None) };
    let mut options = LiveConfig::default();
    if v.is_instance_of::<PyBool>() {
        if !v.is_truthy()? {
            return Ok(None);
        }
    } else if let Ok(d) = v.cast::<PyDict>() {
        set_all(&mut options, Some(d), |_, _| Ok(false))?;
    } else if v.is_instance_of::<PyInt>() {
        let port = LiveConfig::FIELDS.iter().find(|f| f.name == "port").expect("the live table has a port");
        options.set("port", given(port, v)?)?;
    } else {
        return Err(Error::ArgumentType {
            name: "live",
            message: format!(
                "expected None, a bool, a port (int) or a dict of live options, got {}",
                convert::kind_of(v)
            ),
        });
    }
    options.validate()?;
    Ok(Some(options))
}

/// Run many closed loops: in parallel Rust threads with the GIL released,
/// or on the workers of an executor.
///
/// `runs` is a sequence of option dicts, each taking the keywords of
/// `simulate`. Returns a list in the order of `runs`: a Run for each run that
/// finished, and in place of each one that did not, the exception instance
/// `simulate` would have raised (ValueError, TypeError, SimulationError,
/// or the exception of a Python controller) — nothing is raised for it, so
/// one failure loses no other result. Test with `isinstance(r,
/// BaseException)`.
///
/// With `executor=None`, the runs go to Rust threads in this process:
/// `threads` (int ≥ 1, None: the number of CPUs) bounds them; Ctrl-C stops
/// every run and raises KeyboardInterrupt; Python controllers work but
/// share the GIL, so they run one at a time; `max_record_bytes` bounds the
/// samples of all runs together, as in `simulate`: beyond it ValueError is
/// raised before any run starts.
///
/// With `executor` any `concurrent.futures.Executor` (a
/// `ProcessPoolExecutor`, Dask's `Client.get_executor()`, or anything with
/// its `submit`), each run is sent as its option dict (Python objects in it
/// are pickled: a Trajectory or controller object, or a module-level
/// function) and built and run by `simulate` on a worker, which must import
/// this `stewart` package; the Runs come back pickled, bit-identical to the
/// same runs in threads. `threads` must then be None, and
/// `max_record_bytes` bounds each run on its own. Ctrl-C cancels the runs
/// that have not started and raises KeyboardInterrupt (started ones finish
/// on their workers, unwaited).
///
/// `progress=True` shows the runs done on stderr: a tqdm bar when tqdm is
/// installed, a plain line otherwise.
#[pyfunction]
#[pyo3(signature = (runs, executor = None, threads = None, progress = false, max_record_bytes = Whole::of(MAX_RECORD_BYTES)),
       text_signature = "(runs, executor=None, threads=None, progress=False, max_record_bytes=4294967296)")]
pub fn simulate_many(
    py: Python<'_>,
    runs: &Bound<'_, PyAny>,
    executor: Option<&Bound<'_, PyAny>>,
    threads: Option<Whole>,
    progress: bool,
    max_record_bytes: Whole,
) -> PyResult<Vec<Py<PyAny>>> {
    if let Some(executor) = executor {
        if threads.is_some() {
            return Err(
                Error::argument("threads", "is given with an executor; the executor has its own workers").into()
            );
        }
        let max_record_bytes = max_record_bytes.get("max_record_bytes", 0, u64::MAX)?;
        let done = py.import("stewart._distribute")?.getattr("simulate_on")?.call1((
            runs,
            executor,
            progress,
            max_record_bytes,
        ))?;
        return done.extract();
    }
    let threads = Whole::optional(threads, "threads", 1u32, u32::MAX)?.map(|t| t as usize);
    let max_record_bytes = max_record_bytes.get("max_record_bytes", 0, u64::MAX)?;
    // options that fail to build keep their place as their exception
    let mut prepared: Vec<Result<Extras, PyErr>> = Vec::new();
    let mut jobs = Vec::new();
    for item in runs.try_iter()? {
        let item = item?;
        let job = match item.cast::<PyDict>() {
            Ok(d) => prepare(Some(d)).map_err(PyErr::from),
            Err(_) => Err(PyTypeError::new_err("each run must be a dict of simulate() options")),
        };
        prepared.push(job.map(|Job { run, extras }| {
            jobs.push(run);
            extras
        }));
    }
    check_record_memory(&jobs, max_record_bytes)?;
    let threads = threads.unwrap_or_else(batch::default_threads);
    let bar = match progress {
        true => Some(py.import("stewart._distribute")?.getattr("Progress")?.call1((prepared.len(),))?.unbind()),
        false => None,
    };
    // runs that failed to build are done already
    let built_failures = prepared.iter().filter(|p| p.is_err()).count();
    let cancel = AtomicBool::new(false);
    let mut shown = usize::MAX;
    // the calling thread watches for Ctrl-C while the workers run, and shows the progress
    let ended = detach_interruptible(py, |stop| {
        run_many_watched(jobs, threads, &cancel, &mut |ended| {
            if stop.check().is_err() {
                cancel.store(true, Ordering::Relaxed);
            }
            if let Some(bar) = &bar
                && ended != shown
            {
                shown = ended;
                // a failing bar must not stop the runs
                let _ = Python::attach(|py| bar.call_method1(py, "show", (ended + built_failures,)));
            }
        })
    });
    if let Some(bar) = &bar {
        bar.call_method0(py, "close")?;
    }
    let ended = ended?;
    let mut ended = ended.into_iter();
    let mut out = Vec::with_capacity(prepared.len());
    for p in prepared {
        let item: Py<PyAny> = match p {
            Err(e) => e.into_value(py).into_any(),
            Ok(extras) => {
                let result =
                    ended.next().unwrap_or_else(|| Err(BatchError::Panicked("a run produced no result".into())));
                match conclude(result, extras) {
                    Ok(run) => Py::new(py, run)?.into_any(),
                    Err(e) => e.into_value(py).into_any(),
                }
            }
        };
        out.push(item);
    }
    Ok(out)
}

/// The default of every `simulate` option, by name (the paper's run).
#[pyfunction]
pub fn default_options(py: Python<'_>) -> Result<Bound<'_, PyAny>, Error> {
    let v = serde_json::to_value(RunConfig::default()).map_err(|e| Error::Internal(e.to_string()))?;
    Ok(convert::json(py, &v)?)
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

    /// The position error as the controller sees it: `p_des` less the pose
    /// its law used (OEJF: forward kinematics through its own model's joint
    /// vectors; OS and the PID: the measured pose; JS works in leg space on
    /// the desired pose, so zero) [m], shape (N, 3). Under OEJF and OS equal
    /// to `position_error`, to FK's tolerance, without a kinematic model
    /// error.
    #[getter]
    fn estimated_position_error<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        self.series2(py, |r| v3(&r.estimated_position_error))
    }

    /// The orientation error as the controller sees it, a rotation vector in
    /// W [rad], shape (N, 3).
    #[getter]
    fn estimated_orientation_error<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        self.series2(py, |r| v3(&r.estimated_orientation_error))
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
    /// does (protobuf, through the Foxglove SDK): `/tf`
    /// (foxglove.FrameTransforms) and `/state` (state.State)
    /// at the record rate, `/scene` (foxglove.SceneUpdate) at the scene
    /// rate, and the metadata records `parameters` (every option and plant
    /// parameter) and `summary`. Written to `<path>.partial` and renamed
    /// when complete; the GIL is released. A file already at `path` is kept
    /// and FileExistsError raised, unless `overwrite` is true; then only a
    /// regular file is replaced: a directory (IsADirectoryError), a device, a
    /// named pipe, a symbolic link to one, or the run's `csv:` scenario file
    /// raises OSError before anything is written. Raises OSError if the file
    /// cannot be written,
    /// and KeyboardInterrupt on Ctrl-C (checked every 20 ms of wall time);
    /// then `path` keeps what it held and no partial file is left.
    #[pyo3(signature = (path, overwrite = false))]
    fn write_mcap(&self, py: Python<'_>, path: PathBuf, overwrite: bool) -> Result<(), Error> {
        let data = self.data.clone();
        let mut signal: Option<PyErr> = None;
        let written = py.detach(|| {
            write_run(
                Output { path: &path, existing: Existing::overwrite(overwrite) },
                &data.config,
                &data.plant,
                &data.run.records,
                &data.metrics,
                data.notes.clone(),
                &mut || {
                    // Ctrl-C: the file is abandoned (no partial file is left)
                    signal = Python::attach(|py| py.check_signals()).err();
                    signal.is_some()
                },
            )
        });
        match (written, signal) {
            (_, Some(e)) => Err(Error::Python(e)),
            (w, None) => w.map(|_| ()).map_err(Error::Output),
        }
    }

    /// `(type(self)._from_state, (state, records))`: the options, plant and
    /// timing as JSON text, the samples as bytes (72 little-endian floats
    /// each); the metrics are recomputed from them.
    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResult<(Bound<'py, PyAny>, (String, Bound<'py, PyBytes>))> {
        let py = slf.py();
        let d = &slf.get().data;
        let state = crate::pickle::dump("Run", &RunState::of(d))?;
        let records = PyBytes::new(py, &pack_records(&d.run.records));
        Ok((slf.get_type().getattr("_from_state")?, (state, records)))
    }

    /// Rebuild from the state of `__reduce__` (for pickle and copy).
    #[classmethod]
    fn _from_state(_cls: &Bound<'_, pyo3::types::PyType>, state: &str, records: &[u8]) -> Result<Self, Error> {
        let meta: RunState = crate::pickle::load("Run", state)?;
        Ok(Self { data: Arc::new(meta.finished(unpack_records(records)?)) })
    }

    /// The same samples (bit for bit), final state, options, plant and
    /// notes; the wall times, which differ between two runs of the same
    /// options, are not compared.
    fn __eq__(&self, other: &Self) -> bool {
        let deterministic = |d: &Finished| RunState { wall_time: 0.0, plant_time: 0.0, ..RunState::of(d) };
        let (a, b) = (&self.data, &other.data);
        crate::pickle::same(&deterministic(a), &deterministic(b))
            && pack_records(&a.run.records) == pack_records(&b.run.records)
    }

    /// The samples as a pandas DataFrame, one row per sample, indexed by
    /// `time_s`, one flat column per series with its unit in the name:
    /// `position_x_m` … `position_z_m`, `desired_position_*_m`,
    /// `position_error_*_m`, `quaternion_w` … `quaternion_z`,
    /// `desired_quaternion_*`, `orientation_error_*_rad`,
    /// `estimated_position_error_*_m`, `estimated_orientation_error_*_rad`
    /// (the errors as the controller sees them), per leg 1–6
    /// `leg_length_1_m`, `leg_speed_1_m_s`, `command_1_A` (`_V` for bose),
    /// `leg_force_1_N`, `cap_pressure_1_Pa`, `rod_pressure_1_Pa`,
    /// `cap_valve_flow_1_m3_s`, `rod_valve_flow_1_m3_s`, and
    /// `supply_flow_m3_s`, `power_W`, `saturated`. Needs pandas (`pip
    /// install 'stewart[pandas]'`; ImportError saying so otherwise).
    fn to_pandas<'py>(slf: &Bound<'py, Self>) -> PyResult<Bound<'py, PyAny>> {
        slf.py().import("stewart._tables")?.getattr("run_to_pandas")?.call1((slf,))
    }

    /// The samples as an xarray Dataset with dimensions `time` [s], `axis`
    /// (x, y, z), `component` (w, x, y, z), `leg` (1–6) and `chamber` (cap,
    /// rod): `position`, `desired_position`, `position_error`,
    /// `orientation_error`, `estimated_position_error`,
    /// `estimated_orientation_error` (time, axis); `quaternion`, `desired_quaternion`
    /// (time, component); `leg_length`, `leg_speed`, `command`,
    /// `leg_force` (time, leg); `pressure`, `valve_flow` (time, leg,
    /// chamber); `supply_flow`, `power`, `saturated` (time). Each variable
    /// has its `units` and `long_name` attributes; the Dataset's `options`
    /// and `summary` attributes are the JSON text of `options()` and
    /// `summary()`. Needs xarray (`pip install 'stewart[xarray]'`;
    /// ImportError saying so otherwise).
    fn to_xarray<'py>(slf: &Bound<'py, Self>) -> PyResult<Bound<'py, PyAny>> {
        slf.py().import("stewart._tables")?.getattr("run_to_xarray")?.call1((slf,))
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

/// Floats per record in a pickled Run: time, pose and desired pose (3 + 4
/// each), the two errors (3 each), four per-leg vectors, pressures and
/// flows (12 each), supply flow, power and the saturation flag (0 or 1),
/// the two errors as the controller estimates them (3 each).
const RECORD_FLOATS: usize = 78;

fn pack_records(records: &[Record]) -> Vec<u8> {
    let mut out = Vec::with_capacity(records.len() * RECORD_FLOATS * 8);
    for r in records {
        let mut push = |v: &[f64]| v.iter().for_each(|x| out.extend_from_slice(&x.to_le_bytes()));
        push(&[r.time]);
        push(r.pose.position.as_slice());
        push(&r.pose.quaternion_wxyz());
        push(r.desired.position.as_slice());
        push(&r.desired.quaternion_wxyz());
        push(r.position_error.as_slice());
        push(r.orientation_error.as_slice());
        push(r.leg_lengths.as_slice());
        push(r.leg_speeds.as_slice());
        push(r.currents.as_slice());
        push(r.leg_forces.as_slice());
        push(r.pressures.as_flattened());
        push(r.valve_flows.as_flattened());
        push(&[r.supply_flow, r.power, if r.saturated { 1.0 } else { 0.0 }]);
        push(r.estimated_position_error.as_slice());
        push(r.estimated_orientation_error.as_slice());
    }
    out
}

fn unpack_records(bytes: &[u8]) -> Result<Vec<Record>, Error> {
    let size = RECORD_FLOATS * 8;
    if bytes.len() % size != 0 {
        return Err(Error::argument(
            "records",
            format!("has {} bytes, not a whole number of {size}-byte records", bytes.len()),
        ));
    }
    let pose = |v: &[f64]| stewart_core::Pose {
        position: stewart_core::math::Vec3::new(v[0], v[1], v[2]),
        // the quaternion was unit when written: kept bit for bit, not normalised again
        orientation: nalgebra::UnitQuaternion::new_unchecked(nalgebra::Quaternion::new(v[3], v[4], v[5], v[6])),
    };
    let v3 = |v: &[f64]| stewart_core::math::Vec3::new(v[0], v[1], v[2]);
    let v6 = |v: &[f64]| stewart_core::math::Vec6::from_column_slice(v);
    let pairs = |v: &[f64]| -> [[f64; 2]; 6] { std::array::from_fn(|i| [v[2 * i], v[2 * i + 1]]) };
    Ok(bytes
        .chunks_exact(size)
        .map(|chunk| {
            let v: Vec<f64> =
                chunk.chunks_exact(8).map(|b| f64::from_le_bytes(b.try_into().expect("8 bytes"))).collect();
            Record {
                time: v[0],
                pose: pose(&v[1..8]),
                desired: pose(&v[8..15]),
                position_error: v3(&v[15..18]),
                orientation_error: v3(&v[18..21]),
                estimated_position_error: v3(&v[72..75]),
                estimated_orientation_error: v3(&v[75..78]),
                leg_lengths: v6(&v[21..27]),
                leg_speeds: v6(&v[27..33]),
                currents: v6(&v[33..39]),
                leg_forces: v6(&v[39..45]),
                pressures: pairs(&v[45..57]),
                valve_flows: pairs(&v[57..69]),
                supply_flow: v[69],
                power: v[70],
                saturated: v[71] != 0.0,
            }
        })
        .collect())
}

/// A pickled Run apart from its records: the options, the plant, the notes
/// and the loop's timing; the metrics are computed again from the records.
#[derive(serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct RunState {
    config: RunConfig,
    plant: Plant,
    notes: BTreeMap<String, String>,
    wall_time: f64,
    plant_time: f64,
    duration: f64,
    steps: u64,
    rejected_steps: u64,
    evaluations: u64,
    record_rate: f64,
    control_rate: Option<f64>,
    energy_in: f64,
    final_state: stewart_core::plant::State,
}

impl RunState {
    fn of(d: &Finished) -> Self {
        let r = &d.run;
        Self {
            config: d.config.clone(),
            plant: d.plant.clone(),
            notes: d.notes.clone(),
            wall_time: r.wall_time,
            plant_time: r.plant_time,
            duration: r.duration,
            steps: r.steps,
            rejected_steps: r.rejected_steps,
            evaluations: r.evaluations,
            record_rate: r.record_rate,
            control_rate: r.control_rate,
            energy_in: r.energy_in,
            final_state: r.final_state,
        }
    }

    fn finished(self, records: Vec<Record>) -> Finished {
        let run = Run {
            records,
            wall_time: self.wall_time,
            plant_time: self.plant_time,
            duration: self.duration,
            steps: self.steps,
            rejected_steps: self.rejected_steps,
            evaluations: self.evaluations,
            record_rate: self.record_rate,
            control_rate: self.control_rate,
            energy_in: self.energy_in,
            final_state: self.final_state,
        };
        let metrics = Metrics::of(&run, self.config.transient);
        Finished { config: self.config, plant: self.plant, run, metrics, notes: self.notes }
    }
}

/// Gain and phase arrays of a frequency response.
type GainPhase<'py> = (Bound<'py, PyArray1<f64>>, Bound<'py, PyArray1<f64>>);

/// The frequency response of one axis by sine tests (in parallel Rust
/// threads, the GIL released): `(gain, phase)`, arrays of shape (N,) for
/// the N `frequencies` [Hz].
///
/// Each test is the sine scenario along `axis` ("surge", "sway", "heave",
/// "roll", "pitch" or "yaw") with `amplitude` [m or rad] at one frequency,
/// run for `settle` [s] and then `periods` whole periods. Over the whole
/// periods at the end of the record after the settle time, the actual and
/// the desired motion along the axis (the displacement from the neutral
/// pose, or the component of the rotation vector `log(R R_home^T)`) are
/// each fitted by least squares with `c + a sin ωt + b cos ωt`; `gain` is
/// the ratio of the fitted amplitudes, `phase` [rad] the actual's phase
/// less the desired's (negative: a lag), unwrapped along `frequencies` in
/// the order given. The record rate is raised to 20 samples per period
/// where needed.
///
/// `options` are the keywords of `simulate` (its run table) but `axis`,
/// `scenario`, `duration`, `sine_amplitude` and `sine_frequency`, which the
/// tests set. `threads` (int ≥ 1, None: the number of CPUs) bounds the
/// threads. A bad option raises ValueError or TypeError, a test that stops
/// early SimulationError, Ctrl-C KeyboardInterrupt.
#[pyfunction]
#[pyo3(signature = (axis, frequencies, amplitude, *, settle = Real::of(1.0), periods = Whole::of(4), threads = None, **options),
       text_signature = "(axis, frequencies, amplitude, *, settle=1.0, periods=4, threads=None, **options)")]
#[allow(clippy::too_many_arguments)]
pub fn frequency_response<'py>(
    py: Python<'py>,
    axis: &str,
    frequencies: &Bound<'py, PyAny>,
    amplitude: Real,
    settle: Real,
    periods: Whole,
    threads: Option<Whole>,
    options: Option<&Bound<'py, PyDict>>,
) -> PyResult<GainPhase<'py>> {
    let frequencies = convert::floats("frequencies", frequencies)?;
    let tests = SineTests {
        settle: settle.get("settle")?,
        periods: periods.get("periods", 1u32, u32::MAX)?,
        ..SineTests::default()
    };
    let threads =
        Whole::optional(threads, "threads", 1u32, u32::MAX)?.map_or_else(batch::default_threads, |t| t as usize);
    let mut config = RunConfig::default();
    set_all(&mut config, options, |key, _| match key {
        key if set_by_the_sine_tests(key) => Err(Error::argument(
            "options",
            format!("{key} is set by the sine tests; give axis and amplitude as arguments"),
        )),
        _ => Ok(false),
    })?;
    config.axis = axis.to_string();
    config.sine_amplitude = amplitude.get("amplitude")?;
    let cancel = AtomicBool::new(false);
    let ended = detach_interruptible(py, |stop| {
        frequency::frequency_response(&config, &frequencies, &tests, threads, &cancel, &mut || {
            if stop.check().is_err() {
                cancel.store(true, Ordering::Relaxed);
            }
        })
    })?;
    let points = ended.map_err(|e| -> PyErr {
        match e {
            ResponseError::Setup(e) => Error::from(e).into(),
            ResponseError::Run { error: BatchError::Failed(failure), .. } => Error::from(failure.error).into(),
            ResponseError::Run { error: BatchError::Panicked(message), .. } => Error::Internal(message).into(),
            e => Error::Internal(e.to_string()).into(),
        }
    })?;
    let gain: Vec<f64> = points.iter().map(|p| p.gain).collect();
    let phase: Vec<f64> = points.iter().map(|p| p.phase_rad).collect();
    Ok((convert::array1(py, &gain), convert::array1(py, &phase)))
}

/// The closed loop linearised about its rest at neutral, along one axis:
/// `(gain, phase)` of its prediction `H(e^{jωT})`, arrays of shape (N,) for
/// the N `frequencies` [Hz], the phase unwrapped in the order given.
///
/// The map over one control period `T`, `x_{k+1} = Φ x_k + Γ r_k`, is taken
/// by central differences of the real period (the model-based controller's
/// update and the RK4 steps), `x` the plant's state and the controller's
/// memory, `r` the desired offset, speed and acceleration along `axis`
/// ("surge", "sway", "heave", "roll", "pitch" or "yaw"); see
/// docs/analysis.md, "The linearised closed loop", for the layout and where
/// it agrees with `frequency_response`. `options` are those of
/// `frequency_response` (the model-based controller only, at a rate in Hz).
/// A bad option raises ValueError or TypeError; so does a loop with no
/// steady response to predict (one that does not come to rest at neutral,
/// or is unstable about its rest: the compressible and paper laws at the
/// defaults).
#[pyfunction]
#[pyo3(signature = (axis, frequencies, **options), text_signature = "(axis, frequencies, **options)")]
pub fn linear_frequency_response<'py>(
    py: Python<'py>,
    axis: &str,
    frequencies: &Bound<'py, PyAny>,
    options: Option<&Bound<'py, PyDict>>,
) -> PyResult<GainPhase<'py>> {
    let frequencies = convert::floats("frequencies", frequencies)?;
    let mut config = RunConfig::default();
    set_all(&mut config, options, |key, _| match key {
        key if set_by_the_sine_tests(key) => Err(Error::argument(
            "options",
            format!("{key} has no part in the linear prediction (give the axis as an argument)"),
        )),
        _ => Ok(false),
    })?;
    config.axis = axis.to_string();
    let points = py.detach(|| frequency::linear_response(&config, &frequencies)).map_err(|e| -> PyErr {
        match e {
            ResponseError::Setup(e) => Error::from(e).into(),
            e @ ResponseError::NoPrediction(_) => PyValueError::new_err(e.to_string()),
            e => Error::Internal(e.to_string()).into(),
        }
    })?;
    let gain: Vec<f64> = points.iter().map(|p| p.gain).collect();
    let phase: Vec<f64> = points.iter().map(|p| p.phase_rad).collect();
    Ok((convert::array1(py, &gain), convert::array1(py, &phase)))
}

/// Whether the option `key` is one the sine tests set (their own, and the
/// axis and amplitude that are arguments here).
fn set_by_the_sine_tests(key: &str) -> bool {
    frequency::SET_BY_THE_TESTS.contains(&key) || key == "axis" || key == "sine_amplitude"
}

/// Register the functions and classes on the module.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyRun>()?;
    m.add_function(wrap_pyfunction!(frequency_response, m)?)?;
    m.add_function(wrap_pyfunction!(linear_frequency_response, m)?)?;
    m.add_function(wrap_pyfunction!(simulate, m)?)?;
    m.add_function(wrap_pyfunction!(simulate_many, m)?)?;
    m.add_function(wrap_pyfunction!(default_options, m)?)?;
    Ok(())
}
