//! Desired motions: the reference trajectory of [D&P] eq. 23, the basic
//! motions of [Bose] §VI with trapezoidal speed profiles, steps, sines and
//! timed pose samples. Every source gives the pose, the twist and the
//! accelerations, all in W, at any finite time; motions are offsets from a
//! home pose (the geometry's neutral pose).
//!
//! Sampling needs a finite time: [`Trajectory::try_sample`] refuses any
//! other with a [`ParameterError`] naming `t`; the unchecked `sample`
//! (whose callers step a finite clock) gives a NaN motion, NaN in every
//! field, at a NaN time and never panics.

use crate::error::{ParameterError, finite, non_negative, positive};
use crate::kinematics::{Pose, Twist, euler_zyz_rate_matrix, euler_zyz_rate_matrix_dot};
use crate::math::{Quat, Vec3};
use std::f64::consts::PI;

/// The largest magnitude a desired position [m], angle [rad] or any of
/// their rates and accelerations may have. Far beyond any platform, it keeps
/// the loop's arithmetic (squared errors, mass times acceleration) far from
/// overflow: a motion beyond it is refused rather than run into infinities.
pub const MAX_MOTION: f64 = 1e9;

/// `value` if finite and within ±[`MAX_MOTION`].
fn within_motion_range(field: &str, value: f64) -> Result<f64, ParameterError> {
    let value = finite(field, value)?;
    if value.abs() <= MAX_MOTION {
        Ok(value)
    } else {
        Err(ParameterError::new(field, value, format!("must be within ±{MAX_MOTION:e}: no platform moves that far")))
    }
}

/// Desired pose and its first two derivatives at one time.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct DesiredMotion {
    pub pose: Pose,
    /// `[v; ω]` in W
    pub twist: Twist,
    /// `v̇` [m/s²]
    pub linear_acceleration: Vec3,
    /// `ω̇` [rad/s²]
    pub angular_acceleration: Vec3,
}

impl DesiredMotion {
    /// Whether every component is finite and within ±[`MAX_MOTION`]: a
    /// motion a loop can follow without overflowing.
    pub fn is_in_range(&self) -> bool {
        let q = self.pose.orientation.quaternion();
        let vectors = [
            self.pose.position,
            self.twist.linear,
            self.twist.angular,
            self.linear_acceleration,
            self.angular_acceleration,
        ];
        vectors.iter().all(|v| v.iter().all(|x| x.abs() <= MAX_MOTION))
            && [q.w, q.i, q.j, q.k].iter().all(|x| x.is_finite())
    }

    /// NaN in every field: the motion at a NaN time.
    fn nan() -> Self {
        let nan = Vec3::repeat(f64::NAN);
        let q = nalgebra::Quaternion::new(f64::NAN, f64::NAN, f64::NAN, f64::NAN);
        Self {
            pose: Pose::new(nan, Quat::new_unchecked(q)),
            twist: Twist::new(nan, nan),
            linear_acceleration: nan,
            angular_acceleration: nan,
        }
    }
}

/// One of the six degrees of freedom of the platform.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum Axis {
    /// x translation
    Surge,
    /// y translation
    Sway,
    /// z translation
    Heave,
    /// rotation about x
    Roll,
    /// rotation about y
    Pitch,
    /// rotation about z
    Yaw,
}

impl Axis {
    pub const ALL: [Axis; 6] = [Axis::Surge, Axis::Sway, Axis::Heave, Axis::Roll, Axis::Pitch, Axis::Yaw];

    pub fn name(self) -> &'static str {
        match self {
            Axis::Surge => "surge",
            Axis::Sway => "sway",
            Axis::Heave => "heave",
            Axis::Roll => "roll",
            Axis::Pitch => "pitch",
            Axis::Yaw => "yaw",
        }
    }

    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|a| a.name() == name)
    }

    pub fn is_rotation(self) -> bool {
        matches!(self, Axis::Roll | Axis::Pitch | Axis::Yaw)
    }

    /// unit direction of the axis in W
    fn direction(self) -> Vec3 {
        match self {
            Axis::Surge | Axis::Roll => Vec3::x(),
            Axis::Sway | Axis::Pitch => Vec3::y(),
            Axis::Heave | Axis::Yaw => Vec3::z(),
        }
    }
}

