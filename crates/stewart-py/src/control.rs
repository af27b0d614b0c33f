//! `stewart.ModelBasedController`, `stewart.PidController` and
//! `stewart.Command`, wrapping `stewart_core::control`; and the adapter that
//! lets a Python callable be the controller of a run.

use crate::convert::{self, Real, Whole};
use crate::errors::Error;
use crate::kinematics::PyGeometry;
use crate::plant::{PyMeasurement, PyPlant};
use crate::pose::PyPose;
use crate::trajectory::PyDesiredMotion;
use numpy::{PyArray1, PyArray2};
use pyo3::prelude::*;
use std::sync::{Arc, Mutex};
use stewart_core::control::{
    Command, ControlError, Controller, CurrentLaw, Gains, Measurement, ModelBasedController, ModelBasedOptions,
    PidController, Saturation, Scheme,
};
use stewart_core::math::Vec6;
use stewart_core::trajectory::DesiredMotion;
use stewart_sim::config::{LawName, RunConfig};

/// The model-based controller of [D&P] §4 in geometric form (docs/model.md §8),
/// with its own copy of the plant model.
///
/// `ModelBasedController(plant, scheme="oejf", law="observer-force-loop",
/// natural_frequency=10π, damping=1.0, saturation="qp",
/// force_loop_bandwidth=300.0, observer_bandwidth=20.0, mismatch=0.0,
/// mismatch_seed=None, dynamic_mismatch=None, kinematic_mismatch=None,
/// bulk_modulus_mismatch=0.0, dead_volume_mismatch=0.0)`:
///
/// - `plant`: the Plant whose model the controller copies (a servovalve
///   plant: "davliakos2008");
/// - `scheme`: "oejf" (measured lengths → FK → pose, the paper's), "js"
///   (errors in leg space) or "os" (pose and twist measured);
/// - `law`: "observer-force-loop" (default), "compressible", "paper" ([D&P] eq. 20–21 as written;
///   locks the hydraulic plant, docs/model.md §8.1), "force-loop" (needs the
///   chamber pressures); "observer-force-loop" is the force loop on observed
///   pressures, leg lengths and speeds only;
/// - `natural_frequency` ω_n [rad/s] and `damping` ζ of the error dynamics
///   (`Kp = ω_n²`, `Kv = 2ζω_n`);
/// - `saturation`: "qp" (allocation QP) or "clip";
/// - `force_loop_bandwidth` λ_F [1/s] of the force-loop law;
/// - `observer_bandwidth` λ_o [1/s] of the observer's force injection
///   (observer-force-loop law; 0: none);
/// - `mismatch` f: the model's mass, inertia and joint vectors × (1 + f);
///   with `mismatch_seed`, each joint coordinate and the mass drawn within
///   ±f instead (f in [0, 1));
/// - `dynamic_mismatch` (mass and inertia) and `kinematic_mismatch` (joint
///   vectors): the two parts of `mismatch` apart, each None to take
///   `mismatch` (not together with a nonzero `mismatch`);
/// - `bulk_modulus_mismatch` f: the model's bulk modulus β × (1 + f);
///   `dead_volume_mismatch` f: both chambers' dead volumes × (1 + f).
///
/// The model errors mean what the `simulate` options of the same names
/// mean, and are checked alike (finite and > -1).
///
/// Bad values raise ValueError naming the option. The controller keeps
/// state between updates (the FK warm start, the previous force command);
/// `simulate(controller=c)` runs a copy of it, reset to the run's start.
#[pyclass(module = "stewart", name = "ModelBasedController", from_py_object)]
#[derive(Clone, Debug)]
pub struct PyModelBasedController {
    pub inner: ModelBasedController,
}

/// Per-leg PID on leg-length error, the industrial baseline:
/// `i = Kp e + Ki ∫e + Kd ė`, `e = l_des − l`, integrator frozen while the
/// output saturates at `limit`.
///
/// `PidController(plant, kp=None, ki=None, kd=None)`: gains [A/m,
/// A/(m s), A s/m] (V for a proportional valve); None takes the default
/// suited to the plant's valve (1 mA/mm and 20 mA/(mm s) on a 40 mA valve,
/// no D). The output limit is the valve's rated command. Negative gains
/// raise ValueError. `simulate(controller=c)` runs a copy of it in its
/// present state.
#[pyclass(module = "stewart", name = "PidController", from_py_object)]
#[derive(Clone, Debug)]
pub struct PyPidController {
    pub inner: PidController,
}

