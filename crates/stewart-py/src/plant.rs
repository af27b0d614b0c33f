//! `stewart.Plant`, `stewart.State`, `stewart.StateRate` and
//! `stewart.Measurement`, wrapping `stewart_core::plant` (docs/model.md §5–7)
//! and the RK4 step of `stewart_sim`.

use crate::convert::{self, Real};
use crate::errors::Error;
use crate::kinematics::PyGeometry;
use crate::pose::PyPose;
use numpy::{PyArray1, PyArray2};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use stewart_core::Twist;
use stewart_core::control::{Measurement, SplitMix64};
use stewart_core::math::Vec6;
use stewart_core::plant::{Actuation, Input, Output, Plant, State, StateRate, derivative, linear_names, linearize};
use stewart_sim::Sensors;
use stewart_sim::simulate::measure;

/// A validated, immutable plant: a rigid platform on six hydraulic legs
/// (geometry, moving body, cylinders, valves, supply, friction).
///
/// Build one with `Plant.preset(name, theta_s=None)`. Valve commands are
/// currents [A] for the servovalve of "davliakos2008" and voltages [V] for
/// the proportional valve of "bose"; "commands" below means either.
#[pyclass(module = "stewart", name = "Plant", frozen, eq, from_py_object)]
#[derive(Clone, Debug, PartialEq)]
pub struct PyPlant {
    pub inner: Plant,
}

/// What changes in a simulation: pose, twist, chamber pressures (and the
/// valve, supply and friction states the plant may carry). Immutable; make
/// one with `Plant.initial_state`.
#[pyclass(module = "stewart", name = "State", frozen, from_py_object)]
#[derive(Clone, Copy, Debug)]
pub struct PyState {
    pub inner: State,
}

/// The rate of a State under given valve commands, and the intermediate
/// quantities of the stages (leg speeds, flows, forces). From
/// `Plant.derivative`.
#[pyclass(module = "stewart", name = "StateRate", frozen)]
#[derive(Clone, Copy, Debug)]
pub struct PyStateRate {
    inner: StateRate,
}

/// What the sensors report to a controller: leg lengths [m] and speeds
/// [m/s], pose, twist, chamber pressures [Pa]. Each feedback scheme reads
/// its part (OEJF and JS the legs, OS the pose and twist, the force loop
/// the pressures).
///
/// `Measurement(lengths, speeds, pose, twist=None, pressures=None)`:
/// `twist` (6,) `[v, ω]` in W defaults to zero and `pressures` (6, 2) to
/// zero. `Plant.measure(state)` gives the exact measurement of a state.
#[pyclass(module = "stewart", name = "Measurement", frozen, from_py_object)]
#[derive(Clone, Copy, Debug)]
pub struct PyMeasurement {
    pub inner: Measurement,
}

fn twist_of(obj: Option<&Bound<'_, PyAny>>) -> Result<Twist, Error> {
    Ok(match obj {
        Some(t) => Twist::from_vec6(&Vec6::from(convert::finite_vector::<6>("twist", t)?)),
        None => Twist::zero(),
    })
}

fn commands(name: &'static str, obj: &Bound<'_, PyAny>) -> Result<Vec6, Error> {
    Ok(Vec6::from(convert::finite_vector::<6>(name, obj)?))
}

#[pymethods]
impl PyPlant {
    /// A preset by name: "davliakos2008" ([D&P] with the hydraulic values of
    /// docs/model.md §6.6: servovalve, currents in A) or "bose" ([Bose]:
    /// proportional valve, commands in V) with design angle `theta_s` [rad]
    /// (default 5°). An unknown name, or `theta_s` given to davliakos2008,
    /// raises ValueError.
    #[staticmethod]
    #[pyo3(signature = (name, theta_s = None))]
    fn preset(name: &str, theta_s: Option<Real>) -> Result<Self, Error> {
        let theta_s = Real::optional(theta_s, "theta_s")?;
        Ok(Self { inner: Plant::preset(name, theta_s)? })
    }

    /// The joint layout.
    #[getter]
    fn geometry(&self) -> PyGeometry {
        PyGeometry { inner: self.inner.geometry().clone() }
    }

