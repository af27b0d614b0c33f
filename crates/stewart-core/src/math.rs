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

/// Quaternion components in the project's public order (w, x, y, z).
#[inline]
pub fn quat_wxyz(q: &Quat) -> [f64; 4] {
    [q.w, q.i, q.j, q.k]
}

/// LU factorisation with partial pivoting of a 6×6 matrix, `P A = L U`, in
/// place on the stack. Hand-written because nalgebra's generic LU is several
/// times slower at this size, and FK re-uses one factorisation over several
/// iterations.
///
/// Storage is chosen for fast solves: the strict lower triangle holds L (unit
/// diagonal implied); the strict upper triangle holds each row of U divided
/// by its pivot; the reciprocal pivots are kept apart, so a solve makes no
/// division.
#[derive(Clone, Copy, Debug)]
pub struct Lu6 {
    /// L below the diagonal; `U[r][c] / U[r][r]` above it
    lu: [[f64; 6]; 6],
    /// `1 / U[r][r]`
    inv_diag: [f64; 6],
    /// row `r` of `P A` is row `perm[r]` of `A`
    perm: [usize; 6],
}

/// Eliminate column `K` (constant, so every loop below has fixed bounds and
/// unrolls) with threshold pivoting: the diagonal entry is the pivot unless
/// some entry below it is larger than `|diagonal| / threshold`; then the
/// largest is swapped up. `threshold = 1` is partial pivoting. The multipliers
/// and the scaled pivot row are stored in place.
#[inline(always)]
fn eliminate_column<const K: usize>(
    lu: &mut [[f64; 6]; 6],
    perm: &mut [usize; 6],
    inv_diag: &mut [f64; 6],
    threshold: f64,
) {
    // the column maximum only decides the branch, so the common no-swap path
    // does not wait for it
    let mut below = 0.0_f64;
    for row in lu.iter().skip(K + 1) {
        below = below.max(row[K].abs());
    }
    if lu[K][K].abs() < threshold * below {
        let mut p = K;
        let mut best = lu[K][K].abs();
        for (r, row) in lu.iter().enumerate().skip(K + 1) {
            let v = row[K].abs();
            if v > best {
                best = v;
                p = r;
            }
        }
        lu.swap(p, K);
        perm.swap(p, K);
    }
    let pivot = lu[K];
    // a zero, infinite or NaN pivot shows up as a non-finite or zero reciprocal
    let inv = 1.0 / pivot[K];
    inv_diag[K] = inv;
    for row in lu.iter_mut().skip(K + 1) {
        let m = row[K] * inv;
        row[K] = m;
        for c in K + 1..6 {
            row[c] -= m * pivot[c];
        }
    }
    for c in K + 1..6 {
        lu[K][c] = pivot[c] * inv;
    }
}

impl Lu6 {
    /// The factorisation of the identity (a placeholder to [`Lu6::refactor`] into).
    pub const fn identity() -> Self {
        let mut lu = [[0.0; 6]; 6];
        let mut k = 0;
        while k < 6 {
            lu[k][k] = 1.0;
            k += 1;
        }
        Self { lu, inv_diag: [1.0; 6], perm: [0, 1, 2, 3, 4, 5] }
    }

    /// Factor `a`; `None` when a pivot is zero or not finite.
    #[inline]
    pub fn new(a: &Mat6) -> Option<Self> {
        let mut rows = [[0.0; 6]; 6];
        for (r, row) in rows.iter_mut().enumerate() {
            for (c, v) in row.iter_mut().enumerate() {
                *v = a[(r, c)];
            }
        }
        Self::from_rows(&rows)
    }

    /// Factor the matrix whose rows are `rows` (partial pivoting); `None`
    /// when a pivot is zero or not finite.
    #[inline]
    pub fn from_rows(rows: &[[f64; 6]; 6]) -> Option<Self> {
        let mut lu = Self::identity();
        if lu.refactor(rows, 1.0) { Some(lu) } else { None }
    }

