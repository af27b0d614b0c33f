//! The closed loop: plant integrated by RK4 at `dt` (or by an
//! error-controlled pair between the controller's ticks), a controller
//! sampled at its own rate with zero-order hold (or evaluated at every RK4
//! stage), leg sensors, recording and metrics.

use crate::adaptive::{
    Pair, StepFailure, Stepper, Tolerances, floor_pressures, local_stable_dt, plant_rates, plant_stepper,
};
use crate::config::SetupError;
use crate::integrator::{rk4_state, step};
use crate::mcap_out::OutputError;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};
use stewart_core::control::{Command, ControlError, Controller, Measurement, SplitMix64};
use stewart_core::kinematics::inverse_kinematics;
use stewart_core::math::{Vec3, Vec6};
use stewart_core::plant::STATE_LEN;
use stewart_core::plant::{Actuation, Input, Plant, State, StateRate, derivative};
use stewart_core::trajectory::{DesiredMotion, Trajectory};
use stewart_core::{ParameterError, Pose};
use thiserror::Error;

/// When the controller runs.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ControlRate {
    /// sampled at this rate [Hz] with zero-order hold
    Hz(f64),
    /// evaluated at every RK4 stage (docs/model.md §8)
    Continuous,
}

/// How the plant's state is advanced in time.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Integrator {
    /// classical RK4 at the fixed step `dt`
    Rk4,
    /// an embedded pair with error control ([`crate::adaptive`]); its steps
    /// land on every controller tick and record sample of the `dt` grid
    Adaptive { pair: Pair, tolerances: Tolerances },
}

/// Leg sensors: resolution (quantisation step) and white noise, seeded.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Sensors {
    /// length quantisation [m] (0 = none)
    pub length_resolution: f64,
    /// standard deviation of length noise [m]
    pub length_noise: f64,
    /// speed quantisation [m/s] (0 = none)
    pub speed_resolution: f64,
    /// standard deviation of speed noise [m/s]
    pub speed_noise: f64,
    pub seed: u64,
}

/// Options of a run.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SimOptions {
    /// simulated time [s] (default 10)
    pub duration: f64,
    /// RK4 step [s] (default 1e-4)
    pub dt: f64,
    /// default 1 kHz
    pub control_rate: ControlRate,
    /// recorded samples per second [Hz] (default 500)
    pub record_rate: f64,
    /// start of the after-transient window of the metrics [s] (default 1)
    pub transient: f64,
    pub sensors: Sensors,
    /// keep every record in [`Run::records`] (default true); without,
    /// records only reach the caller's sink and a run's memory does not
    /// grow with its duration
    pub keep_records: bool,
    /// default [`Integrator::Rk4`]
    pub integrator: Integrator,
}

impl Default for SimOptions {
    fn default() -> Self {
        Self {
            duration: 10.0,
            dt: 1e-4,
            control_rate: ControlRate::Hz(1000.0),
            record_rate: 500.0,
            transient: 1.0,
            sensors: Sensors::default(),
            keep_records: true,
            integrator: Integrator::Rk4,
        }
    }
}

/// The most RK4 steps a run may take (`duration / dt`): about 3 hours of
/// wall time at the reference run's speed (1.2 µs a step); more is
/// refused up front.
pub const MAX_STEPS: f64 = 1e10;

/// Records reserved up front when a run keeps them (the vector grows past
/// this as the run goes).
const RECORDS_RESERVED: u64 = 4096;

/// A run checks for cancellation every this many steps, and calls its
/// progress hook there once [`PROGRESS_EVERY`] of wall time has passed.
const POLL_STEPS: u64 = 16;

/// Wall time between two calls of a run's progress hook.
pub const PROGRESS_EVERY: Duration = stewart_core::cancel::POLL_EVERY;

impl SimOptions {
    /// RK4 steps of the run: `duration / dt`, a whole number once validated.
    pub fn steps(&self) -> u64 {
        (self.duration / self.dt).round() as u64
    }

    /// Steps between two recorded samples: `1 / record_rate` rounded to
    /// whole steps (so the realised rate is `1 / (record_every · dt)`).
    pub fn record_every(&self) -> u64 {
        ((1.0 / self.record_rate) / self.dt).round().max(1.0) as u64
    }

