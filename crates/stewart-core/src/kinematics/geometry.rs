//! Platform geometry: joint layout, stroke limits and the presets of
//! docs/model.md §2.
//!
//! Leg `i` joins base joint `a_i` (world frame W, fixed) to platform joint
//! `b_i` (platform frame P, origin at the moving body's centre of mass).

use super::pose::Pose;
use crate::error::{ParameterError, finite, non_negative, positive};
use crate::math::{Lu6, Vec3};
use serde::Serialize;
use std::f64::consts::PI;

/// Maximum angles at the leg's two joints [rad], measured from the joint's
/// arm, which points along the neutral leg axis (docs/model.md §4).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, serde::Deserialize)]
pub struct JointLimits {
    /// largest angle at the base joints [rad]
    pub base: f64,
    /// largest angle at the platform joints [rad]
    pub platform: f64,
}

/// Validated, immutable joint layout of a six-leg platform.
#[derive(Clone, Debug, PartialEq, Serialize, serde::Deserialize)]
#[serde(into = "GeometryParameters", try_from = "GeometryParameters")]
pub struct Geometry {
    base_joints: [Vec3; 6],
    platform_joints: [Vec3; 6],
    min_length: f64,
    stroke: f64,
    joint_limits: Option<JointLimits>,
    neutral: Pose,
    /// unit leg directions at the neutral pose, in W (the joint arms)
    neutral_directions: [Vec3; 6],
    /// the side of the base plane FK's physical assembly is on (from the neutral pose)
    assembly_side: super::fk::AssemblySide,
}

/// The arguments of [`Geometry::new`]: what a geometry is serialised as, so
/// that a deserialised one is validated and its derived fields recomputed.
#[derive(Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct GeometryParameters {
    base_joints: [Vec3; 6],
    platform_joints: [Vec3; 6],
    min_length: f64,
    stroke: f64,
    neutral: Pose,
    joint_limits: Option<JointLimits>,
}

impl From<Geometry> for GeometryParameters {
    fn from(g: Geometry) -> Self {
        Self {
            base_joints: g.base_joints,
            platform_joints: g.platform_joints,
            min_length: g.min_length,
            stroke: g.stroke,
            neutral: g.neutral,
            joint_limits: g.joint_limits,
        }
    }
}

impl TryFrom<GeometryParameters> for Geometry {
    type Error = ParameterError;
    fn try_from(p: GeometryParameters) -> Result<Self, ParameterError> {
        Geometry::new(p.base_joints, p.platform_joints, p.min_length, p.stroke, Some(p.neutral), p.joint_limits)
    }
}

/// Joints closer than this are "the same joint" [m].
const MIN_JOINT_SEPARATION: f64 = 1e-6;
/// A neutral Jacobian with a larger LU pivot ratio is a degenerate layout.
const MAX_NEUTRAL_PIVOT_RATIO: f64 = 1e8;

