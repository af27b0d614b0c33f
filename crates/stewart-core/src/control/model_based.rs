//! The model-based servovalve-current law of [D&P] §4 in
//! geometric form, with the current laws of docs/model.md §8.1, the
//! saturation QP.
//!
//! The model-based law (docs/model.md §8):
//!
//! ```text
//! a_cmd = a_des + Kv (v_des − v) + Kp (p_des − p)
//! α_cmd = α_des + Kv (ω_des − ω) + Kp e_R,      e_R = log(R_des Rᵀ)^∨
//! [f; n] = [m (a_cmd + g e_z); I_W α_cmd + ω × I_W ω]       ([D&P] eq. 21)
//! F      = J⁻ᵀ [f; n] + F_fr(l̇)                            (piston forces)
//! i      = current law (F, l̇)                               ([D&P] eq. 20)
//! ```
//!
//! with `Kp = ω_n²`, `Kv = 2 ζ ω_n` ([D&P]: `ω_n = 10π rad/s`, `ζ = 1`).
//! The controller holds its own copy of the model, which may differ from
//! the plant ([`Mismatch`]).

use super::allocation::{ForceAllocator, clamp_into, clip_forces};
use super::observer::{ChamberModel, ObserverSample, PressureObserver};
use super::{Command, ControlError, Controller, Measurement};
use crate::dynamics::{GRAVITY, MassProperties, required_wrench};
use crate::error::{ParameterError, non_negative, positive};
use crate::hydraulics::{Cylinder, Friction, IdealActuator, ServoValve, Supply, Valve, bridge_flows};
use crate::kinematics::{FkOptions, Geometry, Legs, Pose, Twist, forward_kinematics, inverse_kinematics};
use crate::math::{Lu6, Mat6, Vec3, Vec6};
use crate::plant::{Plant, leg_equilibrium};
use crate::trajectory::DesiredMotion;

/// Where the controller's pose and twist come from (docs/model.md §8).
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum Scheme {
    /// measured leg lengths → FK (warm-started) → pose; leg speeds → `J⁻¹ l̇` (the paper's choice)
    Oejf,
    /// errors in leg space; model terms at the desired pose (no FK)
    Js,
    /// pose and twist measured directly
    Os,
}

/// How commanded piston forces become currents (docs/model.md §8.1).
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum CurrentLaw {
    /// [D&P] eq. 20–21 as written (locks the realistic plant; kept for reproduction)
    Paper,
    /// eq. 20 at the valve speed `l̇ + Ḟ_cmd / k_h`, `K01` read as leakage (default)
    Compressible,
    /// inner force loop on measured chamber pressures, `dF_p/dt = λ_F (F_cmd − F_p) + Ḟ_cmd`
    ForceLoop,
    /// the same force loop on the pressures of the observer
    /// ([`super::observer`]): leg lengths and speeds only
    ObserverForceLoop,
}

/// How demands beyond the valve's reach are saturated.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum Saturation {
    /// the allocation QP of [`crate::control::allocation`] (default)
    Qp,
    /// each leg force clamped into its own range
    Clip,
}

/// Model mismatch of the controller's copy (docs/model.md §8): fractions
/// f, each parameter of the copy × (1 + f). The two kinds of rigid-body
/// error are apart because they act differently: a dynamic error (mass,
/// inertia) is a wrong feedforward the feedback corrects, a kinematic error
/// (joint vectors) makes OEJF's FK, and so the error the controller sees,
/// wrong by an offset it cannot correct.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Mismatch {
    /// mass and inertia × (1 + f) (the inertia with the mass: a heavier payload of the same shape)
    pub dynamic: f64,
    /// every joint vector × (1 + f)
    pub kinematic: f64,
    /// the cylinders' bulk modulus β × (1 + f)
    pub bulk_modulus: f64,
    /// both chambers' dead volumes × (1 + f)
    pub dead_volume: f64,
    /// with a seed, `dynamic` and `kinematic` are bounds: each joint
    /// coordinate × (1 + kinematic u) and the mass × (1 + dynamic u), u
    /// uniform in [−1, 1), drawn in that order (the joints first, whatever
    /// their bound, so that a draw's mass factor does not depend on it)
    pub seed: Option<u64>,
}

