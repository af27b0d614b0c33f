//! The controller handle (a controller of the run options, updated by the
//! caller) and the closed-loop handle (the run of the run options, advanced
//! step by step exactly as `stewart_sim::simulate` runs it).

use crate::handle::{self, Failure, Handle, Kind, Outcome, Status, finite, output, text};
use crate::{read_pose, write_pose};
use std::ffi::c_char;
use stewart_core::control::{Command, ControlError, Controller, Measurement, SplitMix64};
use stewart_core::kinematics::{Pose, Twist, inverse_kinematics};
use stewart_core::math::{Vec3, Vec6};
use stewart_core::plant::{Actuation, Input, Plant, State, derivative};
use stewart_core::trajectory::{DesiredMotion, Trajectory};
use stewart_sim::config::{ControllerName, LawName, RunConfig, SchemeName, Setup};
use stewart_sim::simulate::measure;
use stewart_sim::{ControlRate, SimOptions, rk4_state, step};

/// The run options of a TOML text (the keys of `stewart simulate`'s config
/// file); NULL or "" for the defaults.
///
/// # Safety
/// `options` is NULL or a NUL-terminated string.
unsafe fn run_config(options: *const c_char) -> Outcome<RunConfig> {
    if options.is_null() {
        return Ok(RunConfig::default());
    }
    // SAFETY: the caller's promise
    let toml = unsafe { text(options, "options") }?;
    RunConfig::from_toml(toml).map_err(|e| Failure::invalid(format!("options: {e}")))
}

fn setup(config: &RunConfig) -> Outcome<Setup> {
    config.build().map_err(|e| Failure::invalid(e.to_string()))
}

/// A controller's update failed, or returned a non-finite command.
fn checked(update: Result<Command, ControlError>, t: f64) -> Outcome<Command> {
    let command = update.map_err(|e| Failure::failed(format!("the controller failed at t = {t} s: {e}")))?;
    match command.currents.iter().position(|c| !c.is_finite()) {
        None => Ok(command),
        Some(leg) => Err(Failure::failed(format!(
            "the controller's valve command of L{} is {} at t = {t} s",
            leg + 1,
            command.currents[leg]
        ))),
    }
}

/// A controller of the run options, updated by the caller.
pub struct ControllerState {
    controller: Box<dyn Controller + Send>,
    /// the OS scheme needs the measured pose and twist, the force-loop law the pressures
    needs_full_measurement: bool,
}

impl Kind for ControllerState {
    const TAG: u64 = 0x5354_4557_4354_524c; // "STEWCTRL"
    const NAME: &'static str = "stewart_controller";
}

pub type StewartController = Handle<ControllerState>;

/// `stewart_controller_create`: the controller of the run options `options`
/// (TOML text with the keys of `stewart simulate`'s config file, such as
/// `preset`, `scheme`, `law`, `natural_frequency`; NULL or "" for the
/// defaults), at rest at the preset's neutral pose.
///
/// # Safety
/// `options` is NULL or a NUL-terminated string; `out` NULL or writable.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn stewart_controller_create(options: *const c_char, out: *mut *mut StewartController) -> Status {
    let make = || {
        // SAFETY: the caller's promise
        let config = unsafe { run_config(options) }?;
        let needs_full_measurement = config.controller == ControllerName::ModelBased
            && (config.scheme == SchemeName::Os || config.law == LawName::ForceLoop);
        Ok(ControllerState { controller: setup(&config)?.controller, needs_full_measurement })
    };
    // SAFETY: passed on
    unsafe { handle::create(out, make) }
}

/// `stewart_controller_destroy`.
///
/// # Safety
/// `controller` is NULL or a controller handle not used afterwards.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn stewart_controller_destroy(controller: *mut StewartController) {
    // SAFETY: passed on
    unsafe { handle::destroy(controller) }
}

/// `n` when it is one of the two lengths an array may have.
fn one_of(n: usize, lengths: [usize; 2], name: &str) -> Outcome<usize> {
    if lengths.contains(&n) {
        return Ok(n);
    }
    Err(Failure::new(Status::BadLength, format!("{name} has {n} elements, expected {} or {}", lengths[0], lengths[1])))
}