impl Geometry {
    /// Build and validate a layout.
    ///
    /// - `base_joints`: `a_i` in W [m]; `platform_joints`: `b_i` in P [m];
    /// - `min_length`: leg length with the piston fully retracted [m];
    /// - `stroke`: piston stroke [m];
    /// - `neutral`: the home pose (cold start of FK, joint-angle reference).
    ///   `None` places the platform level, above the base, at the height where
    ///   the mean leg length is mid-stroke.
    pub fn new(
        base_joints: [Vec3; 6],
        platform_joints: [Vec3; 6],
        min_length: f64,
        stroke: f64,
        neutral: Option<Pose>,
        joint_limits: Option<JointLimits>,
    ) -> Result<Self, ParameterError> {
        for (name, joints) in [("base_joints", &base_joints), ("platform_joints", &platform_joints)] {
            for (i, j) in joints.iter().enumerate() {
                for k in 0..3 {
                    finite(&format!("{name}[{i}][{k}]"), j[k])?;
                }
            }
            for i in 0..6 {
                for k in i + 1..6 {
                    let d = (joints[i] - joints[k]).norm();
                    if d < MIN_JOINT_SEPARATION {
                        return Err(ParameterError::new(
                            format!("{name}[{k}]"),
                            format!("{:?}", joints[k].as_slice()),
                            format!("coincides with {name}[{i}] (distance {d:.3e} m); the six joints must be distinct"),
                        ));
                    }
                }
            }
        }
        positive("min_length", min_length)?;
        positive("stroke", stroke)?;
        if let Some(lim) = joint_limits {
            for (f, v) in [("joint_limits.base", lim.base), ("joint_limits.platform", lim.platform)] {
                if !(v.is_finite() && v > 0.0 && v <= PI) {
                    return Err(ParameterError::new(f, v, "must be in (0, π] rad"));
                }
            }
        }
        let mut g = Self {
            base_joints,
            platform_joints,
            min_length,
            stroke,
            joint_limits,
            neutral: Pose::from_position(Vec3::zeros()),
            neutral_directions: [Vec3::z(); 6],
            assembly_side: super::fk::AssemblySide::UNSET,
        };
        g.neutral = match neutral {
            Some(p) => {
                if !p.is_finite() {
                    return Err(ParameterError::new("neutral", format!("{p:?}"), "must be finite"));
                }
                p
            }
            None => g.mid_stroke_level_pose()?,
        };
        let legs = super::ik::inverse_kinematics(&g, &g.neutral);
        for i in 0..6 {
            if !(legs.lengths[i] > MIN_JOINT_SEPARATION) {
                return Err(ParameterError::new(
                    format!("neutral (L{})", i + 1),
                    legs.lengths[i],
                    "leg has zero length at the neutral pose",
                ));
            }
        }
        g.neutral_directions = legs.directions;
        g.assembly_side = super::fk::AssemblySide::of(&g);
        let ratio = Lu6::new(&legs.jacobian()).map_or(f64::INFINITY, |lu| lu.pivot_ratio());
        if !(ratio < MAX_NEUTRAL_PIVOT_RATIO) {
            return Err(ParameterError::new(
                "base_joints/platform_joints",
                format!("Jacobian pivot ratio {ratio:.3e} at the neutral pose"),
                "the layout is singular (e.g. collinear or coplanar legs through one line); no pose can be controlled",
            ));
        }
        Ok(g)
    }

    /// The level pose above the base whose mean leg length is mid-stroke.
    fn mid_stroke_level_pose(&self) -> Result<Pose, ParameterError> {
        let target = self.min_length + 0.5 * self.stroke;
        let mean_len = |h: f64| {
            let p = Pose::from_position(Vec3::new(0.0, 0.0, h));
            super::ik::inverse_kinematics(self, &p).lengths.mean()
        };
        // the mean length grows monotonically with h above the highest base joint
        let z0 = self.base_joints.iter().map(|a| a.z).fold(f64::MIN, f64::max)
            - self.platform_joints.iter().map(|b| b.z).fold(f64::MAX, f64::min);
        let (mut lo, mut hi) = (z0, z0 + target);
        if mean_len(lo) > target {
            return Err(ParameterError::new(
                "min_length + stroke/2",
                target,
                "is shorter than the legs of a level platform touching the base plane; give a neutral pose",
            ));
        }
        while mean_len(hi) < target {
            hi += target;
        }
        for _ in 0..200 {
            let mid = 0.5 * (lo + hi);
            if mean_len(mid) < target { lo = mid } else { hi = mid }
        }
        Ok(Pose::from_position(Vec3::new(0.0, 0.0, 0.5 * (lo + hi))))
    }

