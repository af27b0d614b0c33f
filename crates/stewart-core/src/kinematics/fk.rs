//! Forward kinematics: the pose that realises six measured leg lengths
//! (docs/model.md §4).
//!
//! Newton–Raphson on SE(3). The unknown is the pose; the residual is
//! `f_i = |p + R b_i − a_i| − l_i`; its derivative with respect to a
//! translation `δp` and a rotation `δθ` applied on the left
//! (`R ← exp([δθ]×) R`) is exactly the twist Jacobian `J` of the
//! kinematics module, so each step solves `J [δp; δθ] = −f`.
//!
//! Speed (nothing allocates):
//! - the LU factorisation of `J` is kept while the residual falls by at least
//!   [`REFACTOR_RATIO`] per iteration. With a kept factorisation `J₀` the step
//!   is not the plain chord step `−J₀⁻¹ f`: it is refined against the current
//!   Jacobian `J` (cheap to build from the legs just computed), twice,
//!   `x ← x − J₀⁻¹ (J x − f)`, so the step is close to the exact Newton step
//!   for the price of two triangular solves. Warm-started from a pose 1 mm /
//!   0.1° away, one factorisation and two iterations usually suffice;
//! - the orientation is carried as a quaternion that is not renormalised
//!   between iterations: the rotation matrix is built with the factor
//!   `2 / |q|²`, which is exact for any norm. Small rotation steps use the
//!   first-order update `q + ½ [0, δθ] q` (its error, O(|δθ|³), is corrected by
//!   the next iteration), large ones the exact exponential;
//! - the LU uses threshold pivoting (a row swap only when the diagonal is ten
//!   times smaller than an entry below it), so most factorisations swap no
//!   rows; the pivot ratio it reports is computed from those pivots;
//! - the legs, arms and Jacobian rows are plain arrays on the stack.
//!
//! What FK returns (checked before and after Newton, never "converged" on a
//! non-finite value):
//! - lengths must be finite, > 0 and at most [`MAX_LENGTH`]
//!   ([`FkError::InvalidLength`], before any iteration); a solve that fails
//!   on lengths of which a pair differs by more than its joints allow,
//!   `|l_i − l_j| > |a_i − a_j| + |b_i − b_j|`, says so
//!   ([`FkError::Unreachable`]; the check runs only on failure, so it costs
//!   the common case nothing);
//! - **the physical assembly mode**: six lengths are realised by several poses
//!   (e.g. the platform reflected through a planar base). FK returns the one
//!   whose platform joints' centre lies on the same side of the base joints'
//!   plane (horizontal, through their mean height) as at the neutral pose —
//!   above the base for every preset — with the platform normal (the P
//!   frame's z axis) less than 90° from the neutral pose's. A warm start that
//!   converges to another mode is retried once from the neutral pose (the
//!   reported iterations count both); when that, or a cold start, lands in
//!   another mode too, the result is [`FkError::OtherAssembly`]. The check is
//!   two dot products on the converged pose, so the common case costs nothing
//!   more.
//!
//! FK does not apply stroke limits; see [`crate::kinematics::check_stroke`].

use super::geometry::Geometry;
use super::pose::Pose;
use crate::cancel::{Cancel, Interrupted};
use crate::error::{FkError, ParameterError};
use crate::math::{Lu6, Quat, Vec3, Vec6};
use nalgebra::Quaternion;
use thiserror::Error;

/// Options of the solver.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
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

