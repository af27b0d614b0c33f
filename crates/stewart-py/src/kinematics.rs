//! `stewart.Geometry` and its kinematics (docs/model.md §4), wrapping
//! `stewart_core::kinematics`.

use crate::convert::{self, Real, Whole};
use crate::errors::Error;
use crate::interrupt::detach_interruptible;
use crate::pose::PyPose;
use numpy::{PyArray1, PyArray2};
use pyo3::exceptions::PyKeyboardInterrupt;
use pyo3::prelude::*;
use pyo3::types::PyTuple;
use stewart_core::kinematics::{FkBatchError, forward_kinematics_many};
use stewart_core::math::Vec6;
use stewart_core::{FkOptions, FkSolution, Geometry, JointLimits, Pose, Twist, kinematics};

/// Validated, immutable joint layout of a six-leg platform.
///
/// `Geometry(base_joints, platform_joints, min_length, stroke, neutral=None,
/// joint_limits=None)`:
///
/// - `base_joints`: (6, 3) joint positions `a_i` in the world frame W [m];
/// - `platform_joints`: (6, 3) joint positions `b_i` in the platform frame P
///   (origin at the centre of mass) [m];
/// - `min_length`: leg length with the piston fully retracted [m];
/// - `stroke`: piston stroke [m];
/// - `neutral`: the home Pose (cold start of forward kinematics, reference of
///   the joint angles); None places the platform level above the base where
///   the mean leg length is mid-stroke;
/// - `joint_limits`: (base, platform) largest joint angles [rad], or None.
///
/// An invalid layout (coincident or non-finite joints, non-positive lengths,
/// a singular layout) raises ValueError naming the field and value.
#[pyclass(module = "stewart", name = "Geometry", frozen, eq, from_py_object)]
#[derive(Clone, Debug, PartialEq)]
pub struct PyGeometry {
    pub inner: Geometry,
}

/// A converged forward-kinematics solution and how it was reached.
#[pyclass(module = "stewart", name = "FkSolution", frozen, from_py_object)]
#[derive(Clone, Debug)]
pub struct PyFkSolution {
    /// The pose that realises the lengths.
    #[pyo3(get)]
    pose: PyPose,
    /// Newton updates taken.
    #[pyo3(get)]
    iterations: u32,
    /// Largest |length residual| at `pose` [m].
    #[pyo3(get)]
    residual: f64,
    /// LU pivot ratio of the last Jacobian factorised: a cheap conditioning
    /// indicator (NaN when no factorisation was needed); see
    /// `Geometry.condition_number` for the 2-norm value.
    #[pyo3(get)]
    pivot_ratio: f64,
}

impl From<FkSolution> for PyFkSolution {
    fn from(s: FkSolution) -> Self {
        Self { pose: s.pose.into(), iterations: s.iterations, residual: s.residual, pivot_ratio: s.pivot_ratio }
    }
}

#[pymethods]
impl PyFkSolution {
    /// `(type(self)._from_state, (pose, iterations, residual, pivot_ratio))`.
    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResult<(Bound<'py, PyAny>, (PyPose, u32, f64, f64))> {
        let s = slf.get();
        Ok((slf.get_type().getattr("_from_state")?, (s.pose, s.iterations, s.residual, s.pivot_ratio)))
    }

    /// Rebuild from the state of `__reduce__` (for pickle and copy).
    #[classmethod]
    fn _from_state(
        _cls: &Bound<'_, pyo3::types::PyType>,
        pose: PyPose,
        iterations: u32,
        residual: f64,
        pivot_ratio: f64,
    ) -> Self {
        Self { pose, iterations, residual, pivot_ratio }
    }

    /// Equal fields, bit for bit (a NaN pivot ratio equals itself).
    fn __eq__(&self, other: &Self) -> bool {
        self.pose == other.pose
            && self.iterations == other.iterations
            && self.residual.to_bits() == other.residual.to_bits()
            && self.pivot_ratio.to_bits() == other.pivot_ratio.to_bits()
    }

    fn __repr__(&self) -> String {
        format!(
            "FkSolution(pose={}, iterations={}, residual={:e}, pivot_ratio={:?})",
            self.pose.repr(),
            self.iterations,
            self.residual,
            self.pivot_ratio
        )
    }
}