impl Mismatch {
    /// the controller's copy equals the plant
    pub const NONE: Self = Self { dynamic: 0.0, kinematic: 0.0, bulk_modulus: 0.0, dead_volume: 0.0, seed: None };

    /// mass, inertia and every joint vector × (1 + f)
    pub fn uniform(f: f64) -> Self {
        Self { dynamic: f, kinematic: f, ..Self::NONE }
    }

    /// mass (with the inertia) and each joint coordinate drawn within ±f
    pub fn random(fraction: f64, seed: u64) -> Self {
        Self { dynamic: fraction, kinematic: fraction, seed: Some(seed), ..Self::NONE }
    }

    fn validate(&self) -> Result<(), ParameterError> {
        let rigid = [("dynamic_mismatch", self.dynamic), ("kinematic_mismatch", self.kinematic)];
        for (name, f) in rigid {
            let ok = match self.seed {
                Some(_) => f.is_finite() && (0.0..1.0).contains(&f),
                None => f.is_finite() && f > -1.0,
            };
            if !ok {
                let rule =
                    if self.seed.is_some() { "must be in [0, 1) for random draws" } else { "must be finite and > -1" };
                return Err(ParameterError::new(name, f, rule));
            }
        }
        for (name, f) in [("bulk_modulus_mismatch", self.bulk_modulus), ("dead_volume_mismatch", self.dead_volume)] {
            if !(f.is_finite() && f > -1.0) {
                return Err(ParameterError::new(name, f, "must be finite and > -1"));
            }
        }
        Ok(())
    }
}

/// The controller's copy of the plant model.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ControllerModel {
    pub geometry: Geometry,
    pub body: MassProperties,
    pub friction: Friction,
    pub cylinder: Cylinder,
    pub valve: ServoValve,
    pub supply: Supply,
    pub actuator: IdealActuator,
}

/// SplitMix64: a small, seeded, portable generator for mismatch draws.
#[derive(Clone, Copy, Debug)]
pub struct SplitMix64(pub u64);

impl SplitMix64 {
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    /// uniform in [0, 1)
    pub fn uniform(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }
    /// uniform in [−1, 1)
    pub fn symmetric(&mut self) -> f64 {
        2.0 * self.uniform() - 1.0
    }
    /// standard normal (Box–Muller)
    pub fn normal(&mut self) -> f64 {
        let u1 = self.uniform().max(1e-300);
        let u2 = self.uniform();
        (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos()
    }
}

impl ControllerModel {
    /// The controller's copy of `plant`'s model with a mismatch. The
    /// model-based law needs a servovalve plant.
    pub fn from_plant(plant: &Plant, mismatch: Mismatch) -> Result<Self, ParameterError> {
        let valve = match plant.valve() {
            Valve::Servo(v) => *v,
            Valve::Proportional(_) => {
                return Err(ParameterError::new(
                    "valve",
                    "proportional",
                    "the model-based controller needs a servovalve plant; use the PID controller for a proportional valve",
                ));
            }
        };
        mismatch.validate()?;
        // a model error that puts the model's own parameters out of range
        // is named as the error, with the parameter it spoilt
        fn spoilt(name: &'static str, f: f64) -> impl Fn(ParameterError) -> ParameterError {
            move |e| {
                ParameterError::new(
                    name,
                    f,
                    format!("makes the controller's {} = {} invalid: {}", e.field, e.value, e.reason),
                )
            }
        }
        let (dynamic, kinematic) =
            (spoilt("dynamic_mismatch", mismatch.dynamic), spoilt("kinematic_mismatch", mismatch.kinematic));
        let g = plant.geometry();
        let (a, b, body) = match mismatch.seed {
            None => {
                let s = 1.0 + mismatch.kinematic;
                let (a, b) = (g.base_joints().map(|v| v * s), g.platform_joints().map(|v| v * s));
                (a, b, plant.body().scaled(1.0 + mismatch.dynamic).map_err(dynamic)?)
            }
            Some(seed) => {
                let mut rng = SplitMix64(seed);
                let k = mismatch.kinematic;
                let mut draw = |v: Vec3| Vec3::from_fn(|i, _| v[i] * (1.0 + k * rng.symmetric()));
                let a = g.base_joints().map(&mut draw);
                let b = g.platform_joints().map(&mut draw);
                let body = plant.body().scaled(1.0 + mismatch.dynamic * rng.symmetric()).map_err(dynamic)?;
                (a, b, body)
            }
        };
        let geometry = g.with_joints(a, b).map_err(kinematic)?;
        let supply = *plant.supply();
        let mut cylinder = *plant.cylinder();
        cylinder.bulk_modulus *= 1.0 + mismatch.bulk_modulus;
        cylinder.validate().map_err(spoilt("bulk_modulus_mismatch", mismatch.bulk_modulus))?;
        cylinder.dead_volume_cap *= 1.0 + mismatch.dead_volume;
        cylinder.dead_volume_rod *= 1.0 + mismatch.dead_volume;
        cylinder.validate().map_err(spoilt("dead_volume_mismatch", mismatch.dead_volume))?;
        let actuator = IdealActuator::new(&cylinder, supply.pressure, supply.tank_pressure, valve.k1, valve.k01);
        Ok(Self { geometry, body, friction: *plant.friction(), cylinder, valve, supply, actuator })
    }
}

/// Feedback gains from a natural frequency and damping ratio.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Gains {
    /// ω_n [rad/s]
    pub natural_frequency: f64,
    /// ζ
    pub damping: f64,
}

