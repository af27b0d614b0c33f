//! The layout search ([Bose] §III–IV): a grid over the [`BoseLayout`]
//! (`θs`, disc height, stroke, joint radii) checked against the joint-angle,
//! stroke, leg-spacing and force limits, and a design picked by a stated
//! [`Criterion`].

use super::DesignError;
use super::bridge::brent;
use super::inverse::{InverseAnalysis, InverseOptions, basic_motion_times, inverse_analysis};
use super::sizing::{check_sample_count, summarise};
use crate::cancel::{Cancel, Interrupted};
use crate::dynamics::LegInertia;
use crate::error::{ParameterError, non_negative, positive};
use crate::kinematics::{BoseLayout, Geometry, Pose, inverse_kinematics};
use crate::math::Vec3;
use crate::plant::{Plant, PlantParameters};
use crate::trajectory::{Axis, Envelope, Trajectory};
use serde::Serialize;

/// The values a search tries; each list is one axis of the grid.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SearchSpace {
    /// design angles θs [rad]
    pub theta_s: Vec<f64>,
    /// disc heights [m]
    pub height: Vec<f64>,
    /// strokes [m]
    pub stroke: Vec<f64>,
    /// base circle radii [m]
    pub base_radius: Vec<f64>,
    /// disc circle radii [m]
    pub platform_radius: Vec<f64>,
}

fn grid(from: f64, to: f64, step: f64) -> Vec<f64> {
    let n = ((to - from) / step + 1e-9).floor().max(0.0) as usize;
    (0..=n).map(|k| from + k as f64 * step).collect()
}

impl SearchSpace {
    /// Only θs varies (2° to 28° every 2°), the rest as in `layout`. The
    /// layout at `60° − θs` is the mirror image of the one at `θs` (same
    /// leg lengths, angles, forces and flows), and `θs = 30°` is singular
    /// (every leg in a radial plane), so `(0, 30°)` covers all layouts.
    pub fn theta_sweep(layout: &BoseLayout) -> Self {
        Self {
            theta_s: grid(2.0, 28.0, 2.0).into_iter().map(f64::to_radians).collect(),
            height: vec![layout.height],
            stroke: vec![layout.stroke],
            base_radius: vec![layout.base_radius],
            platform_radius: vec![layout.platform_radius],
        }
    }

    /// θs 2°–28° every 2°, height 0.7–1.1 m every 0.1 m, stroke 0.25–0.45 m
    /// every 0.05 m; joint radii as in `layout` (add values to search them).
    pub fn bose(layout: &BoseLayout) -> Self {
        Self {
            theta_s: grid(2.0, 28.0, 2.0).into_iter().map(f64::to_radians).collect(),
            height: grid(0.7, 1.1, 0.1),
            stroke: grid(0.25, 0.45, 0.05),
            base_radius: vec![layout.base_radius],
            platform_radius: vec![layout.platform_radius],
        }
    }

    /// number of candidates
    pub fn len(&self) -> usize {
        self.theta_s.len() * self.height.len() * self.stroke.len() * self.base_radius.len() * self.platform_radius.len()
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

/// What "best" means among the feasible candidates.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, serde::Deserialize)]
pub enum Criterion {
    /// least peak displaced pump flow (no leakage)
    #[default]
    LeastPumpFlow,
    /// least stroke (ties: least pump flow)
    LeastStroke,
    /// least peak piston force
    LeastForce,
    /// largest margin to the joint-angle limits
    LargestJointMargin,
}

impl Criterion {
    pub const ALL: [Criterion; 4] =
        [Criterion::LeastPumpFlow, Criterion::LeastStroke, Criterion::LeastForce, Criterion::LargestJointMargin];

    pub fn name(self) -> &'static str {
        match self {
            Criterion::LeastPumpFlow => "least-pump-flow",
            Criterion::LeastStroke => "least-stroke",
            Criterion::LeastForce => "least-force",
            Criterion::LargestJointMargin => "largest-joint-margin",
        }
    }

    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|c| c.name() == name)
    }

    /// the value minimised, compared lexicographically (the second breaks ties)
    pub fn cost(self, c: &Candidate) -> (f64, f64) {
        match self {
            Criterion::LeastPumpFlow => (c.peak_displaced_flow_m3s, 0.0),
            Criterion::LeastStroke => (c.layout.stroke, c.peak_displaced_flow_m3s),
            Criterion::LeastForce => (c.peak_piston_force_n, 0.0),
            Criterion::LargestJointMargin => (-c.joint_margin_rad, 0.0),
        }
    }
}

