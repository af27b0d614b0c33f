//! Platform pose and twist, and the Euler-angle conversions used at the edges.
//!
//! Orientation is a unit quaternion; its public order is (w, x, y, z)
//! everywhere in this project. Euler angles never enter dynamics,
//! kinematics or control (docs/model.md §3): Z-Y-Z is singular at the neutral
//! orientation.
//!
//! - Z-Y-Z ([D&P] eq. C.2): `R = Rz(p)·Ry(q)·Rz(r)`.
//! - Roll-pitch-yaw ([Bose] eq. 5): `R = Rx(roll)·Ry(pitch)·Rz(yaw)`
//!   (intrinsic x, y′, z″; the columns of R are [Bose]'s i, j, k axes).

use crate::error::ParameterError;
use crate::math::{Mat3, Quat, Vec3, Vec6};
use nalgebra::{Quaternion, Rotation3};
use std::f64::consts::PI;

/// Pose of the platform: position of its centre of mass in the world frame
/// and the rotation from platform to world coordinates.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Pose {
    /// centre-of-mass position in W [m]
    pub position: Vec3,
    /// rotation P → W
    pub orientation: Quat,
}

/// The identity orientation at the origin.
impl Default for Pose {
    fn default() -> Self {
        Self::from_position(Vec3::zeros())
    }
}

/// Twist of the platform: centre-of-mass velocity and angular velocity, both in W.
#[derive(Clone, Copy, Debug, PartialEq, Default, serde::Serialize, serde::Deserialize)]
pub struct Twist {
    /// centre-of-mass velocity in W [m/s]
    pub linear: Vec3,
    /// angular velocity in W [rad/s]
    pub angular: Vec3,
}

impl Twist {
    pub fn new(linear: Vec3, angular: Vec3) -> Self {
        Self { linear, angular }
    }
    pub fn zero() -> Self {
        Self::default()
    }
    /// `[v; ω]`
    pub fn to_vec6(&self) -> Vec6 {
        Vec6::new(self.linear.x, self.linear.y, self.linear.z, self.angular.x, self.angular.y, self.angular.z)
    }
    pub fn from_vec6(v: &Vec6) -> Self {
        Self { linear: Vec3::new(v[0], v[1], v[2]), angular: Vec3::new(v[3], v[4], v[5]) }
    }
}

impl Pose {
    pub fn new(position: Vec3, orientation: Quat) -> Self {
        Self { position, orientation }
    }

    /// Pose at `position` with identity orientation.
    pub fn from_position(position: Vec3) -> Self {
        Self { position, orientation: Quat::identity() }
    }

    /// Build from a position and quaternion components in (w, x, y, z) order.
    /// The quaternion is normalised; it must be finite and within 1e-6 of unit
    /// norm, so that a wrong component order or a typo is caught, not hidden.
    pub fn from_wxyz(position: [f64; 3], q: [f64; 4]) -> Result<Self, ParameterError> {
        for (k, v) in position.iter().enumerate() {
            crate::error::finite(&format!("position[{k}]"), *v)?;
        }
        for (k, v) in q.iter().enumerate() {
            crate::error::finite(&format!("quaternion[{k}]"), *v)?;
        }
        let raw = Quaternion::new(q[0], q[1], q[2], q[3]);
        let n = raw.norm();
        if (n - 1.0).abs() > 1e-6 {
            return Err(ParameterError::new(
                "quaternion",
                format!("{q:?}"),
                format!("norm is {n}; expected a unit quaternion (w, x, y, z)"),
            ));
        }
        Ok(Self { position: Vec3::from(position), orientation: Quat::from_quaternion(raw) })
    }

    /// Quaternion components (w, x, y, z).
    pub fn quaternion_wxyz(&self) -> [f64; 4] {
        crate::math::quat_wxyz(&self.orientation)
    }

    pub fn rotation_matrix(&self) -> Mat3 {
        self.orientation.to_rotation_matrix().into_inner()
    }

    /// From Z-Y-Z Euler angles `[p, q, r]` [rad] ([D&P] eq. C.2).
    pub fn from_euler_zyz(position: Vec3, angles: [f64; 3]) -> Self {
        Self { position, orientation: quat_from_euler_zyz(angles) }
    }

