//! The plant handle: a preset's plant and its state, stepped by RK4 under
//! six valve commands; and forward kinematics on its geometry.

use crate::handle::{self, Failure, Handle, Kind, Outcome, Status, finite, output, text};
use crate::{read_pose, write_pose};
use std::ffi::c_char;
use stewart_core::kinematics::{FkOptions, forward_kinematics, inverse_kinematics};
use stewart_core::math::Vec6;
use stewart_core::plant::{Input, Plant, State, derivative};
use stewart_sim::step;

/// A plant, its state and the commands of its last step.
pub struct PlantState {
    plant: Plant,
    state: State,
    time: f64,
    /// the commands applied over the last step (the holding commands at first)
    input: Input,
    /// at rest at the neutral pose in hydraulic equilibrium
    initial: State,
    /// the holding commands of that equilibrium
    holding: Vec6,
    /// the plant's RK4 stability bound, computed once
    max_dt: f64,
}

impl Kind for PlantState {
    const TAG: u64 = 0x5354_4557_504c_4e54; // "STEWPLNT"
    const NAME: &'static str = "stewart_plant";
}

pub type StewartPlant = Handle<PlantState>;

impl PlantState {
    fn new(plant: Plant) -> Outcome<Self> {
        let (state, holding) =
            plant.equilibrium(plant.geometry().neutral()).map_err(|e| Failure::failed(e.to_string()))?;
        let max_dt = plant.max_stable_dt();
        Ok(Self { plant, state, time: 0.0, input: Input::new(holding), initial: state, holding, max_dt })
    }

    fn reset(&mut self) {
        self.state = self.initial;
        self.time = 0.0;
        self.input = Input::new(self.holding);
    }
}

/// `stewart_plant_create`: the plant of a preset ("davliakos2008" or
/// "bose"; `theta_s` the bose design angle [rad], NULL for its default) at
/// rest at its neutral pose in hydraulic equilibrium, time 0.
///
/// # Safety
/// `preset` is NULL or a NUL-terminated string; `theta_s` NULL or readable;
/// `out` NULL or writable.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn stewart_plant_create(
    preset: *const c_char,
    theta_s: *const f64,
    out: *mut *mut StewartPlant,
) -> Status {
    let make = || {
        // SAFETY: the caller's promise
        let name = unsafe { text(preset, "preset") }?;
        // SAFETY: the caller's promise
        let theta = unsafe { theta_s.as_ref() }.copied();
        let plant = Plant::preset(name, theta).map_err(|e| Failure::invalid(e.to_string()))?;
        PlantState::new(plant)
    };
    // SAFETY: passed on
    unsafe { handle::create(out, make) }
}

/// `stewart_plant_destroy`.
///
/// # Safety
/// `plant` is NULL or a plant handle not used afterwards.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn stewart_plant_destroy(plant: *mut StewartPlant) {
    // SAFETY: passed on
    unsafe { handle::destroy(plant) }
}

/// `stewart_plant_reset`: back to rest at the neutral pose in equilibrium,
/// time 0; `holding` (6, or NULL) receives the holding valve commands.
///
/// # Safety
/// `plant` is NULL or a plant handle; `holding` NULL or `n` writable doubles.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn stewart_plant_reset(plant: *mut StewartPlant, holding: *mut f64, n: usize) -> Status {
    // SAFETY: passed on
    unsafe {
        handle::with(plant, |p| {
            p.reset();
            if !holding.is_null() {
                output(holding, n, 6, "holding")?.copy_from_slice(p.holding.as_slice());
            }
            Ok(())
        })
    }
}

/// `stewart_plant_holding_commands`: the valve commands that hold the plant
/// at rest at its neutral pose.
///
/// # Safety
/// `plant` is NULL or a plant handle; `out` NULL or `n` writable doubles.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn stewart_plant_holding_commands(plant: *mut StewartPlant, out: *mut f64, n: usize) -> Status {
    // SAFETY: passed on
    unsafe {
        handle::with(plant, |p| {
            output(out, n, 6, "out")?.copy_from_slice(p.holding.as_slice());
            Ok(())
        })
    }
}

