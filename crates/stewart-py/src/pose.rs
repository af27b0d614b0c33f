//! `stewart.Pose`: a wrapper of the core's `Pose`.

use crate::convert;
use crate::errors::Error;
use numpy::{PyArray1, PyArray2};
use pyo3::prelude::*;
use stewart_core::Pose;
use stewart_core::math::Vec3;

/// Pose of the platform: position of its centre of mass in the world frame
/// W [m] and orientation as a unit quaternion (w, x, y, z) rotating platform
/// coordinates into W. Immutable.
///
/// `Pose(position, quaternion=(1, 0, 0, 0))`: `position` has shape (3,);
/// `quaternion` (4,) in (w, x, y, z) order must be finite and within 1e-6 of
/// unit norm (it is then normalised); anything else raises ValueError.
#[pyclass(module = "stewart", name = "Pose", frozen, eq, from_py_object)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PyPose {
    pub inner: Pose,
}

impl PyPose {
    /// `Pose(position=[…], quaternion=[…])`, exact (shortest round-trip floats).
    pub fn repr(&self) -> String {
        format!(
            "Pose(position={}, quaternion={})",
            list(self.inner.position.as_slice()),
            list(&self.inner.quaternion_wxyz())
        )
    }
}

impl From<Pose> for PyPose {
    fn from(inner: Pose) -> Self {
        Self { inner }
    }
}

fn list(values: &[f64]) -> String {
    let parts: Vec<String> = values.iter().map(|v| format!("{v:?}")).collect();
    format!("[{}]", parts.join(", "))
}

#[pymethods]
impl PyPose {
    #[new]
    #[pyo3(signature = (position, quaternion = None))]
    fn new(position: &Bound<'_, PyAny>, quaternion: Option<&Bound<'_, PyAny>>) -> Result<Self, Error> {
        let p = convert::vector::<3>("position", position)?;
        let q = match quaternion {
            Some(q) => convert::vector::<4>("quaternion", q)?,
            None => [1.0, 0.0, 0.0, 0.0],
        };
        Ok(Pose::from_wxyz(p, q)?.into())
    }

    /// Pose from Z-Y-Z Euler angles `[p, q, r]` [rad]:
    /// `R = Rz(p)·Ry(q)·Rz(r)` ([D&P] eq. C.2).
    #[staticmethod]
    fn from_euler_zyz(position: &Bound<'_, PyAny>, angles: &Bound<'_, PyAny>) -> Result<Self, Error> {
        let p = convert::finite_vector::<3>("position", position)?;
        let a = convert::finite_vector::<3>("angles", angles)?;
        Ok(Pose::from_euler_zyz(Vec3::from(p), a).into())
    }

    /// Pose from roll-pitch-yaw `[roll, pitch, yaw]` [rad]:
    /// `R = Rx(roll)·Ry(pitch)·Rz(yaw)` ([Bose] eq. 5).
    #[staticmethod]
    fn from_rpy(position: &Bound<'_, PyAny>, angles: &Bound<'_, PyAny>) -> Result<Self, Error> {
        let p = convert::finite_vector::<3>("position", position)?;
        let a = convert::finite_vector::<3>("angles", angles)?;
        Ok(Pose::from_rpy(Vec3::from(p), a).into())
    }

    /// Centre-of-mass position in W [m], shape (3,).
    #[getter]
    fn position<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        convert::array1(py, self.inner.position.as_slice())
    }

    /// Unit quaternion (w, x, y, z), shape (4,).
    #[getter]
    fn quaternion<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        convert::array1(py, &self.inner.quaternion_wxyz())
    }

    /// Rotation matrix R (platform → world), shape (3, 3).
    fn rotation_matrix<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        convert::mat3(py, &self.inner.rotation_matrix())
    }

    /// Z-Y-Z Euler angles `[p, q, r]` [rad], shape (3,).
    ///
    /// Without `previous`: the principal branch q ∈ [0, π], p, r ∈ (−π, π];
    /// at q = 0 (or π) the whole rotation about z goes into p and r = 0.
    /// With `previous` (the angles of the preceding sample): of the two
    /// equivalent branches (p, q, r) and (p + π, −q, r + π), each unwrapped to
    /// within π of `previous`, the closer one, so a trajectory whose q changes
    /// sign stays continuous.
    #[pyo3(signature = (previous = None))]
    fn to_euler_zyz<'py>(
        &self,
        py: Python<'py>,
        previous: Option<&Bound<'py, PyAny>>,
    ) -> Result<Bound<'py, PyArray1<f64>>, Error> {
        let previous = previous.map(|p| convert::finite_vector::<3>("previous", p)).transpose()?;
        Ok(convert::array1(py, &self.inner.to_euler_zyz(previous)))
    }

    /// Roll-pitch-yaw `[roll, pitch, yaw]` [rad], shape (3,), with
    /// pitch ∈ [−π/2, π/2]; at |pitch| = π/2 the rotation about the common
    /// axis goes into yaw.
    fn to_rpy<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        convert::array1(py, &self.inner.to_rpy())
    }

    /// `(type(self)._from_state, (state,))`: the parameters as JSON text.
    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResult<(Bound<'py, PyAny>, (String,))> {
        crate::pickle::reduce(slf.as_any(), "Pose", &slf.get().inner)
    }

    /// Rebuild, validated, from the state of `__reduce__` (for pickle and copy).
    #[classmethod]
    fn _from_state(_cls: &Bound<'_, pyo3::types::PyType>, state: &str) -> Result<Self, Error> {
        Ok(Self { inner: crate::pickle::load("Pose", state)? })
    }

    fn __repr__(&self) -> String {
        self.repr()
    }
}