    /// [D&P] §5, Fig. 7 (docs/model.md §2.1): base radius 1.0 m, platform radius
    /// 0.5 m, pair chords 0.3 m and 0.2 m; neutral `p = (0, 0, 1.26)` m, where
    /// every leg is 1.4387 m. Stroke limits of docs/model.md §6.6: `l_min = 1.05` m,
    /// stroke 0.95 m. No joint-angle limits (the paper gives none).
    pub fn davliakos2008() -> Self {
        let (r0, r1, d0, d1) = (1.0_f64, 0.5_f64, 0.3_f64, 0.2_f64);
        let phi0 = (d0 / (2.0 * r0)).asin();
        let phi1 = (d1 / (2.0 * r1)).asin();
        let on_circle = |r: f64, az: f64| Vec3::new(r * az.cos(), r * az.sin(), 0.0);
        let mut a = [Vec3::zeros(); 6];
        let mut b = [Vec3::zeros(); 6];
        for k in 0..3 {
            let c = (120.0 * k as f64).to_radians();
            a[2 * k] = on_circle(r0, c - phi0);
            a[2 * k + 1] = on_circle(r0, c + phi0);
            b[2 * k] = on_circle(r1, c - PI / 3.0 + phi1);
            b[2 * k + 1] = on_circle(r1, c + PI / 3.0 - phi1);
        }
        let neutral = Pose::from_position(Vec3::new(0.0, 0.0, 1.26));
        Self::new(a, b, 1.05, 0.95, Some(neutral), None).expect("the davliakos2008 preset is valid")
    }

    /// [Bose] §II–III (docs/model.md §2.2), a 6-UPS platform set by the design
    /// angle `theta_s` [rad]. Mounting points on circles 0.5 m (base, z = 0)
    /// and 0.3 m (moving disc, 0.9 m above at neutral); joint centres 0.1 m
    /// along the neutral leg from each mounting point; the platform frame's
    /// origin is the centre of mass of payload, plate and joint frame
    /// ([`crate::BOSE_COM_ABOVE_DISC`] above the disc); stroke 0.4 m with
    /// mid-stroke at neutral. Joint limits 30° at both ends: an assumption,
    /// [Bose] names the limit but gives no value.
    pub fn bose(theta_s: f64) -> Result<Self, ParameterError> {
        if !(theta_s.is_finite() && theta_s > 0.0 && theta_s < PI / 3.0) {
            return Err(ParameterError::new("theta_s", theta_s, "must be in (0, π/3) rad"));
        }
        BoseLayout::bose(theta_s).geometry()
    }

    /// A preset by name: `davliakos2008`, or `bose` with `theta_s` [rad]
    /// (default [`BOSE_DEFAULT_THETA_S`]).
    pub fn preset(name: &str, theta_s: Option<f64>) -> Result<Self, ParameterError> {
        match Preset::from_name(name, theta_s)? {
            Preset::Davliakos2008 => Ok(Self::davliakos2008()),
            Preset::Bose { theta_s } => Self::bose(theta_s),
        }
    }

    /// `a_i` in W [m]
    pub fn base_joints(&self) -> &[Vec3; 6] {
        &self.base_joints
    }
    /// `b_i` in P [m]
    pub fn platform_joints(&self) -> &[Vec3; 6] {
        &self.platform_joints
    }
    /// fully retracted leg length [m]
    pub fn min_length(&self) -> f64 {
        self.min_length
    }
    /// piston stroke [m]
    pub fn stroke(&self) -> f64 {
        self.stroke
    }
    /// fully extended leg length [m]
    pub fn max_length(&self) -> f64 {
        self.min_length + self.stroke
    }
    pub fn joint_limits(&self) -> Option<JointLimits> {
        self.joint_limits
    }
    /// home pose: cold start of FK and reference of the joint angles
    pub fn neutral(&self) -> &Pose {
        &self.neutral
    }
    /// unit leg directions at the neutral pose, in W
    pub fn neutral_directions(&self) -> &[Vec3; 6] {
        &self.neutral_directions
    }

    /// The side of the base plane of FK's physical assembly.
    pub(crate) fn assembly_side(&self) -> &super::fk::AssemblySide {
        &self.assembly_side
    }