    /// Steps between two controller updates, rounded as
    /// [`record_every`](Self::record_every); 1 for a continuous law.
    pub fn control_every(&self) -> u64 {
        match self.control_rate {
            ControlRate::Hz(r) => ((1.0 / r) / self.dt).round().max(1.0) as u64,
            ControlRate::Continuous => 1,
        }
    }

    /// The number of records a run of these options makes: one every
    /// `1 / record_rate` (rounded to whole steps) from 0, and the last
    /// state.
    pub fn record_count(&self) -> u64 {
        let (steps, every) = (self.steps(), self.record_every());
        steps / every + 1 + u64::from(!steps.is_multiple_of(every))
    }

    /// Check the options against the plant (docs/model.md §10).
    pub fn validate(&self, plant: &Plant) -> Result<(), ParameterError> {
        let pos = |f: &str, v: f64| {
            if v.is_finite() && v > 0.0 { Ok(()) } else { Err(ParameterError::new(f, v, "must be finite and > 0")) }
        };
        pos("duration", self.duration)?;
        pos("dt", self.dt)?;
        pos("record_rate", self.record_rate)?;
        if !(self.transient.is_finite() && self.transient >= 0.0) {
            return Err(ParameterError::new("transient", self.transient, "must be finite and >= 0"));
        }
        if self.dt > self.duration {
            return Err(ParameterError::new("dt", self.dt, format!("is longer than the duration {} s", self.duration)));
        }
        if let Integrator::Adaptive { tolerances, .. } = self.integrator {
            pos("rtol", tolerances.rtol)?;
            pos("atol", tolerances.atol)?;
            if plant.actuation() == Actuation::Ideal {
                return Err(ParameterError::new(
                    "integrator",
                    "bs3",
                    "needs the hydraulic plant: the ideal actuator's force jumps where a leg comes to rest \
                     (docs/model.md §6.4), and error-controlled steps shrink to microseconds chasing it; \
                     use integrator rk4 with plant ideal",
                ));
            }
            if self.control_rate == ControlRate::Continuous {
                return Err(ParameterError::new(
                    "control_rate",
                    "continuous",
                    "needs integrator rk4: a law evaluated at every stage would also run in the adaptive \
                     integrator's rejected steps; give a rate in Hz",
                ));
            }
        }
        let bound = plant.max_stable_dt();
        // the adaptive integrator guards its own steps; dt is only its grid of ticks and samples
        if self.integrator == Integrator::Rk4 && self.dt > bound {
            return Err(ParameterError::new(
                "dt",
                self.dt,
                format!(
                    "exceeds this plant's RK4 stability bound {bound:.3e} s (stiff chambers, friction or end stops)"
                ),
            ));
        }
        if let ControlRate::Hz(r) = self.control_rate {
            pos("control_rate", r)?;
            if 1.0 / r < self.dt * (1.0 - 1e-9) {
                return Err(ParameterError::new(
                    "control_rate",
                    r,
                    format!("is faster than the plant step 1/dt = {} Hz", 1.0 / self.dt),
                ));
            }
        }
        let steps = self.duration / self.dt;
        if steps > MAX_STEPS {
            return Err(ParameterError::new(
                "dt",
                format!("{:?}", self.dt),
                format!(
                    "with duration {} s gives {steps:.3e} RK4 steps, more than the limit {MAX_STEPS:e}; \
                     raise dt or shorten the duration",
                    self.duration
                ),
            ));
        }
        // the step count is rounded only within the rounding of duration / dt itself
        let whole = steps.round();
        if (steps - whole).abs() > 1e-9 * whole.max(1.0) {
            return Err(ParameterError::new(
                "duration",
                self.duration,
                format!(
                    "is {} steps of dt = {} s; it must be a whole number of steps (e.g. {} s or {} s)",
                    (steps * 1e6).round() / 1e6,
                    self.dt,
                    steps.floor().max(1.0) * self.dt,
                    steps.ceil() * self.dt
                ),
            ));
        }
        if self.record_rate * self.dt > 1.0 + 1e-9 {
            return Err(ParameterError::new(
                "record_rate",
                self.record_rate,
                format!("is faster than the plant step: at most 1/dt = {} Hz at dt = {} s", 1.0 / self.dt, self.dt),
            ));
        }
        let s = &self.sensors;
        for (f, v) in [
            ("sensors.length_resolution", s.length_resolution),
            ("sensors.length_noise", s.length_noise),
            ("sensors.speed_resolution", s.speed_resolution),
            ("sensors.speed_noise", s.speed_noise),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(ParameterError::new(f, v, "must be finite and >= 0"));
            }
        }
        Ok(())
    }
}