/// The desired motion of 7 doubles (a pose held still) or 19 (pose, twist,
/// linear and angular acceleration).
pub(crate) fn read_desired(d: &[f64]) -> Outcome<DesiredMotion> {
    let pose = read_pose(&d[..7], "desired")?;
    let v = |i: usize| if d.len() == 19 { Vec3::new(d[i], d[i + 1], d[i + 2]) } else { Vec3::zeros() };
    Ok(DesiredMotion { pose, twist: Twist::new(v(7), v(10)), linear_acceleration: v(13), angular_acceleration: v(16) })
}

fn write_desired(d: &DesiredMotion, out: &mut [f64]) {
    write_pose(&d.pose, &mut out[..7]);
    let parts = [d.twist.linear, d.twist.angular, d.linear_acceleration, d.angular_acceleration];
    for (k, part) in parts.iter().enumerate() {
        out[7 + 3 * k..10 + 3 * k].copy_from_slice(part.as_slice());
    }
}

/// The measurement of 12 doubles (lengths, speeds) or 37 (those, the pose
/// 7, the twist 6, cap and rod pressures per leg 12); the parts not given
/// are NaN, so a law that would use them cannot return a finite command.
fn read_measurement(m: &[f64], needs_full: bool) -> Outcome<Measurement> {
    if needs_full && m.len() != 37 {
        return Err(Failure::new(
            Status::BadLength,
            format!(
                "measured has {} elements; this controller (scheme os or law force-loop) needs all 37: \
                 lengths, speeds, pose, twist, pressures",
                m.len()
            ),
        ));
    }
    let lengths = Vec6::from_column_slice(&m[..6]);
    let speeds = Vec6::from_column_slice(&m[6..12]);
    if m.len() == 12 {
        let nan = Vec3::repeat(f64::NAN);
        let pose = Pose::new(nan, nalgebra::Unit::new_unchecked(nalgebra::Quaternion::new(f64::NAN, 0.0, 0.0, 0.0)));
        return Ok(Measurement { lengths, speeds, pose, twist: Twist::new(nan, nan), pressures: [[f64::NAN; 2]; 6] });
    }
    let pose = read_pose(&m[12..19], "measured pose")?;
    let twist = Twist::from_vec6(&Vec6::from_column_slice(&m[19..25]));
    let pressures = std::array::from_fn(|i| [m[25 + 2 * i], m[26 + 2 * i]]);
    Ok(Measurement { lengths, speeds, pose, twist, pressures })
}

/// `stewart_controller_update`: the valve commands (6) for time `t` [s],
/// the desired motion (7 or 19 doubles, see `stewart.h`) and the measurement
/// (12 or 37 doubles).
///
/// # Safety
/// `controller` is NULL or a controller handle; the arrays NULL or of their
/// lengths.
#[unsafe(no_mangle)]
#[allow(clippy::too_many_arguments)]
pub unsafe extern "C" fn stewart_controller_update(
    controller: *mut StewartController,
    t: f64,
    desired: *const f64,
    n_desired: usize,
    measured: *const f64,
    n_measured: usize,
    commands: *mut f64,
    n_commands: usize,
) -> Status {
    // SAFETY: passed on
    unsafe {
        handle::with(controller, |c| {
            if !t.is_finite() {
                return Err(Failure::invalid(format!("t = {t} s must be finite")));
            }
            let desired = finite(desired, n_desired, one_of(n_desired, [7, 19], "desired")?, "desired")?;
            let measured = finite(measured, n_measured, one_of(n_measured, [12, 37], "measured")?, "measured")?;
            let out = output(commands, n_commands, 6, "commands")?;
            let motion = read_desired(desired)?;
            let m = read_measurement(measured, c.needs_full_measurement)?;
            let command = checked(c.controller.update(t, &motion, &m), t)?;
            out.copy_from_slice(command.currents.as_slice());
            Ok(())
        })
    }
}

/// The run of the run options, advanced step by step.
pub struct LoopState {
    config: RunConfig,
    pub(crate) plant: Plant,
    controller: Box<dyn Controller + Send>,
    trajectory: Trajectory,
    pub(crate) options: SimOptions,
    pub(crate) state: State,
    /// RK4 steps taken; the time is `k · dt` as in `simulate`
    k: u64,
    control_every: u64,
    /// the held command
    pub(crate) command: Command,
    rng: SplitMix64,
}