    /// How the legs produce force: "hydraulic" (compressible chambers fed
    /// by the valve's bridge) or "ideal" (the controller's incompressible
    /// two-orifice actuator).
    #[getter]
    fn actuation(&self) -> &'static str {
        match self.inner.actuation() {
            Actuation::Hydraulic => "hydraulic",
            Actuation::Ideal => "ideal",
        }
    }

    /// The same plant driven by the ideal actuator (docs/model.md §6.4).
    fn ideal(&self) -> Self {
        Self { inner: self.inner.ideal() }
    }

    /// Every parameter by name in SI units: scalars as floats, vectors as
    /// numpy arrays (`inertia` (3,) the diagonal in P, `inertia_matrix`
    /// (3, 3), `base_joints` and `platform_joints` (6, 3),
    /// `neutral_position` (3,)). Valve entries follow the valve kind:
    /// `valve_k1`, `valve_k01`, `rated_current` for a servovalve;
    /// `valve_cv`, `valve_cl`, `max_command`, `dead_band` for a
    /// proportional valve.
    fn parameters<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        for (name, values) in self.inner.parameters() {
            match (name, values.len()) {
                (_, 1) => d.set_item(name, values[0])?,
                ("inertia_matrix", 9) => d.set_item(name, convert::array2(py, 3, 3, values))?,
                (_, 18) => d.set_item(name, convert::array2(py, 6, 3, values))?,
                _ => d.set_item(name, convert::array1(py, &values))?,
            }
        }
        Ok(d)
    }

    /// Largest RK4 step this plant tolerates [s] (stiff chambers, friction
    /// at rest, end stops).
    fn max_stable_dt(&self) -> f64 {
        self.inner.max_stable_dt()
    }

    /// Leg forces [N], shape (6,), that hold the platform still at `pose`
    /// (`J⁻ᵀ [0, 0, m g, 0, 0, 0]`). Raises ValueError at a singular pose.
    fn static_leg_forces<'py>(&self, py: Python<'py>, pose: PyPose) -> Result<Bound<'py, PyArray1<f64>>, Error> {
        let f = self
            .inner
            .static_leg_forces(&pose.inner)
            .ok_or_else(|| Error::argument("pose", "is singular: no leg forces hold the platform"))?;
        Ok(convert::vec6(py, &f))
    }

    /// A state at `pose` (default: the neutral pose).
    ///
    /// `twist` (6,) `[v, ω]` in W [m/s, rad/s] defaults to rest.
    /// `pressures` (6, 2) cap and rod chamber pressures [Pa absolute]
    /// default to the hydraulic equilibrium at rest at `pose` (docs/model.md
    /// §6.6; its holding commands are `holding_commands(state)`), in which
    /// case the valve spool, if modelled, starts at the holding command.
    /// Raises ValueError at a pose no valve command can hold, and for a
    /// state outside physics, naming the field: a pose some leg cannot reach
    /// within its stroke, a non-finite entry, a negative absolute pressure.
    #[pyo3(signature = (pose = None, twist = None, pressures = None))]
    fn initial_state(
        &self,
        pose: Option<PyPose>,
        twist: Option<&Bound<'_, PyAny>>,
        pressures: Option<&Bound<'_, PyAny>>,
    ) -> Result<PyState, Error> {
        let pose = pose.map_or(*self.inner.geometry().neutral(), |p| p.inner);
        let twist = twist_of(twist)?;
        // the pose and twist first, so that an unreachable pose is named before the equilibrium fails on it
        self.inner.check_state(&self.inner.state(pose, twist, [[0.0; 2]; 6]))?;
        let state = match pressures {
            Some(p) => self.inner.state(pose, twist, convert::pairs6("pressures", p)?),
            None => {
                let (mut s, _) = self.inner.equilibrium(&pose)?;
                s.twist = twist;
                s
            }
        };
        self.inner.check_state(&state)?;
        Ok(PyState { inner: state })
    }

    /// The holding commands [A or V], shape (6,), of the hydraulic
    /// equilibrium at rest at the state's pose. Raises ValueError where no
    /// command holds the platform.
    fn holding_commands<'py>(&self, py: Python<'py>, state: PyState) -> Result<Bound<'py, PyArray1<f64>>, Error> {
        Ok(convert::vec6(py, &self.inner.holding_commands(&state.inner)?))
    }

    /// The rate of `state` under valve `commands` (6,) [A or V] held
    /// constant.
    ///
    /// `at_rest_forces` (6,) [N] matters only to the ideal actuator: the
    /// force of a closed valve at rest (the controller's command); None
    /// means the stall force.
    #[pyo3(signature = (state, commands, at_rest_forces = None))]
    fn derivative(
        &self,
        state: PyState,
        commands: &Bound<'_, PyAny>,
        at_rest_forces: Option<&Bound<'_, PyAny>>,
    ) -> Result<PyStateRate, Error> {
        let input = input(commands, at_rest_forces)?;
        Ok(PyStateRate { inner: derivative(&self.inner, &state.inner, &input) })
    }

    /// The state after one classical RK4 step of `dt` [s] under `commands`
    /// (6,) [A or V] held over the step (chamber pressures then kept at or
    /// above the vapour floor). `dt` must be finite, > 0 and at most
    /// `max_stable_dt()` (ValueError naming `dt` otherwise).
    #[pyo3(signature = (state, commands, dt, at_rest_forces = None))]
    fn step(
        &self,
        state: PyState,
        commands: &Bound<'_, PyAny>,
        dt: Real,
        at_rest_forces: Option<&Bound<'_, PyAny>>,
    ) -> Result<PyState, Error> {
        let dt = dt.get("dt")?;
        if !(dt.is_finite() && dt > 0.0) {
            return Err(Error::argument("dt", format!("is {dt:?}; must be finite and > 0 [s]")));
        }
        let bound = self.inner.max_stable_dt();
        if dt > bound {
            return Err(Error::argument(
                "dt",
                format!("is {dt:?}; must be at most this plant's RK4 stability bound max_stable_dt() = {bound:e} s"),
            ));
        }
        let input = input(commands, at_rest_forces)?;
        Ok(PyState { inner: stewart_sim::step(&self.inner, &state.inner, &input, dt) })
    }

    /// The linear model `ż = A z + B u`, `y = C z + D u` about `state` under
    /// valve `commands` (6,) [A or V]: a tuple of numpy arrays `(A, B, C, D)`
    /// by central differences of `derivative` (relative accuracy about 1e-9;
    /// docs/analysis.md §1).
    ///
    /// `z` is the state's perturbation: position [m] and rotation vector
    /// [rad] in W (3 + 3, not the quaternion's four), `[v, ω]` (6), the
    /// chamber pressures cap and rod leg by leg (12), then the spool (6),
    /// spool rate (6), supply pressure (1) and bristle (6) states the plant
    /// integrates; `linear_names` gives the names. `u` is the six commands.
    /// `outputs` is a sequence of blocks stacked in order: "pose" (position
    /// and rotation vector, 6), "twist" (6), "leg_lengths" (6),
    /// "leg_speeds" (6), "pressures" (12), "leg_forces" (6). Raises
    /// ValueError for an unknown output or a state outside physics, naming
    /// the field.
    #[pyo3(signature = (state, commands, outputs = None, at_rest_forces = None))]
    fn linearize<'py>(
        &self,
        py: Python<'py>,
        state: PyState,
        commands: &Bound<'py, PyAny>,
        outputs: Option<&Bound<'py, PyAny>>,
        at_rest_forces: Option<&Bound<'py, PyAny>>,
    ) -> Result<LinearArrays<'py>, Error> {
        let input = input(commands, at_rest_forces)?;
        let outputs = output_blocks(outputs)?;
        let m = linearize(&self.inner, &state.inner, &input, &outputs)?;
        Ok((matrix(py, &m.a), matrix(py, &m.b), matrix(py, &m.c), matrix(py, &m.d)))
    }

    /// The names of `linearize`'s states, inputs and outputs for these
    /// `outputs`: three lists of str (e.g. "x", "theta_z", "p1_3", "u1", "F6").
    #[pyo3(signature = (outputs = None))]
    fn linear_names(&self, outputs: Option<&Bound<'_, PyAny>>) -> Result<LinearNames, Error> {
        Ok(linear_names(&self.inner, &output_blocks(outputs)?))
    }

    /// The undamped hydraulic natural frequencies at `pose` (default: the
    /// neutral pose), docs/analysis.md §2: `K = Jᵀ diag(k_i) J` with
    /// `k_i = β (A1²/V1 + A2²/V2)` (dead volumes included; the valve's
    /// flow–pressure coefficient and the leakage are not) against the mass
    /// matrix `M` (the legs' too when they have mass). A dict:
    /// "frequencies_hz" (6,) ascending, "dominant" (6 names: "surge", "sway",
    /// "heave", "roll", "pitch", "yaw"), "dominant_share" (6,) of each mode's
    /// kinetic energy, "shapes" (6, 6) one unit mode shape per row
    /// `[x, y, z (m), θx, θy, θz (rad)]` in W, "leg_stiffness" (6,) [N/m],
    /// "stiffness" and "mass" (6, 6). Raises ValueError for the ideal
    /// actuator (incompressible) or a pose no leg reaches.
    #[pyo3(signature = (pose = None))]
    fn natural_frequencies<'py>(&self, py: Python<'py>, pose: Option<PyPose>) -> Result<Bound<'py, PyDict>, Error> {
        let pose = pose.map_or(*self.inner.geometry().neutral(), |p| p.inner);
        let m = self.inner.natural_frequencies(&pose)?;
        let d = PyDict::new(py);
        let shapes: Vec<f64> = m.shapes.iter().flat_map(|s| s.iter().copied()).collect();
        d.set_item("frequencies_hz", convert::array1(py, &m.frequencies))?;
        d.set_item("dominant", m.dominant.to_vec())?;
        d.set_item("dominant_share", convert::array1(py, &m.dominant_share))?;
        d.set_item("shapes", convert::array2(py, 6, 6, shapes))?;
        d.set_item("leg_stiffness", convert::vec6(py, &m.leg_stiffness))?;
        d.set_item("stiffness", convert::mat6(py, &m.stiffness))?;
        d.set_item("mass", convert::mat6(py, &m.mass))?;
        Ok(d)
    }

    /// The exact sensor readings of `state`: leg lengths and speeds by
    /// inverse kinematics, pose, twist and pressures as they are.
    fn measure(&self, state: PyState) -> PyMeasurement {
        // ideal sensors draw no noise, so the generator's seed is never used
        let exact = Sensors::default();
        PyMeasurement { inner: measure(&self.inner, &state.inner, &exact, &mut SplitMix64(0)) }
    }

    /// `(type(self)._from_state, (state,))`: the parameters as JSON text.
    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResult<(Bound<'py, PyAny>, (String,))> {
        crate::pickle::reduce(slf.as_any(), "Plant", &slf.get().inner)
    }

    /// Rebuild, validated, from the state of `__reduce__` (for pickle and copy).
    #[classmethod]
    fn _from_state(_cls: &Bound<'_, pyo3::types::PyType>, state: &str) -> Result<Self, Error> {
        Ok(Self { inner: crate::pickle::load("Plant", state)? })
    }

    fn __repr__(&self) -> String {
        let p = &self.inner;
        format!(
            "Plant(actuation={:?}, mass={:?}, supply_pressure={:?}, min_length={:?}, stroke={:?})",
            self.actuation(),
            p.body().mass(),
            p.supply().pressure,
            p.geometry().min_length(),
            p.geometry().stroke()
        )
    }
}