/// One recorded sample.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Record {
    /// simulated time [s]
    pub time: f64,
    pub pose: Pose,
    pub desired: Pose,
    /// `p_des − p` [m]
    pub position_error: Vec3,
    /// `log(R_des Rᵀ)^∨` [rad]
    pub orientation_error: Vec3,
    /// the position error as the controller sees it: `p_des` less the pose
    /// its law used at its last update (OEJF: FK through its own model's
    /// joint vectors; OS and PID: the measured pose; JS: the desired pose,
    /// so 0) [m]. The update is at this record's time when the control and
    /// record ticks coincide (as by default, and for a continuous law).
    pub estimated_position_error: Vec3,
    /// the orientation error as the controller sees it, as above [rad]
    pub estimated_orientation_error: Vec3,
    pub leg_lengths: Vec6,
    pub leg_speeds: Vec6,
    /// valve commands held over this sample [A or V]
    pub currents: Vec6,
    /// net axial leg forces on the platform [N]
    pub leg_forces: Vec6,
    /// `[cap, rod]` [Pa]
    pub pressures: [[f64; 2]; 6],
    /// `[into cap, out of rod]` [m³/s]
    pub valve_flows: [[f64; 2]; 6],
    /// [m³/s]
    pub supply_flow: f64,
    /// `(ps − pT) Q_s` [W]
    pub power: f64,
    /// the controller saturated at the last update
    pub saturated: bool,
}

/// A run stopped early.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum SimulationError {
    #[error("invalid option: {0}")]
    Parameter(#[from] ParameterError),
    /// the run could not be set up from its options (a bad value, a file)
    #[error("{0}")]
    Setup(#[from] SetupError),
    #[error("controller failed at t = {time:.4} s: {source}")]
    Control { time: f64, source: ControlError },
    /// the RK4 step ending at `time` gave a non-finite state; the state it
    /// started from is the last finite one
    #[error("the plant state became non-finite at t = {time:.4} s")]
    Diverged { time: f64, last_finite_state: Box<State> },
    #[error("interrupted at t = {time:.4} s")]
    Interrupted { time: f64 },
    /// the scenario's desired motion at `time` is not finite or beyond
    /// ±[`MAX_MOTION`](stewart_core::trajectory::MAX_MOTION): a frequency or
    /// a file's values so large that it overflows or no platform follows
    #[error(
        "the scenario's desired motion at t = {time:.4} s is not finite or beyond ±{:e} (m, rad and their rates): \
         its amplitude, step size, frequency or file values are out of range",
        stewart_core::trajectory::MAX_MOTION
    )]
    Scenario { time: f64 },
    #[error("output failed at t = {time:.4} s: {source}")]
    Output { time: f64, source: OutputError },
    /// the adaptive integrator could not meet its tolerances (a step below
    /// the minimum, or too many rejections of one step)
    #[error("{}", step_failure_text(.0))]
    Step(StepFailure),
}

fn step_failure_text(f: &StepFailure) -> String {
    match *f {
        StepFailure::TooSmall { time, step } => format!(
            "the adaptive integrator's step fell to {step:.3e} s at t = {time:.4} s, below the minimum {:e} s; \
             loosen rtol/atol or use integrator rk4",
            crate::adaptive::MIN_STEP
        ),
        StepFailure::TooManyRejections { time, step } => format!(
            "the adaptive integrator rejected the step at t = {time:.4} s {} times (last tried {step:.3e} s); \
             loosen rtol/atol or use integrator rk4",
            crate::adaptive::MAX_REJECTIONS
        ),
    }
}