impl Kind for LoopState {
    const TAG: u64 = 0x5354_4557_4c4f_4f50; // "STEWLOOP"
    const NAME: &'static str = "stewart_closed_loop";
}

pub type StewartClosedLoop = Handle<LoopState>;

impl LoopState {
    pub(crate) fn new(config: RunConfig) -> Outcome<Self> {
        let Setup { plant, controller, trajectory, initial, options, .. } = setup(&config)?;
        let command =
            Command { currents: Vec6::zeros(), forces: Vec6::repeat(f64::NAN), saturated: false, pose: initial.pose };
        Ok(Self {
            config,
            plant,
            controller,
            trajectory,
            control_every: options.control_every(),
            rng: SplitMix64(options.sensors.seed),
            options,
            state: initial,
            k: 0,
            command,
        })
    }

    pub(crate) fn time(&self) -> f64 {
        self.k as f64 * self.options.dt
    }

    fn input(&self, command: &Command) -> Input {
        let mut input = Input::new(command.currents);
        if self.plant.actuation() == Actuation::Ideal {
            input.at_rest_forces = command.forces;
        }
        input
    }

    /// One RK4 step, the controller first when its period has come: the
    /// body of `simulate_with`'s loop without its records. The desired
    /// motion is the run's trajectory, or `held` (the FMU's inputs) at every
    /// update.
    pub(crate) fn step(&mut self, held: Option<&DesiredMotion>) -> Outcome<()> {
        let (dt, t) = (self.options.dt, self.time());
        let next = if self.options.control_rate == ControlRate::Continuous {
            let mut failure = None;
            let next = rk4_state(&self.state, dt, |offset, s| {
                let m = measure(&self.plant, s, &self.options.sensors, &mut self.rng);
                let tau = t + offset;
                let desired = held.copied().unwrap_or_else(|| self.trajectory.sample(tau));
                match checked(self.controller.update(tau, &desired, &m), tau) {
                    Ok(c) => self.command = c,
                    Err(e) => failure = Some(e),
                }
                let mut input = Input::new(self.command.currents);
                if self.plant.actuation() == Actuation::Ideal {
                    input.at_rest_forces = self.command.forces;
                }
                derivative(&self.plant, s, &input)
            });
            if let Some(e) = failure {
                return Err(e);
            }
            next
        } else {
            if self.k.is_multiple_of(self.control_every) {
                let desired = held.copied().unwrap_or_else(|| self.trajectory.sample(t));
                let m = measure(&self.plant, &self.state, &self.options.sensors, &mut self.rng);
                self.command = checked(self.controller.update(t, &desired, &m), t)?;
            }
            step(&self.plant, &self.state, &self.input(&self.command), dt)
        };
        if !crate::state_is_finite(&next) {
            return Err(Failure::failed(format!(
                "the state diverged in the step from t = {t} s; the last finite state is kept"
            )));
        }
        self.state = next;
        self.k += 1;
        Ok(())
    }
}

/// `stewart_closed_loop_create`: the run of the run options `options` (TOML
/// text as for `stewart_controller_create`; NULL or "" for the reference
/// run) at time 0; `duration` is not used, the loop runs as far as it is
/// stepped.
///
/// # Safety
/// `options` is NULL or a NUL-terminated string; `out` NULL or writable.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn stewart_closed_loop_create(
    options: *const c_char,
    out: *mut *mut StewartClosedLoop,
) -> Status {
    let make = || {
        // SAFETY: the caller's promise
        LoopState::new(unsafe { run_config(options) }?)
    };
    // SAFETY: passed on
    unsafe { handle::create(out, make) }
}

/// `stewart_closed_loop_destroy`.
///
/// # Safety
/// `closed_loop` is NULL or a closed-loop handle not used afterwards.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn stewart_closed_loop_destroy(closed_loop: *mut StewartClosedLoop) {
    // SAFETY: passed on
    unsafe { handle::destroy(closed_loop) }
}