    /// Factor `rows` in place of the current factorisation (no copy of the
    /// whole struct, for loops that refactor), with threshold pivoting: a
    /// diagonal pivot is kept unless an entry below it is larger than
    /// `|pivot| / threshold`, `threshold ∈ (0, 1]`. `1` is partial pivoting;
    /// `0.1`, the usual threshold of sparse solvers, swaps rows far less often
    /// (faster: a swap is a round trip through memory) and bounds the growth
    /// of the entries by `11` per column instead of `2`. Returns `false`,
    /// leaving the factorisation unusable, when a pivot is zero or not finite.
    // always inlined: as a call, the copy of `rows` and the loss of
    // scheduling across the boundary cost FK about a sixth of a warm solve
    #[inline(always)]
    pub fn refactor(&mut self, rows: &[[f64; 6]; 6], threshold: f64) -> bool {
        self.lu = *rows;
        self.perm = [0, 1, 2, 3, 4, 5];
        let (lu, perm, inv) = (&mut self.lu, &mut self.perm, &mut self.inv_diag);
        eliminate_column::<0>(lu, perm, inv, threshold);
        eliminate_column::<1>(lu, perm, inv, threshold);
        eliminate_column::<2>(lu, perm, inv, threshold);
        eliminate_column::<3>(lu, perm, inv, threshold);
        eliminate_column::<4>(lu, perm, inv, threshold);
        eliminate_column::<5>(lu, perm, inv, threshold);
        self.inv_diag.iter().all(|v| v.is_finite() && *v != 0.0)
    }

    /// Solve `A x = b`.
    #[inline]
    pub fn solve(&self, b: &Vec6) -> Vec6 {
        Vec6::from(self.solve_array(&[b[0], b[1], b[2], b[3], b[4], b[5]]))
    }

    /// Solve `A x = b` on plain arrays.
    // always inlined: FK calls it up to three times per iteration, and the
    // call boundary costs about a tenth of a warm FK solve
    #[inline(always)]
    pub fn solve_array(&self, b: &[f64; 6]) -> [f64; 6] {
        let lu = &self.lu;
        let mut x = [0.0; 6];
        for (xr, &pr) in x.iter_mut().zip(&self.perm) {
            *xr = b[pr];
        }
        // L y = P b, then U x = y with U = D U′ (U′ unit upper)
        for r in 1..6 {
            let mut s = x[r];
            for c in 0..r {
                s -= lu[r][c] * x[c];
            }
            x[r] = s;
        }
        for (xr, d) in x.iter_mut().zip(&self.inv_diag) {
            *xr *= d;
        }
        for r in (0..5).rev() {
            let mut s = x[r];
            for c in (r + 1..6).rev() {
                s -= lu[r][c] * x[c];
            }
            x[r] = s;
        }
        x
    }