impl Default for Gains {
    /// [D&P] §5: ω_n = 10π rad/s, ζ = 1.
    fn default() -> Self {
        Self { natural_frequency: 10.0 * std::f64::consts::PI, damping: 1.0 }
    }
}

impl Gains {
    pub fn kp(&self) -> f64 {
        self.natural_frequency * self.natural_frequency
    }
    pub fn kv(&self) -> f64 {
        2.0 * self.damping * self.natural_frequency
    }
}

/// Options of the model-based controller.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ModelBasedOptions {
    pub scheme: Scheme,
    pub law: CurrentLaw,
    pub gains: Gains,
    pub saturation: Saturation,
    /// force-loop bandwidth λ_F [1/s] (default 300)
    pub force_loop_bandwidth: f64,
    /// bandwidth λ_o [1/s] of the observer's force injection (0: the
    /// chamber model alone; docs/control.md)
    pub observer_bandwidth: f64,
    pub fk: FkOptions,
}

impl Default for ModelBasedOptions {
    fn default() -> Self {
        Self {
            scheme: Scheme::Oejf,
            law: CurrentLaw::Compressible,
            gains: Gains::default(),
            saturation: Saturation::Qp,
            force_loop_bandwidth: 300.0,
            observer_bandwidth: DEFAULT_OBSERVER_BANDWIDTH,
            fk: FkOptions::default(),
        }
    }
}

/// The model-based controller of [D&P] §4. Serialised as its model, options
/// and running state (not the QP workspace, which a clone does not keep
/// either); deserialising validates the options as [`ModelBasedController::new`] does.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
#[serde(into = "ModelBasedState", try_from = "ModelBasedState")]
pub struct ModelBasedController {
    model: ControllerModel,
    options: ModelBasedOptions,
    /// warm start of FK
    pose_estimate: Pose,
    /// previous commanded piston forces and their time, for Ḟ_cmd
    previous_forces: Option<(f64, Vec6)>,
    force_rate: Vec6,
    /// the chamber pressures the observer-force-loop law works on
    observer: PressureObserver,
    /// the previous update's measured twist and its time, for the measured acceleration
    previous_twist: Option<(f64, Twist)>,
    allocator: ForceAllocator,
}

/// What a [`ModelBasedController`] is serialised as.
#[derive(serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct ModelBasedState {
    model: ControllerModel,
    options: ModelBasedOptions,
    pose_estimate: Pose,
    previous_forces: Option<(f64, Vec6)>,
    force_rate: Vec6,
    observer: PressureObserver,
    previous_twist: Option<(f64, Twist)>,
}