impl FkOptions {
    /// Check the options as the edges take them from users (the solver
    /// itself runs with any, and fails to converge with nonsense).
    pub fn validate(&self) -> Result<(), ParameterError> {
        let positive = |field: &str, v: f64| {
            if v.is_finite() && v > 0.0 { Ok(()) } else { Err(ParameterError::new(field, v, "must be finite and > 0")) }
        };
        positive("tolerance", self.tolerance)?;
        positive("max_pivot_ratio", self.max_pivot_ratio)?;
        positive("max_rotation_step", self.max_rotation_step)?;
        if self.max_iterations > MAX_ITERATIONS {
            return Err(ParameterError::new(
                "max_iterations",
                self.max_iterations,
                format!("must be at most {MAX_ITERATIONS} (a solve that needs more does not converge)"),
            ));
        }
        Ok(())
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
    /// indicator (use [`crate::kinematics::condition_number`] for the 2-norm
    /// value); NaN when the guess already met the tolerance (0 iterations)
    pub pivot_ratio: f64,
}

/// Residual factor below which the previous factorisation is reused (with
/// refinement against the current Jacobian).
pub const REFACTOR_RATIO: f64 = 0.02;

/// Refinement sweeps of a step computed with a kept factorisation.
const REFINEMENT_SWEEPS: usize = 2;

/// Threshold pivoting of the Jacobian's LU (see [`Lu6::refactor`]): Newton
/// needs an accurate step, not the smallest growth; the final residual is
/// always evaluated exactly.
const PIVOT_THRESHOLD: f64 = 0.1;

/// Rotation steps up to this angle [rad] use the first-order quaternion update.
const SMALL_ROTATION: f64 = 0.05;

/// Rotation matrix (as rows) of the quaternion `q`, of any non-zero norm.
#[inline(always)]
fn rotation_rows(q: &Quaternion<f64>) -> [[f64; 3]; 3] {
    let (w, x, y, z) = (q.w, q.i, q.j, q.k);
    let s = 2.0 / (w * w + x * x + y * y + z * z);
    let (xx, yy, zz) = (x * x, y * y, z * z);
    let (xy, xz, yz) = (x * y, x * z, y * z);
    let (wx, wy, wz) = (w * x, w * y, w * z);
    [
        [1.0 - s * (yy + zz), s * (xy - wz), s * (xz + wy)],
        [s * (xy + wz), 1.0 - s * (xx + zz), s * (yz - wx)],
        [s * (xz - wy), s * (yz + wx), 1.0 - s * (xx + yy)],
    ]
}

/// The longest leg length FK accepts [m]: no platform has legs this long, and
/// beyond it the f64 residual's rounding (≈ 1e-10 m at 1e6 m) approaches any
/// useful tolerance (and squares of lengths near 1e154 m overflow).
pub const MAX_LENGTH: f64 = 1e6;

/// Solve FK for `lengths` [m], starting at `guess` (warm start) or the
/// geometry's neutral pose (cold start). The solution is the physical
/// assembly (see the module docs): a warm start that lands in another mode is
/// retried from the neutral pose.
pub fn forward_kinematics(
    geometry: &Geometry,
    lengths: &Vec6,
    guess: Option<&Pose>,
    options: &FkOptions,
) -> Result<FkSolution, FkError> {
    for leg in 0..6 {
        let value = lengths[leg];
        if !(value.is_finite() && value > 0.0 && value <= MAX_LENGTH) {
            return Err(FkError::InvalidLength { leg, value });
        }
    }
    let start = guess.unwrap_or(geometry.neutral());
    if !start.is_finite() {
        return Err(FkError::InvalidGuess);
    }
    let l = [lengths[0], lengths[1], lengths[2], lengths[3], lengths[4], lengths[5]];
    // a failure on lengths no pose realises says so (checked only on failure: free on the common case)
    let (first, rows) =
        newton(geometry, &l, start, options).map_err(|e| check_reach(geometry, lengths).err().unwrap_or(e))?;
    let side = geometry.assembly_side();
    let mode = side.mode(&first.pose.position, &rows);
    if side.physical(mode) {
        return Ok(first);
    }
    if guess.is_none_or(|g| g == geometry.neutral()) {
        return Err(FkError::OtherAssembly { iterations: first.iterations, height: mode.0 });
    }
    // the warm start led to another assembly: retry from the neutral pose
    let (retry, rows) = newton(geometry, &l, geometry.neutral(), options).map_err(|e| e.after(first.iterations))?;
    let mode = side.mode(&retry.pose.position, &rows);
    let iterations = first.iterations + retry.iterations;
    if side.physical(mode) {
        Ok(FkSolution { iterations, ..retry })
    } else {
        Err(FkError::OtherAssembly { iterations, height: mode.0 })
    }
}

/// Whether `pose` is in `geometry`'s physical assembly mode, the one
/// [`forward_kinematics`] returns (docs/model.md §4): `Ok` with the height
/// [m] of the platform joints' centre above the base joints' plane, or `Err`
/// with that height when the pose is on the other side of the plane or its
/// platform is tilted 90° or more from the neutral pose's.
pub fn physical_assembly(geometry: &Geometry, pose: &Pose) -> Result<f64, f64> {
    let side = geometry.assembly_side();
    let mode = side.mode(&pose.position, &rotation_rows(pose.orientation.quaternion()));
    if side.physical(mode) { Ok(mode.0) } else { Err(mode.0) }
}

/// Reject lengths no pose realises at once: the legs `i`, `j` join points
/// `|a_i − a_j|` apart on the base and `|b_i − b_j|` apart on the platform,
/// so `|l_i − l_j| ≤ |a_i − a_j| + |b_i − b_j|` (triangle inequality).
fn check_reach(geometry: &Geometry, lengths: &Vec6) -> Result<(), FkError> {
    let (a, b) = (geometry.base_joints(), geometry.platform_joints());
    for i in 0..6 {
        for j in i + 1..6 {
            let difference = (lengths[i] - lengths[j]).abs();
            let (da2, db2) = ((a[i] - a[j]).norm_squared(), (b[i] - b[j]).norm_squared());
            // (d_a + d_b)² ≥ d_a² + d_b²: most length sets pass without a root
            if difference * difference <= da2 + db2 {
                continue;
            }
            let reach = da2.sqrt() + db2.sqrt();
            if difference > reach {
                return Err(FkError::Unreachable { legs: [i, j], difference, reach });
            }
        }
    }
    Ok(())
}

/// Which side of the base joints' plane the physical assembly is on; a
/// property of the geometry, computed once when it is built.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct AssemblySide {
    /// height of the base joints' plane [m]: the mean height of the `a_i` in W
    base_z: f64,
    /// centre of the platform joints, in P [m]
    b_mean: Vec3,
    /// the neutral pose's platform joints' centre is above the plane (or in it)
    up: bool,
    /// the neutral pose's platform normal (the P frame's z axis), in W
    normal: Vec3,
}