/// A linear model's state, input and output names.
type LinearNames = (Vec<String>, Vec<String>, Vec<String>);

type LinearArrays<'py> =
    (Bound<'py, PyArray2<f64>>, Bound<'py, PyArray2<f64>>, Bound<'py, PyArray2<f64>>, Bound<'py, PyArray2<f64>>);

/// A dynamic matrix as a numpy array.
fn matrix<'py>(py: Python<'py>, m: &nalgebra::DMatrix<f64>) -> Bound<'py, PyArray2<f64>> {
    // nalgebra stores columns; the transpose's storage is the rows
    convert::array2(py, m.nrows(), m.ncols(), m.transpose().as_slice().to_vec())
}

/// The output blocks by name: a str or a sequence of str; `("pose",)` when not given.
fn output_blocks(given: Option<&Bound<'_, PyAny>>) -> Result<Vec<Output>, Error> {
    let Some(given) = given else { return Ok(vec![Output::Pose]) };
    let names: Vec<String> = if let Ok(one) = given.extract::<String>() {
        vec![one]
    } else {
        given.extract().map_err(|_| Error::ArgumentType {
            name: "outputs",
            message: format!("expected a str or a sequence of str, got {}", convert::kind_of(given)),
        })?
    };
    names.iter().map(|n| Output::from_name(n).map_err(Error::from)).collect()
}

