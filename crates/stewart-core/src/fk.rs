//! Forward kinematics: the pose that realises six measured leg lengths
//! (MODEL.md §4).
//!
//! Newton–Raphson on SE(3). The unknown is the pose; the residual is
//! `f_i = |p + R b_i − a_i| − l_i`; its derivative with respect to a
//! translation `δp` and a rotation `δθ` applied on the left
//! (`R ← exp([δθ]×) R`) is exactly the twist Jacobian `J` of the
//! kinematics module, so each step solves `J [δp; δθ] = −f`.
//!
//! Speed: the LU factorisation of `J` is kept while the residual falls by at
//! least [`REFACTOR_RATIO`] per iteration (a chord step); warm-started from a
//! nearby pose one factorisation usually serves every iteration. The rotation
//! update is the first-order quaternion `q + ½ [0, δθ] q`, renormalised, whose
//! error is O(|δθ|³) and is corrected by the next iteration. Nothing
//! allocates.
//!
//! FK does not apply stroke limits; see [`crate::kinematics::check_stroke`].

use crate::error::FkError;
use crate::geometry::Geometry;
use crate::math::{Lu6, Quat, Vec3, Vec6};
use crate::pose::Pose;
use nalgebra::Quaternion;

/// Options of the solver.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FkOptions {
    /// convergence when the largest |length residual| is at most this [m] (default 1e-12)
    pub tolerance: f64,
    /// iteration cap (default 50)
    pub max_iterations: u32,
    /// a Jacobian whose LU pivot ratio passes this bound is singular (default 1e8)
    pub max_pivot_ratio: f64,
    /// largest rotation per step [rad] (default 0.5): a step limit that keeps
    /// cold starts inside Newton's basin
    pub max_rotation_step: f64,
}

impl Default for FkOptions {
    fn default() -> Self {
        Self { tolerance: 1e-12, max_iterations: 50, max_pivot_ratio: 1e8, max_rotation_step: 0.5 }
    }
}

/// A converged solution and how it was reached.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FkSolution {
    pub pose: Pose,
    /// Newton updates taken
    pub iterations: u32,
    /// largest |length residual| at `pose` [m]
    pub residual: f64,
    /// LU pivot ratio of the last Jacobian factorised: a cheap conditioning
    /// indicator (use [`crate::kinematics::condition_number`] for the 2-norm value)
    pub pivot_ratio: f64,
}

/// Residual factor below which the previous factorisation is reused.
pub const REFACTOR_RATIO: f64 = 0.05;

