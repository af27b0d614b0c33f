//! Leg-force allocation under saturation: a small box-constrained QP.
//!
//! When some leg would need more than its valve can deliver, find the
//! reachable leg forces closest to the demanded ones in the metric of the
//! platform's motion:
//!
//! ```text
//! minimise   ½ (F − F_d)ᵀ H (F − F_d),   H = J M⁻¹ Jᵀ
//! subject to lo_i ≤ F_i ≤ hi_i            (docs/model.md §6.4 reachable forces)
//! ```
//!
//! `Jᵀ (F − F_d)` is the wrench error and `M = diag(m I₃, I_W)` the
//! platform's mass matrix, so the cost is half the acceleration error
//! weighted by the mass matrix, `½ δaᵀ M δa` with `δa = M⁻¹ Jᵀ (F − F_d)`:
//! the kinetic-energy norm of the acceleration error, independent of units.
//! Plain clipping (each `F_i` clamped to its range) is feasible, so the QP is
//! never worse than clipping in this norm; it differs from clipping by
//! redistributing the shortfall of a saturated leg over the others.
//!
//! Six variables and box constraints: a primal active-set method solves it
//! exactly (up to rounding) in a few changes of the set of legs held at a
//! bound, starting from clipping, with one Cholesky factorisation of at most
//! 6×6 per change and nothing on the heap. A general interior-point solver
//! takes about a hundred times the instructions here (twenty times the
//! time of a whole saturated controller update) and allocates on every
//! re-solve.

use crate::math::{Mat6, Vec6};

/// At most this many changes of the held set per solve. Each change adds or
/// releases one bound and strictly lowers the cost (or, releasing, keeps it),
/// so a solve ends well before; the cap guards against cycling on rounding.
const MAX_CHANGES: u32 = 60;

/// A released bound's multiplier must be below `−RELEASE_TOLERANCE` times
/// the scale of the gradient's terms: rounding alone must not release it.
const RELEASE_TOLERANCE: f64 = 1e-10;

/// The weighted-norm cost of leg forces `f` against a demand `f_d`.
pub fn allocation_cost(h: &Mat6, f: &Vec6, f_d: &Vec6) -> f64 {
    let d = f - f_d;
    0.5 * d.dot(&(h * d))
}

/// Each force clamped into its range: the clipping baseline. A leg whose
/// range is empty (`lower > upper`, or a bound NaN) gets its upper bound.
pub fn clip_forces(f_d: &Vec6, lower: &Vec6, upper: &Vec6) -> Vec6 {
    Vec6::from_fn(|i, _| clamp_into(f_d[i], lower[i], upper[i]))
}

/// `x` clamped into `[lo, hi]`, or `hi` when that range is empty or a bound
/// is NaN (where `f64::clamp` panics).
#[inline]
pub(crate) fn clamp_into(x: f64, lo: f64, hi: f64) -> f64 {
    if lo <= hi { x.clamp(lo, hi) } else { hi }
}

/// Outcome of one allocation.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Allocation {
    pub forces: Vec6,
    /// Newton steps on the free legs, one per change of the set of legs held
    /// at a bound and one to confirm the last (0 when the demand was
    /// reachable or the QP did not solve)
    pub iterations: u32,
    /// whether the QP solved; when it does not (a metric that is not
    /// positive definite, a NaN), the clipped forces are returned
    pub solved: bool,
}

/// Where the active-set method holds a leg.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Held {
    Free,
    AtLower,
    AtUpper,
    /// a range of one point, empty, or with a NaN bound: the leg keeps its
    /// clipped force
    Pinned,
}

/// The QP of the module docs. It keeps no state between solves; it is a
/// type so that a controller owns its allocation method like its other parts.
#[derive(Clone, Copy, Debug, Default)]
pub struct ForceAllocator;

impl ForceAllocator {
    pub fn new() -> Self {
        Self
    }

    /// Solve the QP for demanded forces `f_d`, metric `h` (symmetric
    /// positive definite) and per-leg ranges `lower ≤ F ≤ upper` (either
    /// side may be infinite). A leg whose range is empty gets its upper
    /// bound, as in [`clip_forces`].
    pub fn solve(&mut self, h: &Mat6, f_d: &Vec6, lower: &Vec6, upper: &Vec6) -> Allocation {
        let clipped = clip_forces(f_d, lower, upper);
        if !f_d.iter().all(|f| f.is_finite()) {
            return Allocation { forces: clipped, iterations: 0, solved: false };
        }
        if clipped == *f_d {
            // reachable as demanded: nothing to solve
            return Allocation { forces: clipped, iterations: 0, solved: true };
        }
        match active_set(h, f_d, lower, upper, clipped) {
            Some((forces, steps)) => Allocation { forces, iterations: steps, solved: true },
            None => Allocation { forces: clipped, iterations: 0, solved: false },
        }
    }
}

