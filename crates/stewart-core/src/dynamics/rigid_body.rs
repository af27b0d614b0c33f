//! Rigid-body dynamics of the moving platform (docs/model.md §5).
//!
//! Newton–Euler about the centre of mass, in W:
//!
//! ```text
//! m v̇ = Σ F_i u_i − m g e_z
//! I_W ω̇ + ω × (I_W ω) = Σ (R b_i) × (F_i u_i),   I_W = R I_P Rᵀ
//! ```

use crate::error::{ParameterError, finite, positive};
use crate::kinematics::{Pose, Twist};
use crate::math::{Mat3, Quat, Vec3, Vec6};

/// Standard gravity [m/s²], along −z of W.
pub const GRAVITY: f64 = 9.81;

/// Mass and inertia of the moving body (platform plus payload).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(into = "MassParameters", try_from = "MassParameters")]
pub struct MassProperties {
    pub(super) mass: f64,
    pub(super) inertia_p: Mat3,
    pub(super) inertia_p_inv: Mat3,
}

/// The arguments of [`MassProperties::new`], as a body is serialised.
#[derive(Clone, Copy, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct MassParameters {
    mass: f64,
    inertia_p: Mat3,
}

impl From<MassProperties> for MassParameters {
    fn from(m: MassProperties) -> Self {
        Self { mass: m.mass, inertia_p: m.inertia_p }
    }
}

impl TryFrom<MassParameters> for MassProperties {
    type Error = ParameterError;
    fn try_from(p: MassParameters) -> Result<Self, ParameterError> {
        MassProperties::new(p.mass, p.inertia_p)
    }
}

impl MassProperties {
    /// `mass` [kg]; `inertia_p` [kg m²] about the centre of mass in P:
    /// symmetric, positive definite and obeying the triangle inequality of
    /// its principal moments.
    pub fn new(mass: f64, inertia_p: Mat3) -> Result<Self, ParameterError> {
        positive("mass", mass)?;
        for r in 0..3 {
            for c in 0..3 {
                finite(&format!("inertia[{r}][{c}]"), inertia_p[(r, c)])?;
            }
        }
        if (inertia_p - inertia_p.transpose()).norm() > 1e-9 * inertia_p.norm() {
            return Err(ParameterError::new("inertia", format!("{inertia_p:?}"), "must be symmetric"));
        }
        let eig = inertia_p.symmetric_eigen().eigenvalues;
        let (a, b, c) = (eig[0], eig[1], eig[2]);
        if !(a > 0.0 && b > 0.0 && c > 0.0) {
            return Err(ParameterError::new("inertia", format!("principal moments {a}, {b}, {c}"), "must be > 0"));
        }
        let tol = 1e-9 * (a + b + c);
        if a + b < c - tol || b + c < a - tol || a + c < b - tol {
            return Err(ParameterError::new(
                "inertia",
                format!("principal moments {a}, {b}, {c}"),
                "break the triangle inequality; no rigid body has them",
            ));
        }
        // positive definite, but its determinant may underflow (moments of 1e-110) or its inverse overflow
        let inertia_p_inv =
            inertia_p.try_inverse().filter(|inv| inv.iter().all(|v| v.is_finite())).ok_or_else(|| {
                ParameterError::new(
                    "inertia",
                    format!("principal moments {a}, {b}, {c}"),
                    "cannot be inverted in double precision; give moments of a physical size",
                )
            })?;
        Ok(Self { mass, inertia_p, inertia_p_inv })
    }

    /// Diagonal inertia `[Ixx, Iyy, Izz]` in P.
    pub fn diagonal(mass: f64, inertia: [f64; 3]) -> Result<Self, ParameterError> {
        Self::new(mass, Mat3::from_diagonal(&Vec3::from(inertia)))
    }

    /// [D&P] §5: 300 kg, diag(25, 25, 50) kg m².
    pub fn davliakos2008() -> Self {
        Self::diagonal(300.0, [25.0, 25.0, 50.0]).expect("valid")
    }

    /// [Bose] §VI (docs/model.md §2.2): a steel payload cylinder (250 kg,
    /// r = 0.15 m, 7900 kg/m³) standing on a 60 kg steel plate (r = 0.35 m,
    /// 20 mm thick) whose underside is the joint plane, plus the 30 kg joint
    /// ring (r = 0.3 m, thin) in that plane: 340 kg, inertia about the joint
    /// centre of mass from the three shapes (parallel-axis theorem).
    pub fn bose() -> Self {
        let h = 250.0 / (7900.0 * std::f64::consts::PI * 0.15 * 0.15);
        // (mass, centre height above the joint plane, Ixx about own centre, Izz about own centre)
        let parts = [
            (250.0, 0.02 + 0.5 * h, 250.0 * (3.0 * 0.15 * 0.15 + h * h) / 12.0, 0.5 * 250.0 * 0.15 * 0.15),
            (60.0, 0.01, 60.0 * (3.0 * 0.35 * 0.35 + 0.02 * 0.02) / 12.0, 0.5 * 60.0 * 0.35 * 0.35),
            (30.0, 0.0, 0.5 * 30.0 * 0.3 * 0.3, 30.0 * 0.3 * 0.3),
        ];
        let m: f64 = parts.iter().map(|p| p.0).sum();
        let zc = parts.iter().map(|p| p.0 * p.1).sum::<f64>() / m;
        let ixx: f64 = parts.iter().map(|p| p.2 + p.0 * (p.1 - zc).powi(2)).sum();
        let izz: f64 = parts.iter().map(|p| p.3).sum();
        Self::diagonal(m, [ixx, ixx, izz]).expect("valid")
    }