/// How a geometry search is run.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SearchOptions {
    pub space: SearchSpace,
    pub criterion: Criterion,
    pub envelope: Envelope,
    pub legs: LegInertia,
    /// sample step of the basic motions [s] (coarser than the report's)
    pub dt: f64,
    /// smallest retracted length a cylinder needs beyond its stroke (heads,
    /// piston, joint clevises) [m]: `l_min ≥ stroke + dead_length`
    pub dead_length: f64,
    /// legs whose axes come closer than this collide [m] (the barrel's
    /// outer diameter): checked at neutral and at the envelope's extremes
    pub leg_diameter: f64,
}

impl SearchOptions {
    /// [`SearchSpace::bose`] around `layout`, least pump flow, the [Bose]
    /// envelope and legs, 10 ms samples (plus the profile's phase changes),
    /// 0.15 m dead length (heads, piston and clevises of a 25 mm cylinder:
    /// an estimate) and 0.04 m leg diameter (a 25 mm bore barrel, 35 mm
    /// outside, plus clearance).
    pub fn bose(layout: &BoseLayout) -> Self {
        Self {
            space: SearchSpace::bose(layout),
            criterion: Criterion::default(),
            envelope: Envelope::default(),
            legs: LegInertia::bose(),
            dt: 1e-2,
            dead_length: 0.15,
            leg_diameter: 0.04,
        }
    }

    /// The settings checked, the space aside.
    pub fn validate(&self) -> Result<(), ParameterError> {
        self.envelope.validate()?;
        self.legs.validate()?;
        positive("dt", self.dt)?;
        non_negative("dead_length", self.dead_length)?;
        non_negative("leg_diameter", self.leg_diameter)?;
        Ok(())
    }
}

/// One evaluated layout.
#[derive(Clone, Debug, PartialEq, Serialize, serde::Deserialize)]
pub struct Candidate {
    pub layout: BoseLayout,
    /// every constraint met
    pub feasible: bool,
    /// the constraints it breaks, in words
    pub violations: Vec<String>,
    /// stroke the envelope uses [m]
    pub stroke_used_m: f64,
    /// smallest clearance to either stroke end [m]
    pub min_clearance_m: f64,
    /// retracted leg length `l_min` [m]
    pub retracted_length_m: f64,
    pub max_base_joint_angle_rad: f64,
    pub max_platform_joint_angle_rad: f64,
    /// smallest margin to a joint-angle limit [rad]
    pub joint_margin_rad: f64,
    /// peak displaced pump flow, no leakage [m³/s]
    pub peak_displaced_flow_m3s: f64,
    /// peak |piston force| [N]
    pub peak_piston_force_n: f64,
    /// smallest distance between two leg axes, at neutral and at the
    /// envelope's extremes [m]
    pub min_leg_distance_m: f64,
}

/// The result of a geometry search.
#[derive(Clone, Debug, PartialEq, Serialize, serde::Deserialize)]
pub struct SearchResult {
    pub candidates: Vec<Candidate>,
    /// index of the chosen candidate, if any is feasible
    pub best: Option<usize>,
    pub criterion: Criterion,
}

