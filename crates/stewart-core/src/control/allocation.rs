//! Leg-force allocation under saturation: a small QP solved with Clarabel.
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
//! One solver is built up front; each solve updates its data in place
//! (Clarabel still makes one small allocation per re-solve; the allocation
//! tests count it).

use crate::math::{Mat6, Vec6};
use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettings, DefaultSettingsBuilder, DefaultSolver, IPSolver, SolverStatus, SupportedConeT,
};

/// Bounds of this size or more are "no bound" (kept finite for the solver).
const NO_BOUND: f64 = 1e9;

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
    /// interior-point iterations (0 when clipping was used)
    pub iterations: u32,
    /// whether the QP solved; when it does not, the clipped forces are returned
    pub solved: bool,
}

/// The reusable QP of the module docs.
pub struct ForceAllocator {
    solver: DefaultSolver<f64>,
    p_values: Vec<f64>,
    q: Vec<f64>,
    a_values: Vec<f64>,
    b: Vec<f64>,
}

impl std::fmt::Debug for ForceAllocator {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ForceAllocator").finish_non_exhaustive()
    }
}

impl Clone for ForceAllocator {
    fn clone(&self) -> Self {
        Self::new()
    }
}

impl Default for ForceAllocator {
    fn default() -> Self {
        Self::new()
    }
}

fn settings() -> DefaultSettings<f64> {
    DefaultSettingsBuilder::default()
        .verbose(false)
        .presolve_enable(false)
        .tol_gap_abs(1e-9)
        .tol_gap_rel(1e-9)
        .tol_feas(1e-9)
        .max_iter(60)
        .build()
        .expect("valid settings")
}

/// Dense upper triangle of a 6×6 matrix in CSC order (explicit zeros kept,
/// so the pattern never changes between solves).
fn upper_triangle(m: &Mat6, out: &mut [f64]) {
    let mut k = 0;
    for c in 0..6 {
        for r in 0..=c {
            out[k] = m[(r, c)];
            k += 1;
        }
    }
}

impl ForceAllocator {
    pub fn new() -> Self {
        let mut colptr = vec![0usize];
        let mut rowval = Vec::new();
        for c in 0..6 {
            for r in 0..=c {
                rowval.push(r);
            }
            colptr.push(rowval.len());
        }
        let mut p_values = vec![0.0; rowval.len()];
        upper_triangle(&Mat6::identity(), &mut p_values);
        let p = CscMatrix::new(6, 6, colptr, rowval, p_values.clone());
        // the box lo ≤ F ≤ hi as A F ≤ b with A = [I; −I], b = [hi; −lo]:
        // column c holds +1 in row c and −1 in row 6 + c
        let colptr: Vec<usize> = (0..=6).map(|c| 2 * c).collect();
        let rowval: Vec<usize> = (0..6).flat_map(|c| [c, 6 + c]).collect();
        let a_values: Vec<f64> = (0..6).flat_map(|_| [1.0, -1.0]).collect();
        let a = CscMatrix::new(12, 6, colptr, rowval, a_values.clone());
        let q = vec![0.0; 6];
        let b = vec![NO_BOUND; 12];
        let cones = [SupportedConeT::NonnegativeConeT(12)];
        let solver = DefaultSolver::new(&p, &q, &a, &b, &cones, settings()).expect("dimensions are consistent");
        Self { solver, p_values, q, a_values, b }
    }

    /// Solve the QP for demanded forces `f_d`, metric `h` (symmetric
    /// positive definite) and per-leg ranges `lower ≤ F ≤ upper` (either
    /// side may be infinite). The result is clamped into the ranges
    /// (interior-point solutions sit just inside); a leg whose range is
    /// empty gets its upper bound, as in [`clip_forces`].
    pub fn solve(&mut self, h: &Mat6, f_d: &Vec6, lower: &Vec6, upper: &Vec6) -> Allocation {
        let clipped = clip_forces(f_d, lower, upper);
        if clipped == *f_d {
            // reachable as demanded: nothing to solve
            return Allocation { forces: clipped, iterations: 0, solved: true };
        }
        upper_triangle(h, &mut self.p_values);
        let q = -(h * f_d);
        for i in 0..6 {
            self.q[i] = q[i];
            // a missing bound becomes the empty row 0·F ≤ 1 (a huge finite
            // bound instead makes the interior-point method report infeasibility)
            let (has_hi, has_lo) = (upper[i] < NO_BOUND, lower[i] > -NO_BOUND);
            self.a_values[2 * i] = if has_hi { 1.0 } else { 0.0 };
            self.b[i] = if has_hi { upper[i] } else { 1.0 };
            self.a_values[2 * i + 1] = if has_lo { -1.0 } else { 0.0 };
            self.b[6 + i] = if has_lo { -lower[i] } else { 1.0 };
        }
        let updated = self.solver.update_P(&self.p_values).is_ok()
            && self.solver.update_q(&self.q).is_ok()
            && self.solver.update_A(&self.a_values).is_ok()
            && self.solver.update_b(&self.b).is_ok();
        if !updated {
            return Allocation { forces: clipped, iterations: 0, solved: false };
        }
        self.solver.solve();
        let sol = &self.solver.solution;
        let ok = matches!(sol.status, SolverStatus::Solved | SolverStatus::AlmostSolved)
            && sol.x.iter().all(|v| v.is_finite());
        if !ok {
            return Allocation { forces: clipped, iterations: sol.iterations, solved: false };
        }
        let forces = Vec6::from_fn(|i, _| clamp_into(sol.x[i], lower[i], upper[i]));
        Allocation { forces, iterations: sol.iterations, solved: true }
    }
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