/// The primal active-set method (Nocedal & Wright, Numerical Optimization,
/// §16.5) from the feasible point `start`: minimise over the free legs with
/// the held ones at their bounds; if a free leg would leave its range on the
/// way, stop at its bound and hold it; at the minimiser of the face, release
/// the held leg whose bound pulls against the cost most, or stop when none
/// does (the KKT conditions hold). `None` if the metric on the free legs is
/// not positive definite or the method does not settle.
fn active_set(h: &Mat6, f_d: &Vec6, lower: &Vec6, upper: &Vec6, start: Vec6) -> Option<(Vec6, u32)> {
    let mut x = start;
    let mut held = [Held::Free; 6];
    for i in 0..6 {
        held[i] = if !(lower[i] < upper[i]) {
            Held::Pinned
        } else if f_d[i] < lower[i] {
            Held::AtLower
        } else if f_d[i] > upper[i] {
            Held::AtUpper
        } else {
            Held::Free
        };
    }
    for change in 0..MAX_CHANGES {
        // the Newton step on the free legs: H_FF p = −g_F, g = H (x − F_d)
        let g = h * (x - f_d);
        let mut free = [0usize; 6];
        let mut n = 0;
        for i in 0..6 {
            if held[i] == Held::Free {
                free[n] = i;
                n += 1;
            }
        }
        let mut step = [0.0; 6];
        for k in 0..n {
            step[k] = -g[free[k]];
        }
        cholesky_solve(h, &free[..n], &mut step[..n])?;
        // as far along it as every free leg's range allows
        let mut reach = 1.0;
        let mut blocking = None;
        for k in 0..n {
            let i = free[k];
            let to_bound = if step[k] < 0.0 {
                Some(((lower[i] - x[i]) / step[k], Held::AtLower))
            } else if step[k] > 0.0 {
                Some(((upper[i] - x[i]) / step[k], Held::AtUpper))
            } else {
                None
            };
            if let Some((t, side)) = to_bound
                && t < reach
            {
                reach = t.max(0.0);
                blocking = Some((i, side));
            }
        }
        for k in 0..n {
            x[free[k]] += reach * step[k];
        }
        if let Some((i, side)) = blocking {
            x[i] = if side == Held::AtLower { lower[i] } else { upper[i] };
            held[i] = side;
            continue;
        }
        // at the face's minimiser: the multiplier of a held bound is the
        // gradient's pull against it (≥ 0 at the optimum)
        let g = h * (x - f_d);
        let mut release = None;
        let mut most_negative = 0.0;
        for i in 0..6 {
            let multiplier = match held[i] {
                Held::AtLower => g[i],
                Held::AtUpper => -g[i],
                Held::Free | Held::Pinned => continue,
            };
            if !multiplier.is_finite() {
                // a NaN in the metric: no optimality to confirm
                return None;
            }
            let scale: f64 = (0..6).map(|j| (h[(i, j)] * (x[j] - f_d[j])).abs()).sum();
            if multiplier < -RELEASE_TOLERANCE * scale && multiplier < most_negative {
                most_negative = multiplier;
                release = Some(i);
            }
        }
        match release {
            Some(i) => held[i] = Held::Free,
            None => {
                let forces = Vec6::from_fn(|i, _| clamp_into(x[i], lower[i], upper[i]));
                return forces.iter().all(|f| f.is_finite()).then_some((forces, change + 1));
            }
        }
    }
    None
}

