//! The paper's Euler-angle view of the platform dynamics ([D&P] Appendix A,
//! misprints corrected per docs/model.md §3).

use super::rigid_body::{GRAVITY, MassProperties};
use crate::kinematics::{Pose, euler_zyz_rate_matrix, euler_zyz_rate_matrix_dot};
use crate::math::{Mat3, Mat6, Vec3, Vec6};

/// The Euler-angle (Z-Y-Z) view of the dynamics in generalised coordinates
/// `x = (x, y, z, p, q, r)`: `M(x) ẍ + V(x, ẋ) + G(x) = Γᵀ [f; n]`, where
/// `Γ = diag(I₃, T)` maps `ẋ` to the twist (`ω = T(p, q) [ṗ, q̇, ṙ]`).
///
/// Derived from the Newton–Euler model, not transcribed from [D&P] A.1–A.3
/// (whose misprints docs/model.md §3 lists). Singular at `q = 0`, where T loses rank.
#[derive(Clone, Copy, Debug)]
pub struct EulerView {
    /// `M(x)` ([D&P] A.1a, A.2)
    pub mass_matrix: Mat6,
    /// `V(x, ẋ)` ([D&P] A.1b, A.3)
    pub velocity_terms: Vec6,
    /// `G(x) = (0, 0, m g, 0, 0, 0)` ([D&P] A.1c corrected)
    pub gravity: Vec6,
    /// `Γ`: generalised velocities to the twist `[v; ω]`
    pub twist_map: Mat6,
}

/// The Euler-angle view at position `x`, Z-Y-Z angles `angles`, and rates
/// `x_dot` (linear velocity, then the three angle rates).
pub fn euler_view(body: &MassProperties, position: &Vec3, angles: [f64; 3], x_dot: &Vec6) -> EulerView {
    let pose = Pose::from_euler_zyz(*position, angles);
    let i_w = body.inertia_w(&pose.orientation);
    let t = euler_zyz_rate_matrix(angles[0], angles[1]);
    let rates = Vec3::new(x_dot[3], x_dot[4], x_dot[5]);
    let t_dot = euler_zyz_rate_matrix_dot(angles[0], angles[1], rates[0], rates[1]);
    let omega = t * rates;
    let mut mass_matrix = Mat6::zeros();
    mass_matrix.fixed_view_mut::<3, 3>(0, 0).copy_from(&(Mat3::identity() * body.mass));
    mass_matrix.fixed_view_mut::<3, 3>(3, 3).copy_from(&(t.transpose() * i_w * t));
    // Tᵀ (I_W Ṫ θ̇ + ω × I_W ω): Newton–Euler projected on the angle rates
    let v_rot = t.transpose() * (i_w * (t_dot * rates) + omega.cross(&(i_w * omega)));
    let velocity_terms = Vec6::new(0.0, 0.0, 0.0, v_rot.x, v_rot.y, v_rot.z);
    let gravity = Vec6::new(0.0, 0.0, body.mass * GRAVITY, 0.0, 0.0, 0.0);
    let mut twist_map = Mat6::identity();
    twist_map.fixed_view_mut::<3, 3>(3, 3).copy_from(&t);
    EulerView { mass_matrix, velocity_terms, gravity, twist_map }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mass_matrix_entry_by_hand() {
        // docs/model.md §3: M(5,5) = Ixx sin² r + Iyy cos² r (A.2c printed with sin 2r)
        let b = MassProperties::diagonal(300.0, [20.0, 30.0, 50.0]).unwrap();
        let r = 0.7;
        let ev = euler_view(&b, &Vec3::zeros(), [0.3, 0.5, r], &Vec6::zeros());
        let want = 20.0 * r.sin().powi(2) + 30.0 * r.cos().powi(2);
        assert!((ev.mass_matrix[(4, 4)] - want).abs() < 1e-12);
        // M(6,6) = Izz, and gravity on z (A.1c corrected)
        assert!((ev.mass_matrix[(5, 5)] - 50.0).abs() < 1e-12);
        assert_eq!(ev.gravity[2], 300.0 * GRAVITY);
    }

    /// V from the Christoffel symbols of M(x) by central differences: an
    /// independent derivation from the kinetic energy alone.
    #[test]
    fn velocity_terms_match_christoffel_symbols() {
        let b = MassProperties::new(300.0, Mat3::new(25.0, 1.0, -0.5, 1.0, 30.0, 0.3, -0.5, 0.3, 50.0)).unwrap();
        let x = [0.1, -0.2, 1.3, 0.4, 0.6, -0.3];
        let xd = Vec6::new(0.2, 0.1, -0.3, 0.7, -0.5, 0.9);
        let m_at =
            |x: &[f64; 6]| euler_view(&b, &Vec3::new(x[0], x[1], x[2]), [x[3], x[4], x[5]], &Vec6::zeros()).mass_matrix;
        let h = 1e-6;
        let mut dm = [Mat6::zeros(); 6];
        for k in 0..6 {
            let (mut xp, mut xm) = (x, x);
            xp[k] += h;
            xm[k] -= h;
            dm[k] = (m_at(&xp) - m_at(&xm)) / (2.0 * h);
        }
        let mut v = Vec6::zeros();
        for k in 0..6 {
            for i in 0..6 {
                for j in 0..6 {
                    v[k] += (dm[i][(k, j)] - 0.5 * dm[k][(i, j)]) * xd[i] * xd[j];
                }
            }
        }
        let ev = euler_view(&b, &Vec3::new(x[0], x[1], x[2]), [x[3], x[4], x[5]], &xd);
        assert!((ev.velocity_terms - v).norm() < 1e-6, "{} vs {}", ev.velocity_terms, v);
    }
}