/// The motion along one axis with a scalar profile `x(t)`, `ẋ`, `ẍ`
/// [m or rad]: a translation of the home pose, or a rotation about the
/// axis through the centre of mass.
pub fn along_axis(home: &Pose, axis: Axis, x: f64, xd: f64, xdd: f64) -> DesiredMotion {
    let d = axis.direction();
    if axis.is_rotation() {
        DesiredMotion {
            pose: Pose::new(home.position, Quat::from_scaled_axis(d * x) * home.orientation),
            twist: Twist::new(Vec3::zeros(), d * xd),
            linear_acceleration: Vec3::zeros(),
            angular_acceleration: d * xdd,
        }
    } else {
        DesiredMotion {
            pose: Pose::new(home.position + d * x, home.orientation),
            twist: Twist::new(d * xd, Vec3::zeros()),
            linear_acceleration: d * xdd,
            angular_acceleration: Vec3::zeros(),
        }
    }
}

/// [D&P] eq. 23: `x = 0.2 sin(2π f1 t)`, `y = 0.1 cos(2π f1 t)`,
/// `z = z0 + 0.1 sin(2π f1 t)` [m], Z-Y-Z angles `p = 10° cos(2π f2 t)`,
/// `q = 30° sin(2π f2 t)`, `r = 30° sin(2π f2 t)`, `f1 = 0.6 Hz`,
/// `f2 = 0.3 Hz`, about the home pose.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct PaperTrajectory {
    pub home: Pose,
    pub f1: f64,
    pub f2: f64,
}

impl PaperTrajectory {
    pub fn new(home: Pose) -> Self {
        Self { home, f1: 0.6, f2: 0.3 }
    }

    /// Z-Y-Z angles `[p, q, r]`, their rates and accelerations at `t`.
    pub fn euler_angles(&self, t: f64) -> ([f64; 3], [f64; 3], [f64; 3]) {
        let w = 2.0 * PI * self.f2;
        let (s, c) = (w * t).sin_cos();
        let (a10, a30) = (10f64.to_radians(), 30f64.to_radians());
        (
            [a10 * c, a30 * s, a30 * s],
            [-a10 * w * s, a30 * w * c, a30 * w * c],
            [-a10 * w * w * c, -a30 * w * w * s, -a30 * w * w * s],
        )
    }

    pub fn sample(&self, t: f64) -> DesiredMotion {
        let w = 2.0 * PI * self.f1;
        let (s, c) = (w * t).sin_cos();
        let offset = Vec3::new(0.2 * s, 0.1 * c, 0.1 * s);
        let vel = Vec3::new(0.2 * w * c, -0.1 * w * s, 0.1 * w * c);
        let acc = -w * w * offset;
        let (ang, rate, accel) = self.euler_angles(t);
        // ω = T θ̇ and ω̇ = T θ̈ + Ṫ θ̇ (T of kinematics::euler_zyz_rate_matrix)
        let t_mat = euler_zyz_rate_matrix(ang[0], ang[1]);
        let t_dot = euler_zyz_rate_matrix_dot(ang[0], ang[1], rate[0], rate[1]);
        let rate = Vec3::from(rate);
        let omega = t_mat * rate;
        let omega_dot = t_mat * Vec3::from(accel) + t_dot * rate;
        let rel = Pose::from_euler_zyz(Vec3::zeros(), ang).orientation;
        DesiredMotion {
            pose: Pose::new(self.home.position + offset, rel * self.home.orientation),
            twist: Twist::new(vel, omega),
            linear_acceleration: acc,
            angular_acceleration: omega_dot,
        }
    }
}

/// A rest-to-rest trapezoidal speed profile over a distance `d` (signed):
/// accelerate at `a`, cruise at `v_max`, decelerate to rest ([Bose] §VI).
/// Triangular when `d` is too short to reach `v_max`.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Trapezoid {
    pub distance: f64,
    pub max_speed: f64,
    pub acceleration: f64,
}

impl Trapezoid {
    pub fn new(distance: f64, max_speed: f64, acceleration: f64) -> Result<Self, ParameterError> {
        finite("distance", distance)?;
        positive("max_speed", max_speed)?;
        positive("acceleration", acceleration)?;
        Ok(Self { distance, max_speed, acceleration })
    }