    /// Z-Y-Z Euler angles of the orientation; see [`euler_zyz_from_quat`].
    pub fn to_euler_zyz(&self, previous: Option<[f64; 3]>) -> [f64; 3] {
        euler_zyz_from_quat(&self.orientation, previous)
    }

    /// From roll-pitch-yaw `[roll, pitch, yaw]` [rad], `R = Rx·Ry·Rz` ([Bose] eq. 5).
    pub fn from_rpy(position: Vec3, angles: [f64; 3]) -> Self {
        Self { position, orientation: quat_from_rpy(angles) }
    }

    pub fn to_rpy(&self) -> [f64; 3] {
        rpy_from_quat(&self.orientation)
    }

    pub fn is_finite(&self) -> bool {
        self.position.iter().all(|v| v.is_finite()) && self.orientation.coords.iter().all(|v| v.is_finite())
    }
}

fn rot_x(a: f64) -> Quat {
    Quat::from_axis_angle(&Vec3::x_axis(), a)
}
fn rot_y(a: f64) -> Quat {
    Quat::from_axis_angle(&Vec3::y_axis(), a)
}
fn rot_z(a: f64) -> Quat {
    Quat::from_axis_angle(&Vec3::z_axis(), a)
}

/// `Rz(p)·Ry(q)·Rz(r)`.
pub fn quat_from_euler_zyz([p, q, r]: [f64; 3]) -> Quat {
    rot_z(p) * rot_y(q) * rot_z(r)
}

/// `Rx(roll)·Ry(pitch)·Rz(yaw)`.
pub fn quat_from_rpy([roll, pitch, yaw]: [f64; 3]) -> Quat {
    rot_x(roll) * rot_y(pitch) * rot_z(yaw)
}

/// Below this `sin q` the Z-Y-Z angles p and r are not separable.
const ZYZ_GIMBAL: f64 = 1e-12;

/// Z-Y-Z angles `[p, q, r]` of a rotation.
///
/// Without `previous`: the principal branch `q ∈ [0, π]`, `p, r ∈ (−π, π]`;
/// at `q = 0` (or π) the whole rotation about z goes into `p` and `r = 0`.
///
/// With `previous` (the angles of the preceding sample): of the two
/// equivalent branches `(p, q, r)` and `(p + π, −q, r + π)`, each unwrapped to
/// within π of the previous sample, the one closer to it is returned, so a
/// trajectory whose `q` changes sign (as [D&P] eq. 23 does) stays continuous.
/// At the gimbal point `r` keeps its previous value and `p` takes the rest.
pub fn euler_zyz_from_quat(q: &Quat, previous: Option<[f64; 3]>) -> [f64; 3] {
    let m: Rotation3<f64> = q.to_rotation_matrix();
    let m = m.matrix();
    let sq = (m[(0, 2)].powi(2) + m[(1, 2)].powi(2)).sqrt();
    let qa = sq.atan2(m[(2, 2)]);
    let gimbal = sq < ZYZ_GIMBAL;
    match previous {
        None => {
            if gimbal {
                if m[(2, 2)] > 0.0 {
                    [m[(1, 0)].atan2(m[(0, 0)]), 0.0, 0.0]
                } else {
                    // q = π: R = Rz(p − r)·Ry(π)
                    [(-m[(1, 0)]).atan2(-m[(0, 0)]), PI, 0.0]
                }
            } else {
                [m[(1, 2)].atan2(m[(0, 2)]), qa, m[(2, 1)].atan2(-m[(2, 0)])]
            }
        }
        Some(prev) => {
            if gimbal {
                let r = prev[2];
                let (qv, sum) = if m[(2, 2)] > 0.0 {
                    (0.0, m[(1, 0)].atan2(m[(0, 0)]))
                } else {
                    (PI, (-m[(1, 0)]).atan2(-m[(0, 0)]))
                };
                // q = 0: R = Rz(p + r); q = π: R = Rz(p − r)·Ry(π)
                let p = if qv == 0.0 { sum - r } else { sum + r };
                let qv = unwrap_near(qv, prev[1]);
                return [unwrap_near(p, prev[0]), qv, r];
            }
            let p = m[(1, 2)].atan2(m[(0, 2)]);
            let r = m[(2, 1)].atan2(-m[(2, 0)]);
            let a = [unwrap_near(p, prev[0]), unwrap_near(qa, prev[1]), unwrap_near(r, prev[2])];
            let b = [unwrap_near(p + PI, prev[0]), unwrap_near(-qa, prev[1]), unwrap_near(r + PI, prev[2])];
            let dist = |x: &[f64; 3]| (0..3).map(|k| (x[k] - prev[k]).powi(2)).sum::<f64>();
            if dist(&b) < dist(&a) { b } else { a }
        }
    }
}