    /// The same stroke, limits and neutral pose with other joints (used for
    /// the controller's mismatched model copy, docs/model.md §8).
    pub fn with_joints(&self, base_joints: [Vec3; 6], platform_joints: [Vec3; 6]) -> Result<Self, ParameterError> {
        Self::new(base_joints, platform_joints, self.min_length, self.stroke, Some(self.neutral), self.joint_limits)
    }
}

/// A [Bose]-type layout ([Bose] eq. 3–4, docs/model.md §2.2) with every
/// dimension free: mounting points on two circles, pairs at `±θs`, joint
/// centres an arm's length inside the mounting points along the neutral
/// leg, stroke centred on the neutral leg length.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, serde::Deserialize)]
pub struct BoseLayout {
    /// circle of the base mounting points `b_i` [m]
    pub base_radius: f64,
    /// circle of the disc mounting points `t_i` [m]
    pub platform_radius: f64,
    /// height of the disc's mounting plane above the base at neutral [m]
    pub height: f64,
    /// joint arm length at both ends [m]
    pub arm: f64,
    /// piston stroke [m], centred on the neutral leg length
    pub stroke: f64,
    /// design angle θs [rad]: top azimuths `∓θs`, bottom `θs − 60°`, `60° − θs`
    pub theta_s: f64,
    pub joint_limits: JointLimits,
    /// centre of mass of the moving body above the disc's mounting plane [m]
    pub com_above_disc: f64,
}

impl BoseLayout {
    /// The [Bose] §VI dimensions: 0.5 m and 0.3 m circles, 0.9 m, 0.1 m
    /// arms, 0.4 m stroke, 30° joint limits, with design angle `theta_s`.
    pub fn bose(theta_s: f64) -> Self {
        Self {
            base_radius: 0.5,
            platform_radius: 0.3,
            height: 0.9,
            arm: 0.1,
            stroke: 0.4,
            theta_s,
            joint_limits: JointLimits { base: 30f64.to_radians(), platform: 30f64.to_radians() },
            com_above_disc: BOSE_COM_ABOVE_DISC,
        }
    }

    /// neutral leg length between the joint centres [m]
    pub fn neutral_length(&self) -> f64 {
        let d = 2.0 * self.theta_s - PI / 3.0;
        let (rb, rt) = (self.base_radius, self.platform_radius);
        let horizontal2 = rb * rb + rt * rt - 2.0 * rb * rt * d.cos();
        (horizontal2 + self.height * self.height).sqrt() - 2.0 * self.arm
    }

    /// The validated geometry of this layout.
    pub fn geometry(&self) -> Result<Geometry, ParameterError> {
        positive("layout.base_radius", self.base_radius)?;
        positive("layout.platform_radius", self.platform_radius)?;
        positive("layout.height", self.height)?;
        non_negative("layout.arm", self.arm)?;
        positive("layout.stroke", self.stroke)?;
        finite("layout.com_above_disc", self.com_above_disc)?;
        let ts = self.theta_s;
        if !(ts.is_finite() && ts > 0.0 && ts < PI / 3.0) {
            return Err(ParameterError::new("layout.theta_s", ts, "must be in (0, π/3) rad"));
        }
        let (rb, rt, h, arm) = (self.base_radius, self.platform_radius, self.height, self.arm);
        let zc = self.com_above_disc;
        let mut a = [Vec3::zeros(); 6];
        let mut b = [Vec3::zeros(); 6];
        for k in 0..3 {
            let c = (120.0 * k as f64).to_radians();
            let top = [c - ts, c + ts];
            let bottom = [c + ts - PI / 3.0, c + PI / 3.0 - ts];
            for s in 0..2 {
                let bm = Vec3::new(rb * bottom[s].cos(), rb * bottom[s].sin(), 0.0);
                let tm = Vec3::new(rt * top[s].cos(), rt * top[s].sin(), h);
                let u = (tm - bm).normalize();
                a[2 * k + s] = bm + arm * u;
                b[2 * k + s] = tm - arm * u - Vec3::new(0.0, 0.0, h + zc);
            }
        }
        let neutral_len = self.neutral_length();
        if !(neutral_len - 0.5 * self.stroke > 0.0) {
            return Err(ParameterError::new(
                "layout.stroke",
                self.stroke,
                format!("leaves no retracted length: the neutral leg is {neutral_len:.4} m"),
            ));
        }
        let neutral = Pose::from_position(Vec3::new(0.0, 0.0, h + zc));
        Geometry::new(a, b, neutral_len - 0.5 * self.stroke, self.stroke, Some(neutral), Some(self.joint_limits))
    }
}