impl AssemblySide {
    /// A placeholder until the geometry's neutral pose is known.
    pub(crate) const UNSET: Self =
        Self { base_z: 0.0, b_mean: Vec3::new(0.0, 0.0, 0.0), up: true, normal: Vec3::new(0.0, 0.0, 1.0) };

    pub(crate) fn of(geometry: &Geometry) -> Self {
        let a = geometry.base_joints();
        let b = geometry.platform_joints();
        let base_z = (a[0].z + a[1].z + a[2].z + a[3].z + a[4].z + a[5].z) / 6.0;
        let b_mean = (b[0] + b[1] + b[2] + b[3] + b[4] + b[5]) / 6.0;
        let n = geometry.neutral();
        let r = rotation_rows(n.orientation.quaternion());
        let mut side = Self { base_z, b_mean, up: true, normal: Vec3::z() };
        side.up = side.mode(&n.position, &r).0 >= 0.0;
        side.normal = Vec3::new(r[0][2], r[1][2], r[2][2]);
        side
    }

    /// Height [m] of the platform joints' centre above the plane, and the
    /// cosine of the platform normal's angle to the neutral one, at the pose
    /// of position `p` and rotation rows `r`.
    fn mode(&self, p: &Vec3, r: &[[f64; 3]; 3]) -> (f64, f64) {
        let (m, n) = (&self.b_mean, &self.normal);
        let height = p.z + (r[2][0] * m.x + r[2][1] * m.y + r[2][2] * m.z) - self.base_z;
        (height, r[0][2] * n.x + r[1][2] * n.y + r[2][2] * n.z)
    }