/// Roll-pitch-yaw `[roll, pitch, yaw]` with `pitch ∈ [−π/2, π/2]`; at
/// `|pitch| = π/2` the rotation about the common axis goes into yaw.
pub fn rpy_from_quat(q: &Quat) -> [f64; 3] {
    let m: Rotation3<f64> = q.to_rotation_matrix();
    let m = m.matrix();
    let s = m[(0, 2)].clamp(-1.0, 1.0);
    let pitch = s.asin();
    if 1.0 - s.abs() < 1e-14 {
        // gimbal lock: roll and yaw share an axis; put it into yaw
        let yaw = m[(1, 0)].atan2(m[(1, 1)]);
        return [0.0, pitch, yaw];
    }
    [(-m[(1, 2)]).atan2(m[(2, 2)]), pitch, (-m[(0, 1)]).atan2(m[(0, 0)])]
}

/// `angle + 2πk` closest to `reference`.
fn unwrap_near(angle: f64, reference: f64) -> f64 {
    let two_pi = 2.0 * PI;
    angle + two_pi * ((reference - angle) / two_pi).round()
}

/// `T(p, q)`: Z-Y-Z angle rates to the angular velocity in W:
/// `ω = ṗ e_z + q̇ Rz(p) e_y + ṙ Rz(p) Ry(q) e_z`.
pub fn euler_zyz_rate_matrix(p: f64, q: f64) -> Mat3 {
    let (sp, cp) = p.sin_cos();
    let (sq, cq) = q.sin_cos();
    Mat3::new(0.0, -sp, cp * sq, 0.0, cp, sp * sq, 1.0, 0.0, cq)
}

/// `Ṫ(p, q)` for angle rates `(ṗ, q̇)`.
pub fn euler_zyz_rate_matrix_dot(p: f64, q: f64, pd: f64, qd: f64) -> Mat3 {
    let (sp, cp) = p.sin_cos();
    let (sq, cq) = q.sin_cos();
    Mat3::new(
        0.0,
        -cp * pd,
        -sp * pd * sq + cp * cq * qd,
        0.0,
        -sp * pd,
        cp * pd * sq + sp * cq * qd,
        0.0,
        0.0,
        -sq * qd,
    )
}
#[cfg(test)]
mod tests {
    use super::*;

    fn zyz_matrix_by_hand([p, q, r]: [f64; 3]) -> Mat3 {
        // [D&P] eq. C.2 with the misprint in r31 corrected (docs/model.md §3)
        let (sp, cp) = p.sin_cos();
        let (sq, cq) = q.sin_cos();
        let (sr, cr) = r.sin_cos();
        Mat3::new(
            cp * cq * cr - sp * sr,
            -cp * cq * sr - sp * cr,
            cp * sq,
            sp * cq * cr + cp * sr,
            -sp * cq * sr + cp * cr,
            sp * sq,
            -cr * sq,
            sq * sr,
            cq,
        )
    }

    #[test]
    fn zyz_matches_hand_matrix_and_round_trips() {
        for angles in [[0.3, 0.5, -0.2], [-2.0, 1.2, 2.5], [0.1, -0.4, 0.7]] {
            let q = quat_from_euler_zyz(angles);
            let m = q.to_rotation_matrix().into_inner();
            assert!((m - zyz_matrix_by_hand(angles)).norm() < 1e-14);
            let back = euler_zyz_from_quat(&q, None);
            assert!((quat_from_euler_zyz(back).to_rotation_matrix().into_inner() - m).norm() < 1e-13);
            assert!(back[1] >= 0.0);
        }
    }