/// Solve FK for `lengths` [m], starting at `guess` (warm start) or the
/// geometry's neutral pose (cold start).
pub fn forward_kinematics(
    geometry: &Geometry,
    lengths: &Vec6,
    guess: Option<&Pose>,
    options: &FkOptions,
) -> Result<FkSolution, FkError> {
    for leg in 0..6 {
        let value = lengths[leg];
        if !(value.is_finite() && value > 0.0) {
            return Err(FkError::InvalidLength { leg, value });
        }
    }
    let start = guess.unwrap_or(geometry.neutral());
    if !start.is_finite() {
        return Err(FkError::InvalidGuess);
    }
    let a = geometry.base_joints();
    let b = geometry.platform_joints();
    let mut p = start.position;
    let mut q: Quaternion<f64> = *start.orientation.quaternion();

    let mut lu: Option<Lu6> = None;
    let mut pivot_ratio = f64::NAN;
    let mut last_residual = f64::INFINITY;
    let mut iterations = 0;
    loop {
        // residual and, when needed, the Jacobian at the current pose
        let r = Quat::new_unchecked(q).to_rotation_matrix();
        let mut f = Vec6::zeros();
        let mut arms = [Vec3::zeros(); 6];
        let mut legs = [Vec3::zeros(); 6];
        let mut residual = 0.0_f64;
        for i in 0..6 {
            arms[i] = r * b[i];
            legs[i] = p + arms[i] - a[i];
            f[i] = legs[i].norm() - lengths[i];
            residual = residual.max(f[i].abs());
        }
        if !residual.is_finite() {
            return Err(FkError::NotConverged { iterations, residual });
        }
        if residual <= options.tolerance {
            let orientation = Quat::new_normalize(q);
            return Ok(FkSolution { pose: Pose::new(p, orientation), iterations, residual, pivot_ratio });
        }
        if iterations >= options.max_iterations {
            return Err(FkError::NotConverged { iterations, residual });
        }
        if lu.is_none() || residual > REFACTOR_RATIO * last_residual {
            let mut j = crate::math::Mat6::zeros();
            for i in 0..6 {
                let u = legs[i] / (f[i] + lengths[i]);
                let m = arms[i].cross(&u);
                j[(i, 0)] = u.x;
                j[(i, 1)] = u.y;
                j[(i, 2)] = u.z;
                j[(i, 3)] = m.x;
                j[(i, 4)] = m.y;
                j[(i, 5)] = m.z;
            }
            match Lu6::new(&j) {
                Some(fact) => {
                    pivot_ratio = fact.pivot_ratio();
                    if !(pivot_ratio < options.max_pivot_ratio) {
                        return Err(FkError::Singular { iterations, condition: pivot_ratio });
                    }
                    lu = Some(fact);
                }
                None => return Err(FkError::Singular { iterations, condition: f64::INFINITY }),
            }
        }
        last_residual = residual;
        let step = -lu.as_ref().expect("factorised above").solve(&f);
        let mut dtheta = Vec3::new(step[3], step[4], step[5]);
        let mut dp = Vec3::new(step[0], step[1], step[2]);
        let angle = dtheta.norm();
        if angle > options.max_rotation_step {
            let s = options.max_rotation_step / angle;
            dtheta *= s;
            dp *= s;
            // a clipped step is not a Newton step: refactor next time
            lu = None;
        }
        p += dp;
        q = if angle > 0.05 {
            (Quat::from_scaled_axis(dtheta) * Quat::new_unchecked(q)).into_inner()
        } else {
            let dq = Quaternion::new(0.0, 0.5 * dtheta.x, 0.5 * dtheta.y, 0.5 * dtheta.z) * q;
            let qn = q + dq;
            qn / qn.norm()
        };
        iterations += 1;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kinematics::leg_lengths;

    #[test]
    fn neutral_lengths_give_neutral_pose() {
        let g = Geometry::davliakos2008();
        let l = Vec6::repeat(leg_lengths(&g, g.neutral())[0]);
        let s = forward_kinematics(&g, &l, None, &FkOptions::default()).unwrap();
        assert_eq!(s.iterations, 0);
        let l = Vec6::repeat(1.4387);
        let s = forward_kinematics(&g, &l, None, &FkOptions::default()).unwrap();
        assert!(s.residual <= 1e-12);
        assert!(s.pose.position.xy().norm() < 1e-12 && (s.pose.position.z - 1.26).abs() < 1e-4);
        assert!(s.pose.orientation.angle() < 1e-10);
    }

    #[test]
    fn errors() {
        let g = Geometry::davliakos2008();
        let o = FkOptions::default();
        let mut l = Vec6::repeat(1.4);
        l[2] = f64::NAN;
        assert!(matches!(forward_kinematics(&g, &l, None, &o), Err(FkError::InvalidLength { leg: 2, .. })));
        l[2] = -1.0;
        assert!(matches!(forward_kinematics(&g, &l, None, &o), Err(FkError::InvalidLength { leg: 2, .. })));
        // too short for the two hexagons to meet: no pose realises it
        let short = Vec6::repeat(0.05);
        assert!(matches!(
            forward_kinematics(&g, &short, None, &o),
            Err(FkError::NotConverged { .. } | FkError::Singular { .. })
        ));
        let bad = Pose::from_position(Vec3::new(f64::NAN, 0.0, 1.0));
        assert_eq!(forward_kinematics(&g, &Vec6::repeat(1.4), Some(&bad), &o), Err(FkError::InvalidGuess));
        let capped = FkOptions { max_iterations: 1, ..o };
        let far = leg_lengths(&g, &Pose::from_euler_zyz(Vec3::new(0.2, 0.1, 1.3), [0.3, 0.4, 0.2]));
        assert!(matches!(
            forward_kinematics(&g, &far, None, &capped),
            Err(FkError::NotConverged { iterations: 1, .. })
        ));
    }
}