impl SimulationError {
    /// simulated time of the failure, if any
    pub fn time(&self) -> Option<f64> {
        match self {
            SimulationError::Parameter(_) | SimulationError::Setup(_) => None,
            SimulationError::Control { time, .. }
            | SimulationError::Diverged { time, .. }
            | SimulationError::Interrupted { time }
            | SimulationError::Scenario { time }
            | SimulationError::Output { time, .. } => Some(*time),
            SimulationError::Step(StepFailure::TooSmall { time, .. } | StepFailure::TooManyRejections { time, .. }) => {
                Some(*time)
            }
        }
    }
}

/// A finished run: its samples, and the timing of the loop.
#[derive(Clone, Debug, PartialEq)]
pub struct Run {
    /// every record, when the options asked to keep them (else empty)
    pub records: Vec<Record>,
    /// wall time of the loop [s]
    pub wall_time: f64,
    /// wall time of the RK4 plant steps: the loop's wall time less the time
    /// spent in controller updates, sensors and records [s]
    pub plant_time: f64,
    /// simulated time [s]
    pub duration: f64,
    /// integration steps taken (accepted)
    pub steps: u64,
    /// steps the adaptive integrator rejected (0 for RK4)
    pub rejected_steps: u64,
    /// evaluations of the plant's rates, those of the records included
    pub evaluations: u64,
    /// samples per second as realised: `1 / (record_every · dt)` [Hz]
    pub record_rate: f64,
    /// controller updates per second as realised, `1 / (control_every · dt)`;
    /// `None` for a law evaluated at every RK4 stage [Hz]
    pub control_rate: Option<f64>,
    /// hydraulic energy in, the final state's running integral [J]
    pub energy_in: f64,
    pub final_state: State,
}

/// Sensor readings of a state (lengths and speeds with noise and
/// quantisation); the pose, twist and pressures are passed exactly.
pub fn measure(plant: &Plant, state: &State, sensors: &Sensors, rng: &mut SplitMix64) -> Measurement {
    let legs = inverse_kinematics(plant.geometry(), &state.pose);
    let mut lengths = legs.lengths;
    let mut speeds = legs.rates(&state.twist);
    let q = |v: f64, r: f64| if r > 0.0 { (v / r).round() * r } else { v };
    for i in 0..6 {
        if sensors.length_noise > 0.0 {
            lengths[i] += sensors.length_noise * rng.normal();
        }
        if sensors.speed_noise > 0.0 {
            speeds[i] += sensors.speed_noise * rng.normal();
        }
        lengths[i] = q(lengths[i], sensors.length_resolution);
        speeds[i] = q(speeds[i], sensors.speed_resolution);
    }
    Measurement { lengths, speeds, pose: state.pose, twist: state.twist, pressures: state.pressures }
}

/// The loops' divergence check, cheap enough for every step: a NaN or an
/// infinity anywhere in the pose, twist or pressures makes the sum
/// non-finite.
pub fn state_is_finite(s: &State) -> bool {
    let sum = s.pose.position.sum()
        + s.pose.orientation.coords.sum()
        + s.twist.linear.sum()
        + s.twist.angular.sum()
        + s.pressures.iter().flatten().sum::<f64>();
    sum.is_finite()
}

pub(crate) fn input_of(plant: &Plant, command: &Command) -> Input {
    let mut input = Input::new(command.currents);
    if plant.actuation() == Actuation::Ideal {
        input.at_rest_forces = command.forces;
    }
    input
}

fn record(time: f64, state: &State, desired: &DesiredMotion, rate: &StateRate, command: &Command) -> Record {
    Record {
        time,
        pose: state.pose,
        desired: desired.pose,
        position_error: desired.pose.position - state.pose.position,
        orientation_error: (desired.pose.orientation * state.pose.orientation.inverse()).scaled_axis(),
        estimated_position_error: desired.pose.position - command.pose.position,
        estimated_orientation_error: (desired.pose.orientation * command.pose.orientation.inverse()).scaled_axis(),
        leg_lengths: rate.leg_lengths,
        leg_speeds: rate.leg_speeds,
        currents: rate.applied_commands,
        leg_forces: rate.leg_forces,
        pressures: state.pressures,
        valve_flows: rate.valve_flows,
        supply_flow: rate.supply_flow,
        power: rate.hydraulic_power,
        saturated: command.saturated,
    }
}