    /// `(ramp time, cruise time, peak speed)`.
    fn phases(&self) -> (f64, f64, f64) {
        let d = self.distance.abs();
        let (v, a) = (self.max_speed, self.acceleration);
        if d >= v * v / a {
            (v / a, d / v - v / a, v)
        } else {
            let vp = (d * a).sqrt();
            (vp / a, 0.0, vp)
        }
    }

    /// Total time to rest [s].
    pub fn duration(&self) -> f64 {
        let (ta, tc, _) = self.phases();
        2.0 * ta + tc
    }

    /// `(x, ẋ, ẍ)` at `t` (held at the end after the motion).
    pub fn sample(&self, t: f64) -> (f64, f64, f64) {
        let (ta, tc, vp) = self.phases();
        let a = self.acceleration;
        let sign = self.distance.signum();
        let (x, v, acc) = if t <= 0.0 {
            (0.0, 0.0, 0.0)
        } else if t < ta {
            (0.5 * a * t * t, a * t, a)
        } else if t < ta + tc {
            (0.5 * a * ta * ta + vp * (t - ta), vp, 0.0)
        } else if t < 2.0 * ta + tc {
            let r = 2.0 * ta + tc - t;
            (self.distance.abs() - 0.5 * a * r * r, a * r, -a)
        } else {
            (self.distance.abs(), 0.0, 0.0)
        };
        (sign * x, sign * v, sign * acc)
    }
}

/// A basic motion of [Bose] §VI: from home along one axis to `distance`
/// [m or rad] with a trapezoidal profile, starting at `start` [s].
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct BasicMotion {
    pub home: Pose,
    pub axis: Axis,
    pub profile: Trapezoid,
    pub start: f64,
}

/// [Bose]'s envelope (docs/model.md §2.2): ±0.05 m surge and sway, ±0.15 m
/// heave, ±10° roll, pitch and yaw (an assumption: the paper gives no
/// angular amplitude); 0.3 m/s and 3 m/s², 20 °/s and 200 °/s².
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct Envelope {
    /// amplitudes per axis (surge, sway, heave [m]; roll, pitch, yaw [rad])
    pub amplitude: [f64; 6],
    pub max_speed: f64,
    pub max_acceleration: f64,
    pub max_angular_speed: f64,
    pub max_angular_acceleration: f64,
}

impl Default for Envelope {
    fn default() -> Self {
        let a = 10f64.to_radians();
        Self {
            amplitude: [0.05, 0.05, 0.15, a, a, a],
            max_speed: 0.3,
            max_acceleration: 3.0,
            max_angular_speed: 20f64.to_radians(),
            max_angular_acceleration: 200f64.to_radians(),
        }
    }
}

impl Envelope {
    pub fn validate(&self) -> Result<(), ParameterError> {
        for (k, a) in self.amplitude.iter().enumerate() {
            non_negative(&format!("envelope.amplitude[{}]", Axis::ALL[k].name()), *a)?;
        }
        positive("envelope.max_speed", self.max_speed)?;
        positive("envelope.max_acceleration", self.max_acceleration)?;
        positive("envelope.max_angular_speed", self.max_angular_speed)?;
        positive("envelope.max_angular_acceleration", self.max_angular_acceleration)?;
        Ok(())
    }

    /// The basic motion from `home` to the envelope limit along `axis`.
    pub fn basic_motion(&self, home: Pose, axis: Axis, start: f64) -> BasicMotion {
        let k = Axis::ALL.iter().position(|a| *a == axis).expect("axis");
        let (v, a) = if axis.is_rotation() {
            (self.max_angular_speed, self.max_angular_acceleration)
        } else {
            (self.max_speed, self.max_acceleration)
        };
        BasicMotion {
            home,
            axis,
            profile: Trapezoid { distance: self.amplitude[k], max_speed: v, acceleration: a },
            start,
        }
    }
}

impl BasicMotion {
    pub fn sample(&self, t: f64) -> DesiredMotion {
        let (x, xd, xdd) = self.profile.sample(t - self.start);
        along_axis(&self.home, self.axis, x, xd, xdd)
    }
    /// time at which the platform is at rest at the target [s]
    pub fn end_time(&self) -> f64 {
        self.start + self.profile.duration()
    }
}

/// A step of `size` [m or rad] along one axis at time `at` [s]; the desired
/// rates are zero (the step itself is not differentiated).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Step {
    pub home: Pose,
    pub axis: Axis,
    pub size: f64,
    pub at: f64,
}