/// `stewart_closed_loop_reset`: back to time 0 with a fresh controller.
///
/// # Safety
/// `closed_loop` is NULL or a closed-loop handle.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn stewart_closed_loop_reset(closed_loop: *mut StewartClosedLoop) -> Status {
    // SAFETY: passed on
    unsafe {
        handle::with(closed_loop, |l| {
            *l = LoopState::new(l.config.clone())?;
            Ok(())
        })
    }
}

/// `stewart_closed_loop_step`: `steps` RK4 steps of `dt`. On a failure the
/// steps before it stay taken.
///
/// # Safety
/// `closed_loop` is NULL or a closed-loop handle.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn stewart_closed_loop_step(closed_loop: *mut StewartClosedLoop, steps: u64) -> Status {
    // SAFETY: passed on
    unsafe {
        handle::with(closed_loop, |l| {
            for _ in 0..steps {
                l.step(None)?;
            }
            Ok(())
        })
    }
}

/// `stewart_closed_loop_timing`: the RK4 step `dt` [s] and the steps per
/// controller update (1 for a continuous law).
///
/// # Safety
/// `closed_loop` is NULL or a closed-loop handle; `dt` and `control_every`
/// NULL or writable.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn stewart_closed_loop_timing(
    closed_loop: *mut StewartClosedLoop,
    dt: *mut f64,
    control_every: *mut u64,
) -> Status {
    // SAFETY: passed on
    unsafe {
        handle::with(closed_loop, |l| {
            if dt.is_null() || control_every.is_null() {
                return Err(Failure::new(Status::NullPointer, "dt or control_every is NULL"));
            }
            *dt = l.options.dt;
            *control_every = l.control_every;
            Ok(())
        })
    }
}

/// `stewart_closed_loop_desired`: the desired motion of the run at time `t`
/// [s] (19 doubles: pose, twist, linear and angular acceleration).
///
/// # Safety
/// `closed_loop` is NULL or a closed-loop handle; `out` NULL or `n` writable doubles.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn stewart_closed_loop_desired(
    closed_loop: *mut StewartClosedLoop,
    t: f64,
    out: *mut f64,
    n: usize,
) -> Status {
    // SAFETY: passed on
    unsafe {
        handle::with(closed_loop, |l| {
            if !t.is_finite() {
                return Err(Failure::invalid(format!("t = {t} s must be finite")));
            }
            write_desired(&l.trajectory.sample(t), output(out, n, 19, "out")?);
            Ok(())
        })
    }
}

macro_rules! loop_reader {
    ($(#[$doc:meta])* $name:ident, $len:expr, |$l:ident, $out:ident| $body:expr) => {
        $(#[$doc])*
        ///
        /// # Safety
        /// `closed_loop` is NULL or a closed-loop handle; `out` NULL or `n` writable doubles.
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn $name(closed_loop: *mut StewartClosedLoop, out: *mut f64, n: usize) -> Status {
            // SAFETY: passed on
            unsafe {
                handle::with(closed_loop, |$l| {
                    let $out = output(out, n, $len, "out")?;
                    $body;
                    Ok(())
                })
            }
        }
    };
}

loop_reader!(
    /// `stewart_closed_loop_time` [s] (1).
    stewart_closed_loop_time, 1, |l, out| out[0] = l.time()
);
loop_reader!(
    /// `stewart_closed_loop_pose`: the platform's pose (7).
    stewart_closed_loop_pose, 7, |l, out| write_pose(&l.state.pose, out)
);
loop_reader!(
    /// `stewart_closed_loop_leg_lengths` [m] (6).
    stewart_closed_loop_leg_lengths, 6, |l, out| {
        out.copy_from_slice(inverse_kinematics(l.plant.geometry(), &l.state.pose).lengths.as_slice())
    }
);
loop_reader!(
    /// `stewart_closed_loop_pressures`: `cap, rod` per leg [Pa] (12).
    stewart_closed_loop_pressures, 12, |l, out| {
        for (o, v) in out.iter_mut().zip(l.state.pressures.iter().flatten()) {
            *o = *v;
        }
    }
);
loop_reader!(
    /// `stewart_closed_loop_commands`: the valve commands held since the
    /// last controller update [A] (6; zero before the first step).
    stewart_closed_loop_commands, 6, |l, out| out.copy_from_slice(l.command.currents.as_slice())
);