/// The first non-finite valve command of `command`, as a control failure
/// naming the leg and the value: a NaN would otherwise pass the plant's
/// pressure floor (`f64::max` ignores it) and the run would go on.
fn check_command(command: &Command) -> Result<(), ControlError> {
    match command.currents.iter().position(|c| !c.is_finite()) {
        None => Ok(()),
        Some(leg) => Err(ControlError::External(format!(
            "the valve command of L{} is {}; a controller must return finite commands",
            leg + 1,
            command.currents[leg]
        ))),
    }
}

/// What both loops (fixed RK4 and adaptive) keep between samples: the
/// sensors' generator, the held command, the records kept and the wall
/// time spent outside the plant steps.
struct Sampler {
    rng: SplitMix64,
    command: Command,
    records: Vec<Record>,
    keep_records: bool,
    /// wall time of everything but the plant steps (controller, sensors, records, output)
    loop_time: f64,
}

impl Sampler {
    fn new(options: &SimOptions, initial: &State) -> Self {
        let reserved = if options.keep_records { options.record_count().min(RECORDS_RESERVED) } else { 0 };
        Self {
            rng: SplitMix64(options.sensors.seed),
            command: Command {
                currents: Vec6::zeros(),
                forces: Vec6::repeat(f64::NAN),
                saturated: false,
                pose: initial.pose,
            },
            records: Vec::with_capacity(reserved as usize),
            keep_records: options.keep_records,
            loop_time: 0.0,
        }
    }

    /// At time `t`: the controller's update when `control_now`, then the
    /// record when `record_now` (handed to `sink`, kept when asked).
    /// Returns the record's full rate, when one was made.
    #[allow(clippy::too_many_arguments)]
    fn sample(
        &mut self,
        t: f64,
        control_now: bool,
        record_now: bool,
        plant: &Plant,
        controller: &mut dyn Controller,
        trajectory: &Trajectory,
        state: &State,
        sensors: &Sensors,
        sink: &mut dyn FnMut(&Record) -> Result<(), OutputError>,
    ) -> Result<Option<StateRate>, SimulationError> {
        if !(control_now || record_now) {
            return Ok(None);
        }
        let t_loop = Instant::now();
        let desired = trajectory.sample(t);
        if !desired.is_in_range() {
            return Err(SimulationError::Scenario { time: t });
        }
        if control_now {
            let control_err = |source: ControlError| SimulationError::Control { time: t, source };
            let m = measure(plant, state, sensors, &mut self.rng);
            self.command = controller.update(t, &desired, &m).map_err(control_err)?;
            check_command(&self.command).map_err(control_err)?;
        }
        let mut rate = None;
        if record_now {
            let r_rate = derivative(plant, state, &input_of(plant, &self.command));
            let r = record(t, state, &desired, &r_rate, &self.command);
            sink(&r).map_err(|source| SimulationError::Output { time: t, source })?;
            if self.keep_records {
                self.records.push(r);
            }
            rate = Some(r_rate);
        }
        self.loop_time += t_loop.elapsed().as_secs_f64();
        Ok(rate)
    }
}