/// `amplitude · sin(2π frequency t)` along one axis [m or rad, Hz].
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Sine {
    pub home: Pose,
    pub axis: Axis,
    pub amplitude: f64,
    pub frequency: f64,
}

impl Step {
    /// A step with a finite `size` [m or rad] at a finite time `at` [s].
    pub fn new(home: Pose, axis: Axis, size: f64, at: f64) -> Result<Self, ParameterError> {
        Ok(Self { home, axis, size: within_motion_range("size", size)?, at: finite("at", at)? })
    }
}

impl Sine {
    /// A sine of finite `amplitude` [m or rad] and `frequency` ≥ 0 [Hz].
    pub fn new(home: Pose, axis: Axis, amplitude: f64, frequency: f64) -> Result<Self, ParameterError> {
        let amplitude = within_motion_range("amplitude", amplitude)?;
        let frequency = non_negative("frequency", frequency)?;
        // its peak speed A ω and acceleration A ω² are held to the same range
        let w = 2.0 * PI * frequency;
        if !(amplitude.abs() * w.max(w * w) <= MAX_MOTION) {
            return Err(ParameterError::new(
                "frequency",
                frequency,
                format!(
                    "with amplitude {amplitude}, the sine's peak speed or acceleration passes ±{MAX_MOTION:e} \
                     (m or rad, per s or s²)"
                ),
            ));
        }
        Ok(Self { home, axis, amplitude, frequency })
    }
}

/// Timed pose samples, interpolated: position by cubic Hermite with
/// Catmull–Rom tangents (continuous velocity), orientation by slerp with a
/// constant angular velocity per segment. Held at the ends.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(into = "TimedPosesParameters", try_from = "TimedPosesParameters")]
pub struct TimedPoses {
    times: Vec<f64>,
    poses: Vec<Pose>,
}

/// The arguments of [`TimedPoses::new`], as samples are serialised.
#[derive(serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct TimedPosesParameters {
    times: Vec<f64>,
    poses: Vec<Pose>,
}

impl From<TimedPoses> for TimedPosesParameters {
    fn from(t: TimedPoses) -> Self {
        Self { times: t.times, poses: t.poses }
    }
}

impl TryFrom<TimedPosesParameters> for TimedPoses {
    type Error = ParameterError;
    fn try_from(p: TimedPosesParameters) -> Result<Self, ParameterError> {
        TimedPoses::new(p.times, p.poses)
    }
}

impl TimedPoses {
    /// Samples at strictly increasing times (at least two).
    pub fn new(times: Vec<f64>, poses: Vec<Pose>) -> Result<Self, ParameterError> {
        if times.len() != poses.len() {
            return Err(ParameterError::new(
                "poses",
                poses.len(),
                format!("expected one pose per time ({})", times.len()),
            ));
        }
        if times.len() < 2 {
            return Err(ParameterError::new("times", times.len(), "need at least two samples"));
        }
        for k in 0..times.len() {
            finite(&format!("times[{k}]"), times[k])?;
            if !poses[k].is_finite() {
                return Err(ParameterError::new(format!("poses[{k}]"), format!("{:?}", poses[k]), "must be finite"));
            }
            for (axis, x) in ["x", "y", "z"].iter().zip(poses[k].position.iter()) {
                within_motion_range(&format!("poses[{k}].{axis}"), *x)?;
            }
            if k > 0 && times[k] <= times[k - 1] {
                return Err(ParameterError::new(format!("times[{k}]"), times[k], "times must increase strictly"));
            }
        }
        Ok(Self { times, poses })
    }

    pub fn end_time(&self) -> f64 {
        *self.times.last().expect("two samples")
    }