    /// moving mass [kg]
    pub fn mass(&self) -> f64 {
        self.mass
    }
    /// inertia about the centre of mass in P [kg m²]
    pub fn inertia_p(&self) -> &Mat3 {
        &self.inertia_p
    }

    /// The same body with mass and inertia × `factor` (model mismatch).
    pub fn scaled(&self, factor: f64) -> Result<Self, ParameterError> {
        positive("mass scale factor", factor)?;
        Self::new(self.mass * factor, self.inertia_p * factor)
    }

    /// Inertia in W, `R I_P Rᵀ`.
    #[inline]
    pub fn inertia_w(&self, orientation: &Quat) -> Mat3 {
        let r = orientation.to_rotation_matrix().into_inner();
        r * self.inertia_p * r.transpose()
    }

    /// Kinetic energy `½ m |v|² + ½ ωᵀ I_W ω` [J].
    pub fn kinetic_energy(&self, pose: &Pose, twist: &Twist) -> f64 {
        0.5 * self.mass * twist.linear.norm_squared()
            + 0.5 * twist.angular.dot(&(self.inertia_w(&pose.orientation) * twist.angular))
    }

    /// Gravitational potential energy `m g z` [J].
    pub fn potential_energy(&self, pose: &Pose) -> f64 {
        self.mass * GRAVITY * pose.position.z
    }

    /// Angular momentum about the centre of mass in W [kg m²/s].
    pub fn angular_momentum(&self, pose: &Pose, twist: &Twist) -> Vec3 {
        self.inertia_w(&pose.orientation) * twist.angular
    }
}

/// Forward dynamics: `(v̇, ω̇)` [m/s², rad/s²] of the platform under the leg
/// wrench `[f; n]` (about the centre of mass, in W) and gravity.
#[inline]
pub fn platform_acceleration(body: &MassProperties, pose: &Pose, twist: &Twist, wrench: &Vec6) -> (Vec3, Vec3) {
    let f = Vec3::new(wrench[0], wrench[1], wrench[2]);
    let n = Vec3::new(wrench[3], wrench[4], wrench[5]);
    let v_dot = f / body.mass - Vec3::new(0.0, 0.0, GRAVITY);
    // work in P so that only the constant inverse inertia is needed
    let q = pose.orientation;
    let w_p = q.inverse_transform_vector(&twist.angular);
    let n_p = q.inverse_transform_vector(&n);
    let w_dot_p = body.inertia_p_inv * (n_p - w_p.cross(&(body.inertia_p * w_p)));
    (v_dot, q.transform_vector(&w_dot_p))
}

/// Inverse dynamics: the leg wrench `[f; n]` (about the centre of mass, in
/// W) that produces accelerations `(v̇, ω̇)` at a pose and twist:
/// `f = m (v̇ + g e_z)`, `n = I_W ω̇ + ω × I_W ω`.
#[inline]
pub fn required_wrench(body: &MassProperties, pose: &Pose, twist: &Twist, v_dot: &Vec3, w_dot: &Vec3) -> Vec6 {
    let f = body.mass * (v_dot + Vec3::new(0.0, 0.0, GRAVITY));
    let q = pose.orientation;
    let w_p = q.inverse_transform_vector(&twist.angular);
    let a_p = q.inverse_transform_vector(w_dot);
    let n_p = body.inertia_p * a_p + w_p.cross(&(body.inertia_p * w_p));
    let n = q.transform_vector(&n_p);
    Vec6::new(f.x, f.y, f.z, n.x, n.y, n.z)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_inertia_too_small_to_invert_is_refused_not_a_panic() {
        for moments in [[1e-120; 3], [1e-200, 1e-200, 1e-200]] {
            let e = MassProperties::diagonal(1.0, moments).unwrap_err();
            assert_eq!(e.field, "inertia", "{e}");
            assert!(e.reason.contains("cannot be inverted"), "{e}");
        }
        assert!(MassProperties::diagonal(1e-9, [1e-12; 3]).is_ok());
    }
    use crate::math::so3_exp;

    #[test]
    fn inverse_dynamics_inverts_forward() {
        let b = MassProperties::new(300.0, Mat3::new(25.0, 1.0, -0.5, 1.0, 30.0, 0.3, -0.5, 0.3, 50.0)).unwrap();
        let pose = Pose::new(Vec3::new(0.1, 0.0, 1.2), so3_exp(&Vec3::new(0.2, -0.3, 0.4)));
        let tw = Twist::new(Vec3::new(0.3, -0.1, 0.2), Vec3::new(1.0, -2.0, 0.5));
        let w = Vec6::new(10.0, -20.0, 3000.0, 5.0, -7.0, 11.0);
        let (vd, wd) = platform_acceleration(&b, &pose, &tw, &w);
        assert!((required_wrench(&b, &pose, &tw, &vd, &wd) - w).norm() < 1e-9);
    }

    #[test]
    fn rejects_bad_bodies() {
        assert_eq!(MassProperties::diagonal(0.0, [1.0, 1.0, 1.0]).unwrap_err().field, "mass");
        assert_eq!(MassProperties::diagonal(1.0, [1.0, 1.0, 3.0]).unwrap_err().field, "inertia");
        assert_eq!(MassProperties::diagonal(1.0, [1.0, -1.0, 1.0]).unwrap_err().field, "inertia");
        assert_eq!(MassProperties::diagonal(1.0, [f64::NAN, 1.0, 1.0]).unwrap_err().field, "inertia[0][0]");
        let mut m = Mat3::identity();
        m[(0, 1)] = 0.5;
        assert_eq!(MassProperties::new(1.0, m).unwrap_err().field, "inertia");
    }
}
