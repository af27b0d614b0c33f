//! Inverse kinematics, leg rates, the twist Jacobian and statics
//! (docs/model.md §4).
//!
//! - leg vector `L_i = p + R b_i − a_i`, length `l_i = |L_i|`, unit `u_i = L_i / l_i`;
//! - leg rates `l̇ = J [v; ω]`, row i of J = `[u_iᵀ, ((R b_i) × u_i)ᵀ]`;
//! - statics: leg forces `F` (positive pushes the platform away from the
//!   base) give the wrench about the centre of mass `[f; n] = Jᵀ F`.

use super::geometry::Geometry;
use super::pose::{Pose, Twist};
use crate::math::{Mat6, Vec3, Vec6};

/// The six legs at one pose.
#[derive(Clone, Copy, Debug)]
pub struct Legs {
    /// leg lengths `l_i` [m]
    pub lengths: Vec6,
    /// unit leg directions `u_i`, base → platform, in W
    pub directions: [Vec3; 6],
    /// platform joints relative to the centre of mass, `R b_i`, in W [m]
    pub arms_w: [Vec3; 6],
    /// moment arms of the legs, `(R b_i) × u_i`, in W [m]: the angular half
    /// of each Jacobian row, shared by rates, wrench and Jacobian
    pub moments_w: [Vec3; 6],
}

impl Legs {
    /// The 6×6 twist Jacobian at this pose: `l̇ = J [v; ω]`.
    #[inline]
    pub fn jacobian(&self) -> Mat6 {
        let mut j = Mat6::zeros();
        for i in 0..6 {
            let u = self.directions[i];
            let m = self.moments_w[i];
            j[(i, 0)] = u.x;
            j[(i, 1)] = u.y;
            j[(i, 2)] = u.z;
            j[(i, 3)] = m.x;
            j[(i, 4)] = m.y;
            j[(i, 5)] = m.z;
        }
        j
    }

    /// Leg rates `l̇_i = u_i·v + ((R b_i) × u_i)·ω` [m/s].
    #[inline]
    pub fn rates(&self, twist: &Twist) -> Vec6 {
        Vec6::from_fn(|i, _| self.directions[i].dot(&twist.linear) + self.moments_w[i].dot(&twist.angular))
    }

    /// Wrench `[f; n]` about the centre of mass in W from axial leg forces
    /// `F` [N]: `Σ F_i u_i` and `Σ (R b_i) × (F_i u_i)`, i.e. `Jᵀ F`.
    #[inline]
    pub fn wrench(&self, forces: &Vec6) -> Vec6 {
        let mut f = Vec3::zeros();
        let mut n = Vec3::zeros();
        for i in 0..6 {
            f += forces[i] * self.directions[i];
            n += forces[i] * self.moments_w[i];
        }
        Vec6::new(f.x, f.y, f.z, n.x, n.y, n.z)
    }
}

/// Lengths, directions and arms of the six legs at `pose`.
#[inline]
pub fn inverse_kinematics(geometry: &Geometry, pose: &Pose) -> Legs {
    let r = pose.orientation.to_rotation_matrix();
    // filled in place: the result is not assembled from copies
    let mut legs = Legs {
        lengths: Vec6::zeros(),
        directions: [Vec3::zeros(); 6],
        arms_w: [Vec3::zeros(); 6],
        moments_w: [Vec3::zeros(); 6],
    };
    for i in 0..6 {
        let arm = r * geometry.platform_joints()[i];
        let leg = pose.position + arm - geometry.base_joints()[i];
        let l = leg.norm();
        let direction = leg * (1.0 / l);
        legs.lengths[i] = l;
        legs.directions[i] = direction;
        legs.arms_w[i] = arm;
        legs.moments_w[i] = arm.cross(&direction);
    }
    legs
}

/// Leg lengths at `pose` [m].
#[inline]
pub fn leg_lengths(geometry: &Geometry, pose: &Pose) -> Vec6 {
    inverse_kinematics(geometry, pose).lengths
}

/// The twist Jacobian at `pose`.
#[inline]
pub fn jacobian(geometry: &Geometry, pose: &Pose) -> Mat6 {
    inverse_kinematics(geometry, pose).jacobian()
}

/// Leg rates for a twist at a pose [m/s].
#[inline]
pub fn leg_rates(geometry: &Geometry, pose: &Pose, twist: &Twist) -> Vec6 {
    inverse_kinematics(geometry, pose).rates(twist)
}

/// Wrench `Jᵀ F` on the platform from axial leg forces [N, N m].
#[inline]
pub fn statics(geometry: &Geometry, pose: &Pose, forces: &Vec6) -> Vec6 {
    inverse_kinematics(geometry, pose).wrench(forces)
}

/// Singularity measure: the 2-norm condition number of J (ratio of largest to
/// smallest singular value; infinite at a singular pose). J mixes m/m and
/// m/rad columns, so the number depends on the unit of length; it is meant
/// for comparing poses of one platform.
pub fn condition_number(geometry: &Geometry, pose: &Pose) -> f64 {
    let s = jacobian(geometry, pose).singular_values();
    let (mut lo, mut hi) = (f64::INFINITY, 0.0_f64);
    for v in s.iter() {
        lo = lo.min(*v);
        hi = hi.max(*v);
    }
    if lo > 0.0 { hi / lo } else { f64::INFINITY }
}

/// Whether the pose's condition number passes `bound`.
pub fn is_singular(geometry: &Geometry, pose: &Pose, bound: f64) -> bool {
    !(condition_number(geometry, pose) < bound)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::so3_exp;

    fn test_pose() -> Pose {
        Pose::new(Vec3::new(0.05, -0.1, 1.3), so3_exp(&Vec3::new(0.1, -0.2, 0.3)))
    }

    #[test]
    fn jacobian_matches_finite_differences() {
        let g = Geometry::davliakos2008();
        let pose = test_pose();
        let j = jacobian(&g, &pose);
        let h = 1e-6;
        for k in 0..6 {
            let mut d = Vec6::zeros();
            d[k] = h;
            let shift = |s: f64| {
                let p = Pose::new(
                    pose.position + s * Vec3::new(d[0], d[1], d[2]),
                    so3_exp(&(s * Vec3::new(d[3], d[4], d[5]))) * pose.orientation,
                );
                leg_lengths(&g, &p)
            };
            let col = (shift(1.0) - shift(-1.0)) / (2.0 * h);
            assert!((col - j.column(k)).norm() < 1e-8, "column {k}");
        }
    }

    #[test]
    fn rates_and_statics_are_jacobian_and_transpose() {
        let g = Geometry::davliakos2008();
        let pose = test_pose();
        let legs = inverse_kinematics(&g, &pose);
        let tw = Twist::new(Vec3::new(0.1, 0.2, -0.3), Vec3::new(0.4, -0.5, 0.6));
        assert!((legs.rates(&tw) - legs.jacobian() * tw.to_vec6()).norm() < 1e-14);
        let f = Vec6::new(100.0, -200.0, 300.0, 50.0, 0.0, -10.0);
        assert!((legs.wrench(&f) - legs.jacobian().transpose() * f).norm() < 1e-10);
        // virtual work: F·l̇ = wrench·twist
        assert!((f.dot(&legs.rates(&tw)) - legs.wrench(&f).dot(&tw.to_vec6())).abs() < 1e-10);
    }

    #[test]
    fn condition_number_finite_at_neutral() {
        let g = Geometry::davliakos2008();
        let c = condition_number(&g, g.neutral());
        assert!(c > 1.0 && c < 100.0, "{c}");
        assert!(!is_singular(&g, g.neutral(), 1e6));
    }
}