/// Evaluate one layout on the envelope (both directions of every basic
/// motion, mechanics only): stroke, joint angles, retracted length and the
/// stall band of `template`'s cylinder and supply. A failure of the layout
/// is a violation of the candidate; only `cancel` stops the evaluation.
pub fn evaluate_layout(
    template: &Plant,
    layout: &BoseLayout,
    options: &SearchOptions,
    cancel: &Cancel,
) -> Result<Candidate, Interrupted> {
    let mut cand = Candidate {
        layout: *layout,
        feasible: false,
        violations: Vec::new(),
        stroke_used_m: 0.0,
        min_clearance_m: 0.0,
        retracted_length_m: layout.neutral_length() - 0.5 * layout.stroke,
        max_base_joint_angle_rad: 0.0,
        max_platform_joint_angle_rad: 0.0,
        joint_margin_rad: 0.0,
        peak_displaced_flow_m3s: 0.0,
        peak_piston_force_n: 0.0,
        min_leg_distance_m: 0.0,
    };
    let plant = layout.geometry().and_then(|geometry| {
        let mut p: PlantParameters = template.params().clone();
        p.cylinder.stroke = geometry.stroke();
        p.geometry = geometry;
        Plant::new(p)
    });
    let plant = match plant {
        Ok(p) => p,
        Err(e) => {
            cand.violations.push(format!("invalid layout: {e}"));
            return Ok(cand);
        }
    };
    let g = plant.geometry();
    let home = *g.neutral();
    let mut runs = Vec::new();
    for axis in Axis::ALL {
        for dir in [1.0, -1.0] {
            let mut env = options.envelope;
            for a in env.amplitude.iter_mut() {
                *a *= dir;
            }
            let motion = env.basic_motion(home, axis, 0.0);
            let run = basic_motion_times(&motion, options.dt).map_err(DesignError::from).and_then(|t| {
                inverse_analysis(
                    &plant,
                    &options.legs,
                    axis.name(),
                    &Trajectory::Basic(motion),
                    &t,
                    &InverseOptions { solve_valve: false },
                    cancel,
                )
            });
            match run {
                Ok(r) => runs.push(r),
                Err(DesignError::Interrupted(i)) => return Err(i),
                Err(e) => {
                    cand.violations.push(format!("{e}"));
                    return Ok(cand);
                }
            }
        }
    }
    let refs: Vec<&InverseAnalysis> = runs.iter().collect();
    let s = summarise("overall", &refs, g);
    let lim = layout.joint_limits;
    let cyl = plant.cylinder();
    let (ps, pt) = (plant.supply().pressure, plant.supply().tank_pressure);
    cand.stroke_used_m = s.stroke_m;
    cand.min_clearance_m = s.min_clearance_m;
    cand.max_base_joint_angle_rad = s.max_base_joint_angle_rad;
    cand.max_platform_joint_angle_rad = s.max_platform_joint_angle_rad;
    cand.joint_margin_rad = (lim.base - s.max_base_joint_angle_rad).min(lim.platform - s.max_platform_joint_angle_rad);
    cand.peak_displaced_flow_m3s = s.peak_displaced_flow_m3s;
    cand.peak_piston_force_n = s.peak_piston_force_n;
    if s.min_clearance_m < 0.0 {
        cand.violations.push(format!("stroke: {:.1} mm beyond an end", -s.min_clearance_m * 1e3));
    }
    if cand.joint_margin_rad < 0.0 {
        cand.violations.push(format!("joint angle: {:.2} deg beyond the limit", -cand.joint_margin_rad.to_degrees()));
    }
    if cand.retracted_length_m < layout.stroke + options.dead_length {
        cand.violations.push(format!(
            "retracted length {:.3} m < stroke + dead length {:.3} m",
            cand.retracted_length_m,
            layout.stroke + options.dead_length
        ));
    }
    // the piston forces the mechanics demand, against the stall band of the supply
    let (f_ext, f_ret) = (cyl.cap_area * ps - cyl.rod_area * pt, cyl.cap_area * pt - cyl.rod_area * ps);
    let (mut f_hi, mut f_lo) = (f64::NEG_INFINITY, f64::INFINITY);
    for r in &runs {
        for smp in &r.samples {
            for f in smp.piston_forces {
                f_hi = f_hi.max(f);
                f_lo = f_lo.min(f);
            }
        }
    }
    // leg interference at neutral and at the end of every run (the envelope's extremes)
    let mut poses = vec![home];
    for r in &runs {
        if let Some(last) = r.samples.last() {
            let q = crate::math::Quat::from_quaternion(nalgebra::Quaternion::new(
                last.orientation_wxyz[0],
                last.orientation_wxyz[1],
                last.orientation_wxyz[2],
                last.orientation_wxyz[3],
            ));
            poses.push(Pose::new(Vec3::from(last.position), q));
        }
    }
    cand.min_leg_distance_m = poses.iter().map(|p| min_leg_distance(g, p, layout.arm)).fold(f64::INFINITY, f64::min);
    if cand.min_leg_distance_m < options.leg_diameter {
        cand.violations.push(format!(
            "legs {:.1} mm apart, closer than the leg diameter {:.1} mm",
            cand.min_leg_distance_m * 1e3,
            options.leg_diameter * 1e3
        ));
    }
    if f_hi >= f_ext || f_lo <= f_ret {
        cand.violations.push(format!(
            "piston force {:.0}..{:.0} N outside the stall band {:.0}..{:.0} N",
            f_lo, f_hi, f_ret, f_ext
        ));
    }
    cand.feasible = cand.violations.is_empty();
    Ok(cand)
}