/// Solver options from the Python keywords.
fn fk_options(tolerance: Real, max_iterations: Whole) -> Result<FkOptions, Error> {
    let tolerance = tolerance.get("tolerance")?;
    let max_iterations = max_iterations.get("max_iterations", 0, u32::MAX)?;
    let options = FkOptions { tolerance, max_iterations, ..FkOptions::default() };
    options.validate()?;
    Ok(options)
}

#[pymethods]
impl PyGeometry {
    #[new]
    #[pyo3(signature = (base_joints, platform_joints, min_length, stroke, neutral = None, joint_limits = None))]
    fn new(
        base_joints: &Bound<'_, PyAny>,
        platform_joints: &Bound<'_, PyAny>,
        min_length: Real,
        stroke: Real,
        neutral: Option<PyPose>,
        joint_limits: Option<&Bound<'_, PyAny>>,
    ) -> Result<Self, Error> {
        let (min_length, stroke) = (min_length.get("min_length")?, stroke.get("stroke")?);
        let a = convert::points6("base_joints", base_joints)?;
        let b = convert::points6("platform_joints", platform_joints)?;
        let limits = joint_limits
            .map(|l| convert::vector::<2>("joint_limits", l).map(|[base, platform]| JointLimits { base, platform }))
            .transpose()?;
        Ok(Self { inner: Geometry::new(a, b, min_length, stroke, neutral.map(|p| p.inner), limits)? })
    }

    /// A preset by name: "davliakos2008" ([D&P] §5) or "bose" ([Bose]) with
    /// design angle `theta_s` [rad] (default 5°, in (0, π/3)). An unknown
    /// name, or `theta_s` given to davliakos2008, raises ValueError.
    #[staticmethod]
    #[pyo3(signature = (name, theta_s = None))]
    fn preset(name: &str, theta_s: Option<Real>) -> Result<Self, Error> {
        let theta_s = Real::optional(theta_s, "theta_s")?;
        Ok(Self { inner: Geometry::preset(name, theta_s)? })
    }

