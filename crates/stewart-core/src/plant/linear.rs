//! Linear models of the plant about any state (docs/analysis.md §1):
//! `ż = A z + B u`, `y = C z + D u`, by central differences of
//! [`derivative`].
//!
//! # The state vector `z`
//!
//! A perturbation of the [`State`] in this order (`n = 24` plus the optional
//! states the plant integrates, [`Plant::optional_states`]):
//!
//! | entries | quantity | unit |
//! |---|---|---|
//! | 0–2 | position of the centre of mass, in W | m |
//! | 3–5 | rotation vector `δθ` of the orientation, in W: `q = exp(δθ) ⊗ q₀` | rad |
//! | 6–8 | linear velocity `v`, in W | m/s |
//! | 9–11 | angular velocity `ω`, in W | rad/s |
//! | 12–23 | chamber pressures, `[cap, rod]` leg by leg | Pa |
//! | then 6 | spool states (spool dynamics only) | A or V |
//! | then 6 | spool rates (second-order spool only) | A/s or V/s |
//! | then 1 | supply pressure (accumulator only) | Pa |
//! | then 6 | LuGre bristle deflections (LuGre friction only) | m |
//!
//! The orientation enters as three components, not the quaternion's four
//! (whose unit norm would leave `A` with a spurious direction); its rate is
//! `δθ̇ = J_l(δθ)⁻¹ ω`, so `A` holds the `½ [ω]×` coupling about a spinning
//! state. The energy integrals are outputs of the model, not states, and are
//! left out. The input `u` is the six valve commands (A or V).
//!
//! # Accuracy
//!
//! Each column is a central difference with step `h_j = ε^⅓ s_j`, `s_j` the
//! scale over which the model bends in that direction (below); the error is
//! `O(h²)` truncation plus `O(ε/h)` rounding, about 1e-9 of a column's
//! largest entry on the presets (at most 4e-9 measured against differences
//! at other steps, `tests/linear.rs`). At a kink of the model the result is the mean
//! of the two one-sided slopes, and the model holds on one side only. The
//! kinks: the servovalve's null (its opening `k1 |i| + k01` changes side at
//! `i = 0`, so the flow's slope goes from `k1 √(p1 − pT)` to `k1 √(ps − p1)`),
//! the proportional valve's dead-band edges, friction at rest when its two
//! sides differ (the [D&P] values do: the slopes at rest differ by 16 %), a
//! chamber on the vapour floor and an end stop's contact. Away from them,
//! the linear and the nonlinear response to a 0.05 mA step for 20 ms agree
//! to 0.5 % (`stewart-sim/tests/linear_response.rs`). The matrices are dynamic (`DMatrix`):
//! this is analysis, not a hot path, and the size depends on the plant.

use super::derivative::derivative;
use super::parameters::Plant;
use super::state::{Input, State, StateRate};
use crate::error::ParameterError;
use crate::hydraulics::FrictionModel;
use crate::math::{Mat3, Vec3, Vec6, skew, so3_exp};
use nalgebra::DMatrix;

/// What a linear model's output `y` holds: blocks chosen by
/// [`linearize`], stacked in the order given.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Output {
    /// position [m] and rotation vector `δθ` from the reference orientation [rad], in W (6)
    Pose,
    /// `[v; ω]` in W (6)
    Twist,
    /// leg lengths [m] (6)
    LegLengths,
    /// leg speeds `l̇` [m/s] (6)
    LegSpeeds,
    /// chamber pressures `[cap, rod]` leg by leg [Pa] (12)
    Pressures,
    /// net axial force of each leg on the platform [N] (6, [`StateRate::leg_forces`])
    LegForces,
}

impl Output {
    /// Every block, in the order of [`Output::name`]s.
    pub const ALL: [Output; 6] =
        [Output::Pose, Output::Twist, Output::LegLengths, Output::LegSpeeds, Output::Pressures, Output::LegForces];