/// Smallest distance between two legs at `pose` [m], each leg the polyline
/// mounting point → base joint centre → platform joint centre → mounting
/// point: the joint arms of length `arm` point along the neutral leg axis,
/// fixed in W at the base and moving with the platform at the top.
pub fn min_leg_distance(geometry: &Geometry, pose: &Pose, arm: f64) -> f64 {
    let r = pose.orientation.to_rotation_matrix();
    let r_rel = pose.orientation * geometry.neutral().orientation.inverse();
    let u0 = geometry.neutral_directions();
    let mut legs = [[Vec3::zeros(); 4]; 6];
    for (i, leg) in legs.iter_mut().enumerate() {
        let base = geometry.base_joints()[i];
        let top = pose.position + r * geometry.platform_joints()[i];
        *leg = [base - arm * u0[i], base, top, top + arm * (r_rel * u0[i])];
    }
    let mut d = f64::INFINITY;
    for i in 0..6 {
        for j in i + 1..6 {
            for a in 0..3 {
                for b in 0..3 {
                    d = d.min(segment_distance(&legs[i][a], &legs[i][a + 1], &legs[j][b], &legs[j][b + 1]));
                }
            }
        }
    }
    d
}

/// Distance between segments `[p1, q1]` and `[p2, q2]` (closest points by
/// clamped parameters, Ericson's *Real-Time Collision Detection* §5.1.9).
fn segment_distance(p1: &Vec3, q1: &Vec3, p2: &Vec3, q2: &Vec3) -> f64 {
    let (d1, d2, r) = (q1 - p1, q2 - p2, p1 - p2);
    let (a, e, f) = (d1.norm_squared(), d2.norm_squared(), d2.dot(&r));
    let eps = 1e-18;
    let (s, t) = if a <= eps && e <= eps {
        (0.0, 0.0)
    } else if a <= eps {
        (0.0, (f / e).clamp(0.0, 1.0))
    } else {
        let c = d1.dot(&r);
        if e <= eps {
            ((-c / a).clamp(0.0, 1.0), 0.0)
        } else {
            let b = d1.dot(&d2);
            let denom = a * e - b * b;
            let mut s = if denom > eps { ((b * f - c * e) / denom).clamp(0.0, 1.0) } else { 0.0 };
            let mut t = (b * s + f) / e;
            if t < 0.0 {
                t = 0.0;
                s = (-c / a).clamp(0.0, 1.0);
            } else if t > 1.0 {
                t = 1.0;
                s = ((b - c) / a).clamp(0.0, 1.0);
            }
            (s, t)
        }
    };
    ((p1 + s * d1) - (p2 + t * d2)).norm()
}

