//! The one place where Rust errors become Python exceptions.
//!
//! Every `#[pymethods]` function returns `Result<T, Error>`; `?` turns a
//! core error or a `PyErr` into [`Error`], and pyo3 turns [`Error`] into the
//! Python exception through `From<Error> for PyErr` below.
//!
//! | Rust                                   | Python                                  |
//! |----------------------------------------|-----------------------------------------|
//! | `ParameterError`                       | `ValueError`                            |
//! | bad argument (shape, non-finite value) | `ValueError`                            |
//! | argument that is not numeric (None, a bool or text for a number, None for an array) | `TypeError` (`name: expected a number, got None`) |
//! | integer argument out of its range      | `ValueError` naming the argument and the range |
//! | option of the wrong type               | `TypeError`                             |
//! | unknown option keyword                 | `ValueError`                            |
//! | `FkError::NotConverged`                | `stewart.ConvergenceError`              |
//! | `FkError::Singular`                    | `stewart.SingularityError`              |
//! | `FkError::InvalidLength/Unreachable/InvalidGuess` | `ValueError`                 |
//! | `FkError::OtherAssembly`               | `stewart.StewartError`                  |
//! | `LimitError`                           | `stewart.LimitError`                    |
//! | `SimulationError::Parameter`           | `ValueError`                            |
//! | `SetupError` (building a run)          | as its source: `ParameterError`, `DataError` (`ValueError`), a failed read (`OSError`), `EquilibriumError` |
//! | `SimulationError::Control`             | `stewart.SimulationError` (`kind = "control"`, `__cause__` the FK error) |
//! | `SimulationError::Diverged`            | `stewart.SimulationError` (`kind = "diverged"`) |
//! | `SimulationError::Scenario`            | `stewart.SimulationError` (`kind = "scenario"`) |
//! | `SimulationError::Output`              | `stewart.SimulationError` (`kind = "output"`, `__cause__` the OSError) |
//! | `SimulationError::Step`                | `stewart.SimulationError` (`kind = "step"`: the adaptive integrator's step fell below its minimum or was rejected too often) |
//! | `SimulationError::Interrupted`         | `KeyboardInterrupt`                     |
//! | `ControlError::Singular`               | `stewart.SingularityError`              |
//! | `ControlError::External`               | `stewart.StewartError`                  |
//! | `DesignError::Parameter`               | `ValueError`                            |
//! | `DesignError::Singular`                | `stewart.SingularityError`              |
//! | `DesignError/IdentifyError::Interrupted`, `FkBatchError::Interrupted` | `KeyboardInterrupt` (the signal handler's own exception when a signal stopped the call) |
//! | `IdentifyError::Parameter/TooFewData/TooFewDistinct/RankDeficient/NonFinite` | `ValueError`  |
//! | `IdentifyError::Data`, `DataError`     | `ValueError` (`file:line:column: what`) |
//! | `IdentifyError::Solver`                | `stewart.StewartError`                  |
//! | `EquilibriumError::Singular`           | `stewart.SingularityError`              |
//! | `EquilibriumError::Unreachable`        | `ValueError`                            |
//! | reading a file failed                  | `OSError` (e.g. `FileNotFoundError`, with `filename`); `ValueError` for a file that is not UTF-8 text |
//! | writing a file failed (`OutputError`)  | `OSError` with errno and filename (e.g. ENOSPC for a full disk; `FileExistsError` for a file kept without `overwrite=True`) |
//! | the live server cannot start (`LiveError`: a port in use, a bad address) | `OSError` |
//! | a panic caught at the boundary         | `stewart.StewartError`                  |

use pyo3::exceptions::{
    PyBaseException, PyException, PyFileExistsError, PyKeyboardInterrupt, PyOSError, PyTypeError, PyValueError,
};
use pyo3::prelude::*;
use stewart_core::control::ControlError;
use stewart_core::design::DesignError;
use stewart_core::design::identify::IdentifyError;
use stewart_core::plant::EquilibriumError;
use stewart_core::{DataError, FkError, JointEnd, LimitError as CoreLimitError, ParameterError};
use stewart_sim::SimulationError as CoreSimulationError;
use stewart_sim::config::SetupError;
use stewart_sim::live::LiveError;
use stewart_sim::mcap_out::OutputError;