    /// The name used at the edges (`pose`, `twist`, `leg_lengths`, `leg_speeds`, `pressures`, `leg_forces`).
    pub fn name(self) -> &'static str {
        match self {
            Output::Pose => "pose",
            Output::Twist => "twist",
            Output::LegLengths => "leg_lengths",
            Output::LegSpeeds => "leg_speeds",
            Output::Pressures => "pressures",
            Output::LegForces => "leg_forces",
        }
    }

    /// By its [`Output::name`].
    pub fn from_name(name: &str) -> Result<Self, ParameterError> {
        Self::ALL.into_iter().find(|o| o.name() == name).ok_or_else(|| {
            let names: Vec<&str> = Self::ALL.iter().map(|o| o.name()).collect();
            ParameterError::new("outputs", name, format!("unknown output; expected one of {}", names.join(", ")))
        })
    }

    /// Number of entries.
    pub fn size(self) -> usize {
        match self {
            Output::Pressures => 12,
            _ => 6,
        }
    }

    fn labels(self) -> Vec<String> {
        match self {
            Output::Pose => ["x", "y", "z", "theta_x", "theta_y", "theta_z"].map(String::from).to_vec(),
            Output::Twist => ["vx", "vy", "vz", "wx", "wy", "wz"].map(String::from).to_vec(),
            Output::Pressures => pressure_labels(),
            Output::LegLengths => legs("l"),
            Output::LegSpeeds => legs("l_dot"),
            Output::LegForces => legs("F"),
        }
    }
}

fn legs(prefix: &str) -> Vec<String> {
    (1..=6).map(|i| format!("{prefix}{i}")).collect()
}

fn pressure_labels() -> Vec<String> {
    (1..=6).flat_map(|i| [format!("p1_{i}"), format!("p2_{i}")]).collect()
}

/// A linear model `ż = A z + B u`, `y = C z + D u` about a state, with the
/// names of its states, inputs and outputs (module docs for the layout).
#[derive(Clone, Debug, PartialEq)]
pub struct LinearModel {
    pub a: DMatrix<f64>,
    pub b: DMatrix<f64>,
    pub c: DMatrix<f64>,
    pub d: DMatrix<f64>,
    /// `x`, `y`, `z`, `theta_x`, …, `p1_1`, `p2_1`, …, then the optional states
    pub states: Vec<String>,
    /// `u1` … `u6`
    pub inputs: Vec<String>,
    pub outputs: Vec<String>,
}

/// The optional blocks of `z` a plant has, in order.
#[derive(Clone, Copy)]
struct Layout {
    spool: bool,
    spool_rate: bool,
    supply: bool,
    bristles: bool,
}

impl Layout {
    fn of(plant: &Plant) -> Self {
        let o = plant.optional_states();
        Self { spool: o.spool, spool_rate: o.spool_rate, supply: o.supply_pressure, bristles: o.bristles }
    }

    fn len(self) -> usize {
        24 + 6 * (self.spool as usize + self.spool_rate as usize + self.bristles as usize) + self.supply as usize
    }

    fn names(self) -> Vec<String> {
        let mut n: Vec<String> = ["x", "y", "z", "theta_x", "theta_y", "theta_z", "vx", "vy", "vz", "wx", "wy", "wz"]
            .map(String::from)
            .to_vec();
        n.extend(pressure_labels());
        if self.spool {
            n.extend(legs("spool"));
        }
        if self.spool_rate {
            n.extend(legs("spool_rate"));
        }
        if self.supply {
            n.push("supply_pressure".into());
        }
        if self.bristles {
            n.extend(legs("bristle"));
        }
        n
    }

    /// `z`'s scales `s_j` (module docs): 0.1 m and 0.1 rad for the pose; the
    /// friction curve's regularisation speed for the velocities (and the
    /// same over 0.1 m for the angular ones); the valve's transition
    /// pressure for the pressures; 1 % of the rated command for the spool;
    /// the breakaway deflection `F_s / σ0` for the bristles.
    fn scales(self, plant: &Plant) -> Vec<f64> {
        let f = plant.friction();
        let v = f.regularisation_speed.min(f.stribeck_speed);
        let p = plant.valve().transition_pressure();
        let c = 0.01 * plant.valve().rated_command();
        let mut s = vec![0.1; 6];
        s.extend([v, v, v, 10.0 * v, 10.0 * v, 10.0 * v]);
        s.extend([p; 12]);
        if self.spool {
            s.extend([c; 6]);
        }
        if self.spool_rate {
            // the spool's rate over its natural period: c ω_n; 1e3 rad/s bounds any servovalve's
            s.extend([c * 1e3; 6]);
        }
        if self.supply {
            s.push(p);
        }
        if self.bristles {
            let deflection = match f.model {
                FrictionModel::LuGre { stiffness, .. } => f.extension.breakaway.max(f.retraction.breakaway) / stiffness,
                FrictionModel::Stribeck => 1e-6,
            };
            s.extend([deflection.max(1e-12); 6]);
        }
        s
    }