/// Height of the [Bose] moving body's centre of mass above the disc's
/// underside [m]: payload cylinder 250 kg (r = 0.15 m, steel 7900 kg/m³, so
/// 0.4477 m tall) on a 60 kg plate 20 mm thick, and the 30 kg joint ring in
/// the disc plane (docs/model.md §2.2).
pub const BOSE_COM_ABOVE_DISC: f64 = {
    let h = 250.0 / (7900.0 * PI * 0.15 * 0.15);
    (250.0 * (0.02 + 0.5 * h) + 60.0 * 0.01) / 340.0
};

/// A named platform (docs/model.md §2), as `Geometry::preset` and
/// `Plant::preset` read its name.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Preset {
    /// [D&P] §5
    Davliakos2008,
    /// [Bose], with its design angle θs [rad]
    Bose { theta_s: f64 },
}

impl Preset {
    /// The preset of a name; `theta_s` [rad] applies to `bose` only (default
    /// [`BOSE_DEFAULT_THETA_S`]).
    pub fn from_name(name: &str, theta_s: Option<f64>) -> Result<Self, ParameterError> {
        match (name, theta_s) {
            ("davliakos2008", None) => Ok(Self::Davliakos2008),
            ("davliakos2008", Some(t)) => Err(ParameterError::new("theta_s", t, "applies only to the bose preset")),
            ("bose", t) => Ok(Self::Bose { theta_s: t.unwrap_or(BOSE_DEFAULT_THETA_S) }),
            (other, _) => Err(ParameterError::new("preset", other, "unknown preset; expected davliakos2008 or bose")),
        }
    }
}

