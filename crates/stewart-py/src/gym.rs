//! `stewart._Episode`: the Rust core of `stewart.gym.StewartEnv`. The plant,
//! scenario, sensors and clock of a `simulate` run (built from the same
//! option table), advanced one control period at a time under the caller's
//! valve commands, or under its leg-force commands through the model-based
//! controller's inner loop, so that a learning agent is the controller (or
//! its outer loop). One call per period: the inner loop, the RK4 steps, the
//! sensor readings and the tracking errors are all on this side.

use crate::convert;
use crate::errors::Error;
use crate::sim::prepare_setup;
use numpy::PyArray1;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use stewart_core::control::{Measurement, ModelBasedController, SplitMix64};
use stewart_core::math::Vec6;
use stewart_core::plant::{Input, Plant, State};
use stewart_core::trajectory::Trajectory;
use stewart_sim::Sensors;
use stewart_sim::simulate::{ControlRate, measure};

/// Length of an observation: leg lengths and speeds (6 + 6), chamber
/// pressures (12), position and orientation errors (3 + 3).
const OBSERVATION: usize = 30;

#[pyclass(module = "stewart", name = "_Episode")]
pub struct PyEpisode {
    plant: Plant,
    /// the inner loop of the force action (None: the actions are valve
    /// commands), as built and as it runs
    inner: Option<(ModelBasedController, ModelBasedController)>,
    /// the measurement behind the last observation (the inner loop's input)
    measured: Measurement,
    trajectory: Trajectory,
    sensors: Sensors,
    rng: SplitMix64,
    initial: State,
    state: State,
    dt: f64,
    /// RK4 steps per control period
    every: u64,
    /// RK4 steps of the episode
    total: u64,
    /// RK4 steps taken
    taken: u64,
}

impl PyEpisode {
    /// The observation at the present state, with the errors' squared norms.
    fn observe(&mut self) -> ([f64; OBSERVATION], f64, f64) {
        let t = self.taken as f64 * self.dt;
        let m = measure(&self.plant, &self.state, &self.sensors, &mut self.rng);
        self.measured = m;
        let desired = self.trajectory.sample(t);
        let e_p = desired.pose.position - self.state.pose.position;
        let e_o = (desired.pose.orientation * self.state.pose.orientation.inverse()).scaled_axis();
        let mut out = [0.0; OBSERVATION];
        out[..6].copy_from_slice(m.lengths.as_slice());
        out[6..12].copy_from_slice(m.speeds.as_slice());
        out[12..24].copy_from_slice(m.pressures.as_flattened());
        out[24..27].copy_from_slice(e_p.as_slice());
        out[27..30].copy_from_slice(e_o.as_slice());
        (out, e_p.norm(), e_o.norm())
    }
}

#[pymethods]
impl PyEpisode {
    /// An episode of the run `simulate(**options)` would make (its plant,
    /// scenario, duration, dt, control rate and sensors; its controller is
    /// the caller). `action` is "commands" (valve commands) or "forces"
    /// (piston forces through the inner loop of the model-based controller
    /// the options describe: its law, scheme and model errors). A continuous
    /// control rate raises ValueError, as does "forces" on a plant the
    /// model-based controller cannot drive.
    #[new]
    #[pyo3(signature = (action, **options))]
    fn new(action: &str, options: Option<&Bound<'_, PyDict>>) -> Result<Self, Error> {
        let (config, setup) = prepare_setup(options)?;
        let o = &setup.options;
        o.validate(&setup.plant)?;
        if o.control_rate == ControlRate::Continuous {
            return Err(Error::argument("control_rate", "is \"continuous\"; an environment steps at a control period"));
        }
        let inner = match action {
            "commands" => None,
            "forces" => {
                let c = config.model_based_controller(&config.base_plant()?, &setup.plant)?;
                Some((c.clone(), c))
            }
            other => {
                return Err(Error::argument("action", format!("is {other:?}; expected \"commands\" or \"forces\"")));
            }
        };
        // replaced by the first reset's reading
        let measured = measure(&setup.plant, &setup.initial, &Sensors::default(), &mut SplitMix64(0));
        Ok(Self {
            inner,
            measured,
            plant: setup.plant,
            trajectory: setup.trajectory,
            sensors: o.sensors,
            rng: SplitMix64(o.sensors.seed),
            initial: setup.initial,
            state: setup.initial,
            dt: o.dt,
            every: o.control_every(),
            total: o.steps(),
            taken: 0,
        })
    }

    /// The valve's rated command [A or V]: the scale of a command action of 1.
    #[getter]
    fn rated_command(&self) -> f64 {
        self.plant.valve().rated_command()
    }

    /// The piston forces [N] of force actions −1 and 1: the stall forces
    /// of the controller's model, retracting and extending.
    #[getter]
    fn force_range(&self) -> Option<(f64, f64)> {
        self.inner.as_ref().map(|(c, _)| (c.model().actuator.stall_retract, c.model().actuator.stall_extend))
    }

    /// The control period [s].
    #[getter]
    fn period(&self) -> f64 {
        self.every as f64 * self.dt
    }

    /// Back to the initial state at t = 0, the sensor noise drawn from
    /// `seed`; returns the first observation (30,).
    fn reset<'py>(&mut self, py: Python<'py>, seed: u64) -> Bound<'py, PyArray1<f64>> {
        self.state = self.initial;
        self.taken = 0;
        if let Some((initial, running)) = &mut self.inner {
            *running = initial.clone();
        }
        self.rng = SplitMix64(seed);
        convert::array1(py, &self.observe().0)
    }

    /// Hold `action` (6,) for one control period: valve commands [A or V],
    /// or piston forces [N] whose currents the inner loop sets at the
    /// period's start from the last observation's measurement. Returns
    /// `(observation (30,), |position error| [m], |orientation error|
    /// [rad], mean hydraulic power over the period [W], time [s],
    /// terminated, truncated)`: terminated when the state became non-finite
    /// (the state is then kept at the last finite one), truncated at the end
    /// of the scenario's duration.
    #[allow(clippy::type_complexity)]
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        action: &Bound<'py, PyAny>,
    ) -> Result<(Bound<'py, PyArray1<f64>>, f64, f64, f64, f64, bool, bool), Error> {
        let action = Vec6::from(convert::finite_vector::<6>("action", action)?);
        let commands = match &mut self.inner {
            None => action,
            Some((_, c)) => c.follow_forces(self.taken as f64 * self.dt, &action, &self.measured)?.currents,
        };
        let input = Input::new(commands);
        let energy = self.state.energy.hydraulic_in;
        let start = self.taken;
        let mut terminated = false;
        while self.taken < self.total && self.taken - start < self.every {
            let next = stewart_sim::step(&self.plant, &self.state, &input, self.dt);
            if !next.is_finite() {
                terminated = true;
                break;
            }
            self.state = next;
            self.taken += 1;
        }
        let elapsed = (self.taken - start) as f64 * self.dt;
        let power = if elapsed > 0.0 { (self.state.energy.hydraulic_in - energy) / elapsed } else { 0.0 };
        let (obs, e_p, e_o) = self.observe();
        let t = self.taken as f64 * self.dt;
        Ok((convert::array1(py, &obs), e_p, e_o, power, t, terminated, self.taken >= self.total))
    }
}