fn input(given: &Bound<'_, PyAny>, at_rest_forces: Option<&Bound<'_, PyAny>>) -> Result<Input, Error> {
    let mut input = Input::new(commands("commands", given)?);
    if let Some(f) = at_rest_forces {
        input.at_rest_forces = Vec6::from(convert::vector::<6>("at_rest_forces", f)?);
    }
    Ok(input)
}

#[pymethods]
impl PyState {
    /// Platform pose.
    #[getter]
    fn pose(&self) -> PyPose {
        self.inner.pose.into()
    }

    /// Twist `[v, ω]` [m/s, rad/s], both in W, shape (6,).
    #[getter]
    fn twist<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        convert::vec6(py, &self.inner.twist.to_vec6())
    }

    /// Chamber pressures `[cap, rod]` per leg [Pa absolute], shape (6, 2).
    #[getter]
    fn pressures<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        convert::pairs6_array(py, &self.inner.pressures)
    }

    /// Hydraulic energy delivered at the valve ports since the start [J].
    #[getter]
    fn energy_in(&self) -> f64 {
        self.inner.energy.hydraulic_in
    }

    /// `(type(self)._from_state, (state,))`: the parameters as JSON text.
    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResult<(Bound<'py, PyAny>, (String,))> {
        crate::pickle::reduce(slf.as_any(), "State", &slf.get().inner)
    }

    /// Rebuild, validated, from the state of `__reduce__` (for pickle and copy).
    #[classmethod]
    fn _from_state(_cls: &Bound<'_, pyo3::types::PyType>, state: &str) -> Result<Self, Error> {
        Ok(Self { inner: crate::pickle::load("State", state)? })
    }

    /// Equal parameters and state, bit for bit.
    fn __eq__(&self, other: &Self) -> bool {
        crate::pickle::same(&self.inner, &other.inner)
    }

    fn __repr__(&self) -> String {
        format!(
            "State(pose={}, twist={:?})",
            PyPose::from(self.inner.pose).repr(),
            self.inner.twist.to_vec6().as_slice()
        )
    }
}