impl From<ModelBasedController> for ModelBasedState {
    fn from(c: ModelBasedController) -> Self {
        Self {
            model: c.model,
            options: c.options,
            pose_estimate: c.pose_estimate,
            previous_forces: c.previous_forces,
            force_rate: c.force_rate,
            observer: c.observer,
            previous_twist: c.previous_twist,
        }
    }
}

impl TryFrom<ModelBasedState> for ModelBasedController {
    type Error = ParameterError;
    fn try_from(s: ModelBasedState) -> Result<Self, ParameterError> {
        let mut c = ModelBasedController::new(s.model, s.options)?;
        c.pose_estimate = s.pose_estimate;
        c.previous_forces = s.previous_forces;
        c.force_rate = s.force_rate;
        c.observer = s.observer;
        c.previous_twist = s.previous_twist;
        Ok(c)
    }
}

/// Largest natural frequency [rad/s] and damping ratio of the feedback.
pub const MAX_GAIN_PARAMETER: f64 = 1e6;

impl ModelBasedController {
    pub fn new(model: ControllerModel, options: ModelBasedOptions) -> Result<Self, ParameterError> {
        positive("natural_frequency", options.gains.natural_frequency)?;
        positive("damping", options.gains.damping)?;
        // far past any loop a valve can close, and short of gains that overflow (Kp = ω², Kv = 2ζω)
        for (name, v) in [("natural_frequency", options.gains.natural_frequency), ("damping", options.gains.damping)] {
            if v > MAX_GAIN_PARAMETER {
                return Err(ParameterError::new(name, v, format!("must be at most {MAX_GAIN_PARAMETER:e}")));
            }
        }
        positive("force_loop_bandwidth", options.force_loop_bandwidth)?;
        non_negative("observer_bandwidth", options.observer_bandwidth)?;
        positive("fk.tolerance", options.fk.tolerance)?;
        let pose_estimate = *model.geometry.neutral();
        let observer = PressureObserver::new(resting_pressures(&model, &pose_estimate));
        Ok(Self {
            model,
            options,
            pose_estimate,
            previous_forces: None,
            force_rate: Vec6::zeros(),
            observer,
            previous_twist: None,
            allocator: ForceAllocator::new(),
        })
    }

    pub fn model(&self) -> &ControllerModel {
        &self.model
    }
    pub fn options(&self) -> &ModelBasedOptions {
        &self.options
    }

    /// Start FK's warm start from `pose` (e.g. the initial pose), and the
    /// pressure observer from the model's hydraulic equilibrium at rest there.
    pub fn reset(&mut self, pose: Pose) {
        self.pose_estimate = pose;
        self.previous_forces = None;
        self.force_rate = Vec6::zeros();
        self.observer = PressureObserver::new(resting_pressures(&self.model, &pose));
        self.previous_twist = None;
    }

    /// The observer's estimated `[cap, rod]` chamber pressures [Pa].
    pub fn estimated_pressures(&self) -> &[[f64; 2]; 6] {
        &self.observer.pressures
    }

    /// Restart the observer from `pressures` [Pa] (e.g. a reading taken once
    /// at start-up, or a deliberately wrong guess to test convergence).
    pub fn set_estimated_pressures(&mut self, pressures: [[f64; 2]; 6]) {
        self.observer = PressureObserver::new(pressures);
    }

    /// The pose (FK of the measured lengths, warm-started from the last
    /// estimate), twist (`J⁻¹ l̇`), legs and the Jacobian's LU the measured
    /// leg motion gives.
    fn motion_from_lengths(&mut self, m: &Measurement) -> Result<(Pose, Twist, Legs, Lu6), ControlError> {
        let g = &self.model.geometry;
        let fk = forward_kinematics(g, &m.lengths, Some(&self.pose_estimate), &self.options.fk)?;
        self.pose_estimate = fk.pose;
        let legs = inverse_kinematics(g, &fk.pose);
        let lu = Lu6::new(&legs.jacobian()).ok_or(ControlError::Singular)?;
        Ok((fk.pose, Twist::from_vec6(&lu.solve(&m.speeds)), legs, lu))
    }