    /// The motion at `t` [s] (NaN in every field at a NaN time).
    pub fn sample(&self, t: f64) -> DesiredMotion {
        if t.is_nan() {
            return DesiredMotion::nan();
        }
        let n = self.times.len();
        let still = |p: Pose| DesiredMotion {
            pose: p,
            twist: Twist::zero(),
            linear_acceleration: Vec3::zeros(),
            angular_acceleration: Vec3::zeros(),
        };
        if t < self.times[0] {
            return still(self.poses[0]);
        }
        if t >= self.times[n - 1] {
            return still(self.poses[n - 1]);
        }
        let k = self.times.partition_point(|x| *x <= t) - 1;
        let (t0, t1) = (self.times[k], self.times[k + 1]);
        let h = t1 - t0;
        let u = (t - t0) / h;
        let p = |j: usize| self.poses[j].position;
        let tangent = |j: usize| {
            let (a, b) = (j.saturating_sub(1), (j + 1).min(n - 1));
            (p(b) - p(a)) / (self.times[b] - self.times[a])
        };
        let (m0, m1) = (tangent(k), tangent(k + 1));
        let (p0, p1) = (p(k), p(k + 1));
        // cubic Hermite basis and its derivatives in u
        let (u2, u3) = (u * u, u * u * u);
        let pos = (2.0 * u3 - 3.0 * u2 + 1.0) * p0
            + (u3 - 2.0 * u2 + u) * h * m0
            + (-2.0 * u3 + 3.0 * u2) * p1
            + (u3 - u2) * h * m1;
        let vel = ((6.0 * u2 - 6.0 * u) * p0
            + (3.0 * u2 - 4.0 * u + 1.0) * h * m0
            + (-6.0 * u2 + 6.0 * u) * p1
            + (3.0 * u2 - 2.0 * u) * h * m1)
            / h;
        let acc =
            ((12.0 * u - 6.0) * p0 + (6.0 * u - 4.0) * h * m0 + (-12.0 * u + 6.0) * p1 + (6.0 * u - 2.0) * h * m1)
                / (h * h);
        let (q0, q1) = (self.poses[k].orientation, self.poses[k + 1].orientation);
        let rel = (q1 * q0.inverse()).scaled_axis();
        let q = Quat::from_scaled_axis(rel * u) * q0;
        DesiredMotion {
            pose: Pose::new(pos, q),
            twist: Twist::new(vel, rel / h),
            linear_acceleration: acc,
            angular_acceleration: Vec3::zeros(),
        }
    }
}

/// Any desired-motion source.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub enum Trajectory {
    Paper(PaperTrajectory),
    Basic(BasicMotion),
    Step(Step),
    Sine(Sine),
    Samples(TimedPoses),
    /// hold a pose
    Hold(Pose),
}

impl Trajectory {
    /// The motion at a finite time `t` [s]; any other time is an error
    /// naming `t`.
    pub fn try_sample(&self, t: f64) -> Result<DesiredMotion, ParameterError> {
        Ok(self.sample(finite("t", t)?))
    }