/// Solve `H_SS y = b` in place for the legs `s` (the submatrix of `h` on
/// those rows and columns) by Cholesky; `None` if it is not positive
/// definite (or holds a NaN).
fn cholesky_solve(h: &Mat6, s: &[usize], b: &mut [f64]) -> Option<()> {
    let n = s.len();
    let mut l = [[0.0_f64; 6]; 6];
    for r in 0..n {
        for c in 0..=r {
            let mut sum = h[(s[r], s[c])];
            for k in 0..c {
                sum -= l[r][k] * l[c][k];
            }
            if r == c {
                if !(sum > 0.0) {
                    return None;
                }
                l[r][r] = sum.sqrt();
            } else {
                l[r][c] = sum / l[c][c];
            }
        }
    }
    for r in 0..n {
        let mut sum = b[r];
        for k in 0..r {
            sum -= l[r][k] * b[k];
        }
        b[r] = sum / l[r][r];
    }
    for r in (0..n).rev() {
        let mut sum = b[r];
        for k in r + 1..n {
            sum -= l[k][r] * b[k];
        }
        b[r] = sum / l[r][r];
    }
    Some(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unconstrained_optimum_is_the_demand() {
        let mut qp = ForceAllocator::new();
        let h = Mat6::identity() * 2.0;
        let f_d = Vec6::new(1.0, -2.0, 3.0, -4.0, 5.0, -6.0);
        let a = qp.solve(&h, &f_d, &Vec6::repeat(-1e12), &Vec6::repeat(10.0));
        assert!(a.solved && (a.forces - f_d).norm() < 1e-6, "{:?}", a);
    }

    #[test]
    fn two_sided_bounds_hold_and_couple() {
        let mut qp = ForceAllocator::new();
        // a coupled metric: one leg pinned at its lower bound pulls the others
        let mut h = Mat6::identity() * 2.0;
        for i in 0..5 {
            h[(i, i + 1)] = 0.5;
            h[(i + 1, i)] = 0.5;
        }
        let f_d = Vec6::new(-10.0, 0.0, 0.0, 0.0, 0.0, 10.0);
        let lo = Vec6::repeat(-1.0);
        let hi = Vec6::repeat(1.0);
        let a = qp.solve(&h, &f_d, &lo, &hi);
        assert!(a.solved);
        assert!((a.forces[0] + 1.0).abs() < 1e-6 && (a.forces[5] - 1.0).abs() < 1e-6, "{:?}", a.forces);
        // KKT: free legs have zero gradient
        let g = h * (a.forces - f_d);
        for i in 1..5 {
            if a.forces[i].abs() < 1.0 - 1e-6 {
                assert!(g[i].abs() < 1e-5, "leg {i}: {}", g[i]);
            }
        }
        assert!(g[0] >= -1e-5 && g[5] <= 1e-5);
        assert!(allocation_cost(&h, &a.forces, &f_d) <= allocation_cost(&h, &clip_forces(&f_d, &lo, &hi), &f_d) + 1e-9);
    }

    #[test]
    fn what_cannot_be_solved_is_clipped_and_said() {
        let mut qp = ForceAllocator::new();
        let (lo, hi) = (Vec6::repeat(-1.0), Vec6::repeat(1.0));
        let f_d = Vec6::new(5.0, -5.0, 0.5, 7.0, -7.0, 0.0);
        let mut nan = Mat6::identity();
        nan[(0, 1)] = f64::NAN;
        nan[(1, 0)] = f64::NAN;
        let not_definite = -Mat6::identity();
        let mut infinite = f_d;
        infinite[0] = f64::INFINITY;
        for (h, f_d) in [(nan, f_d), (not_definite, f_d), (Mat6::identity(), infinite)] {
            let a = qp.solve(&h, &f_d, &lo, &hi);
            assert!(!a.solved, "{h} {f_d}: {a:?}");
            assert_eq!(a.forces, clip_forces(&f_d, &lo, &hi));
        }
    }

    #[test]
    fn a_leg_with_a_one_point_range_holds_it_and_the_others_make_up() {
        let mut qp = ForceAllocator::new();
        let mut h = Mat6::identity() * 2.0;
        h[(0, 1)] = 1.0;
        h[(1, 0)] = 1.0;
        let f_d = Vec6::new(3.0, 0.0, 0.0, 0.0, 0.0, 0.0);
        let (mut lo, mut hi) = (Vec6::repeat(-10.0), Vec6::repeat(10.0));
        (lo[0], hi[0]) = (1.0, 1.0);
        let a = qp.solve(&h, &f_d, &lo, &hi);
        // leg 0 pinned at 1: leg 1 minimises 2 (F1)² / 2 + (F0 − 3) F1, so F1 = (3 − 1) / 2
        assert!(a.solved && a.forces[0] == 1.0 && (a.forces[1] - 1.0).abs() < 1e-15, "{a:?}");
        assert!(a.forces.iter().skip(2).all(|f| *f == 0.0), "{a:?}");
    }

    #[test]
    fn diagonal_metric_reduces_to_clipping() {
        let mut qp = ForceAllocator::new();
        let h = Mat6::from_diagonal(&Vec6::new(1.0, 2.0, 3.0, 4.0, 5.0, 6.0));
        let f_d = Vec6::new(5.0, -5.0, 0.5, 7.0, -7.0, 0.0);
        let lo = Vec6::new(-1e12, -2.0, -1e12, -1e12, -1e12, -1.0);
        let hi = Vec6::new(1.0, 1e12, 1.0, 3.0, 1e12, 1e12);
        let a = qp.solve(&h, &f_d, &lo, &hi);
        assert!((a.forces - clip_forces(&f_d, &lo, &hi)).norm() < 1e-6, "{:?}", a.forces);
    }
}