    /// The state `z` away from `reference`.
    fn state(self, reference: &State, z: &[f64]) -> State {
        let mut s = *reference;
        s.pose.position += Vec3::new(z[0], z[1], z[2]);
        s.pose.orientation = so3_exp(&Vec3::new(z[3], z[4], z[5])) * reference.pose.orientation;
        s.twist.linear += Vec3::new(z[6], z[7], z[8]);
        s.twist.angular += Vec3::new(z[9], z[10], z[11]);
        for i in 0..6 {
            s.pressures[i][0] += z[12 + 2 * i];
            s.pressures[i][1] += z[13 + 2 * i];
        }
        let mut k = 24;
        let mut block = |on: bool, target: &mut Vec6| {
            if on {
                *target += Vec6::from_column_slice(&z[k..k + 6]);
                k += 6;
            }
        };
        block(self.spool, &mut s.spool);
        block(self.spool_rate, &mut s.spool_rate);
        if self.supply {
            s.supply_pressure += z[k];
            k += 1;
        }
        if self.bristles {
            s.bristles += Vec6::from_column_slice(&z[k..k + 6]);
        }
        s
    }

    /// `ż` at `z` (the state `s`) from the plant's rate there.
    fn rate(self, z: &[f64], s: &State, rate: &StateRate) -> Vec<f64> {
        let theta = Vec3::new(z[3], z[4], z[5]);
        let theta_dot = left_jacobian_inverse(&theta) * s.twist.angular;
        let mut out = Vec::with_capacity(self.len());
        out.extend(rate.velocity.iter());
        out.extend(theta_dot.iter());
        out.extend(rate.linear_acceleration.iter());
        out.extend(rate.angular_acceleration.iter());
        out.extend(rate.pressure_rates.iter().flatten());
        if self.spool {
            out.extend(rate.spool_rate.iter());
        }
        if self.spool_rate {
            out.extend(rate.spool_acceleration.iter());
        }
        if self.supply {
            out.push(rate.supply_pressure_rate);
        }
        if self.bristles {
            out.extend(rate.bristle_rates.iter());
        }
        out
    }
}

/// The state `z` (module docs for the layout) away from `reference`: the
/// packing [`linearize`] differences, for callers that difference maps of
/// the state of their own (a closed loop over one control period).
pub fn perturbed_state(plant: &Plant, reference: &State, z: &[f64]) -> State {
    Layout::of(plant).state(reference, z)
}

/// The inverse of [`perturbed_state`]: `z` of `state` from `reference`
/// (the orientation as the rotation vector `log(q q₀⁻¹)`).
pub fn state_perturbation(plant: &Plant, reference: &State, state: &State) -> Vec<f64> {
    let layout = Layout::of(plant);
    let mut z = Vec::with_capacity(layout.len());
    z.extend((state.pose.position - reference.pose.position).iter());
    z.extend((state.pose.orientation * reference.pose.orientation.inverse()).scaled_axis().iter());
    z.extend((state.twist.linear - reference.twist.linear).iter());
    z.extend((state.twist.angular - reference.twist.angular).iter());
    for i in 0..6 {
        z.push(state.pressures[i][0] - reference.pressures[i][0]);
        z.push(state.pressures[i][1] - reference.pressures[i][1]);
    }
    if layout.spool {
        z.extend((state.spool - reference.spool).iter());
    }
    if layout.spool_rate {
        z.extend((state.spool_rate - reference.spool_rate).iter());
    }
    if layout.supply {
        z.push(state.supply_pressure - reference.supply_pressure);
    }
    if layout.bristles {
        z.extend((state.bristles - reference.bristles).iter());
    }
    z
}

/// The scales `s_j` of `z`'s entries over which the model bends (module
/// docs); a difference step is `ε^⅓ s_j`.
pub fn state_scales(plant: &Plant) -> Vec<f64> {
    Layout::of(plant).scales(plant)
}