/// A controller's output for one update.
#[pyclass(module = "stewart", name = "Command", frozen)]
#[derive(Clone, Copy, Debug)]
pub struct PyCommand {
    inner: Command,
}

fn scheme(name: &str) -> Result<Scheme, Error> {
    match name {
        "oejf" => Ok(Scheme::Oejf),
        "js" => Ok(Scheme::Js),
        "os" => Ok(Scheme::Os),
        _ => Err(Error::argument("scheme", format!("is {name:?}; expected \"oejf\", \"js\" or \"os\""))),
    }
}

fn law(name: &str) -> Result<CurrentLaw, Error> {
    LawName::from_name(name).map(LawName::law).ok_or_else(|| {
        let names: Vec<String> = LawName::NAMES.iter().map(|n| format!("{n:?}")).collect();
        Error::argument("law", format!("is {name:?}; expected one of {}", names.join(", ")))
    })
}

fn saturation(name: &str) -> Result<Saturation, Error> {
    match name {
        "qp" => Ok(Saturation::Qp),
        "clip" => Ok(Saturation::Clip),
        _ => Err(Error::argument("saturation", format!("is {name:?}; expected \"qp\" or \"clip\""))),
    }
}

#[pymethods]
impl PyModelBasedController {
    #[new]
    #[pyo3(signature = (
        plant,
        scheme = "oejf",
        law = "observer-force-loop",
        natural_frequency = Real::of(31.41592653589793),
        damping = Real::of(1.0),
        saturation = "qp",
        force_loop_bandwidth = Real::of(300.0),
        observer_bandwidth = Real::of(20.0),
        mismatch = Real::of(0.0),
        mismatch_seed = None,
        dynamic_mismatch = None,
        kinematic_mismatch = None,
        bulk_modulus_mismatch = Real::of(0.0),
        dead_volume_mismatch = Real::of(0.0),
    ), text_signature = "(plant, scheme='oejf', law='observer-force-loop', natural_frequency=31.41592653589793, \
        damping=1.0, saturation='qp', force_loop_bandwidth=300.0, observer_bandwidth=20.0, mismatch=0.0, \
        mismatch_seed=None, dynamic_mismatch=None, kinematic_mismatch=None, bulk_modulus_mismatch=0.0, \
        dead_volume_mismatch=0.0)")]
    #[allow(clippy::too_many_arguments)]
    fn new(
        plant: PyPlant,
        scheme: &str,
        law: &str,
        natural_frequency: Real,
        damping: Real,
        saturation: &str,
        force_loop_bandwidth: Real,
        observer_bandwidth: Real,
        mismatch: Real,
        mismatch_seed: Option<Whole>,
        dynamic_mismatch: Option<Real>,
        kinematic_mismatch: Option<Real>,
        bulk_modulus_mismatch: Real,
        dead_volume_mismatch: Real,
    ) -> Result<Self, Error> {
        let natural_frequency = natural_frequency.get("natural_frequency")?;
        let damping = damping.get("damping")?;
        let force_loop_bandwidth = force_loop_bandwidth.get("force_loop_bandwidth")?;
        let observer_bandwidth = observer_bandwidth.get("observer_bandwidth")?;
        // the run options' model errors, so that their rules and names are the runs'
        let errors = RunConfig {
            mismatch: mismatch.get("mismatch")?,
            dynamic_mismatch: Real::optional(dynamic_mismatch, "dynamic_mismatch")?,
            kinematic_mismatch: Real::optional(kinematic_mismatch, "kinematic_mismatch")?,
            mismatch_seed: Whole::optional(mismatch_seed, "mismatch_seed", 0, u64::MAX)?,
            bulk_modulus_mismatch: bulk_modulus_mismatch.get("bulk_modulus_mismatch")?,
            dead_volume_mismatch: dead_volume_mismatch.get("dead_volume_mismatch")?,
            ..RunConfig::default()
        };
        let model = errors.controller_model(&plant.inner)?;
        let options = ModelBasedOptions {
            scheme: self::scheme(scheme)?,
            law: self::law(law)?,
            gains: Gains { natural_frequency, damping },
            saturation: self::saturation(saturation)?,
            force_loop_bandwidth,
            observer_bandwidth,
            ..ModelBasedOptions::default()
        };
        let mut inner = ModelBasedController::new(model, options)?;
        inner.reset(*plant.inner.geometry().neutral());
        Ok(Self { inner })
    }

    /// "oejf", "js" or "os".
    #[getter]
    fn scheme(&self) -> &'static str {
        match self.inner.options().scheme {
            Scheme::Oejf => "oejf",
            Scheme::Js => "js",
            Scheme::Os => "os",
        }
    }

    /// "compressible", "paper", "force-loop" or "observer-force-loop".
    #[getter]
    fn law(&self) -> &'static str {
        LawName::of(self.inner.options().law).name()
    }

    /// "qp" or "clip".
    #[getter]
    fn saturation(&self) -> &'static str {
        match self.inner.options().saturation {
            Saturation::Qp => "qp",
            Saturation::Clip => "clip",
        }
    }

    /// ω_n [rad/s].
    #[getter]
    fn natural_frequency(&self) -> f64 {
        self.inner.options().gains.natural_frequency
    }

    /// ζ.
    #[getter]
    fn damping(&self) -> f64 {
        self.inner.options().gains.damping
    }

    /// `(Kp, Kv) = (ω_n², 2ζω_n)` [1/s², 1/s].
    #[getter]
    fn gains(&self) -> (f64, f64) {
        let g = self.inner.options().gains;
        (g.kp(), g.kv())
    }

    /// λ_F [1/s].
    #[getter]
    fn force_loop_bandwidth(&self) -> f64 {
        self.inner.options().force_loop_bandwidth
    }
    /// λ_o [1/s].
    #[getter]
    fn observer_bandwidth(&self) -> f64 {
        self.inner.options().observer_bandwidth
    }

    /// The controller's copy of the joint layout (scaled or perturbed by
    /// the mismatch).
    #[getter]
    fn model_geometry(&self) -> PyGeometry {
        PyGeometry { inner: self.inner.model().geometry.clone() }
    }

    /// The controller's copy of the moving mass [kg].
    #[getter]
    fn model_mass(&self) -> f64 {
        self.inner.model().body.mass()
    }

    /// The controller's copy of the inertia about the centre of mass in P
    /// [kg m²], shape (3, 3).
    #[getter]
    fn model_inertia<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        convert::mat3(py, self.inner.model().body.inertia_p())
    }

    /// Restart the FK warm start at `pose` and forget the previous force
    /// command.
    fn reset(&mut self, pose: PyPose) {
        self.inner.reset(pose.inner);
    }

    /// One update at time `t` [s]: the Command for the desired motion and
    /// the measurement. Raises ConvergenceError or SingularityError when
    /// forward kinematics of the measured lengths fails (OEJF), and
    /// SingularityError at a singular Jacobian.
    fn update(&mut self, t: Real, desired: PyDesiredMotion, measurement: PyMeasurement) -> Result<PyCommand, Error> {
        update(&mut self.inner, t, &desired.inner, &measurement.inner)
    }

    /// The inner loop alone at time `t` [s]: the law's currents that make
    /// the pistons follow `forces` (6,) [N], each clipped into its leg's
    /// reachable band (`Command.forces` are the clipped ones, `saturated`
    /// says whether one was), for a caller that picks the forces (an outer
    /// loop of its own, a learning agent). The pose is FK of the measured
    /// lengths (the measured pose under OS); the force rate, the pressure
    /// observer and the FK warm start carry over between calls as in
    /// `update`. Raises as `update` does; non-finite forces raise ValueError.
    fn follow_forces(
        &mut self,
        t: Real,
        forces: &Bound<'_, PyAny>,
        measurement: PyMeasurement,
    ) -> Result<PyCommand, Error> {
        let t = t.get("t")?;
        convert::require_finite("t", &[t])?;
        let forces = Vec6::from(convert::finite_vector::<6>("forces", forces)?);
        Ok(PyCommand { inner: self.inner.follow_forces(t, &forces, &measurement.inner)? })
    }

    /// `(type(self)._from_state, (state,))`: the parameters as JSON text.
    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResult<(Bound<'py, PyAny>, (String,))> {
        crate::pickle::reduce(slf.as_any(), "ModelBasedController", &slf.borrow().inner)
    }

    /// Rebuild, validated, from the state of `__reduce__` (for pickle and copy).
    #[classmethod]
    fn _from_state(_cls: &Bound<'_, pyo3::types::PyType>, state: &str) -> Result<Self, Error> {
        Ok(Self { inner: crate::pickle::load("ModelBasedController", state)? })
    }

    /// Equal parameters and state, bit for bit.
    fn __eq__(&self, other: &Self) -> bool {
        crate::pickle::same(&self.inner, &other.inner)
    }

    fn __repr__(&self) -> String {
        format!(
            "ModelBasedController(scheme={:?}, law={:?}, natural_frequency={:?}, damping={:?}, saturation={:?})",
            self.scheme(),
            self.law(),
            self.natural_frequency(),
            self.damping(),
            self.saturation()
        )
    }
}

