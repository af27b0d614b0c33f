//! The plant handle: a preset's plant and its state, stepped by RK4 under
//! six valve commands; and forward kinematics on its geometry.

use crate::handle::{self, Failure, Handle, Kind, Outcome, Status, finite, output, text};
use crate::{read_pose, write_pose};
use std::ffi::c_char;
use stewart_core::dynamics::MassProperties;
use stewart_core::kinematics::{FkOptions, Geometry, forward_kinematics, inverse_kinematics};
use stewart_core::math::{Vec3, Vec6};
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

/// `stewart_plant_parameters`: the main parameters of a plant, SI units.
/// The parameters not in it (valve, friction, end stops, leg inertia,
/// joint limits) are those of the preset the plant is made from.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StewartPlantParameters {
    /// platform mass [kg]
    pub mass: f64,
    /// principal moments `Ixx, Iyy, Izz` in the platform frame [kg m²]
    /// (the preset's products of inertia are kept)
    pub inertia: [f64; 3],
    /// supply pressure [Pa]
    pub supply_pressure: f64,
    /// tank (return) pressure [Pa]
    pub tank_pressure: f64,
    /// effective bulk modulus of the oil [Pa]
    pub bulk_modulus: f64,
    /// piston area on the cap side [m²]
    pub cap_area: f64,
    /// annulus area on the rod side [m²]
    pub rod_area: f64,
    /// cap-side chamber volume at zero extension [m³]
    pub dead_volume_cap: f64,
    /// rod-side chamber volume at full extension [m³]
    pub dead_volume_rod: f64,
    /// internal leakage coefficient [m³/(s Pa)]
    pub internal_leakage: f64,
    /// leg length fully retracted [m]
    pub min_length: f64,
    /// piston stroke [m] (of the geometry and of the cylinders)
    pub stroke: f64,
    /// base joints `a_i` in the world frame, leg by leg `x, y, z` [m]
    pub base_joints: [[f64; 3]; 6],
    /// platform joints `b_i` in the platform frame, leg by leg `x, y, z` [m]
    pub platform_joints: [[f64; 3]; 6],
}

impl StewartPlantParameters {
    /// The main parameters of `plant`.
    pub fn of(plant: &Plant) -> Self {
        let p = plant.params();
        let c = &p.cylinder;
        let g = &p.geometry;
        let i = p.body.inertia_p();
        let joints = |v: &[Vec3; 6]| std::array::from_fn(|k| [v[k].x, v[k].y, v[k].z]);
        Self {
            mass: p.body.mass(),
            inertia: [i[(0, 0)], i[(1, 1)], i[(2, 2)]],
            supply_pressure: p.supply.pressure,
            tank_pressure: p.supply.tank_pressure,
            bulk_modulus: c.bulk_modulus,
            cap_area: c.cap_area,
            rod_area: c.rod_area,
            dead_volume_cap: c.dead_volume_cap,
            dead_volume_rod: c.dead_volume_rod,
            internal_leakage: c.internal_leakage,
            min_length: g.min_length(),
            stroke: g.stroke(),
            base_joints: joints(g.base_joints()),
            platform_joints: joints(g.platform_joints()),
        }
    }

    /// `base` with these parameters, validated: a non-finite field or one
    /// the plant refuses is an error naming the field.
    pub fn apply(&self, base: &Plant) -> Outcome<Plant> {
        let bad = |e: stewart_core::ParameterError| Failure::invalid(format!("parameters: {e}"));
        let scalars = [
            ("mass", self.mass),
            ("inertia[0]", self.inertia[0]),
            ("inertia[1]", self.inertia[1]),
            ("inertia[2]", self.inertia[2]),
            ("supply_pressure", self.supply_pressure),
            ("tank_pressure", self.tank_pressure),
            ("bulk_modulus", self.bulk_modulus),
            ("cap_area", self.cap_area),
            ("rod_area", self.rod_area),
            ("dead_volume_cap", self.dead_volume_cap),
            ("dead_volume_rod", self.dead_volume_rod),
            ("internal_leakage", self.internal_leakage),
            ("min_length", self.min_length),
            ("stroke", self.stroke),
        ];
        if let Some((name, v)) = scalars.iter().find(|(_, v)| !v.is_finite()) {
            return Err(Failure::invalid(format!("parameters: {name} = {v} must be finite")));
        }
        let mut p = base.params().clone();
        let mut inertia = *p.body.inertia_p();
        for k in 0..3 {
            inertia[(k, k)] = self.inertia[k];
        }
        p.body = MassProperties::new(self.mass, inertia).map_err(bad)?;
        p.supply.pressure = self.supply_pressure;
        p.supply.tank_pressure = self.tank_pressure;
        let c = &mut p.cylinder;
        c.bulk_modulus = self.bulk_modulus;
        c.cap_area = self.cap_area;
        c.rod_area = self.rod_area;
        c.dead_volume_cap = self.dead_volume_cap;
        c.dead_volume_rod = self.dead_volume_rod;
        c.internal_leakage = self.internal_leakage;
        c.stroke = self.stroke;
        let vectors = |v: &[[f64; 3]; 6]| v.map(|j| Vec3::new(j[0], j[1], j[2]));
        let same_geometry = {
            let now = Self::of(base);
            (now.min_length, now.stroke, now.base_joints, now.platform_joints)
                == (self.min_length, self.stroke, self.base_joints, self.platform_joints)
        };
        // a changed geometry gets its own neutral pose: level, legs at mid-stroke
        if !same_geometry {
            p.geometry = Geometry::new(
                vectors(&self.base_joints),
                vectors(&self.platform_joints),
                self.min_length,
                self.stroke,
                None,
                base.geometry().joint_limits(),
            )
            .map_err(bad)?;
        }
        Plant::new(p).map_err(bad)
    }
}

/// `stewart_plant_parameters_get`: the main parameters of `plant`.
///
/// # Safety
/// `plant` is NULL or a plant handle; `out` NULL or writable.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn stewart_plant_parameters_get(
    plant: *mut StewartPlant,
    out: *mut StewartPlantParameters,
) -> Status {
    // SAFETY: passed on
    unsafe {
        handle::with(plant, |p| {
            if out.is_null() {
                return Err(Failure::new(Status::NullPointer, "out is NULL"));
            }
            *out = StewartPlantParameters::of(&p.plant);
            Ok(())
        })
    }
}

/// `stewart_plant_create_with_parameters`: the plant of a preset (as for
/// `stewart_plant_create`) with `parameters` in place of its own, at rest
/// at its neutral pose in hydraulic equilibrium, time 0.
///
/// # Safety
/// `preset` is NULL or a NUL-terminated string; `theta_s` NULL or readable;
/// `parameters` NULL or readable; `out` NULL or writable.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn stewart_plant_create_with_parameters(
    preset: *const c_char,
    theta_s: *const f64,
    parameters: *const StewartPlantParameters,
    out: *mut *mut StewartPlant,
) -> Status {
    let make = || {
        // SAFETY: the caller's promise
        let name = unsafe { text(preset, "preset") }?;
        // SAFETY: the caller's promise
        let theta = unsafe { theta_s.as_ref() }.copied();
        // SAFETY: the caller's promise
        let Some(parameters) = (unsafe { parameters.as_ref() }) else {
            return Err(Failure::new(Status::NullPointer, "parameters is NULL"));
        };
        let base = Plant::preset(name, theta).map_err(|e| Failure::invalid(e.to_string()))?;
        PlantState::new(parameters.apply(&base)?)
    };
    // SAFETY: passed on
    unsafe { handle::create(out, make) }
}