    /// Commanded accelerations `[a; α]`, the pose, twist and legs the model
    /// terms are evaluated at, and the LU of those legs' Jacobian.
    fn commanded_acceleration(
        &mut self,
        desired: &DesiredMotion,
        m: &Measurement,
    ) -> Result<(Vec6, Pose, Twist, Legs, Lu6), ControlError> {
        let (kp, kv) = (self.options.gains.kp(), self.options.gains.kv());
        let des = Vec6::new(
            desired.linear_acceleration.x,
            desired.linear_acceleration.y,
            desired.linear_acceleration.z,
            desired.angular_acceleration.x,
            desired.angular_acceleration.y,
            desired.angular_acceleration.z,
        );
        let g = &self.model.geometry;
        let cartesian = |pose: &Pose, twist: &Twist| {
            let e_p = desired.pose.position - pose.position;
            let e_r = (desired.pose.orientation * pose.orientation.inverse()).scaled_axis();
            let e_v = desired.twist.linear - twist.linear;
            let e_w = desired.twist.angular - twist.angular;
            let lin = kv * e_v + kp * e_p;
            let ang = kv * e_w + kp * e_r;
            des + Vec6::new(lin.x, lin.y, lin.z, ang.x, ang.y, ang.z)
        };
        match self.options.scheme {
            Scheme::Oejf => {
                let (pose, twist, legs, lu) = self.motion_from_lengths(m)?;
                Ok((cartesian(&pose, &twist), pose, twist, legs, lu))
            }
            Scheme::Os => {
                let legs = inverse_kinematics(g, &m.pose);
                let lu = Lu6::new(&legs.jacobian()).ok_or(ControlError::Singular)?;
                Ok((cartesian(&m.pose, &m.twist), m.pose, m.twist, legs, lu))
            }
            Scheme::Js => {
                let legs = inverse_kinematics(g, &desired.pose);
                let lu = Lu6::new(&legs.jacobian()).ok_or(ControlError::Singular)?;
                let e = legs.lengths - m.lengths;
                let e_dot = legs.rates(&desired.twist) - m.speeds;
                Ok((des + lu.solve(&(kv * e_dot + kp * e)), desired.pose, desired.twist, legs, lu))
            }
        }
    }

    /// The law's leg speed for the current: `l̇`, or the valve speed
    /// `l̇ + Ḟ_cmd / k_h` of the compressible law. The compression term is
    /// limited to the fastest flow the valve can pass (`k_max √(ps − pT)` over
    /// the rod area), which only matters while the start-up saturates.
    fn valve_speed(&self, i: usize, length: f64, speed: f64) -> f64 {
        match self.options.law {
            CurrentLaw::Compressible => {
                let s = length - self.model.geometry.min_length();
                let v = &self.model.valve;
                let sup = &self.model.supply;
                let reach = (v.k1 * v.rated_current + v.k01) * (sup.pressure - sup.tank_pressure).sqrt()
                    / self.model.cylinder.rod_area;
                let compression = self.force_rate[i] / self.model.cylinder.hydraulic_stiffness(s);
                speed + clamp_into(compression, -reach, reach)
            }
            CurrentLaw::Paper | CurrentLaw::ForceLoop | CurrentLaw::ObserverForceLoop => speed,
        }
    }

    /// Current for piston force `f` at valve speed `v` (compressible or paper law).
    fn ideal_current(&self, f: f64, v: f64) -> f64 {
        let a = &self.model.actuator;
        let i_max = self.model.valve.rated_current;
        match self.options.law {
            CurrentLaw::Compressible => {
                // K01 is the bridge's leakage here: the current vanishes with the valve speed
                let margin = if v >= 0.0 { a.stall_extend - f } else { f - a.stall_retract };
                if margin > 0.0 { v * (a.ac / margin).sqrt() / a.k1 } else { i_max.copysign(v) }
            }
            _ => a.current(f, v).unwrap_or(i_max.copysign(v)),
        }
    }

