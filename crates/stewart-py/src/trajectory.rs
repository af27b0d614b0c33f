//! `stewart.Trajectory` and `stewart.DesiredMotion`, wrapping
//! `stewart_core::trajectory` ([D&P] eq. 23, [Bose] §VI basic motions,
//! steps, sines, timed poses).

use crate::convert::{self, Real};
use crate::errors::Error;
use crate::pose::PyPose;
use numpy::PyArray1;
use pyo3::prelude::*;
use stewart_core::trajectory::{Axis, DesiredMotion, Envelope, PaperTrajectory, Sine, Step, TimedPoses, Trajectory};
use stewart_core::{ParameterError, Pose};

/// A desired-motion source: pose, twist and accelerations (all in W) at any
/// time. Motions are offsets from a home pose (usually
/// `plant.geometry.neutral`). Build one with the static methods; pass it to
/// `simulate(scenario=...)` or sample it with `sample(t)`.
#[pyclass(module = "stewart", name = "Trajectory", frozen, from_py_object)]
#[derive(Clone, Debug)]
pub struct PyTrajectory {
    pub inner: Trajectory,
}

/// Desired pose and its first two derivatives at one time.
#[pyclass(module = "stewart", name = "DesiredMotion", frozen, from_py_object)]
#[derive(Clone, Copy, Debug)]
pub struct PyDesiredMotion {
    pub inner: DesiredMotion,
}

fn axis(name: &str) -> Result<Axis, Error> {
    Axis::from_name(name)
        .ok_or_else(|| Error::argument("axis", format!("is {name:?}; expected surge, sway, heave, roll, pitch or yaw")))
}

fn finite(name: &'static str, v: f64) -> Result<f64, Error> {
    convert::require_finite(name, &[v])?;
    Ok(v)
}

#[pymethods]
impl PyTrajectory {
    /// [D&P] eq. 23 about `home`: x = 0.2 sin(2π f1 t), y = 0.1 cos(2π f1 t),
    /// z = z0 + 0.1 sin(2π f1 t) [m]; Z-Y-Z angles p = 10° cos(2π f2 t),
    /// q = r = 30° sin(2π f2 t); f1 = 0.6 Hz, f2 = 0.3 Hz.
    #[staticmethod]
    fn paper(home: PyPose) -> Self {
        Self { inner: Trajectory::Paper(PaperTrajectory::new(home.inner)) }
    }

    /// A [Bose] §VI basic motion: from `home` to the envelope limit along
    /// `axis` ("surge", "sway", "heave" [m]; "roll", "pitch", "yaw" [rad]:
    /// 0.05, 0.05, 0.15 m and 10°), with a trapezoidal speed profile
    /// (0.3 m/s, 3 m/s²; 20 °/s, 200 °/s²) starting at `start` [s].
    #[staticmethod]
    #[pyo3(signature = (home, axis, start = Real::of(0.0)), text_signature = "(home, axis, start=0.0)")]
    fn basic(home: PyPose, axis: &str, start: Real) -> Result<Self, Error> {
        let start = finite("start", start.get("start")?)?;
        let m = Envelope::default().basic_motion(home.inner, self::axis(axis)?, start);
        Ok(Self { inner: Trajectory::Basic(m) })
    }

    /// A step of `size` [m or rad] along `axis` at time `at` [s]; the
    /// desired rates are zero. `size` is within ±1e9 (ValueError otherwise).
    #[staticmethod]
    fn step(home: PyPose, axis: &str, size: Real, at: Real) -> Result<Self, Error> {
        let s = Step::new(home.inner, self::axis(axis)?, size.get("size")?, at.get("at")?)?;
        Ok(Self { inner: Trajectory::Step(s) })
    }

    /// `amplitude · sin(2π frequency t)` along `axis` [m or rad, Hz]. The
    /// amplitude and the peak speed and acceleration are within ±1e9
    /// (ValueError otherwise).
    #[staticmethod]
    fn sine(home: PyPose, axis: &str, amplitude: Real, frequency: Real) -> Result<Self, Error> {
        let s = Sine::new(home.inner, self::axis(axis)?, amplitude.get("amplitude")?, frequency.get("frequency")?)?;
        Ok(Self { inner: Trajectory::Sine(s) })
    }