    /// `height` [m] of the platform joints' centre above the plane is on the
    /// physical side, and the platform normal `tilt` (the dot product of the
    /// pose's and the neutral pose's) is within 90° of the neutral one
    fn physical(&self, (height, tilt): (f64, f64)) -> bool {
        tilt > 0.0 && if self.up { height > 0.0 } else { height < 0.0 }
    }
}

impl FkError {
    /// The same failure, counting `earlier` iterations of a first attempt.
    fn after(self, earlier: u32) -> Self {
        match self {
            Self::NotConverged { iterations, residual } => {
                Self::NotConverged { iterations: iterations + earlier, residual }
            }
            Self::Singular { iterations, condition } => Self::Singular { iterations: iterations + earlier, condition },
            e => e,
        }
    }
}

/// Newton from `start`; the solution and its rotation matrix (rows).
#[inline(always)]
fn newton(
    geometry: &Geometry,
    l: &[f64; 6],
    start: &Pose,
    options: &FkOptions,
) -> Result<(FkSolution, [[f64; 3]; 3]), FkError> {
    let a = geometry.base_joints();
    let b = geometry.platform_joints();
    let mut p = start.position;
    let mut q: Quaternion<f64> = *start.orientation.quaternion();

    let mut lu = Lu6::identity();
    let mut have_lu = false;
    let mut pivot_ratio = f64::NAN;
    let mut last_residual = f64::INFINITY;
    let mut iterations = 0;
    loop {
        // residual at the current pose; arms R b_i and legs kept for the Jacobian
        let r = rotation_rows(&q);
        let mut f = [0.0; 6];
        let mut norms = [0.0; 6];
        let mut arms = [[0.0; 3]; 6];
        let mut legs = [[0.0; 3]; 6];
        let mut residual = 0.0_f64;
        for i in 0..6 {
            let bi = &b[i];
            let arm = [
                r[0][0] * bi.x + r[0][1] * bi.y + r[0][2] * bi.z,
                r[1][0] * bi.x + r[1][1] * bi.y + r[1][2] * bi.z,
                r[2][0] * bi.x + r[2][1] * bi.y + r[2][2] * bi.z,
            ];
            let leg = [p.x + arm[0] - a[i].x, p.y + arm[1] - a[i].y, p.z + arm[2] - a[i].z];
            let n = (leg[0] * leg[0] + leg[1] * leg[1] + leg[2] * leg[2]).sqrt();
            norms[i] = n;
            f[i] = n - l[i];
            // NaN (a NaN pose) is skipped by max: the pose is checked at convergence
            residual = residual.max(f[i].abs());
            arms[i] = arm;
            legs[i] = leg;
        }
        if !residual.is_finite() {
            return Err(FkError::NotConverged { iterations, residual });
        }
        if residual <= options.tolerance {
            let pose = Pose::new(p, Quat::new_normalize(q));
            if !pose.is_finite() {
                return Err(FkError::NotConverged { iterations, residual: f64::NAN });
            }
            return Ok((FkSolution { pose, iterations, residual, pivot_ratio }, r));
        }
        if iterations >= options.max_iterations {
            return Err(FkError::NotConverged { iterations, residual });
        }

        // Jacobian rows [u_iᵀ, ((R b_i) × u_i)ᵀ] at the current pose
        let mut jac = [[0.0; 6]; 6];
        for i in 0..6 {
            let s = 1.0 / norms[i];
            let u = [legs[i][0] * s, legs[i][1] * s, legs[i][2] * s];
            let m = &arms[i];
            jac[i] =
                [u[0], u[1], u[2], m[1] * u[2] - m[2] * u[1], m[2] * u[0] - m[0] * u[2], m[0] * u[1] - m[1] * u[0]];
        }
        let refactor = !have_lu || residual > REFACTOR_RATIO * last_residual;
        if refactor {
            if !lu.refactor(&jac, PIVOT_THRESHOLD) {
                return Err(FkError::Singular { iterations, condition: f64::INFINITY });
            }
            pivot_ratio = lu.pivot_ratio();
            if pivot_ratio.is_nan() || pivot_ratio >= options.max_pivot_ratio {
                return Err(FkError::Singular { iterations, condition: pivot_ratio });
            }
            have_lu = true;
        }
        last_residual = residual;

        // x solves J x = f; the step is −x
        let mut x = lu.solve_array(&f);
        if !refactor {
            for _ in 0..REFINEMENT_SWEEPS {
                let mut lin = [0.0; 6];
                for i in 0..6 {
                    let ji = &jac[i];
                    lin[i] = ((ji[0] * x[0] + ji[1] * x[1]) + (ji[2] * x[2] + ji[3] * x[3]))
                        + (ji[4] * x[4] + ji[5] * x[5])
                        - f[i];
                }
                let dx = lu.solve_array(&lin);
                for k in 0..6 {
                    x[k] -= dx[k];
                }
            }
        }
        let mut dp = Vec3::new(-x[0], -x[1], -x[2]);
        let mut dtheta = Vec3::new(-x[3], -x[4], -x[5]);
        let angle = dtheta.norm();
        if angle > options.max_rotation_step {
            let s = options.max_rotation_step / angle;
            dtheta *= s;
            dp *= s;
            // a clipped step is not a Newton step: refactor next time
            have_lu = false;
        }
        p += dp;
        q = if angle > SMALL_ROTATION {
            (Quat::from_scaled_axis(dtheta) * Quat::new_normalize(q)).into_inner()
        } else {
            q + Quaternion::new(0.0, 0.5 * dtheta.x, 0.5 * dtheta.y, 0.5 * dtheta.z) * q
        };
        iterations += 1;
    }
}