/// Run the closed loop from `initial` and hand every record to `sink`
/// (which may write it out and may stop the run by returning an error);
/// the records are also kept in [`Run::records`] when
/// [`SimOptions::keep_records`] says so. `cancel` is polled every 16 RK4
/// steps and `progress(t)` called there once [`PROGRESS_EVERY`] (20 ms) of
/// wall time has passed since its last call, whatever the step and the
/// record rate, so a caller can poll for signals in `progress` and store
/// true in `cancel` (the run ends as [`SimulationError::Interrupted`]).
#[allow(clippy::too_many_arguments)]
pub fn simulate_with(
    plant: &Plant,
    controller: &mut dyn Controller,
    trajectory: &Trajectory,
    initial: State,
    options: &SimOptions,
    cancel: Option<&AtomicBool>,
    progress: &mut dyn FnMut(f64),
    sink: &mut dyn FnMut(&Record) -> Result<(), OutputError>,
) -> Result<Run, SimulationError> {
    options.validate(plant)?;
    if let Integrator::Adaptive { pair, tolerances } = options.integrator {
        let stepper = plant_stepper(plant, pair.tableau(), tolerances);
        return simulate_adaptive(plant, controller, trajectory, initial, options, stepper, cancel, progress, sink);
    }
    let started = Instant::now();
    let dt = options.dt;
    let steps = options.steps();
    let record_every = options.record_every();
    let control_every = options.control_every();
    let mut state = initial;
    let mut sampler = Sampler::new(options, &initial);
    let mut last_progress = started;
    let control_err = |time: f64| move |source: ControlError| SimulationError::Control { time, source };
    let continuous = options.control_rate == ControlRate::Continuous;

    for k in 0..=steps {
        let t = k as f64 * dt;
        let control_now = k % control_every == 0;
        let record_now = k % record_every == 0 || k == steps;
        sampler.sample(t, control_now, record_now, plant, controller, trajectory, &state, &options.sensors, sink)?;
        if k == steps {
            break;
        }
        // on a wall-time budget, not per record: a fine dt or a slow record rate stays responsive
        if k % POLL_STEPS == 0 {
            let now = Instant::now();
            if now.duration_since(last_progress) >= PROGRESS_EVERY {
                last_progress = now;
                progress(t);
            }
            if cancel.is_some_and(|c| c.load(Ordering::Relaxed)) {
                return Err(SimulationError::Interrupted { time: t });
            }
        }
        let next = if continuous {
            // the law at every RK4 stage, on the exact stage state (sensors as configured)
            let mut failure = None;
            let next = rk4_state(&state, dt, |offset, s| {
                let m = measure(plant, s, &options.sensors, &mut sampler.rng);
                let tau = t + offset;
                match controller.update(tau, &trajectory.sample(tau), &m).and_then(|c| check_command(&c).map(|()| c)) {
                    Ok(c) => sampler.command = c,
                    Err(e) => failure = Some(e),
                }
                derivative(plant, s, &input_of(plant, &sampler.command))
            });
            if let Some(e) = failure {
                return Err(control_err(t)(e));
            }
            next
        } else {
            step(plant, &state, &input_of(plant, &sampler.command), dt)
        };
        if !state_is_finite(&next) {
            return Err(SimulationError::Diverged { time: t + dt, last_finite_state: Box::new(state) });
        }
        state = next;
    }
    let wall_time = started.elapsed().as_secs_f64();
    Ok(Run {
        records: sampler.records,
        wall_time,
        plant_time: (wall_time - sampler.loop_time).max(0.0),
        duration: steps as f64 * dt,
        steps,
        rejected_steps: 0,
        evaluations: 4 * steps + options.record_count(),
        record_rate: 1.0 / (record_every as f64 * dt),
        control_rate: (!continuous).then(|| 1.0 / (control_every as f64 * dt)),
        energy_in: state.energy.hydraulic_in,
        final_state: state,
    })
}