    /// The motion at `t` [s], unchecked: `t` should be finite (see
    /// [`Trajectory::try_sample`]); a NaN time gives NaN in every field.
    pub fn sample(&self, t: f64) -> DesiredMotion {
        if t.is_nan() {
            return DesiredMotion::nan();
        }
        match self {
            Trajectory::Paper(p) => p.sample(t),
            Trajectory::Basic(b) => b.sample(t),
            Trajectory::Step(s) => {
                let x = if t >= s.at { s.size } else { 0.0 };
                along_axis(&s.home, s.axis, x, 0.0, 0.0)
            }
            Trajectory::Sine(s) => {
                let w = 2.0 * PI * s.frequency;
                let (sn, cs) = (w * t).sin_cos();
                along_axis(&s.home, s.axis, s.amplitude * sn, s.amplitude * w * cs, -s.amplitude * w * w * sn)
            }
            Trajectory::Samples(s) => s.sample(t),
            Trajectory::Hold(p) => DesiredMotion {
                pose: *p,
                twist: Twist::zero(),
                linear_acceleration: Vec3::zeros(),
                angular_acceleration: Vec3::zeros(),
            },
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// derivatives of a source against central differences of its own poses
    fn check_derivatives(traj: &Trajectory, times: &[f64], tol: f64) {
        let h = 1e-5;
        for &t in times {
            let (a, m, b) = (traj.sample(t - h), traj.sample(t), traj.sample(t + h));
            let v = (b.pose.position - a.pose.position) / (2.0 * h);
            assert!((v - m.twist.linear).norm() < tol, "v at {t}: {v} vs {}", m.twist.linear);
            let w = (b.pose.orientation * a.pose.orientation.inverse()).scaled_axis() / (2.0 * h);
            assert!((w - m.twist.angular).norm() < tol, "ω at {t}: {w} vs {}", m.twist.angular);
            let acc = (b.twist.linear - a.twist.linear) / (2.0 * h);
            assert!((acc - m.linear_acceleration).norm() < tol * 10.0, "a at {t}");
            let alpha = (b.twist.angular - a.twist.angular) / (2.0 * h);
            assert!(
                (alpha - m.angular_acceleration).norm() < tol * 10.0,
                "α at {t}: {alpha} vs {}",
                m.angular_acceleration
            );
        }
    }

    #[test]
    fn paper_trajectory_values_and_derivatives() {
        let home = Pose::from_position(Vec3::new(0.0, 0.0, 1.26));
        let p = PaperTrajectory::new(home);
        let m0 = p.sample(0.0);
        // at t = 0: 0.1 m in y, 10° about z (docs/model.md §9)
        assert!((m0.pose.position - Vec3::new(0.0, 0.1, 1.26)).norm() < 1e-15);
        let (axis, angle) = m0.pose.orientation.axis_angle().unwrap();
        assert!((angle - 10f64.to_radians()).abs() < 1e-12 && (axis.z - 1.0).abs() < 1e-12);
        check_derivatives(&Trajectory::Paper(p), &[0.0, 0.37, 1.1, 2.9], 1e-6);
    }

    #[test]
    fn trapezoid_by_hand() {
        // 0.15 m at 0.3 m/s and 3 m/s²: 0.1 s ramps, 0.4 s cruise
        let t = Trapezoid::new(0.15, 0.3, 3.0).unwrap();
        assert!((t.duration() - 0.6).abs() < 1e-12);
        let (x, v, a) = t.sample(0.05);
        assert!((x - 0.5 * 3.0 * 0.0025).abs() < 1e-15 && (v - 0.15).abs() < 1e-15 && a == 3.0);
        let (x, v, a) = t.sample(0.3);
        assert!((x - (0.015 + 0.3 * 0.2)).abs() < 1e-12 && v == 0.3 && a == 0.0);
        assert_eq!(t.sample(1.0), (0.15, 0.0, 0.0));
        // too short for the cruise speed: triangular
        let t = Trapezoid::new(-0.01, 0.3, 3.0).unwrap();
        assert!((t.duration() - 2.0 * (0.01f64 / 3.0).sqrt()).abs() < 1e-12);
        assert!((t.sample(10.0).0 + 0.01).abs() < 1e-15);
    }

    #[test]
    fn basic_motions_reach_the_envelope() {
        let home = Pose::from_position(Vec3::new(0.0, 0.0, 1.0));
        let env = Envelope::default();
        for axis in Axis::ALL {
            let m = env.basic_motion(home, axis, 0.0);
            let end = m.sample(m.end_time() + 1.0);
            let k = Axis::ALL.iter().position(|a| *a == axis).unwrap();
            if axis.is_rotation() {
                assert!((end.pose.orientation.angle() - env.amplitude[k]).abs() < 1e-12);
            } else {
                assert!(((end.pose.position - home.position).norm() - env.amplitude[k]).abs() < 1e-12);
            }
            check_derivatives(&Trajectory::Basic(m), &[0.03, 0.2, m.end_time() - 0.03], 1e-6);
        }
    }

    #[test]
    fn sine_and_samples() {
        let home = Pose::from_position(Vec3::new(0.0, 0.0, 1.0));
        let s = Trajectory::Sine(Sine { home, axis: Axis::Pitch, amplitude: 0.1, frequency: 0.5 });
        check_derivatives(&s, &[0.1, 0.7], 1e-6);
        let times: Vec<f64> = (0..20).map(|k| k as f64 * 0.1).collect();
        let poses: Vec<Pose> = times.iter().map(|t| Pose::from_position(Vec3::new(t.sin(), 0.0, 1.0))).collect();
        let tp = TimedPoses::new(times, poses).unwrap();
        let m = tp.sample(0.55);
        assert!((m.pose.position.x - 0.55f64.sin()).abs() < 1e-3);
        assert!((m.twist.linear.x - 0.55f64.cos()).abs() < 1e-2);
        assert!(TimedPoses::new(vec![0.0, 0.0], vec![home, home]).is_err());
        assert!(TimedPoses::new(vec![0.0], vec![home]).is_err());
    }
}