/// The largest `max_iterations` [`FkOptions::validate`] accepts: a solve
/// that has not converged in this many Newton updates (each ~0.2 µs; a
/// converging one needs fewer than 20) will not, and the cap keeps one
/// solve under a few milliseconds so a batch can be stopped between rows.
pub const MAX_ITERATIONS: u32 = 10_000;

/// Rows between two checks of the [`Cancel`] hook of a batch (at most
/// ~30 ms of work at [`MAX_ITERATIONS`], ~10 µs for converging rows).
const ROWS_PER_CHECK: usize = 16;

/// A batch of forward kinematics stopped without results.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum FkBatchError {
    /// options that [`FkOptions::validate`] refuses
    #[error(transparent)]
    Parameter(#[from] ParameterError),
    /// The caller's [`Cancel`] hook asked to stop.
    #[error(transparent)]
    Interrupted(#[from] Interrupted),
}

/// Forward kinematics of many rows of leg lengths [m], one result per row.
/// Row k starts from `guess` (default: the neutral pose), or, with
/// `warm_start` (for the samples of a trajectory), from the last converged
/// solution of rows 0..k while there is one. A failed row does not stop
/// the others. Options [`FkOptions::validate`] refuses are refused;
/// `cancel` is checked every few rows, and a stop returns no rows.
pub fn forward_kinematics_many(
    geometry: &Geometry,
    rows: impl IntoIterator<Item = Vec6>,
    guess: Option<&Pose>,
    warm_start: bool,
    options: &FkOptions,
    cancel: &Cancel,
) -> Result<Vec<Result<FkSolution, FkError>>, FkBatchError> {
    options.validate()?;
    let mut from = *guess.unwrap_or(geometry.neutral());
    let mut out = Vec::new();
    for (k, lengths) in rows.into_iter().enumerate() {
        if k % ROWS_PER_CHECK == 0 {
            cancel.check()?;
        }
        let solution = forward_kinematics(geometry, &lengths, Some(&from), options);
        if let (true, Ok(s)) = (warm_start, &solution) {
            from = s.pose;
        }
        out.push(solution);
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kinematics::leg_lengths;
    use crate::math::so3_exp;

    #[test]
    fn many_rows_warm_start_from_the_last_solution() {
        let g = Geometry::davliakos2008();
        let o = FkOptions::default();
        let poses: Vec<Pose> = (0..5)
            .map(|k| {
                let t = 0.02 * k as f64;
                Pose::new(g.neutral().position + Vec3::new(t, -t, 0.5 * t), so3_exp(&Vec3::new(t, 0.5 * t, -t)))
            })
            .collect();
        let mut rows: Vec<Vec6> = poses.iter().map(|p| leg_lengths(&g, p)).collect();
        rows[2][3] = f64::NAN;
        let warm = forward_kinematics_many(&g, rows.iter().copied(), None, true, &o, &Cancel::never()).unwrap();
        let cold = forward_kinematics_many(&g, rows.iter().copied(), None, false, &o, &Cancel::never()).unwrap();
        assert!(matches!(warm[2], Err(FkError::InvalidLength { leg: 3, .. })));
        // the same pose by the same iterations (the pivot ratio may be NaN)
        let same =
            |a: &FkSolution, b: &FkSolution| (a.pose, a.iterations, a.residual) == (b.pose, b.iterations, b.residual);
        // row 3 warm-starts from row 1's solution, as a loop over the rows would
        let from_row_1 = forward_kinematics(&g, &rows[3], Some(&warm[1].as_ref().unwrap().pose), &o).unwrap();
        assert!(same(warm[3].as_ref().unwrap(), &from_row_1));
        for k in [0, 1, 3, 4] {
            let (w, c) = (warm[k].as_ref().unwrap(), cold[k].as_ref().unwrap());
            assert!((w.pose.position - poses[k].position).norm() < 1e-9, "row {k}");
            assert!(same(c, &forward_kinematics(&g, &rows[k], Some(g.neutral()), &o).unwrap()), "row {k}");
        }
    }

    #[test]
    fn a_batch_stops_when_asked_and_refuses_an_absurd_iteration_cap() {
        let g = Geometry::davliakos2008();
        let o = FkOptions::default();
        // 100,000 cold starts of a few Newton iterations each: far more than two polling budgets of work
        let rows: Vec<Vec6> = (0..100_000)
            .map(|k| {
                let t = 0.01 * (k % 7) as f64;
                leg_lengths(
                    &g,
                    &Pose::new(g.neutral().position + Vec3::new(t, -t, t), so3_exp(&Vec3::new(0.0, t, 0.0))),
                )
            })
            .collect();
        let stop = || true;
        let e = forward_kinematics_many(&g, rows.iter().copied(), None, false, &o, &Cancel::new(&stop)).unwrap_err();
        assert_eq!(e, FkBatchError::Interrupted(Interrupted));
        let calls = std::cell::Cell::new(0);
        let third = || {
            calls.set(calls.get() + 1);
            calls.get() == 3
        };
        let e = forward_kinematics_many(&g, rows.iter().copied(), None, false, &o, &Cancel::new(&third)).unwrap_err();
        assert_eq!((e, calls.get()), (FkBatchError::Interrupted(Interrupted), 3));
        let absurd = FkOptions { max_iterations: u32::MAX, ..o };
        let e = forward_kinematics_many(&g, rows.iter().copied(), None, true, &absurd, &Cancel::never()).unwrap_err();
        assert!(matches!(&e, FkBatchError::Parameter(p) if p.field == "max_iterations"), "{e:?}");
        let capped = FkOptions { max_iterations: MAX_ITERATIONS, ..o };
        let never = || false;
        let some = forward_kinematics_many(&g, rows[..50].iter().copied(), None, false, &capped, &Cancel::new(&never));
        assert!(some.unwrap().iter().all(|r| r.is_ok()));
    }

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