    #[test]
    fn zyz_negative_q_principal_branch_flips() {
        let q = quat_from_euler_zyz([0.2, -0.3, 0.1]);
        let a = euler_zyz_from_quat(&q, None);
        assert!((a[0] - (0.2 + PI - 2.0 * PI)).abs() < 1e-12);
        assert!((a[1] - 0.3).abs() < 1e-12);
        assert!((a[2] - (0.1 + PI - 2.0 * PI)).abs() < 1e-12);
        let c = euler_zyz_from_quat(&q, Some([0.2, -0.29, 0.1]));
        assert!((c[0] - 0.2).abs() < 1e-12 && (c[1] + 0.3).abs() < 1e-12 && (c[2] - 0.1).abs() < 1e-12);
    }

    #[test]
    fn zyz_continuous_through_q_zero() {
        // the paper's eq. 23b angles over one period, extracted sample by sample
        let mut prev: Option<[f64; 3]> = None;
        for k in 0..400 {
            let t = k as f64 * 0.01;
            let w = 2.0 * PI * 0.3 * t;
            let want = [10f64.to_radians() * w.cos(), 30f64.to_radians() * w.sin(), 30f64.to_radians() * w.sin()];
            let got = euler_zyz_from_quat(&quat_from_euler_zyz(want), prev);
            if k == 0 {
                // gimbal at t = 0 without history: all of z into p
                assert!((got[0] - want[0]).abs() < 1e-12 && got[2] == 0.0);
            } else {
                for j in 0..3 {
                    assert!((got[j] - want[j]).abs() < 1e-9, "t={t} j={j} got {got:?} want {want:?}");
                }
            }
            prev = Some(got);
        }
    }

    #[test]
    fn zyz_gimbal_puts_rotation_in_p() {
        let q = quat_from_euler_zyz([0.4, 0.0, 0.3]);
        let a = euler_zyz_from_quat(&q, None);
        assert!((a[0] - 0.7).abs() < 1e-12 && a[1] == 0.0 && a[2] == 0.0);
        let q = quat_from_euler_zyz([0.4, PI, 0.3]);
        let a = euler_zyz_from_quat(&q, None);
        let m = quat_from_euler_zyz(a).to_rotation_matrix().into_inner();
        assert!((m - q.to_rotation_matrix().into_inner()).norm() < 1e-12);
    }

    #[test]
    fn rpy_matches_bose_axes() {
        let (x, y, z) = (0.2_f64, -0.3_f64, 0.5_f64);
        let m = quat_from_rpy([x, y, z]).to_rotation_matrix().into_inner();
        // [Bose] eq. 5b–5d: the columns of R
        let i = Vec3::new(
            y.cos() * z.cos(),
            x.sin() * y.sin() * z.cos() + x.cos() * z.sin(),
            -x.cos() * y.sin() * z.cos() + x.sin() * z.sin(),
        );
        let j = Vec3::new(
            -y.cos() * z.sin(),
            -x.sin() * y.sin() * z.sin() + x.cos() * z.cos(),
            x.cos() * y.sin() * z.sin() + x.sin() * z.cos(),
        );
        let k = Vec3::new(y.sin(), -x.sin() * y.cos(), x.cos() * y.cos());
        assert!((m.column(0) - i).norm() < 1e-14);
        assert!((m.column(1) - j).norm() < 1e-14);
        assert!((m.column(2) - k).norm() < 1e-14);
        let back = rpy_from_quat(&quat_from_rpy([x, y, z]));
        assert!((back[0] - x).abs() < 1e-13 && (back[1] - y).abs() < 1e-13 && (back[2] - z).abs() < 1e-13);
    }

    #[test]
    fn from_wxyz_validates() {
        assert!(Pose::from_wxyz([0.0; 3], [1.0, 0.0, 0.0, 0.0]).is_ok());
        let e = Pose::from_wxyz([0.0; 3], [0.0, 0.0, 0.0, 0.0]).unwrap_err();
        assert_eq!(e.field, "quaternion");
        let e = Pose::from_wxyz([f64::NAN, 0.0, 0.0], [1.0, 0.0, 0.0, 0.0]).unwrap_err();
        assert_eq!(e.field, "position[0]");
        let p = Pose::from_wxyz([0.0; 3], [0.0, 1.0, 0.0, 0.0]).unwrap();
        assert_eq!(p.quaternion_wxyz(), [0.0, 1.0, 0.0, 0.0]);
    }
}