/// `J_l(φ)⁻¹ = I − ½ [φ]× + (1/θ² − (1 + cos θ)/(2 θ sin θ)) [φ]×²`, `θ = |φ|`:
/// the rate of the rotation vector of `exp(φ) ⊗ q₀` is `J_l⁻¹ ω`.
fn left_jacobian_inverse(phi: &Vec3) -> Mat3 {
    let t = phi.norm();
    let k = skew(phi);
    // the series 1/12 + θ²/720 below 1e-4 rad, where the closed form cancels
    let c = if t < 1e-4 { 1.0 / 12.0 + t * t / 720.0 } else { 1.0 / (t * t) - (1.0 + t.cos()) / (2.0 * t * t.sin()) };
    Mat3::identity() - 0.5 * k + c * k * k
}

/// The outputs `y` at the state `s` (`z` its perturbation) with rate `rate`.
fn outputs(blocks: &[Output], z: &[f64], s: &State, rate: &StateRate) -> Vec<f64> {
    let mut y = Vec::new();
    for block in blocks {
        match block {
            Output::Pose => {
                y.extend(s.pose.position.iter());
                y.extend(&z[3..6]);
            }
            Output::Twist => y.extend(s.twist.to_vec6().iter()),
            Output::LegLengths => y.extend(rate.leg_lengths.iter()),
            Output::LegSpeeds => y.extend(rate.leg_speeds.iter()),
            Output::Pressures => y.extend(s.pressures.iter().flatten()),
            Output::LegForces => y.extend(rate.leg_forces.iter()),
        }
    }
    y
}

/// The names of a linear model's states, inputs and outputs ([`LinearModel`]'s
/// fields) for `plant` and the output blocks `outputs`.
pub fn linear_names(plant: &Plant, outputs: &[Output]) -> (Vec<String>, Vec<String>, Vec<String>) {
    (
        Layout::of(plant).names(),
        (1..=6).map(|i| format!("u{i}")).collect(),
        outputs.iter().flat_map(|o| o.labels()).collect(),
    )
}

/// The linear model of `plant` about `state` under `input` (module docs for
/// the layout of `z` and the accuracy), with the output blocks `outputs` in
/// the order given. The state is checked first ([`Plant::check_state`]);
/// the commands must be finite.
pub fn linearize(
    plant: &Plant,
    state: &State,
    input: &Input,
    outputs_: &[Output],
) -> Result<LinearModel, ParameterError> {
    plant.check_state(state)?;
    if let Some(k) = input.commands.iter().position(|c| !c.is_finite()) {
        return Err(ParameterError::new(format!("commands[{k}]"), input.commands[k], "must be finite"));
    }
    let layout = Layout::of(plant);
    let n = layout.len();
    let m: usize = outputs_.iter().map(|o| o.size()).sum();
    let cube_root_eps = f64::EPSILON.cbrt();
    let at = |z: &[f64], input: &Input| {
        let s = layout.state(state, z);
        let r = derivative(plant, &s, input);
        (layout.rate(z, &s, &r), outputs(outputs_, z, &s, &r))
    };
    let mut a = DMatrix::zeros(n, n);
    let mut c = DMatrix::zeros(m, n);
    for (j, scale) in layout.scales(plant).into_iter().enumerate() {
        let h = cube_root_eps * scale;
        let mut z = vec![0.0; n];
        z[j] = h;
        let (fp, yp) = at(&z, input);
        z[j] = -h;
        let (fm, ym) = at(&z, input);
        for i in 0..n {
            a[(i, j)] = (fp[i] - fm[i]) / (2.0 * h);
        }
        for i in 0..m {
            c[(i, j)] = (yp[i] - ym[i]) / (2.0 * h);
        }
    }
    let mut b = DMatrix::zeros(n, 6);
    let mut d = DMatrix::zeros(m, 6);
    let zero = vec![0.0; n];
    let command_scale = 0.01 * plant.valve().rated_command();
    for j in 0..6 {
        let h = cube_root_eps * command_scale;
        let (mut up, mut down) = (*input, *input);
        up.commands[j] += h;
        down.commands[j] -= h;
        let (fp, yp) = at(&zero, &up);
        let (fm, ym) = at(&zero, &down);
        for i in 0..n {
            b[(i, j)] = (fp[i] - fm[i]) / (2.0 * h);
        }
        for i in 0..m {
            d[(i, j)] = (yp[i] - ym[i]) / (2.0 * h);
        }
    }
    let (states, inputs, outputs) = linear_names(plant, outputs_);
    Ok(LinearModel { a, b, c, d, states, inputs, outputs })
}