fn update(c: &mut dyn Controller, t: Real, desired: &DesiredMotion, m: &Measurement) -> Result<PyCommand, Error> {
    let t = t.get("t")?;
    convert::require_finite("t", &[t])?;
    let inner = c.update(t, desired, m).map_err(Error::from)?;
    // as a run refuses them: a measurement or a desired motion out of range
    if let Some(k) = inner.currents.iter().position(|i| !i.is_finite()) {
        return Err(Error::argument(
            "measurement",
            format!(
                "gives the valve command {} for L{}: the measurement or the desired motion is out of range",
                inner.currents[k],
                k + 1
            ),
        ));
    }
    Ok(PyCommand { inner })
}

#[pymethods]
impl PyPidController {
    #[new]
    #[pyo3(signature = (plant, kp = None, ki = None, kd = None))]
    fn new(plant: PyPlant, kp: Option<Real>, ki: Option<Real>, kd: Option<Real>) -> Result<Self, Error> {
        let d = PidController::for_plant(&plant.inner);
        let gain = |g: Option<Real>, name, default| g.map_or(Ok(default), |g| g.get(name));
        let inner = PidController::new(
            plant.inner.geometry().clone(),
            gain(kp, "kp", d.kp)?,
            gain(ki, "ki", d.ki)?,
            gain(kd, "kd", d.kd)?,
            d.limit,
        )?;
        Ok(Self { inner })
    }