    /// Force loop: the current at which the chamber equations give
    /// `dF_p/dt = target`, from the measured pressures. `Q1` and `Q2` are
    /// affine in |i| on each side of zero, so the inversion is exact.
    fn force_loop_current(&self, length: f64, speed: f64, p: [f64; 2], target: f64) -> f64 {
        let c = &self.model.cylinder;
        let v = &self.model.valve;
        let sup = &self.model.supply;
        let (v1, v2) = c.volumes(length - self.model.geometry.min_length());
        let (b, a1, a2) = (c.bulk_modulus, c.cap_area, c.rod_area);
        let leak = c.internal_leakage * (p[0] - p[1]);
        // dF/dt = A1 β/V1 (Q1 − A1 ṡ − leak) − A2 β/V2 (−Q2 + A2 ṡ + leak) = target
        let rhs = target + b * (a1 * a1 / v1 + a2 * a2 / v2) * speed + b * (a1 / v1 + a2 / v2) * leak;
        let lhs = |k13: f64, k24: f64| {
            let f = bridge_flows(k13, k24, p[0], p[1], sup.pressure, sup.tank_pressure, v.transition_pressure);
            b * (a1 / v1 * f.cap_in + a2 / v2 * f.rod_out)
        };
        let at_null = lhs(v.k01, v.k01);
        let i = if rhs >= at_null {
            let slope = (lhs(v.k01 + v.k1, v.k01) - at_null) / 1.0;
            if slope > 0.0 { (rhs - at_null) / slope } else { v.rated_current }
        } else {
            let slope = (at_null - lhs(v.k01, v.k01 + v.k1)) / 1.0;
            if slope > 0.0 { -(at_null - rhs) / slope } else { -v.rated_current }
        };
        clamp_into(i, -v.rated_current, v.rated_current)
    }

    /// Advance the pressure observer to this update. The force injection
    /// needs the measured acceleration, the change of the measured twist over
    /// the interval (OEJF and OS; JS has no measured twist, so the chamber
    /// model runs alone). Its gain `L = λ_o / k_h` makes the force error
    /// decay at `λ_o` through the injection.
    fn advance_observer(&mut self, t: f64, m: &Measurement, pose: &Pose, twist: &Twist, lu: &Lu6) {
        let min = self.model.geometry.min_length();
        let now = ObserverSample { time: t, pistons: m.lengths.map(|l| l - min), speeds: m.speeds };
        let chambers = ChamberModel::new(&self.model.cylinder, &self.model.valve, &self.model.supply);
        let measured = match (self.options.scheme, self.previous_twist) {
            (Scheme::Js, _) | (_, None) => None,
            _ if self.options.observer_bandwidth == 0.0 => None,
            (_, Some((t0, w0))) if t > t0 => {
                let (a, alpha) = ((twist.linear - w0.linear) / (t - t0), (twist.angular - w0.angular) / (t - t0));
                let rigid = lu.solve_transpose(&required_wrench(&self.model.body, pose, twist, &a, &alpha));
                Some(Vec6::from_fn(|i, _| rigid[i] + self.model.friction.force(m.speeds[i])))
            }
            _ => None,
        };
        if self.options.scheme != Scheme::Js && self.previous_twist.is_none_or(|(t0, _)| t > t0) {
            self.previous_twist = Some((t, *twist));
        }
        // k_h varies little over the stroke next to λ_o's uncertainty: evaluated mid-stroke
        let k_h = self.model.cylinder.hydraulic_stiffness(0.5 * self.model.cylinder.stroke);
        let gain = self.options.observer_bandwidth / k_h;
        self.observer.advance(&chambers, now, measured.as_ref().map(|f| (gain, f)));
    }

    fn compute(&mut self, t: f64, desired: &DesiredMotion, m: &Measurement) -> Result<Command, ControlError> {
        let (acc, pose, twist, legs, lu) = self.commanded_acceleration(desired, m)?;
        let body = &self.model.body;
        let wrench = required_wrench(
            body,
            &pose,
            &twist,
            &Vec3::new(acc[0], acc[1], acc[2]),
            &Vec3::new(acc[3], acc[4], acc[5]),
        );
        let rigid = lu.solve_transpose(&wrench);
        let demand = Vec6::from_fn(|i, _| rigid[i] + self.model.friction.force(m.speeds[i]));

        let (lower, upper, beyond_reach) = self.force_band(m);
        let saturated = (0..6).any(|i| demand[i] < lower[i] || demand[i] > upper[i]);
        let forces = if !saturated {
            demand
        } else {
            match self.options.saturation {
                Saturation::Clip => clip_forces(&demand, &lower, &upper),
                Saturation::Qp => {
                    let h = allocation_metric(&legs.jacobian(), body, &pose);
                    self.allocator.solve(&h, &demand, &lower, &upper).forces
                }
            }
        };

        let currents = self.currents_for(t, m, &forces, &beyond_reach, (&pose, &twist, &lu));
        Ok(Command { currents, forces, saturated, pose })
    }