#[pymethods]
impl PyStateRate {
    /// `v̇` [m/s²] in W, shape (3,).
    #[getter]
    fn linear_acceleration<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        convert::vec3(py, &self.inner.linear_acceleration)
    }

    /// `ω̇` [rad/s²] in W, shape (3,).
    #[getter]
    fn angular_acceleration<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        convert::vec3(py, &self.inner.angular_acceleration)
    }

    /// `[ṗ_cap, ṗ_rod]` per leg [Pa/s], shape (6, 2).
    #[getter]
    fn pressure_rates<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        convert::pairs6_array(py, &self.inner.pressure_rates)
    }

    /// Leg lengths [m], shape (6,).
    #[getter]
    fn leg_lengths<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        convert::vec6(py, &self.inner.leg_lengths)
    }

    /// Leg speeds `l̇` [m/s], shape (6,).
    #[getter]
    fn leg_speeds<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        convert::vec6(py, &self.inner.leg_speeds)
    }

    /// Valve signals applied after saturation (and spool lag) [A or V], shape (6,).
    #[getter]
    fn applied_commands<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        convert::vec6(py, &self.inner.applied_commands)
    }

    /// Piston forces `A1 p1 − A2 p2` [N], shape (6,).
    #[getter]
    fn piston_forces<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        convert::vec6(py, &self.inner.piston_forces)
    }

    /// Friction forces, signed like the leg speeds [N], shape (6,).
    #[getter]
    fn friction_forces<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        convert::vec6(py, &self.inner.friction_forces)
    }

    /// Net axial force of each leg on the platform after friction and end
    /// stops [N], shape (6,).
    #[getter]
    fn leg_forces<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        convert::vec6(py, &self.inner.leg_forces)
    }

    /// `[net flow into the cap chamber, net flow out of the rod chamber]`
    /// per leg [m³/s], shape (6, 2).
    #[getter]
    fn valve_flows<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        convert::pairs6_array(py, &self.inner.valve_flows)
    }

    /// Total flow drawn from the supply [m³/s].
    #[getter]
    fn supply_flow(&self) -> f64 {
        self.inner.supply_flow
    }

    /// Hydraulic power `(ps − pT) Q_s` [W] ([D&P] Fig. 10d).
    #[getter]
    fn hydraulic_power(&self) -> f64 {
        self.inner.hydraulic_power
    }

    /// `(type(self)._from_state, (state,))`: the parameters as JSON text.
    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResult<(Bound<'py, PyAny>, (String,))> {
        crate::pickle::reduce(slf.as_any(), "StateRate", &slf.get().inner)
    }

    /// Rebuild, validated, from the state of `__reduce__` (for pickle and copy).
    #[classmethod]
    fn _from_state(_cls: &Bound<'_, pyo3::types::PyType>, state: &str) -> Result<Self, Error> {
        Ok(Self { inner: crate::pickle::load("StateRate", state)? })
    }

    /// Equal parameters and state, bit for bit.
    fn __eq__(&self, other: &Self) -> bool {
        crate::pickle::same(&self.inner, &other.inner)
    }

    fn __repr__(&self) -> String {
        format!(
            "StateRate(linear_acceleration={:?}, angular_acceleration={:?}, supply_flow={:?})",
            self.inner.linear_acceleration.as_slice(),
            self.inner.angular_acceleration.as_slice(),
            self.inner.supply_flow
        )
    }
}