pyo3::create_exception!(
    stewart,
    StewartError,
    PyException,
    "Base class of the errors raised by stewart's algorithms (bad arguments raise ValueError)."
);
pyo3::create_exception!(
    stewart,
    ConvergenceError,
    StewartError,
    "Forward kinematics did not converge; attributes `iterations` (int) and `residual` (largest |length residual| [m])."
);
pyo3::create_exception!(
    stewart,
    SingularityError,
    StewartError,
    "Forward kinematics met a singular Jacobian; attributes `iterations` (int) and `pivot_ratio` (LU pivot ratio, inf when a pivot vanished)."
);
pyo3::create_exception!(
    stewart,
    LimitError,
    StewartError,
    "A pose breaks a mechanical limit; attributes `leg` (the array index 0..5 of the leg that messages call L1..L6), `kind` ('stroke', 'base_joint' or 'platform_joint'), `value` (length [m] or angle [rad]) and `bounds` ((lower, upper), same unit)."
);

pyo3::create_exception!(
    stewart,
    SimulationError,
    StewartError,
    "A closed-loop run stopped early; attributes `time` (simulated time of the failure [s]), `reason` (what went wrong) and `kind` ('control': the controller failed, with the forward-kinematics error as `__cause__` when FK failed; 'diverged': the plant state became non-finite; 'output': a sink failed; 'step': the adaptive integrator's step fell below its minimum or was rejected too often; 'scenario': the desired motion became non-finite, its amplitude, step, frequency or file values out of range)."
);

/// Register the exception classes on the module.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("StewartError", py.get_type::<StewartError>())?;
    m.add("ConvergenceError", py.get_type::<ConvergenceError>())?;
    m.add("SingularityError", py.get_type::<SingularityError>())?;
    m.add("LimitError", py.get_type::<LimitError>())?;
    m.add("SimulationError", py.get_type::<SimulationError>())?;
    Ok(())
}