    /// Each leg's reachable force range `(lower, upper)` at its measured
    /// speed (docs/model.md §6.4), and whether the leg is so fast that full
    /// current reaches no force inside the stall band. The valve speed is
    /// not used here, since it depends on the forces chosen.
    fn force_band(&self, m: &Measurement) -> (Vec6, Vec6, [bool; 6]) {
        let i_max = self.model.valve.rated_current;
        let mut lower = Vec6::zeros();
        let mut upper = Vec6::zeros();
        let mut beyond_reach = [false; 6];
        for i in 0..6 {
            let (lo, hi) = self.model.actuator.force_bounds(m.speeds[i], i_max);
            // and inside the stall band by a margin, so that eq. 20 has a finite answer
            let a = &self.model.actuator;
            let margin = STALL_MARGIN * (a.stall_extend - a.stall_retract);
            lower[i] = lo.max(a.stall_retract + margin);
            upper[i] = hi.min(a.stall_extend - margin);
            if lower[i] > upper[i] {
                // so fast that full current reaches no force inside the band: the
                // leg is commanded the force full current gives (finite at any speed)
                let edge = if m.speeds[i] >= 0.0 { hi } else { lo };
                lower[i] = edge.clamp(f64::MIN, f64::MAX);
                upper[i] = lower[i];
                beyond_reach[i] = true;
            }
        }
        (lower, upper, beyond_reach)
    }

    /// The law's currents for piston forces `forces` (inside the band of
    /// [`Self::force_band`]): the force rate from the previous update, the
    /// observer advanced to `t` at the estimated `(pose, twist, J's LU)`.
    fn currents_for(
        &mut self,
        t: f64,
        m: &Measurement,
        forces: &Vec6,
        beyond_reach: &[bool; 6],
        (pose, twist, lu): (&Pose, &Twist, &Lu6),
    ) -> Vec6 {
        let i_max = self.model.valve.rated_current;
        // the rate of the commanded force, from the previous update
        if let Some((t0, f0)) = self.previous_forces
            && t > t0
        {
            self.force_rate = (forces - f0) / (t - t0);
        }
        self.previous_forces = Some((t, *forces));

        if self.options.law == CurrentLaw::ObserverForceLoop {
            self.advance_observer(t, m, pose, twist, lu);
        }
        let mut currents = Vec6::zeros();
        for i in 0..6 {
            currents[i] = match self.options.law {
                // full current in the direction of motion: what the forces above assume
                CurrentLaw::Paper | CurrentLaw::Compressible if beyond_reach[i] => i_max.copysign(m.speeds[i]),
                CurrentLaw::Paper | CurrentLaw::Compressible => {
                    self.ideal_current(forces[i], self.valve_speed(i, m.lengths[i], m.speeds[i]))
                }
                CurrentLaw::ForceLoop => {
                    let p = m.pressures[i];
                    let fp = self.model.cylinder.piston_force(p[0], p[1]);
                    let target = self.options.force_loop_bandwidth * (forces[i] - fp) + self.force_rate[i];
                    self.force_loop_current(m.lengths[i], m.speeds[i], p, target)
                }
                CurrentLaw::ObserverForceLoop => {
                    let p = self.observer.pressures[i];
                    let fp = self.model.cylinder.piston_force(p[0], p[1]);
                    let target = self.options.force_loop_bandwidth * (forces[i] - fp) + self.force_rate[i];
                    self.force_loop_current(m.lengths[i], m.speeds[i], p, target)
                }
            };
            currents[i] = clamp_into(currents[i], -i_max, i_max);
        }
        self.observer.currents = currents;
        currents
    }