    /// Timed poses: `times` (N,) [s] strictly increasing (N ≥ 2),
    /// `positions` (N, 3) [m], `quaternions` (N, 4) unit (w, x, y, z).
    /// Interpolated (position by cubic Hermite with Catmull–Rom tangents,
    /// orientation by slerp) and held at the ends. Bad samples raise
    /// ValueError naming the index.
    #[staticmethod]
    fn timed_poses(
        times: &Bound<'_, PyAny>,
        positions: &Bound<'_, PyAny>,
        quaternions: &Bound<'_, PyAny>,
    ) -> Result<Self, Error> {
        let t = convert::floats("times", times)?;
        let n = t.len();
        let p = convert::rows::<3>("positions", positions, Some(n))?;
        let q = convert::rows::<4>("quaternions", quaternions, Some(n))?;
        let poses = p
            .iter()
            .zip(&q)
            .enumerate()
            .map(|(k, (p, q))| {
                Pose::from_wxyz(*p, *q)
                    .map_err(|e| ParameterError::new(format!("poses[{k}].{}", e.field), e.value, e.reason))
            })
            .collect::<Result<Vec<_>, _>>()?;
        Ok(Self { inner: Trajectory::Samples(TimedPoses::new(t, poses)?) })
    }

    /// Hold `pose` for ever.
    #[staticmethod]
    fn hold(pose: PyPose) -> Self {
        Self { inner: Trajectory::Hold(pose.inner) }
    }

    /// The desired motion at time `t` [s]; a non-finite `t` raises
    /// ValueError naming `t`.
    fn sample(&self, t: Real) -> Result<PyDesiredMotion, Error> {
        Ok(PyDesiredMotion { inner: self.inner.try_sample(t.get("t")?)? })
    }

    /// `(type(self)._from_state, (state,))`: the parameters as JSON text.
    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResult<(Bound<'py, PyAny>, (String,))> {
        crate::pickle::reduce(slf.as_any(), "Trajectory", &slf.get().inner)
    }

    /// Rebuild, validated, from the state of `__reduce__` (for pickle and copy).
    #[classmethod]
    fn _from_state(_cls: &Bound<'_, pyo3::types::PyType>, state: &str) -> Result<Self, Error> {
        Ok(Self { inner: crate::pickle::load("Trajectory", state)? })
    }

    /// Equal parameters and state, bit for bit.
    fn __eq__(&self, other: &Self) -> bool {
        crate::pickle::same(&self.inner, &other.inner)
    }

    pub fn __repr__(&self) -> String {
        let kind = match &self.inner {
            Trajectory::Paper(_) => "paper".to_string(),
            Trajectory::Basic(b) => format!("basic {}", b.axis.name()),
            Trajectory::Step(s) => format!("step {}", s.axis.name()),
            Trajectory::Sine(s) => format!("sine {}", s.axis.name()),
            Trajectory::Samples(s) => format!("timed poses to {} s", s.end_time()),
            Trajectory::Hold(_) => "hold".to_string(),
        };
        format!("Trajectory({kind})")
    }
}

#[pymethods]
impl PyDesiredMotion {
    /// Desired pose.
    #[getter]
    fn pose(&self) -> PyPose {
        self.inner.pose.into()
    }

    /// Desired twist `[v, ω]` [m/s, rad/s] in W, shape (6,).
    #[getter]
    fn twist<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        convert::vec6(py, &self.inner.twist.to_vec6())
    }

    /// Desired `v̇` [m/s²] in W, shape (3,).
    #[getter]
    fn linear_acceleration<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        convert::vec3(py, &self.inner.linear_acceleration)
    }

    /// Desired `ω̇` [rad/s²] in W, shape (3,).
    #[getter]
    fn angular_acceleration<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        convert::vec3(py, &self.inner.angular_acceleration)
    }

    /// `(type(self)._from_state, (state,))`: the parameters as JSON text.
    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResult<(Bound<'py, PyAny>, (String,))> {
        crate::pickle::reduce(slf.as_any(), "DesiredMotion", &slf.get().inner)
    }

    /// Rebuild, validated, from the state of `__reduce__` (for pickle and copy).
    #[classmethod]
    fn _from_state(_cls: &Bound<'_, pyo3::types::PyType>, state: &str) -> Result<Self, Error> {
        Ok(Self { inner: crate::pickle::load("DesiredMotion", state)? })
    }

    /// Equal parameters and state, bit for bit.
    fn __eq__(&self, other: &Self) -> bool {
        crate::pickle::same(&self.inner, &other.inner)
    }

    fn __repr__(&self) -> String {
        format!(
            "DesiredMotion(pose={}, twist={:?})",
            PyPose::from(self.inner.pose).repr(),
            self.inner.twist.to_vec6().as_slice()
        )
    }
}

/// Register the classes on the module.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyTrajectory>()?;
    m.add_class::<PyDesiredMotion>()?;
    Ok(())
}
