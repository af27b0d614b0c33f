//! Math aliases and small helpers shared by every algorithm.
//!
//! Everything here is a fixed-size, stack-allocated nalgebra type, so code
//! built on it does not touch the heap.

use nalgebra::{Matrix3, Matrix6, UnitQuaternion, Vector3, Vector6};

/// 3-vector [SI units of the quantity it holds].
pub type Vec3 = Vector3<f64>;
/// 6-vector: a twist `[v; ω]`, a wrench `[f; n]` or one value per leg.
pub type Vec6 = Vector6<f64>;
/// 3×3 matrix (rotation, inertia).
pub type Mat3 = Matrix3<f64>;
/// 6×6 matrix (the twist Jacobian, a mass matrix).
pub type Mat6 = Matrix6<f64>;
/// Unit quaternion. Its public order in this project is always (w, x, y, z).
pub type Quat = UnitQuaternion<f64>;

/// The cross-product matrix: `skew(a) * b == a × b`.
#[inline]
pub fn skew(a: &Vec3) -> Mat3 {
    Mat3::new(0.0, -a.z, a.y, a.z, 0.0, -a.x, -a.y, a.x, 0.0)
}

/// Exponential map of so(3): the rotation by `|theta|` about `theta/|theta|`.
#[inline]
pub fn so3_exp(theta: &Vec3) -> Quat {
    Quat::from_scaled_axis(*theta)
}

/// Logarithm of SO(3) as a rotation vector, angle in [0, π].
#[inline]
pub fn so3_log(q: &Quat) -> Vec3 {
    q.scaled_axis()
}

/// Quaternion components in the project's public order (w, x, y, z).
#[inline]
pub fn quat_wxyz(q: &Quat) -> [f64; 4] {
    [q.w, q.i, q.j, q.k]
}

/// LU factorisation with partial pivoting of a 6×6 matrix, in place on the
/// stack. Hand-written because nalgebra's generic LU is several times slower
/// at this size, and FK re-uses one factorisation over several iterations.
#[derive(Clone, Copy, Debug)]
pub struct Lu6 {
    /// L (below the diagonal, unit diagonal implied) and U (on and above).
    lu: [[f64; 6]; 6],
    perm: [usize; 6],
}

impl Lu6 {
    /// Factor `a`; `None` when a pivot is zero or not finite.
    #[inline]
    pub fn new(a: &Mat6) -> Option<Self> {
        let mut lu = [[0.0; 6]; 6];
        for (r, row) in lu.iter_mut().enumerate() {
            for (c, v) in row.iter_mut().enumerate() {
                *v = a[(r, c)];
            }
        }
        let mut perm = [0, 1, 2, 3, 4, 5];
        for k in 0..6 {
            let mut p = k;
            let mut best = lu[k][k].abs();
            for (r, row) in lu.iter().enumerate().skip(k + 1) {
                let v = row[k].abs();
                if v > best {
                    best = v;
                    p = r;
                }
            }
            // `!(best > 0)` also catches NaN
            if !(best > 0.0) || !best.is_finite() {
                return None;
            }
            if p != k {
                lu.swap(p, k);
                perm.swap(p, k);
            }
            let inv = 1.0 / lu[k][k];
            for r in k + 1..6 {
                let f = lu[r][k] * inv;
                lu[r][k] = f;
                for c in k + 1..6 {
                    lu[r][c] -= f * lu[k][c];
                }
            }
        }
        Some(Self { lu, perm })
    }

    /// Solve `A x = b`.
    #[inline]
    pub fn solve(&self, b: &Vec6) -> Vec6 {
        let mut x = [0.0; 6];
        for (r, xr) in x.iter_mut().enumerate() {
            *xr = b[self.perm[r]];
        }
        for r in 1..6 {
            let mut s = x[r];
            for c in 0..r {
                s -= self.lu[r][c] * x[c];
            }
            x[r] = s;
        }
        for r in (0..6).rev() {
            let mut s = x[r];
            for c in r + 1..6 {
                s -= self.lu[r][c] * x[c];
            }
            x[r] = s / self.lu[r][r];
        }
        Vec6::from(x)
    }

    /// Solve `Aᵀ x = b`.
    #[inline]
    pub fn solve_transpose(&self, b: &Vec6) -> Vec6 {
        // Aᵀ = Uᵀ Lᵀ P, so solve Uᵀ y = b, then Lᵀ z = y, then x = Pᵀ z.
        let mut y = [0.0; 6];
        for r in 0..6 {
            let mut s = b[r];
            for c in 0..r {
                s -= self.lu[c][r] * y[c];
            }
            y[r] = s / self.lu[r][r];
        }
        for r in (0..6).rev() {
            let mut s = y[r];
            for c in r + 1..6 {
                s -= self.lu[c][r] * y[c];
            }
            y[r] = s;
        }
        let mut x = Vec6::zeros();
        for r in 0..6 {
            x[self.perm[r]] = y[r];
        }
        x
    }

    /// Ratio of the largest to the smallest pivot magnitude: a cheap
    /// conditioning indicator (a lower bound on the 2-norm condition number
    /// up to a modest factor, not the condition number itself).
    #[inline]
    pub fn pivot_ratio(&self) -> f64 {
        let mut lo = f64::INFINITY;
        let mut hi = 0.0_f64;
        for k in 0..6 {
            let v = self.lu[k][k].abs();
            lo = lo.min(v);
            hi = hi.max(v);
        }
        hi / lo
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lu_solves_match_nalgebra() {
        let a = Mat6::from_fn(|r, c| ((r * 7 + c * 3) % 11) as f64 - 5.0 + if r == c { 9.0 } else { 0.0 });
        let b = Vec6::new(1.0, -2.0, 3.0, 0.5, -0.25, 4.0);
        let lu = Lu6::new(&a).unwrap();
        let x = lu.solve(&b);
        assert!((a * x - b).norm() < 1e-12);
        let xt = lu.solve_transpose(&b);
        assert!((a.transpose() * xt - b).norm() < 1e-12);
    }

    #[test]
    fn lu_rejects_singular() {
        let mut a = Mat6::identity();
        a[(3, 3)] = 0.0;
        assert!(Lu6::new(&a).is_none());
        a[(3, 3)] = f64::NAN;
        assert!(Lu6::new(&a).is_none());
    }

    #[test]
    fn skew_is_cross() {
        let a = Vec3::new(1.0, 2.0, 3.0);
        let b = Vec3::new(-0.5, 0.25, 2.0);
        assert!((skew(&a) * b - a.cross(&b)).norm() < 1e-15);
    }
}