    /// The inner loop alone: the law's currents that make the pistons
    /// follow the force commands `forces` [N], each clipped into its leg's
    /// reachable band (`Command::saturated` when one was), for a caller that
    /// chooses the forces itself (a learning agent, an outer loop of its
    /// own). The pose is the measured one under the OS scheme and FK of the
    /// measured lengths otherwise (JS has no pose of its own without a
    /// desired motion); the force rate, the observer and the FK warm start
    /// carry over between calls as in [`Controller::update`]. Only the
    /// force-loop laws hold a force level; `Compressible` and `Paper` set the
    /// current from the leg speed and the force's rate.
    pub fn follow_forces(&mut self, t: f64, forces: &Vec6, m: &Measurement) -> Result<Command, ControlError> {
        let (pose, twist, lu) = match self.options.scheme {
            Scheme::Os => {
                let legs = inverse_kinematics(&self.model.geometry, &m.pose);
                (m.pose, m.twist, Lu6::new(&legs.jacobian()).ok_or(ControlError::Singular)?)
            }
            Scheme::Oejf | Scheme::Js => {
                let (pose, twist, _, lu) = self.motion_from_lengths(m)?;
                (pose, twist, lu)
            }
        };
        let (lower, upper, beyond_reach) = self.force_band(m);
        let clipped = clip_forces(forces, &lower, &upper);
        let saturated = (0..6).any(|i| clipped[i] != forces[i]);
        let currents = self.currents_for(t, m, &clipped, &beyond_reach, (&pose, &twist, &lu));
        Ok(Command { currents, forces: clipped, saturated, pose })
    }
}

/// The model's chamber pressures at rest at `pose`: each leg's hydraulic
/// equilibrium (docs/model.md §6.6) under the static force `J⁻ᵀ [0, 0, m g, 0, 0, 0]`;
/// where none exists (a singular pose, a force beyond stall), the null
/// pressure in the rod chamber and the static force on the cap side.
fn resting_pressures(model: &ControllerModel, pose: &Pose) -> [[f64; 2]; 6] {
    let legs = inverse_kinematics(&model.geometry, pose);
    let weight = Vec6::new(0.0, 0.0, model.body.mass() * GRAVITY, 0.0, 0.0, 0.0);
    let forces = Lu6::new(&legs.jacobian()).map_or(Vec6::zeros(), |lu| lu.solve_transpose(&weight));
    let c = &model.cylinder;
    let null = 0.5 * (model.supply.pressure + model.supply.tank_pressure);
    std::array::from_fn(|i| {
        leg_equilibrium(c, &Valve::Servo(model.valve), &model.supply, forces[i])
            .map_or([((forces[i] + c.rod_area * null) / c.cap_area).max(0.0), null], |(p, _)| p)
    })
}

/// Default bandwidth of the observer's force injection [1/s] (docs/control.md).
pub const DEFAULT_OBSERVER_BANDWIDTH: f64 = 20.0;

/// Saturated force demands stay this fraction of the stall band inside
/// stall (docs/model.md §6.4: "saturate the force demand inside the stall
/// band"); 0.1 % is 9.4 N with the davliakos2008 defaults.
pub const STALL_MARGIN: f64 = 1e-3;

/// The QP metric `H = J M⁻¹ Jᵀ`, `M = diag(m I₃, I_W)`.
pub fn allocation_metric(jac: &Mat6, body: &MassProperties, pose: &Pose) -> Mat6 {
    let i_w_inv = body.inertia_w(&pose.orientation).try_inverse().unwrap_or_else(nalgebra::Matrix3::identity);
    let mut m_inv = Mat6::zeros();
    for k in 0..3 {
        m_inv[(k, k)] = 1.0 / body.mass();
    }
    m_inv.fixed_view_mut::<3, 3>(3, 3).copy_from(&i_w_inv);
    jac * m_inv * jac.transpose()
}

impl Controller for ModelBasedController {
    fn update(&mut self, t: f64, desired: &DesiredMotion, measured: &Measurement) -> Result<Command, ControlError> {
        self.compute(t, desired, measured)
    }
}