    /// Base joints `a_i` in W [m], shape (6, 3).
    #[getter]
    fn base_joints<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        convert::points6_array(py, self.inner.base_joints())
    }

    /// Platform joints `b_i` in P [m], shape (6, 3).
    #[getter]
    fn platform_joints<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        convert::points6_array(py, self.inner.platform_joints())
    }

    /// Fully retracted leg length [m].
    #[getter]
    fn min_length(&self) -> f64 {
        self.inner.min_length()
    }

    /// Piston stroke [m].
    #[getter]
    fn stroke(&self) -> f64 {
        self.inner.stroke()
    }

    /// Fully extended leg length, `min_length + stroke` [m].
    #[getter]
    fn max_length(&self) -> f64 {
        self.inner.max_length()
    }

    /// The home pose: cold start of forward kinematics and reference of the
    /// joint angles.
    #[getter]
    fn neutral(&self) -> PyPose {
        (*self.inner.neutral()).into()
    }

    /// Unit leg directions at the neutral pose, in W, shape (6, 3): the
    /// joint arms the joint angles are measured from.
    #[getter]
    fn neutral_directions<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        convert::points6_array(py, self.inner.neutral_directions())
    }

    /// Largest joint angles (base, platform) [rad], or None when the
    /// geometry has no joint-angle limits.
    #[getter]
    fn joint_limits(&self) -> Option<(f64, f64)> {
        self.inner.joint_limits().map(|l| (l.base, l.platform))
    }

    /// Leg lengths `l_i = |p + R b_i − a_i|` at `pose` [m], shape (6,).
    fn inverse_kinematics<'py>(&self, py: Python<'py>, pose: PyPose) -> Bound<'py, PyArray1<f64>> {
        convert::array1(py, kinematics::leg_lengths(&self.inner, &pose.inner).as_slice())
    }

    /// The twist Jacobian J at `pose`, shape (6, 6), C order: `l̇ = J [v; ω]`,
    /// row i = `[u_iᵀ, ((R b_i) × u_i)ᵀ]`, with v and ω in W.
    fn jacobian<'py>(&self, py: Python<'py>, pose: PyPose) -> Bound<'py, PyArray2<f64>> {
        convert::mat6(py, &kinematics::jacobian(&self.inner, &pose.inner))
    }

    /// Leg rates `l̇ = J [v; ω]` [m/s], shape (6,), for the twist
    /// `[vx, vy, vz, ωx, ωy, ωz]` (centre-of-mass velocity [m/s] and angular
    /// velocity [rad/s], both in W).
    fn leg_rates<'py>(
        &self,
        py: Python<'py>,
        pose: PyPose,
        twist: &Bound<'py, PyAny>,
    ) -> Result<Bound<'py, PyArray1<f64>>, Error> {
        let t = Twist::from_vec6(&Vec6::from(convert::finite_vector::<6>("twist", twist)?));
        Ok(convert::array1(py, kinematics::leg_rates(&self.inner, &pose.inner, &t).as_slice()))
    }

    /// Wrench `[fx, fy, fz, nx, ny, nz] = Jᵀ F` on the platform, about its
    /// centre of mass in W [N, N m], shape (6,), from axial leg forces `F`
    /// [N] (positive pushes the platform away from the base).
    fn statics<'py>(
        &self,
        py: Python<'py>,
        pose: PyPose,
        forces: &Bound<'py, PyAny>,
    ) -> Result<Bound<'py, PyArray1<f64>>, Error> {
        let f = Vec6::from(convert::finite_vector::<6>("forces", forces)?);
        Ok(convert::array1(py, kinematics::statics(&self.inner, &pose.inner, &f).as_slice()))
    }

    /// Joint angles at `pose` [rad] as `(base, platform)`, each shape (6,):
    /// the angle between the leg axis and the joint's arm, which points along
    /// the neutral leg axis (fixed in W at the base, moving with R at the
    /// platform); zero at the neutral pose ([Bose] eq. 6).
    fn joint_angles<'py>(&self, py: Python<'py>, pose: PyPose) -> PyResult<Bound<'py, PyTuple>> {
        let ja = kinematics::joint_angles(&self.inner, &pose.inner);
        PyTuple::new(py, [convert::array1(py, &ja.base), convert::array1(py, &ja.platform)])
    }

    /// Check the stroke limits `min_length ≤ l_i ≤ max_length` and, when the
    /// geometry has them, the joint-angle limits at `pose`. Returns None, or
    /// raises LimitError for the first limit broken.
    fn check_limits(&self, pose: PyPose) -> Result<(), Error> {
        Ok(kinematics::check_limits(&self.inner, &pose.inner)?)
    }

    /// 2-norm condition number of the Jacobian at `pose` (inf at a singular
    /// pose). J mixes m/m and m/rad columns, so the value depends on the unit
    /// of length: compare poses of one platform with it.
    fn condition_number(&self, pose: PyPose) -> f64 {
        kinematics::condition_number(&self.inner, &pose.inner)
    }

    /// The pose that realises the leg `lengths` [m], shape (6,).
    ///
    /// Newton–Raphson on SE(3) from `guess` (a Pose; default the neutral
    /// pose) until the largest |length residual| is at most `tolerance` [m].
    /// Stroke limits are not applied (see `check_limits`). Raises
    /// ConvergenceError when `max_iterations` is reached (e.g. lengths no pose
    /// realises), SingularityError at a singular Jacobian, ValueError for a
    /// length that is not finite, > 0 and at most 1e6 m or for lengths no pose
    /// realises, StewartError when only a non-physical assembly is found.
    #[pyo3(signature = (lengths, guess = None, tolerance = Real::of(1e-12), max_iterations = Whole::of(50)),
           text_signature = "($self, lengths, guess=None, tolerance=1e-12, max_iterations=50)")]
    fn forward_kinematics(
        &self,
        lengths: &Bound<'_, PyAny>,
        guess: Option<PyPose>,
        tolerance: Real,
        max_iterations: Whole,
    ) -> Result<PyPose, Error> {
        Ok(self.forward_kinematics_info(lengths, guess, tolerance, max_iterations)?.pose)
    }

    /// Like `forward_kinematics`, returning an FkSolution (pose, iterations,
    /// residual, pivot_ratio) instead of the pose alone.
    #[pyo3(signature = (lengths, guess = None, tolerance = Real::of(1e-12), max_iterations = Whole::of(50)),
           text_signature = "($self, lengths, guess=None, tolerance=1e-12, max_iterations=50)")]
    fn forward_kinematics_info(
        &self,
        lengths: &Bound<'_, PyAny>,
        guess: Option<PyPose>,
        tolerance: Real,
        max_iterations: Whole,
    ) -> Result<PyFkSolution, Error> {
        let options = fk_options(tolerance, max_iterations)?;
        let l = Vec6::from(convert::vector::<6>("lengths", lengths)?);
        let guess = guess.map(|g| g.inner);
        Ok(stewart_core::forward_kinematics(&self.inner, &l, guess.as_ref(), &options)?.into())
    }

    /// Forward kinematics of each row of `lengths` [m], shape (N, 6).
    ///
    /// Returns `(positions (N, 3), quaternions (N, 4) in (w, x, y, z),
    /// converged (N,) bool)`. Row k starts from the last converged solution
    /// of rows 0..k, or from `guess` while none has (`warm_start=True`, for a
    /// trajectory), or always from `guess` (`warm_start=False`, for unrelated
    /// samples); `guess` defaults to the neutral pose. A row that fails for any reason (no convergence,
    /// singular Jacobian, a bad or unreachable length, a non-physical assembly) is NaN in both arrays
    /// and False in `converged`; nothing is raised for it. `max_iterations`
    /// is at most 10000 here (a row that needs more does not converge). The
    /// GIL is released while solving, and Ctrl-C stops the batch
    /// (KeyboardInterrupt, checked every 20 ms).
    #[pyo3(signature = (lengths, guess = None, warm_start = true, tolerance = Real::of(1e-12), max_iterations = Whole::of(50)),
           text_signature = "($self, lengths, guess=None, warm_start=True, tolerance=1e-12, max_iterations=50)")]
    fn forward_kinematics_many<'py>(
        &self,
        py: Python<'py>,
        lengths: &Bound<'py, PyAny>,
        guess: Option<PyPose>,
        warm_start: bool,
        tolerance: Real,
        max_iterations: Whole,
    ) -> Result<Bound<'py, PyTuple>, Error> {
        let options = fk_options(tolerance, max_iterations)?;
        let rows = convert::rows::<6>("lengths", lengths, None)?;
        let guess: Option<Pose> = guess.map(|g| g.inner);
        let geometry = &self.inner;
        let n = rows.len();
        let solved = detach_interruptible(py, move |cancel| {
            let rows = rows.iter().map(|row| Vec6::from(*row));
            let solutions = forward_kinematics_many(geometry, rows, guess.as_ref(), warm_start, &options, cancel)?;
            let mut positions = Vec::with_capacity(3 * n);
            let mut quaternions = Vec::with_capacity(4 * n);
            let mut converged = Vec::with_capacity(n);
            for solution in solutions {
                match solution {
                    Ok(s) => {
                        positions.extend_from_slice(s.pose.position.as_slice());
                        quaternions.extend_from_slice(&s.pose.quaternion_wxyz());
                        converged.push(true);
                    }
                    Err(_) => {
                        positions.extend_from_slice(&[f64::NAN; 3]);
                        quaternions.extend_from_slice(&[f64::NAN; 4]);
                        converged.push(false);
                    }
                }
            }
            Ok::<_, FkBatchError>((positions, quaternions, converged))
        })?;
        let (positions, quaternions, converged) = solved.map_err(|e| match e {
            FkBatchError::Parameter(p) => Error::Parameter(p),
            FkBatchError::Interrupted(i) => Error::Python(PyKeyboardInterrupt::new_err(i.to_string())),
            e => Error::Failed(e.to_string()),
        })?;
        let out = PyTuple::new(
            py,
            [
                convert::array2(py, n, 3, positions).into_any(),
                convert::array2(py, n, 4, quaternions).into_any(),
                convert::bools(py, converged).into_any(),
            ],
        )?;
        Ok(out)
    }

    /// `(type(self)._from_state, (state,))`: the parameters as JSON text.
    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResult<(Bound<'py, PyAny>, (String,))> {
        crate::pickle::reduce(slf.as_any(), "Geometry", &slf.get().inner)
    }

    /// Rebuild, validated, from the state of `__reduce__` (for pickle and copy).
    #[classmethod]
    fn _from_state(_cls: &Bound<'_, pyo3::types::PyType>, state: &str) -> Result<Self, Error> {
        Ok(Self { inner: crate::pickle::load("Geometry", state)? })
    }

    fn __repr__(&self) -> String {
        let g = &self.inner;
        let limits = g.joint_limits().map_or("None".to_string(), |l| format!("({:?}, {:?})", l.base, l.platform));
        format!(
            "Geometry(min_length={:?}, stroke={:?}, neutral={}, joint_limits={limits})",
            g.min_length(),
            g.stroke(),
            PyPose::from(*g.neutral()).repr(),
        )
    }
}

/// Register the classes on the module.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyGeometry>()?;
    m.add_class::<PyFkSolution>()?;
    Ok(())
}