    /// Proportional gain [A/m].
    #[getter]
    fn kp(&self) -> f64 {
        self.inner.kp
    }

    /// Integral gain [A/(m s)].
    #[getter]
    fn ki(&self) -> f64 {
        self.inner.ki
    }

    /// Derivative gain [A s/m].
    #[getter]
    fn kd(&self) -> f64 {
        self.inner.kd
    }

    /// Output limit [A or V].
    #[getter]
    fn limit(&self) -> f64 {
        self.inner.limit
    }

    /// One update at time `t` [s]: the Command (currents only; forces are
    /// NaN) for the desired motion and the measured leg lengths and speeds.
    fn update(&mut self, t: Real, desired: PyDesiredMotion, measurement: PyMeasurement) -> Result<PyCommand, Error> {
        update(&mut self.inner, t, &desired.inner, &measurement.inner)
    }

    /// `(type(self)._from_state, (state,))`: the parameters as JSON text.
    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResult<(Bound<'py, PyAny>, (String,))> {
        crate::pickle::reduce(slf.as_any(), "PidController", &slf.borrow().inner)
    }

    /// Rebuild, validated, from the state of `__reduce__` (for pickle and copy).
    #[classmethod]
    fn _from_state(_cls: &Bound<'_, pyo3::types::PyType>, state: &str) -> Result<Self, Error> {
        Ok(Self { inner: crate::pickle::load("PidController", state)? })
    }

    /// Equal parameters and state, bit for bit.
    fn __eq__(&self, other: &Self) -> bool {
        crate::pickle::same(&self.inner, &other.inner)
    }