/// Every error a binding function can return.
#[derive(Debug)]
pub enum Error {
    /// a model or an option failed validation in the core
    Parameter(ParameterError),
    /// forward kinematics failed
    Fk(FkError),
    /// a pose breaks a limit
    Limit(CoreLimitError),
    /// an argument has the wrong shape or a bad value
    Argument { name: &'static str, message: String },
    /// an argument (or an option) of the wrong type
    ArgumentType { name: &'static str, message: String },
    /// a keyword that names no option
    Unknown(String),
    /// a controller or an analysis met a singular Jacobian
    Singular(String),
    /// the data given cannot be read or fitted (too few points, a malformed file)
    Data(String),
    /// an algorithm stopped without an answer (a solver's status, a caller's controller)
    Failed(String),
    /// a file could not be read
    Read { path: String, error: std::io::Error },
    /// a closed-loop run stopped
    Simulation(CoreSimulationError),
    /// a file could not be written
    Output(OutputError),
    /// the live server could not start
    Live(LiveError),
    /// a panic caught at the boundary (a bug)
    Internal(String),
    /// already a Python exception
    Python(PyErr),
}

impl Error {
    pub fn argument(name: &'static str, message: impl Into<String>) -> Self {
        Self::Argument { name, message: message.into() }
    }

    /// The error prefixed with the file its data came from (`path: ...`).
    pub fn in_file(self, path: &str) -> Self {
        match self {
            Self::Parameter(p) => Self::Data(format!("{path}: {p}")),
            Self::Data(m) => Self::Data(format!("{path}: {m}")),
            Self::Failed(m) => Self::Failed(format!("{path}: {m}")),
            other => other,
        }
    }
}

impl From<ParameterError> for Error {
    fn from(e: ParameterError) -> Self {
        Self::Parameter(e)
    }
}

impl From<FkError> for Error {
    fn from(e: FkError) -> Self {
        Self::Fk(e)
    }
}

impl From<CoreLimitError> for Error {
    fn from(e: CoreLimitError) -> Self {
        Self::Limit(e)
    }
}

impl From<CoreSimulationError> for Error {
    fn from(e: CoreSimulationError) -> Self {
        match e {
            CoreSimulationError::Parameter(p) => Self::Parameter(p),
            CoreSimulationError::Setup(s) => s.into(),
            other => Self::Simulation(other),
        }
    }
}

impl From<SetupError> for Error {
    fn from(e: SetupError) -> Self {
        match e {
            SetupError::Parameter(p) => Self::Parameter(p),
            SetupError::Read { path, source } => Self::Read { path: path.display().to_string(), error: source },
            SetupError::Data(d) => d.into(),
            SetupError::Equilibrium(q) => q.into(),
            other => Self::Failed(other.to_string()),
        }
    }
}

impl From<ControlError> for Error {
    fn from(e: ControlError) -> Self {
        match e {
            ControlError::Fk(fk) => Self::Fk(fk),
            ControlError::Singular => Self::Singular(e.to_string()),
            other => Self::Failed(other.to_string()),
        }
    }
}

impl From<DesignError> for Error {
    fn from(e: DesignError) -> Self {
        match e {
            DesignError::Parameter(p) => Self::Parameter(p),
            DesignError::Singular { .. } => Self::Singular(e.to_string()),
            DesignError::Interrupted(_) => Self::Python(PyKeyboardInterrupt::new_err(e.to_string())),
            other => Self::Failed(other.to_string()),
        }
    }
}

impl From<IdentifyError> for Error {
    fn from(e: IdentifyError) -> Self {
        match e {
            IdentifyError::Parameter(p) => Self::Parameter(p),
            IdentifyError::TooFewData { .. }
            | IdentifyError::TooFewDistinct { .. }
            | IdentifyError::RankDeficient { .. }
            | IdentifyError::NonFinite { .. }
            | IdentifyError::Data(_) => Self::Data(e.to_string()),
            IdentifyError::Interrupted(_) => Self::Python(PyKeyboardInterrupt::new_err(e.to_string())),
            other => Self::Failed(other.to_string()),
        }
    }
}

impl From<DataError> for Error {
    fn from(e: DataError) -> Self {
        Self::Data(e.to_string())
    }
}

impl From<EquilibriumError> for Error {
    fn from(e: EquilibriumError) -> Self {
        match e {
            EquilibriumError::Singular { .. } => Self::Singular(e.to_string()),
            other => Self::Data(other.to_string()),
        }
    }
}

impl From<PyErr> for Error {
    fn from(e: PyErr) -> Self {
        Self::Python(e)
    }
}

/// The exception `err` with attributes set on its instance by `set`.
fn annotate(err: PyErr, set: impl FnOnce(&Bound<'_, PyBaseException>) -> PyResult<()>) -> PyErr {
    Python::attach(|py| match set(err.value(py)) {
        Ok(()) => err,
        Err(e) => e,
    })
}

/// The OSError of a failed read or write: `OSError(errno, strerror, filename)`
/// picks the subclass (`FileNotFoundError`, ...) by errno. Without an errno,
/// data that is not text (invalid UTF-8) is a bad file, a `ValueError`.
fn os_error(path: &str, error: &std::io::Error, doing: &str) -> PyErr {
    match error.raw_os_error() {
        Some(errno) => {
            let text = error.to_string();
            let strerror = text.strip_suffix(&format!(" (os error {errno})")).unwrap_or(&text).to_string();
            PyOSError::new_err((errno, strerror, path.to_string()))
        }
        None if error.kind() == std::io::ErrorKind::InvalidData => {
            PyValueError::new_err(format!("{path}: {doing}: {error}"))
        }
        None => PyOSError::new_err(format!("{path}: {doing}: {error}")),
    }
}

/// `stewart.SimulationError` with its attributes, and the cause when known.
fn simulation_error(e: CoreSimulationError) -> PyErr {
    let message = e.to_string();
    let time = e.time();
    let (kind, reason, cause) = match e {
        CoreSimulationError::Parameter(p) => return PyValueError::new_err(p.to_string()),
        CoreSimulationError::Setup(s) => return Error::from(s).into(),
        CoreSimulationError::Interrupted { .. } => return PyKeyboardInterrupt::new_err(message),
        CoreSimulationError::Control { source, .. } => {
            let reason = source.to_string();
            let cause = match source {
                ControlError::Fk(fk) => Some(PyErr::from(Error::Fk(fk))),
                _ => None,
            };
            ("control", reason, cause)
        }
        CoreSimulationError::Diverged { .. } => ("diverged", "the plant state became non-finite".into(), None),
        CoreSimulationError::Output { source, .. } => {
            ("output", source.to_string(), Some(Error::Output(source).into()))
        }
        CoreSimulationError::Step(_) => ("step", message.clone(), None),
        CoreSimulationError::Scenario { .. } => ("scenario", message.clone(), None),
        _ => ("other", message.clone(), None),
    };
    let err = annotate(SimulationError::new_err(message), |v| {
        v.setattr("time", time)?;
        v.setattr("reason", reason)?;
        v.setattr("kind", kind)
    });
    if let Some(c) = cause {
        Python::attach(|py| err.set_cause(py, Some(c)));
    }
    err
}

impl From<Error> for PyErr {
    fn from(e: Error) -> PyErr {
        match e {
            Error::Simulation(e) => simulation_error(e),
            Error::Output(e) if e.already_exists() => PyFileExistsError::new_err((
                e.source.raw_os_error().unwrap_or(17),
                match &e.kept {
                    Some(kept) => format!(
                        "exists (it appeared while the file was written); the finished file is kept as {}",
                        kept.display()
                    ),
                    None => "exists; pass overwrite=True to replace it".into(),
                },
                e.path.display().to_string(),
            )),
            Error::Output(e) => os_error(&e.path.display().to_string(), &e.source, &format!("cannot {}", e.action)),
            Error::Singular(message) => SingularityError::new_err(message),
            Error::Data(message) | Error::Unknown(message) => PyValueError::new_err(message),
            Error::Failed(message) => StewartError::new_err(message),
            Error::Read { path, error } => os_error(&path, &error, "cannot read"),
            Error::Live(e) => PyOSError::new_err(e.to_string()),
            Error::Internal(message) => StewartError::new_err(format!("internal error (please report): {message}")),
            Error::Parameter(e) => PyValueError::new_err(e.to_string()),
            Error::Argument { name, message } => PyValueError::new_err(format!("{name}: {message}")),
            Error::ArgumentType { name, message } => PyTypeError::new_err(format!("{name}: {message}")),
            Error::Python(e) => e,
            Error::Fk(fk) => {
                let message = fk.to_string();
                match fk {
                    FkError::NotConverged { iterations, residual } => {
                        annotate(ConvergenceError::new_err(message), |v| {
                            v.setattr("iterations", iterations)?;
                            v.setattr("residual", residual)
                        })
                    }
                    FkError::Singular { iterations, condition } => annotate(SingularityError::new_err(message), |v| {
                        v.setattr("iterations", iterations)?;
                        v.setattr("pivot_ratio", condition)
                    }),
                    FkError::InvalidLength { .. } | FkError::Unreachable { .. } | FkError::InvalidGuess => {
                        PyValueError::new_err(message)
                    }
                    _ => StewartError::new_err(message),
                }
            }
            Error::Limit(limit) => {
                let message = limit.to_string();
                let (leg, kind, value, bounds) = match limit {
                    CoreLimitError::Stroke { leg, length, min, max } => (leg, "stroke", length, (min, max)),
                    CoreLimitError::Joint { leg, end: JointEnd::Base, angle, limit } => {
                        (leg, "base_joint", angle, (0.0, limit))
                    }
                    CoreLimitError::Joint { leg, end: JointEnd::Platform, angle, limit } => {
                        (leg, "platform_joint", angle, (0.0, limit))
                    }
                    _ => return StewartError::new_err(message),
                };
                annotate(LimitError::new_err(message), |v| {
                    v.setattr("leg", leg)?;
                    v.setattr("kind", kind)?;
                    v.setattr("value", value)?;
                    v.setattr("bounds", bounds)
                })
            }
        }
    }
}