#[pymethods]
impl PyMeasurement {
    #[new]
    #[pyo3(signature = (lengths, speeds, pose, twist = None, pressures = None))]
    fn new(
        lengths: &Bound<'_, PyAny>,
        speeds: &Bound<'_, PyAny>,
        pose: PyPose,
        twist: Option<&Bound<'_, PyAny>>,
        pressures: Option<&Bound<'_, PyAny>>,
    ) -> Result<Self, Error> {
        Ok(Self {
            inner: Measurement {
                lengths: Vec6::from(convert::finite_vector::<6>("lengths", lengths)?),
                speeds: Vec6::from(convert::finite_vector::<6>("speeds", speeds)?),
                pose: pose.inner,
                twist: twist_of(twist)?,
                pressures: pressures.map(|p| convert::pairs6("pressures", p)).transpose()?.unwrap_or([[0.0; 2]; 6]),
            },
        })
    }

    /// Leg lengths [m], shape (6,).
    #[getter]
    fn lengths<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        convert::vec6(py, &self.inner.lengths)
    }

    /// Leg speeds [m/s], shape (6,).
    #[getter]
    fn speeds<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        convert::vec6(py, &self.inner.speeds)
    }

    /// Platform pose.
    #[getter]
    fn pose(&self) -> PyPose {
        self.inner.pose.into()
    }

    /// Twist `[v, ω]` in W, shape (6,).
    #[getter]
    fn twist<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        convert::vec6(py, &self.inner.twist.to_vec6())
    }

    /// Chamber pressures `[cap, rod]` per leg [Pa], shape (6, 2).
    #[getter]
    fn pressures<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        convert::pairs6_array(py, &self.inner.pressures)
    }

    /// `(type(self)._from_state, (state,))`: the parameters as JSON text.
    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResult<(Bound<'py, PyAny>, (String,))> {
        crate::pickle::reduce(slf.as_any(), "Measurement", &slf.get().inner)
    }

    /// Rebuild, validated, from the state of `__reduce__` (for pickle and copy).
    #[classmethod]
    fn _from_state(_cls: &Bound<'_, pyo3::types::PyType>, state: &str) -> Result<Self, Error> {
        Ok(Self { inner: crate::pickle::load("Measurement", state)? })
    }

    /// Equal parameters and state, bit for bit.
    fn __eq__(&self, other: &Self) -> bool {
        crate::pickle::same(&self.inner, &other.inner)
    }

    fn __repr__(&self) -> String {
        format!(
            "Measurement(lengths={:?}, speeds={:?}, pose={})",
            self.inner.lengths.as_slice(),
            self.inner.speeds.as_slice(),
            PyPose::from(self.inner.pose).repr()
        )
    }
}

/// Register the classes on the module.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyPlant>()?;
    m.add_class::<PyState>()?;
    m.add_class::<PyStateRate>()?;
    m.add_class::<PyMeasurement>()?;
    Ok(())
}