    /// Solve `Aᵀ x = b`.
    #[inline]
    pub fn solve_transpose(&self, b: &Vec6) -> Vec6 {
        // Aᵀ = U′ᵀ D Lᵀ P: solve U′ᵀ y = b, scale by D⁻¹, solve Lᵀ w = ·, then x = Pᵀ w
        let lu = &self.lu;
        let mut y = [0.0; 6];
        for r in 0..6 {
            let mut s = b[r];
            for c in 0..r {
                s -= lu[c][r] * y[c];
            }
            y[r] = s;
        }
        for (yr, d) in y.iter_mut().zip(&self.inv_diag) {
            *yr *= d;
        }
        for r in (0..5).rev() {
            let mut s = y[r];
            for c in r + 1..6 {
                s -= lu[c][r] * y[c];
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
        // the pivots are the reciprocals of inv_diag: max|U_kk| / min|U_kk|
        let mut lo = f64::INFINITY;
        let mut hi = 0.0_f64;
        for v in &self.inv_diag {
            lo = lo.min(v.abs());
            hi = hi.max(v.abs());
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
    fn lu_pivots_and_matches_reference() {
        // a zero leading entry forces a row swap; compare with nalgebra's LU
        let mut a = Mat6::from_fn(|r, c| ((r * 7 + c * 3) % 11) as f64 - 5.0 + if r == c { 9.0 } else { 0.0 });
        a[(0, 0)] = 0.0;
        a[(2, 2)] = 0.5;
        assert!(a.singular_values().min() > 0.1, "{}", a.singular_values());
        let lu = Lu6::new(&a).unwrap();
        let reference = a.lu();
        for k in 0..6 {
            let b = Vec6::from_fn(|r, _| if r == k { 1.0 } else { 0.1 * r as f64 });
            let x = lu.solve(&b);
            assert!((x - reference.solve(&b).unwrap()).norm() < 1e-10 * x.norm().max(1.0));
            assert!((a.transpose() * lu.solve_transpose(&b) - b).norm() < 1e-11);
        }
        let rows: [[f64; 6]; 6] = std::array::from_fn(|r| std::array::from_fn(|c| a[(r, c)]));
        let x = Lu6::from_rows(&rows).unwrap().solve_array(&[1.0, 2.0, 3.0, 4.0, 5.0, 6.0]);
        assert!((a * Vec6::from(x) - Vec6::new(1.0, 2.0, 3.0, 4.0, 5.0, 6.0)).norm() < 1e-11);
        // threshold pivoting solves the same system
        let mut t = Lu6::identity();
        assert!(t.refactor(&rows, 0.1));
        let xt = t.solve_array(&[1.0, 2.0, 3.0, 4.0, 5.0, 6.0]);
        assert!((Vec6::from(xt) - Vec6::from(x)).norm() < 1e-12);
        // a pivot ten times smaller than the entry below is kept at 0.1, swapped at 0.5
        let mut small = Mat6::identity();
        small[(0, 0)] = 0.2;
        small[(0, 1)] = 1.0;
        small[(1, 0)] = 1.0;
        let rows_small: [[f64; 6]; 6] = std::array::from_fn(|r| std::array::from_fn(|c| small[(r, c)]));
        assert!(t.refactor(&rows_small, 0.1));
        // kept: pivots 0.2, 1 − 1/0.2 = −4, 1, …
        assert!((t.pivot_ratio() - 20.0).abs() < 1e-12, "{}", t.pivot_ratio());
        assert!(t.refactor(&rows_small, 0.5));
        // swapped: pivots 1, 1 − 0.2 = 0.8, 1, …
        assert!((t.pivot_ratio() - 1.25).abs() < 1e-12, "{}", t.pivot_ratio());
        let b = Vec6::new(1.0, 2.0, 3.0, 4.0, 5.0, 6.0);
        assert!((small * t.solve(&b) - b).norm() < 1e-14);
        // pivots of a diagonal matrix
        let d = Mat6::from_diagonal(&Vec6::new(2.0, -8.0, 1.0, 4.0, 0.5, 1.0));
        assert!((Lu6::new(&d).unwrap().pivot_ratio() - 16.0).abs() < 1e-12);
    }

    #[test]
    fn lu_rejects_singular() {
        let mut a = Mat6::identity();
        a[(3, 3)] = 0.0;
        assert!(Lu6::new(&a).is_none());
        a[(3, 3)] = f64::NAN;
        assert!(Lu6::new(&a).is_none());
        a[(3, 3)] = f64::INFINITY;
        assert!(Lu6::new(&a).is_none());
        // rank 5: two equal rows
        let mut b = Mat6::from_fn(|r, c| ((r * 7 + c * 3) % 11) as f64);
        let row = b.row(1).into_owned();
        b.set_row(4, &row);
        assert!(Lu6::new(&b).is_none_or(|lu| lu.pivot_ratio() > 1e12));
    }

    #[test]
    fn skew_is_cross() {
        let a = Vec3::new(1.0, 2.0, 3.0);
        let b = Vec3::new(-0.5, 0.25, 2.0);
        assert!((skew(&a) * b - a.cross(&b)).norm() < 1e-15);
    }
}