    fn __repr__(&self) -> String {
        format!(
            "PidController(kp={:?}, ki={:?}, kd={:?}, limit={:?})",
            self.inner.kp, self.inner.ki, self.inner.kd, self.inner.limit
        )
    }
}

#[pymethods]
impl PyCommand {
    /// `(type(self)._from_state, (currents, forces, saturated, pose))`: a
    /// PID's forces are NaN, which plain floats carry.
    #[allow(clippy::type_complexity)]
    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResult<(Bound<'py, PyAny>, ([f64; 6], [f64; 6], bool, PyPose))> {
        let c = slf.get().inner;
        let six = |v: &Vec6| std::array::from_fn(|i| v[i]);
        Ok((slf.get_type().getattr("_from_state")?, (six(&c.currents), six(&c.forces), c.saturated, c.pose.into())))
    }

    /// Rebuild from the state of `__reduce__` (for pickle and copy).
    #[classmethod]
    fn _from_state(
        _cls: &Bound<'_, pyo3::types::PyType>,
        currents: [f64; 6],
        forces: [f64; 6],
        saturated: bool,
        pose: PyPose,
    ) -> Self {
        Self {
            inner: Command { currents: Vec6::from(currents), forces: Vec6::from(forces), saturated, pose: pose.inner },
        }
    }

    /// Equal fields, bit for bit (NaN forces equal themselves).
    fn __eq__(&self, other: &Self) -> bool {
        let bits = |c: &Command| {
            (
                c.currents.map(f64::to_bits),
                c.forces.map(f64::to_bits),
                c.saturated,
                c.pose.position.map(f64::to_bits),
                c.pose.quaternion_wxyz().map(f64::to_bits),
            )
        };
        bits(&self.inner) == bits(&other.inner)
    }

    /// Valve commands [A or V], shape (6,).
    #[getter]
    fn currents<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        convert::vec6(py, &self.inner.currents)
    }

    /// Commanded piston forces after saturation [N], shape (6,) (NaN for
    /// controllers that command no force).
    #[getter]
    fn forces<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        convert::vec6(py, &self.inner.forces)
    }

    /// Some leg's demand was beyond the valve's reach.
    #[getter]
    fn saturated(&self) -> bool {
        self.inner.saturated
    }

    /// The pose the law used (the FK result for OEJF).
    #[getter]
    fn pose(&self) -> PyPose {
        self.inner.pose.into()
    }

    fn __repr__(&self) -> String {
        format!("Command(currents={:?}, saturated={})", self.inner.currents.as_slice(), self.inner.saturated)
    }
}

/// Where a Python controller's exception waits until the run has stopped.
pub type ErrorSlot = Arc<Mutex<Option<PyErr>>>;

/// A Python callable `fn(t, lengths, speeds) -> currents` as the
/// controller of a run. It takes the GIL for each call; an exception (or a
/// return value that is not six finite floats) is kept in `error` and
/// stops the run.
pub struct CallbackController {
    pub function: Py<PyAny>,
    pub error: ErrorSlot,
}

impl Controller for CallbackController {
    fn update(&mut self, t: f64, _desired: &DesiredMotion, m: &Measurement) -> Result<Command, ControlError> {
        let result = Python::attach(|py| -> PyResult<[f64; 6]> {
            let out = self.function.bind(py).call1((t, convert::vec6(py, &m.lengths), convert::vec6(py, &m.speeds)))?;
            Ok(convert::finite_vector::<6>("controller return value", &out)?)
        });
        match result {
            Ok(c) => {
                Ok(Command { currents: Vec6::from(c), forces: Vec6::repeat(f64::NAN), saturated: false, pose: m.pose })
            }
            Err(e) => {
                let message = format!("the Python controller raised {e}");
                if let Ok(mut slot) = self.error.lock() {
                    slot.get_or_insert(e);
                }
                // the run stops on any error; the kept exception is what the caller sees
                Err(ControlError::External(message))
            }
        }
    }
}

/// Register the classes on the module.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyModelBasedController>()?;
    m.add_class::<PyPidController>()?;
    m.add_class::<PyCommand>()?;
    Ok(())
}