/// `stewart_plant_step`: one classical RK4 step of `dt` [s] under six valve
/// commands held over it. A state that turns non-finite is not taken: the
/// call fails and the last finite state stays.
///
/// # Safety
/// `plant` is NULL or a plant handle; `commands` NULL or `n` readable doubles.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn stewart_plant_step(
    plant: *mut StewartPlant,
    commands: *const f64,
    n: usize,
    dt: f64,
) -> Status {
    // SAFETY: passed on
    unsafe {
        handle::with(plant, |p| {
            let commands = finite(commands, n, 6, "commands")?;
            if !(dt.is_finite() && dt > 0.0 && dt <= p.max_dt) {
                return Err(Failure::invalid(format!(
                    "dt = {dt} s must be finite, > 0 and at most this plant's RK4 stability bound {:.3e} s",
                    p.max_dt
                )));
            }
            let input = Input::new(Vec6::from_column_slice(commands));
            let next = step(&p.plant, &p.state, &input, dt);
            if !crate::state_is_finite(&next) {
                return Err(Failure::failed(format!(
                    "the state diverged in the step from t = {} s; the last finite state is kept",
                    p.time
                )));
            }
            p.state = next;
            p.input = input;
            p.time += dt;
            Ok(())
        })
    }
}

macro_rules! reader {
    ($(#[$doc:meta])* $name:ident, $len:expr, |$p:ident, $out:ident| $body:expr) => {
        $(#[$doc])*
        ///
        /// # Safety
        /// `plant` is NULL or a plant handle; `out` NULL or `n` writable doubles.
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn $name(plant: *mut StewartPlant, out: *mut f64, n: usize) -> Status {
            // SAFETY: passed on
            unsafe {
                handle::with(plant, |$p| {
                    let $out = output(out, n, $len, "out")?;
                    $body;
                    Ok(())
                })
            }
        }
    };
}

reader!(
    /// `stewart_plant_time`: the simulated time [s] (1 value).
    stewart_plant_time, 1, |p, out| out[0] = p.time
);
reader!(
    /// `stewart_plant_pose`: `x, y, z` [m], `qw, qx, qy, qz` (7).
    stewart_plant_pose, 7, |p, out| write_pose(&p.state.pose, out)
);
reader!(
    /// `stewart_plant_twist`: `vx, vy, vz` [m/s], `wx, wy, wz` [rad/s] in W (6).
    stewart_plant_twist, 6, |p, out| out.copy_from_slice(p.state.twist.to_vec6().as_slice())
);
reader!(
    /// `stewart_plant_leg_lengths` [m] (6).
    stewart_plant_leg_lengths, 6, |p, out| {
        out.copy_from_slice(inverse_kinematics(p.plant.geometry(), &p.state.pose).lengths.as_slice())
    }
);
reader!(
    /// `stewart_plant_leg_speeds` [m/s] (6).
    stewart_plant_leg_speeds, 6, |p, out| {
        let legs = inverse_kinematics(p.plant.geometry(), &p.state.pose);
        out.copy_from_slice(legs.rates(&p.state.twist).as_slice())
    }
);
reader!(
    /// `stewart_plant_pressures`: `cap, rod` per leg [Pa] (12).
    stewart_plant_pressures, 12, |p, out| {
        for (o, v) in out.iter_mut().zip(p.state.pressures.iter().flatten()) {
            *o = *v;
        }
    }
);
reader!(
    /// `stewart_plant_leg_forces`: the legs' forces on the platform [N] at
    /// the current state under the last step's commands (6).
    stewart_plant_leg_forces, 6, |p, out| {
        out.copy_from_slice(derivative(&p.plant, &p.state, &p.input).leg_forces.as_slice())
    }
);

/// `stewart_fk`: the pose (7) whose leg lengths are `lengths` (6) on the
/// plant's geometry, by Newton from `guess` (7, or NULL for the neutral pose).
///
/// # Safety
/// `plant` is NULL or a plant handle; the arrays NULL or of their lengths.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn stewart_fk(
    plant: *mut StewartPlant,
    lengths: *const f64,
    n_lengths: usize,
    guess: *const f64,
    n_guess: usize,
    pose: *mut f64,
    n_pose: usize,
) -> Status {
    // SAFETY: passed on
    unsafe {
        handle::with(plant, |p| {
            let lengths = Vec6::from_column_slice(finite(lengths, n_lengths, 6, "lengths")?);
            let guess =
                if guess.is_null() { None } else { Some(read_pose(finite(guess, n_guess, 7, "guess")?, "guess")?) };
            let out = output(pose, n_pose, 7, "pose")?;
            let solution = forward_kinematics(p.plant.geometry(), &lengths, guess.as_ref(), &FkOptions::default())
                .map_err(|e| Failure::failed(e.to_string()))?;
            write_pose(&solution.pose, out);
            Ok(())
        })
    }
}