/// Default [Bose] design angle θs = 5° [rad]. [Bose] does not state its θs;
/// 5° is where the peak flow displaced by an upward heave at 0.3 m/s (no
/// valve leakage) equals [Bose]'s 49.91 L/min (49.90 L/min here; the exact
/// root is 5.05°), and it lies inside the band of layouts (about 4°–12°)
/// that meet the joint-angle, stroke and leg-spacing limits. See the design
/// module and docs/design.md.
pub const BOSE_DEFAULT_THETA_S: f64 = 5.0 * PI / 180.0;

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kinematics::inverse_kinematics;

    #[test]
    fn davliakos_dimensions() {
        let g = Geometry::davliakos2008();
        for (i, a) in g.base_joints().iter().enumerate() {
            assert!((a.norm() - 1.0).abs() < 1e-14 && a.z == 0.0, "a{i}");
        }
        for b in g.platform_joints() {
            assert!((b.norm() - 0.5).abs() < 1e-14 && b.z == 0.0);
        }
        for k in 0..3 {
            assert!(((g.base_joints()[2 * k] - g.base_joints()[2 * k + 1]).norm() - 0.3).abs() < 1e-14);
            // platform pairs straddle the base pairs: (b1, b2), (b3, b4), (b5, b0)
            let (i, j) = (2 * k + 1, (2 * k + 2) % 6);
            assert!(((g.platform_joints()[i] - g.platform_joints()[j]).norm() - 0.2).abs() < 1e-14);
        }
        let l = inverse_kinematics(&g, g.neutral()).lengths;
        for i in 0..6 {
            assert!((l[i] - 1.4387).abs() < 5e-5, "leg {i}: {}", l[i]);
        }
        // hand value for leg 0: a0 = (cos φ0, −sin φ0, 0), b0 at azimuth φ1 − 60°
        let (p0, p1) = (0.15f64.asin(), 0.2f64.asin());
        let a0 = Vec3::new(p0.cos(), -p0.sin(), 0.0);
        let b0 = 0.5 * Vec3::new((p1 - PI / 3.0).cos(), (p1 - PI / 3.0).sin(), 0.0);
        assert!(((b0 + Vec3::new(0.0, 0.0, 1.26) - a0).norm() - l[0]).abs() < 1e-15);
    }

    #[test]
    fn bose_dimensions() {
        let ts = 12f64.to_radians();
        let g = Geometry::bose(ts).unwrap();
        let l = inverse_kinematics(&g, g.neutral()).lengths;
        for i in 0..6 {
            assert!((l[i] - (g.min_length() + 0.2)).abs() < 1e-12);
        }
        // mounting points are 0.1 m behind the joint centres along the leg
        let u = g.neutral_directions();
        let neutral_z = g.neutral().position.z;
        for i in 0..6 {
            let bm = g.base_joints()[i] - 0.1 * u[i];
            assert!((bm.xy().norm() - 0.5).abs() < 1e-12 && bm.z.abs() < 1e-12);
            let tm = g.platform_joints()[i] + Vec3::new(0.0, 0.0, neutral_z) + 0.1 * u[i];
            assert!((tm.xy().norm() - 0.3).abs() < 1e-12 && (tm.z - 0.9).abs() < 1e-12);
        }
        let az = |v: Vec3| v.y.atan2(v.x);
        let tm0 = g.platform_joints()[0] + 0.1 * u[0];
        assert!((az(tm0) + ts).abs() < 1e-12);
        let bm1 = g.base_joints()[1] - 0.1 * u[1];
        assert!((az(bm1) - (PI / 3.0 - ts)).abs() < 1e-12);
        // payload height 250/(7900 π 0.15²)
        assert!((BOSE_COM_ABOVE_DISC - (250.0 * (0.02 + 0.5 * 0.447_68) + 0.6) / 340.0).abs() < 1e-5);
    }

    #[test]
    fn rejects_bad_layouts() {
        let g = Geometry::davliakos2008();
        let (a, b) = (*g.base_joints(), *g.platform_joints());
        let mut bad = a;
        bad[3] = bad[1];
        let e = Geometry::new(bad, b, 1.0, 1.0, None, None).unwrap_err();
        assert_eq!(e.field, "base_joints[3]");
        let mut bad = b;
        bad[2].x = f64::NAN;
        let e = Geometry::new(a, bad, 1.0, 1.0, None, None).unwrap_err();
        assert_eq!(e.field, "platform_joints[2][0]");
        let e = Geometry::new(a, b, -1.0, 1.0, None, None).unwrap_err();
        assert_eq!(e.field, "min_length");
        let e = Geometry::new(a, b, 1.0, 0.0, None, None).unwrap_err();
        assert_eq!(e.field, "stroke");
        // all six legs through one vertical line pair: degenerate
        let line = |k: usize| Vec3::new(0.1 * k as f64, 0.0, 0.0);
        let a_line = [line(0), line(1), line(2), line(3), line(4), line(5)];
        let e = Geometry::new(a_line, a_line, 1.0, 1.0, None, None).unwrap_err();
        assert!(e.reason.contains("singular"), "{e}");
        assert!(Geometry::bose(0.0).is_err());
        assert!(Geometry::preset("nope", None).is_err());
        let e = Geometry::new(a, b, 1.0, 1.0, None, Some(JointLimits { base: -1.0, platform: 0.5 })).unwrap_err();
        assert_eq!(e.field, "joint_limits.base");
    }

    #[test]
    fn default_neutral_is_mid_stroke() {
        let g0 = Geometry::davliakos2008();
        let g = Geometry::new(*g0.base_joints(), *g0.platform_joints(), 1.05, 0.95, None, None).unwrap();
        let l = inverse_kinematics(&g, g.neutral()).lengths;
        assert!((l.mean() - (1.05 + 0.475)).abs() < 1e-9);
    }
}