/// The loop of [`simulate_with`] under the adaptive integrator: from one
/// event of the `dt` grid (a controller tick, a record sample, the end) to
/// the next in as many error-controlled steps as the tolerances need, under
/// the command held since the last tick. The rate of a record sample is
/// the first stage of the steps that follow it.
#[allow(clippy::too_many_arguments)]
fn simulate_adaptive(
    plant: &Plant,
    controller: &mut dyn Controller,
    trajectory: &Trajectory,
    initial: State,
    options: &SimOptions,
    mut stepper: Stepper<STATE_LEN>,
    cancel: Option<&AtomicBool>,
    progress: &mut dyn FnMut(f64),
    sink: &mut dyn FnMut(&Record) -> Result<(), OutputError>,
) -> Result<Run, SimulationError> {
    let started = Instant::now();
    let dt = options.dt;
    let steps = options.steps();
    let record_every = options.record_every();
    let control_every = options.control_every();
    let mut state = initial;
    let mut sampler = Sampler::new(options, &initial);
    let mut last_progress = started;
    // the rate at `state` under the held command, when still valid (FSAL)
    let mut first_stage = None;
    // the friction and end-stop part of the plant's bound: the ideal plant's
    let other_bounds = plant.ideal().max_stable_dt();
    let mut k = 0;
    loop {
        let t = k as f64 * dt;
        let control_now = k % control_every == 0;
        let record_now = k % record_every == 0 || k == steps;
        let rate = sampler.sample(
            t,
            control_now,
            record_now,
            plant,
            controller,
            trajectory,
            &state,
            &options.sensors,
            sink,
        )?;
        if control_now {
            // a new held command: the last step's final stage no longer applies
            first_stage = None;
        }
        if let Some(rate) = rate {
            stepper.counters.evaluations += 1;
            first_stage = Some(rate.to_array());
        }
        if k == steps {
            break;
        }
        let now = Instant::now();
        if now.duration_since(last_progress) >= PROGRESS_EVERY {
            last_progress = now;
            progress(t);
        }
        if cancel.is_some_and(|c| c.load(Ordering::Relaxed)) {
            return Err(SimulationError::Interrupted { time: t });
        }
        let next = (k / control_every + 1) * control_every;
        let next = next.min((k / record_every + 1) * record_every).min(steps);
        let input = input_of(plant, &sampler.command);
        // the stiffness guard for this interval, from the plant's bound where it is now
        stepper.guard_from_rk4_bound(local_stable_dt(plant, &state, &input, other_bounds));
        let k1 = match first_stage {
            Some(k1) => k1,
            None => {
                stepper.counters.evaluations += 1;
                plant_rates(plant, &state, &input)
            }
        };
        let rate = |x: &[f64; STATE_LEN]| plant_rates(plant, &State::from_array(x), &input);
        let (x, last) = stepper
            .advance(&state.to_array(), &k1, t, next as f64 * dt, rate, floor_pressures)
            .map_err(SimulationError::Step)?;
        let advanced = State::from_array(&x);
        if !state_is_finite(&advanced) {
            return Err(SimulationError::Diverged { time: next as f64 * dt, last_finite_state: Box::new(state) });
        }
        state = advanced;
        first_stage = last;
        k = next;
    }
    let wall_time = started.elapsed().as_secs_f64();
    Ok(Run {
        records: sampler.records,
        wall_time,
        plant_time: (wall_time - sampler.loop_time).max(0.0),
        duration: steps as f64 * dt,
        steps: stepper.counters.accepted,
        rejected_steps: stepper.counters.rejected,
        evaluations: stepper.counters.evaluations,
        record_rate: 1.0 / (record_every as f64 * dt),
        control_rate: Some(1.0 / (control_every as f64 * dt)),
        energy_in: state.energy.hydraulic_in,
        final_state: state,
    })
}

/// [`simulate_with`] without cancellation, progress or sink.
pub fn simulate(
    plant: &Plant,
    controller: &mut dyn Controller,
    trajectory: &Trajectory,
    initial: State,
    options: &SimOptions,
) -> Result<Run, SimulationError> {
    simulate_with(plant, controller, trajectory, initial, options, None, &mut |_| {}, &mut |_| Ok(()))
}

#[cfg(test)]
mod tests {
    use super::*;
    use stewart_core::Twist;
    use stewart_core::trajectory::PaperTrajectory;

    struct Zero(Pose);

    impl Controller for Zero {
        fn update(&mut self, _: f64, _: &DesiredMotion, _: &Measurement) -> Result<Command, ControlError> {
            Ok(Command { currents: Vec6::zeros(), forces: Vec6::repeat(f64::NAN), saturated: false, pose: self.0 })
        }
    }

    #[test]
    fn a_diverging_run_stops_with_the_time_and_the_last_finite_state() {
        let plant = Plant::davliakos2008();
        let home = *plant.geometry().neutral();
        let trajectory = Trajectory::Paper(PaperTrajectory::new(home));
        let (mut initial, _) = plant.equilibrium(&home).unwrap();
        // finite, but its gyroscopic term ω × (I ω) overflows in the first step
        initial.twist = Twist::new(Vec3::zeros(), Vec3::new(1e200, 1e200, 0.0));
        assert!(state_is_finite(&initial));
        let options = SimOptions { duration: 0.1, ..SimOptions::default() };
        let err = simulate(&plant, &mut Zero(home), &trajectory, initial, &options).expect_err("the state overflows");
        let SimulationError::Diverged { time, last_finite_state } = &err else { panic!("{err:?}") };
        assert_eq!(*time, options.dt);
        assert_eq!(**last_finite_state, initial);
        assert_eq!(err.to_string(), "the plant state became non-finite at t = 0.0001 s");
    }
}