/// Search the layouts of `options.space` (module docs) and pick the best
/// feasible one by `options.criterion`. `template` supplies the body,
/// cylinder areas, valve, supply and friction. A `dt` that would give one
/// candidate more than [`MAX_REPORT_SAMPLES`](super::sizing::MAX_REPORT_SAMPLES)
/// samples is refused; `cancel` is checked at every sample.
pub fn search_geometry(
    template: &Plant,
    base: &BoseLayout,
    options: &SearchOptions,
    cancel: &Cancel,
) -> Result<SearchResult, DesignError> {
    options.validate()?;
    let home = *template.geometry().neutral();
    let motions: Vec<_> = Axis::ALL.into_iter().map(|axis| options.envelope.basic_motion(home, axis, 0.0)).collect();
    // both directions of every motion take the same time
    check_sample_count("dt", options.dt, motions.iter().chain(&motions))?;
    let sp = &options.space;
    if sp.is_empty() {
        return Err(ParameterError::new("space", 0, "the search space has no candidates").into());
    }
    let mut candidates = Vec::with_capacity(sp.len());
    for &theta_s in &sp.theta_s {
        for &height in &sp.height {
            for &stroke in &sp.stroke {
                for &base_radius in &sp.base_radius {
                    for &platform_radius in &sp.platform_radius {
                        let layout = BoseLayout { theta_s, height, stroke, base_radius, platform_radius, ..*base };
                        candidates.push(evaluate_layout(template, &layout, options, cancel)?);
                    }
                }
            }
        }
    }
    let best = pick_best(&candidates, options.criterion);
    Ok(SearchResult { candidates, best, criterion: options.criterion })
}

/// The index of the best feasible candidate by `criterion` (the first of
/// equal ones), if any is feasible. Searches of parts of a grid, joined in
/// grid order, pick the candidate the whole search would.
pub fn pick_best(candidates: &[Candidate], criterion: Criterion) -> Option<usize> {
    candidates
        .iter()
        .enumerate()
        .filter(|(_, c)| c.feasible)
        .min_by(|(_, a), (_, b)| {
            let (ca, cb) = (criterion.cost(a), criterion.cost(b));
            ca.0.total_cmp(&cb.0).then(ca.1.total_cmp(&cb.1))
        })
        .map(|(k, _)| k)
}

/// The [Bose] default θs from its reported pump flow: the angle in
/// `(0.5°, 29.5°)` at which the peak displaced heave flow (no leakage,
/// upward heave at the envelope's speed, cylinders of cap area `cap_area`
/// [m²]) equals `target` [m³/s]; `None` if no angle there gives it. Uses
/// only kinematics (sampling every `dt`).
pub fn theta_s_for_heave_flow(
    layout: &BoseLayout,
    envelope: &Envelope,
    cap_area: f64,
    target: f64,
    dt: f64,
) -> Option<f64> {
    let a1 = cap_area;
    let flow = |ts: f64| -> Option<f64> {
        let g = BoseLayout { theta_s: ts, ..*layout }.geometry().ok()?;
        let m = envelope.basic_motion(*g.neutral(), Axis::Heave, 0.0);
        let times = basic_motion_times(&m, dt).ok()?;
        let mut peak: f64 = 0.0;
        for t in times {
            let d = m.sample(t);
            let legs = inverse_kinematics(&g, &d.pose);
            let q: f64 = legs.rates(&d.twist).iter().map(|v| (a1 * v).max(0.0)).sum();
            peak = peak.max(q);
        }
        Some(peak)
    };
    let (lo, hi) = (0.5f64.to_radians(), 29.5f64.to_radians());
    let (f_lo, f_hi) = (flow(lo)? - target, flow(hi)? - target);
    if f_lo.signum() == f_hi.signum() {
        return None;
    }
    Some(brent(|t| flow(t).map_or(f64::NAN, |q| q - target), lo, hi, f_lo, f_hi, 1e-8))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn layout_reproduces_the_bose_preset() {
        for deg in [5.0f64, 10.0, 17.0] {
            let ts = deg.to_radians();
            let a = BoseLayout::bose(ts).geometry().unwrap();
            let b = Geometry::bose(ts).unwrap();
            for i in 0..6 {
                assert!((a.base_joints()[i] - b.base_joints()[i]).norm() < 1e-14);
                assert!((a.platform_joints()[i] - b.platform_joints()[i]).norm() < 1e-14);
            }
            assert!((a.min_length() - b.min_length()).abs() < 1e-14);
            assert!((BoseLayout::bose(ts).neutral_length() - (b.min_length() + 0.2)).abs() < 1e-12);
        }
    }
}
