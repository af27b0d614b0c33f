//! Parameter identification as constrained least squares, solved with
//! Clarabel.
//!
//! Every fit here is linear in its parameters `x` (for fixed nonlinear
//! shape parameters), so it is the quadratic programme
//!
//! ```text
//! minimise   ½ ‖A x − y‖²  =  ½ xᵀ (AᵀA) x − (Aᵀy)ᵀ x + const
//! subject to lower ≤ x ≤ upper          (physically signed parameters)
//! ```
//!
//! solved after scaling each column of `A` and `y` to unit norm
//! ([`constrained_least_squares`]).
//!
//! - **Valve** ([Bose] §V–VI, eq. 10c–10d, 17; docs/model.md §6.3). With equal
//!   pressure drops in the two metered ports, a catalogue point (total drop
//!   `Δp_v`, command `e`, flow `Q`) obeys
//!   `Q = (c_v (|e| − e0)⁺ + 2 c_l) √(Δp_v / 2)`: the metered pair plus the
//!   leakage of the other pair, the supply flow of eq. 10c. Unknowns
//!   `c_v ≥ 0`, `c_l ≥ 0`; or, as [Bose] does, `c_l` tied to `c_v` by the
//!   leakage fraction `f`, `c_l = f c_v (e_max − e0) / (2 (1 − f))`, leaving
//!   `c_v` alone. [Bose] minimises `Σ (Q_graph − Q_calc)²` over a grid of
//!   `c_v`; the QP finds the same minimum exactly.
//! - **Friction** ([D&P] eq. 6–8, Fig. 6; docs/model.md §7). Per side of motion
//!   (extension `l̇ > 0`, retraction `l̇ < 0`), the regularised Stribeck
//!   curve `F = b l̇ + (Fc + (Fs − Fc) e^(−(l̇/v_s)²)) tanh(l̇/v_ε)` is linear
//!   in `(b, Fc, Fs − Fc)`, all constrained `≥ 0` (so the force opposes the
//!   motion and `Fs ≥ Fc`). The Stribeck speed `v_s` (shared by both sides,
//!   as in [`Friction`]) is found by a one-dimensional search over the
//!   residual of the inner QPs (variable projection): a log-spaced scan,
//!   then golden-section refinement. `v_ε` is a regularisation, not a
//!   physical parameter, and is given.
//!
//! CSV readers for both data sets are at the end; their errors carry the
//! line and column.

use super::M3S_PER_LPM;
use crate::cancel::{Cancel, Interrupted};
use crate::error::{DataError, ParameterError, finite, positive};
use crate::hydraulics::{Friction, FrictionModel, FrictionSide, ProportionalValve};
use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSettingsBuilder, DefaultSolver, IPSolver, SolverStatus, SupportedConeT};
use nalgebra::DMatrix;
use serde::Serialize;
use thiserror::Error;

/// An identification failed.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum IdentifyError {
    #[error(transparent)]
    Parameter(#[from] ParameterError),
    /// Fewer data than parameters.
    #[error("{what}: {got} usable data points, need at least {needed}")]
    TooFewData { what: String, needed: usize, got: usize },
    /// Too few distinct values of a regressor (speeds, command openings)
    /// for the parameters fitted: the data cannot determine them.
    #[error("{what}: {got} distinct values, need at least {needed} to fit {parameters}")]
    TooFewDistinct { what: String, needed: usize, got: usize, parameters: String },
    /// The normal equations are rank-deficient: two or more parameters have
    /// (nearly) proportional regressors, so the data cannot tell them apart.
    #[error(
        "{what}: the data cannot tell {parameters} apart (rank-deficient normal equations: smallest eigenvalue {min_eigenvalue:.1e} of the column-normalised A^T A, below {MIN_GRAM_EIGENVALUE:.0e})"
    )]
    RankDeficient { what: String, parameters: String, min_eigenvalue: f64 },
    /// A result overflowed (or lost all precision): the data's magnitudes
    /// are beyond what the fit can represent.
    #[error("{what}: {quantity} is not finite ({value}); the data's magnitudes overflow the arithmetic of the fit")]
    NonFinite { what: String, quantity: String, value: f64 },
    /// The QP solver did not reach a solution.
    #[error("least-squares solver stopped with status {status}")]
    Solver { status: String },
    /// A data file is malformed.
    #[error(transparent)]
    Data(#[from] DataError),
    /// The caller's [`Cancel`] hook asked to stop.
    #[error(transparent)]
    Interrupted(#[from] Interrupted),
}

// ---------------------------------------------------------------------------
// the solver

/// Below this smallest eigenvalue of the column-normalised `AᵀA` (1 for
/// orthogonal regressors, 0 for proportional ones) the normal equations
/// are taken as rank-deficient: the standard errors would exceed the
/// parameters by ~10⁵ for any noise.
pub const MIN_GRAM_EIGENVALUE: f64 = 1e-10;

/// Data rows between two checks of the [`Cancel`] hook in a pass over the
/// data (the passes over whole columns check once each).
const ROWS_PER_CHECK: usize = 4096;

/// Solution of a constrained least-squares problem.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct LsqSolution {
    /// the parameters, clamped to their bounds
    pub x: Vec<f64>,
    /// root-mean-square residual `√(‖A x − y‖² / m)`
    pub residual_rms: f64,
    /// largest |residual|
    pub residual_max: f64,
    /// which parameters sit on a bound (within 1e-7 of the scaled range),
    /// or have an all-zero column (fixed at the bound nearest zero)
    pub at_bound: Vec<bool>,
    /// standard errors `√diag(σ² (AᵀA)⁻¹)`, `σ² = ‖r‖²/(m − n)`, from the
    /// unconstrained linearisation; NaN (unknown) for a parameter on a
    /// bound, when m ≤ n, or when the normal equations are rank-deficient
    pub std_errors: Vec<f64>,
    /// smallest eigenvalue of the column-normalised `AᵀA` over the columns
    /// that are not all zero (1 when there is none); below
    /// [`MIN_GRAM_EIGENVALUE`] the data do not determine the parameters
    pub min_gram_eigenvalue: f64,
    /// interior-point iterations
    pub iterations: u32,
}

/// The Euclidean norm of `values` without overflow or underflow: the
/// largest magnitude is factored out first.
fn norm(values: impl Iterator<Item = f64> + Clone) -> f64 {
    let big = values.clone().fold(0.0f64, |m, v| m.max(v.abs()));
    if big == 0.0 || !big.is_finite() {
        return big;
    }
    big * values.map(|v| (v / big) * (v / big)).sum::<f64>().sqrt()
}

/// RMS and largest magnitude of `residuals`, without overflow.
fn rms_and_max(residuals: &[f64]) -> (f64, f64) {
    let n = residuals.len().max(1) as f64;
    let max = residuals.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    (norm(residuals.iter().copied()) / n.sqrt(), max)
}

/// A scaled bound beyond this is far from the data's own fit (the scaled
/// columns and data have unit norm).
const FAR_BOUND: f64 = 1e3;

/// Clarabel on `minimise ½ zᵀ P z + qᵀ z` subject to the bound rows
/// `sign · z_c ≤ b`: the solution and the iterations it took.
fn solve_scaled(
    p: &CscMatrix<f64>,
    q: &[f64],
    k: usize,
    rows: &[(usize, f64, f64)],
) -> Result<(Vec<f64>, u32), IdentifyError> {
    let nr = rows.len();
    let mut colptr = vec![0usize];
    let mut rowval = Vec::new();
    let mut nzval = Vec::new();
    for c in 0..k {
        for (r, row) in rows.iter().enumerate() {
            if row.0 == c {
                rowval.push(r);
                nzval.push(row.1);
            }
        }
        colptr.push(rowval.len());
    }
    let amat = CscMatrix::new(nr, k, colptr, rowval, nzval);
    let b: Vec<f64> = rows.iter().map(|r| r.2).collect();
    let cones = if nr > 0 { vec![SupportedConeT::NonnegativeConeT(nr)] } else { vec![] };
    let settings = DefaultSettingsBuilder::default()
        .verbose(false)
        .tol_gap_abs(1e-12)
        .tol_gap_rel(1e-12)
        .tol_feas(1e-12)
        .max_iter(200)
        .build()
        .map_err(|e| IdentifyError::Solver { status: format!("{e:?}") })?;
    let mut solver = DefaultSolver::new(p, q, &amat, &b, &cones, settings)
        .map_err(|e| IdentifyError::Solver { status: format!("{e:?}") })?;
    solver.solve();
    let status = solver.solution.status;
    if !matches!(status, SolverStatus::Solved | SolverStatus::AlmostSolved) {
        return Err(IdentifyError::Solver { status: format!("{status:?}") });
    }
    Ok((solver.solution.x.clone(), solver.solution.iterations))
}

/// `minimise ½‖A x − y‖²` subject to `lower ≤ x ≤ upper` with Clarabel.
/// `a` holds the `m × n` matrix row by row; infinite bounds are absent.
/// Columns of `A` that are entirely zero fix their parameter at the bound
/// nearest zero. Each parameter is measured from the point of its range
/// nearest zero (a lower bound of 1 m³/s far above the data's own fit is
/// then the origin, not a bound the solver must reach from afar), and the
/// columns and the data so shifted are scaled to unit norm (without
/// overflow) before the solve, so data and bounds of any finite magnitude
/// can be fitted; a result that still overflows is
/// [`IdentifyError::NonFinite`].
/// `cancel` is checked between the passes over the data.
pub fn constrained_least_squares(
    a: &[f64],
    n: usize,
    y: &[f64],
    lower: &[f64],
    upper: &[f64],
    cancel: &Cancel,
) -> Result<LsqSolution, IdentifyError> {
    let m = y.len();
    if n == 0 || a.len() != m * n || lower.len() != n || upper.len() != n {
        return Err(ParameterError::new("a", a.len(), format!("expected {m} x {n} entries and {n} bounds each")).into());
    }
    for (k, v) in a.iter().chain(y.iter()).enumerate() {
        // the name is formatted only for the value at fault: this pass runs over every datum
        if !v.is_finite() {
            return Err(ParameterError::new(format!("data[{k}]"), v, "must be finite").into());
        }
    }
    for j in 0..n {
        if lower[j].is_nan() || upper[j].is_nan() || lower[j] > upper[j] {
            return Err(
                ParameterError::new(format!("bounds[{j}]"), format!("[{}, {}]", lower[j], upper[j]), "empty").into()
            );
        }
    }
    if m < n {
        return Err(IdentifyError::TooFewData { what: "least squares".into(), needed: n, got: m });
    }
    let non_finite = |quantity: &str, value: f64| IdentifyError::NonFinite {
        what: "least squares".into(),
        quantity: quantity.into(),
        value,
    };
    // scale the columns and the data to unit norm
    let col = |j: usize| (0..m).map(move |i| a[i * n + j]);
    let mut d = Vec::with_capacity(n);
    for j in 0..n {
        cancel.check()?;
        d.push(norm(col(j)));
    }
    let live: Vec<usize> = (0..n).filter(|&j| d[j] > 0.0).collect();
    let k = live.len();
    // the origin of each parameter: its range's point nearest zero (a zero
    // column's parameter stays there)
    let x0: Vec<f64> = (0..n).map(|j| 0.0f64.clamp(lower[j], upper[j])).collect();
    let mut x = x0.clone();
    let fixed_part: Vec<f64> = (0..m).map(|i| (0..n).map(|j| a[i * n + j] * x0[j]).sum()).collect();
    let data_left = (0..m).map(|i| y[i] - fixed_part[i]);
    if let Some(v) = data_left.clone().find(|v| !v.is_finite()) {
        return Err(non_finite("the data less the bounds' share", v));
    }
    let sy = norm(data_left).max(1e-300);
    let scaled = |i: usize, c: usize| a[i * n + live[c]] / d[live[c]];
    // the normalised AᵀA (dense, k ≤ n), its conditioning and its inverse
    let mut gram = DMatrix::zeros(k, k);
    for c in 0..k {
        for r in 0..=c {
            cancel.check()?;
            let v = (0..m).map(|i| scaled(i, r) * scaled(i, c)).sum::<f64>();
            gram[(r, c)] = v;
            gram[(c, r)] = v;
        }
    }
    let min_gram_eigenvalue =
        if k > 0 { gram.clone().symmetric_eigenvalues().iter().copied().fold(f64::INFINITY, f64::min) } else { 1.0 };
    let mut iterations = 0;
    if k > 0 {
        let ys: Vec<f64> = (0..m).map(|i| (y[i] - fixed_part[i]) / sy).collect();
        // P = AᵀA upper triangle, column by column, dense pattern
        let mut colptr = vec![0usize];
        let mut rowval = Vec::new();
        let mut nzval = Vec::new();
        for c in 0..k {
            for r in 0..=c {
                rowval.push(r);
                nzval.push(gram[(r, c)]);
            }
            colptr.push(rowval.len());
        }
        let p = CscMatrix::new(k, k, colptr, rowval, nzval);
        let mut q = Vec::with_capacity(k);
        for c in 0..k {
            cancel.check()?;
            q.push(-(0..m).map(|i| scaled(i, c) * ys[i]).sum::<f64>());
        }
        // bounds as rows of A x + s = b, s ≥ 0, in the scaled parameters
        let mut rows: Vec<(usize, f64, f64)> = Vec::new();
        for (c, &j) in live.iter().enumerate() {
            let (lo, hi) = (-(lower[j] - x0[j]) * (d[j] / sy), (upper[j] - x0[j]) * (d[j] / sy));
            if lo.is_finite() {
                rows.push((c, -1.0, lo));
            }
            if hi.is_finite() {
                rows.push((c, 1.0, hi));
            }
        }
        // A bound far beyond the data's scale (unit, once scaled) stalls the
        // interior point, which must keep its slack in range: solve without
        // the far bounds first, and with them only if that answer breaks one.
        let (near, far): (Vec<_>, Vec<_>) = rows.iter().copied().partition(|r| r.2.abs() <= FAR_BOUND);
        let mut solved = solve_scaled(&p, &q, k, &near)?;
        // the near bounds hold already (to the solver's tolerance): only a far one may be broken
        if far.iter().any(|&(c, sign, b)| sign * solved.0[c] > b) {
            solved = solve_scaled(&p, &q, k, &rows)?;
        }
        let (z, its) = solved;
        iterations = its;
        for (c, &j) in live.iter().enumerate() {
            x[j] = (x0[j] + z[c] * (sy / d[j])).clamp(lower[j], upper[j]);
            if !x[j].is_finite() {
                return Err(non_finite(&format!("x[{j}]"), x[j]));
            }
        }
    }
    // bound activity (an interior-point solution sits just inside: snap it), residuals and standard errors
    let at_bound: Vec<bool> = (0..n)
        .map(|j| {
            let tol = 1e-7 * (sy / d[j].max(1e-300));
            let hit = d[j] == 0.0 || (x[j] - lower[j]).abs() <= tol || (upper[j] - x[j]).abs() <= tol;
            if hit && d[j] > 0.0 {
                x[j] = if (x[j] - lower[j]).abs() <= (upper[j] - x[j]).abs() { lower[j] } else { upper[j] };
            }
            hit
        })
        .collect();
    cancel.check()?;
    let r: Vec<f64> = (0..m).map(|i| (0..n).map(|j| a[i * n + j] * x[j]).sum::<f64>() - y[i]).collect();
    let (residual_rms, residual_max) = rms_and_max(&r);
    if !(residual_rms.is_finite() && residual_max.is_finite()) {
        return Err(non_finite("the residual", residual_max));
    }
    let mut std_errors = vec![f64::NAN; n];
    if m > n
        && k > 0
        && min_gram_eigenvalue >= MIN_GRAM_EIGENVALUE
        && let Some(inv) = gram.try_inverse()
    {
        // σ² in units of sy², so that large data do not overflow it
        let s2 = (residual_rms / sy).powi(2) * (m as f64 / (m - n) as f64);
        for (c, &j) in live.iter().enumerate() {
            if !at_bound[j] {
                std_errors[j] = (s2 * inv[(c, c)]).max(0.0).sqrt() * (sy / d[j]);
            }
        }
    }
    Ok(LsqSolution { x, residual_rms, residual_max, at_bound, std_errors, min_gram_eigenvalue, iterations })
}

// ---------------------------------------------------------------------------
// valve

/// One catalogue point of a proportional valve.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct ValvePoint {
    /// total pressure drop across the two metered ports `Δp_v` [Pa]
    pub pressure_drop: f64,
    /// command signal `e` [V] (its magnitude is used)
    pub command: f64,
    /// flow magnitude `Q` [m³/s]
    pub flow: f64,
}

/// How the leakage coefficient is found.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub enum LeakageModel {
    /// fit `c_l ≥ 0` with `c_v`
    Free,
    /// tie `c_l` to `c_v` by the leakage fraction of rated flow ([Bose] eq. 17)
    Fraction(f64),
}

/// The largest lower bound on a valve's flow coefficient `c_v` a fit takes
/// [m³/(s V √Pa)]: about a thousand times the largest valves made (10,000
/// L/min at 10 V and 70 bar is 1e-5). A lower bound forces the fit up to
/// it, and beyond this the fitted flows and their residuals leave any
/// physical range (at 1e300 they overflow in L/min).
pub const MAX_FLOW_COEFFICIENT_MIN: f64 = 1e-2;

/// Options of [`identify_valve`].
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct ValveFitOptions {
    /// dead band `e0` [V]
    pub dead_band: f64,
    /// rated command `e_max` [V]
    pub max_command: f64,
    pub leakage: LeakageModel,
    /// bounds on `c_v` [m³/(s V √Pa)]; `[0, ∞)` by default ([Bose]'s grid
    /// spans 0.1–0.35 L/min/V/√bar)
    pub flow_coefficient_bounds: [f64; 2],
}

impl Default for ValveFitOptions {
    /// [Bose]'s valve: `e0 = 0.5 V`, `e_max = 10 V`, free leakage.
    fn default() -> Self {
        Self {
            dead_band: 0.5,
            max_command: 10.0,
            leakage: LeakageModel::Free,
            flow_coefficient_bounds: [0.0, f64::INFINITY],
        }
    }
}

/// Result of [`identify_valve`].
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ValveFit {
    /// `c_v` [m³/(s V √Pa)]
    pub flow_coefficient: f64,
    /// `c_l` [m³/(s √Pa)]
    pub leakage_coefficient: f64,
    /// standard errors of `c_v` and `c_l`; a tied `c_l` has `κ` times that
    /// of `c_v`; NaN (unknown) for a coefficient on its bound or when there
    /// are no more points than parameters
    pub flow_coefficient_std: f64,
    pub leakage_coefficient_std: f64,
    /// the leakage fraction of rated flow these imply, `2 c_l / (c_v (e_max − e0) + 2 c_l)`
    pub leakage_fraction: f64,
    /// RMS and largest residual of the returned coefficients [m³/s]
    pub residual_rms: f64,
    pub residual_max: f64,
    /// the model's flow at each point [m³/s]
    pub predicted: Vec<f64>,
    pub dead_band: f64,
    pub max_command: f64,
}

impl ValveFit {
    /// `template` with the identified coefficients.
    pub fn valve(&self, template: &ProportionalValve) -> ProportionalValve {
        ProportionalValve {
            flow_coefficient: self.flow_coefficient,
            leakage_coefficient: self.leakage_coefficient,
            dead_band: self.dead_band,
            max_command: self.max_command,
            ..*template
        }
    }
}

/// The catalogue flow of [Bose] eq. 17 [m³/s]: `(c_v (|e| − e0)⁺ + 2 c_l) √(Δp_v / 2)`.
pub fn valve_catalogue_flow(
    flow_coefficient: f64,
    leakage_coefficient: f64,
    dead_band: f64,
    point: &ValvePoint,
) -> f64 {
    let x = (0.5 * point.pressure_drop.max(0.0)).sqrt();
    (flow_coefficient * (point.command.abs() - dead_band).max(0.0) + 2.0 * leakage_coefficient) * x
}

/// How many distinct values `values` holds, counted up to `cap` (one pass,
/// no sort: the data may be millions of rows).
fn distinct(values: impl Iterator<Item = f64>, cap: usize) -> usize {
    let mut seen: Vec<f64> = Vec::with_capacity(cap);
    for v in values {
        if !seen.contains(&v) {
            seen.push(v);
            if seen.len() >= cap {
                break;
            }
        }
    }
    seen.len()
}

/// Refuse a result of a fit (`what`) that is not finite.
fn check_finite(what: &str, quantities: &[(&str, f64)]) -> Result<(), IdentifyError> {
    match quantities.iter().find(|(_, v)| !v.is_finite()) {
        Some((q, v)) => Err(IdentifyError::NonFinite { what: what.into(), quantity: (*q).into(), value: *v }),
        None => Ok(()),
    }
}

/// Refuse a standard error that overflowed (NaN, unknown, is allowed).
fn check_std(what: &str, quantities: &[(&str, f64)]) -> Result<(), IdentifyError> {
    match quantities.iter().find(|(_, v)| v.is_infinite()) {
        Some((q, v)) => Err(IdentifyError::NonFinite { what: what.into(), quantity: (*q).into(), value: *v }),
        None => Ok(()),
    }
}

/// Fit `c_v` (and `c_l`) to catalogue points (module docs). Degenerate data
/// are refused: with free leakage, points at fewer than two distinct
/// openings `(|e| − e0)⁺` ([`IdentifyError::TooFewDistinct`]); with tied
/// leakage, no point that involves `c_v`. The residuals are those of the
/// returned coefficients; a standard error that cannot be estimated (a
/// coefficient on its bound, as many points as parameters) is NaN.
/// `cancel` is checked between the passes over the data.
pub fn identify_valve(
    points: &[ValvePoint],
    options: &ValveFitOptions,
    cancel: &Cancel,
) -> Result<ValveFit, IdentifyError> {
    let e0 = options.dead_band;
    let emax = options.max_command;
    if !(e0.is_finite() && e0 >= 0.0) {
        return Err(ParameterError::new("dead_band", e0, "must be finite and >= 0").into());
    }
    positive("max_command", emax)?;
    if e0 >= emax {
        return Err(ParameterError::new("dead_band", e0, format!("must be below max_command = {emax}")).into());
    }
    let [lo, hi] = options.flow_coefficient_bounds;
    if lo.is_nan() || hi.is_nan() || lo < 0.0 || hi < lo {
        return Err(ParameterError::new(
            "flow_coefficient_bounds",
            format!("[{lo}, {hi}]"),
            "need 0 <= lower <= upper",
        )
        .into());
    }
    for (k, p) in points.iter().enumerate() {
        if !(p.pressure_drop.is_finite() && p.pressure_drop > 0.0) {
            return Err(
                ParameterError::new(format!("points[{k}].pressure_drop"), p.pressure_drop, "must be > 0").into()
            );
        }
        if !p.command.is_finite() {
            finite(&format!("points[{k}].command"), p.command)?;
        }
        if k % ROWS_PER_CHECK == 0 {
            cancel.check()?;
        }
        if !(p.flow.is_finite() && p.flow >= 0.0) {
            return Err(ParameterError::new(format!("points[{k}].flow"), p.flow, "must be finite and >= 0").into());
        }
    }
    let y: Vec<f64> = points.iter().map(|p| p.flow).collect();
    let xs: Vec<f64> = points.iter().map(|p| (0.5 * p.pressure_drop).sqrt()).collect();
    let opening = |p: &ValvePoint| (p.command.abs() - e0).max(0.0);
    let (cv, cl, cv_std, cl_std) = match options.leakage {
        LeakageModel::Free => {
            if points.len() < 2 {
                return Err(IdentifyError::TooFewData { what: "valve fit".into(), needed: 2, got: points.len() });
            }
            // Q/√(Δp/2) = c_v o + 2 c_l: one opening o cannot separate the two
            let openings = distinct(points.iter().map(opening), 2);
            if openings < 2 {
                return Err(IdentifyError::TooFewDistinct {
                    what: "valve fit: command openings (|e| - e0)+".into(),
                    needed: 2,
                    got: openings,
                    parameters: "c_v and c_l".into(),
                });
            }
            let a: Vec<f64> = points.iter().zip(&xs).flat_map(|(p, x)| [opening(p) * x, 2.0 * x]).collect();
            let sol = constrained_least_squares(&a, 2, &y, &[lo, 0.0], &[hi, f64::INFINITY], cancel)?;
            if sol.min_gram_eigenvalue < MIN_GRAM_EIGENVALUE {
                return Err(IdentifyError::RankDeficient {
                    what: "valve fit".into(),
                    parameters: "c_v and c_l".into(),
                    min_eigenvalue: sol.min_gram_eigenvalue,
                });
            }
            (sol.x[0], sol.x[1], sol.std_errors[0], sol.std_errors[1])
        }
        LeakageModel::Fraction(f) => {
            if !(f.is_finite() && (0.0..1.0).contains(&f)) {
                return Err(ParameterError::new("leakage_fraction", f, "must be in [0, 1)").into());
            }
            if points.is_empty() {
                return Err(IdentifyError::TooFewData { what: "valve fit".into(), needed: 1, got: 0 });
            }
            let kappa = ProportionalValve::leakage_from_fraction(1.0, emax, e0, f);
            let a: Vec<f64> = points.iter().zip(&xs).map(|(p, x)| (opening(p) + 2.0 * kappa) * x).collect();
            if a.iter().all(|v| *v == 0.0) {
                return Err(IdentifyError::TooFewData {
                    what: "valve fit: points with |command| beyond the dead band (leakage fraction 0)".into(),
                    needed: 1,
                    got: 0,
                });
            }
            let sol = constrained_least_squares(&a, 1, &y, &[lo], &[hi], cancel)?;
            // c_l = κ c_v exactly, so its standard error is κ times that of c_v
            (sol.x[0], kappa * sol.x[0], sol.std_errors[0], kappa * sol.std_errors[0])
        }
    };
    let rated = cv * (emax - e0) + 2.0 * cl;
    // the residuals of the coefficients returned (clamped and snapped to their bounds)
    let predicted: Vec<f64> = points.iter().map(|p| valve_catalogue_flow(cv, cl, e0, p)).collect();
    let residuals: Vec<f64> = points.iter().zip(&predicted).map(|(p, q)| p.flow - q).collect();
    let (residual_rms, residual_max) = rms_and_max(&residuals);
    let what = "valve fit";
    check_finite(what, &[("c_v", cv), ("c_l", cl), ("the rated flow", rated), ("the residual", residual_rms)])?;
    check_finite(what, &[("the largest residual", residual_max)])?;
    check_std(what, &[("the standard error of c_v", cv_std), ("the standard error of c_l", cl_std)])?;
    Ok(ValveFit {
        flow_coefficient: cv,
        leakage_coefficient: cl,
        flow_coefficient_std: cv_std,
        leakage_coefficient_std: cl_std,
        leakage_fraction: if rated > 0.0 { 2.0 * cl / rated } else { 0.0 },
        residual_rms,
        residual_max,
        predicted,
        dead_band: e0,
        max_command: emax,
    })
}

// ---------------------------------------------------------------------------
// friction

/// One friction measurement: leg speed and the friction force (signed like the speed).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct FrictionSample {
    /// leg speed `l̇` [m/s]
    pub speed: f64,
    /// friction force [N], positive opposing extension
    pub force: f64,
}

/// Options of [`identify_friction`].
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct FrictionFitOptions {
    /// regularisation speed `v_ε` of the tanh [m/s] (given, not fitted)
    pub regularisation_speed: f64,
    /// a fixed Stribeck speed `v_s` [m/s]; `None` searches it
    pub stribeck_speed: Option<f64>,
    /// the search range of `v_s` [m/s]
    pub stribeck_speed_range: [f64; 2],
}

impl Default for FrictionFitOptions {
    /// `v_ε` = 1 mm/s (docs/model.md §7), `v_s` searched over 0.1 mm/s – 1 m/s.
    fn default() -> Self {
        Self { regularisation_speed: 1e-3, stribeck_speed: None, stribeck_speed_range: [1e-4, 1.0] }
    }
}

/// Result of [`identify_friction`].
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct FrictionFit {
    /// the identified curve (Stribeck model)
    #[serde(skip)]
    pub friction: Friction,
    /// the same values, flat: extension and retraction `(b, Fc, Fs)` [N s/m, N, N]
    pub extension: [f64; 3],
    pub retraction: [f64; 3],
    /// standard errors of `(b, Fc, Fs)` per side; NaN (unknown) for a
    /// parameter on its bound (`Fs`'s when `Fs = Fc`)
    pub extension_std: [f64; 3],
    pub retraction_std: [f64; 3],
    /// Stribeck speed `v_s` [m/s] and the given `v_ε` [m/s]
    pub stribeck_speed: f64,
    pub regularisation_speed: f64,
    /// samples used per side
    pub extension_samples: usize,
    pub retraction_samples: usize,
    /// RMS and largest residual of the returned curve over all samples used [N]
    pub residual_rms: f64,
    pub residual_max: f64,
    /// the model's force at each input sample [N]
    pub predicted: Vec<f64>,
}

/// One side's regressors at Stribeck speed `vs`: `[l̇, tanh, e^(−(l̇/vs)²) tanh]`.
fn friction_rows(
    samples: &[FrictionSample],
    vs: f64,
    ve: f64,
    cancel: &Cancel,
) -> Result<(Vec<f64>, Vec<f64>), Interrupted> {
    let mut a = Vec::with_capacity(3 * samples.len());
    let mut y = Vec::with_capacity(samples.len());
    for (k, s) in samples.iter().enumerate() {
        if k % ROWS_PER_CHECK == 0 {
            cancel.check()?;
        }
        let th = (s.speed / ve).tanh();
        let r = s.speed / vs;
        a.extend_from_slice(&[s.speed, th, (-r * r).exp() * th]);
        y.push(s.force);
    }
    Ok((a, y))
}

/// Both sides' QPs at one Stribeck speed: `(√(total squared residual), extension, retraction)`.
fn friction_at(
    ext: &[FrictionSample],
    ret: &[FrictionSample],
    vs: f64,
    ve: f64,
    cancel: &Cancel,
) -> Result<(f64, LsqSolution, LsqSolution), IdentifyError> {
    let lower = [0.0; 3];
    let upper = [f64::INFINITY; 3];
    let (a, y) = friction_rows(ext, vs, ve, cancel)?;
    let e = constrained_least_squares(&a, 3, &y, &lower, &upper, cancel)?;
    let (a, y) = friction_rows(ret, vs, ve, cancel)?;
    // on the retraction side every regressor is negative: the magnitudes stay ≥ 0
    let r = constrained_least_squares(&a, 3, &y, &lower, &upper, cancel)?;
    // √(total squared residual), which orders the Stribeck speeds as the sum does, without overflow
    let cost = (e.residual_rms * (ext.len() as f64).sqrt()).hypot(r.residual_rms * (ret.len() as f64).sqrt());
    Ok((cost, e, r))
}

/// Fit the friction curve to (speed, force) samples (module docs). Samples
/// at zero speed carry no information about the sliding curve and are
/// skipped. Degenerate data are refused: each side needs at least three
/// distinct speeds (for its `b`, `Fc`, `Fs`), a searched `v_s` at least
/// seven in all, and regressors that are not (nearly) proportional at the
/// chosen `v_s` ([`IdentifyError::RankDeficient`]). The residuals are those
/// of the returned curve; a standard error that cannot be estimated (a
/// parameter on its bound) is NaN. `cancel` is checked between the passes
/// over the data.
pub fn identify_friction(
    samples: &[FrictionSample],
    options: &FrictionFitOptions,
    cancel: &Cancel,
) -> Result<FrictionFit, IdentifyError> {
    let ve = positive("regularisation_speed", options.regularisation_speed)?;
    for (k, s) in samples.iter().enumerate() {
        if !(s.speed.is_finite() && s.force.is_finite()) {
            finite(&format!("samples[{k}].speed"), s.speed)?;
            finite(&format!("samples[{k}].force"), s.force)?;
        }
        if k % ROWS_PER_CHECK == 0 {
            cancel.check()?;
        }
    }
    let ext: Vec<FrictionSample> = samples.iter().copied().filter(|s| s.speed > 0.0).collect();
    let ret: Vec<FrictionSample> = samples.iter().copied().filter(|s| s.speed < 0.0).collect();
    const SIDES: [&str; 2] = ["extension samples (speed > 0)", "retraction samples (speed < 0)"];
    let mut speeds = 0;
    for (what, side) in SIDES.into_iter().zip([&ext, &ret]) {
        if side.len() < 3 {
            return Err(IdentifyError::TooFewData { what: what.into(), needed: 3, got: side.len() });
        }
        let got = distinct(side.iter().map(|s| s.speed), 7);
        if got < 3 {
            let parameters = "that side's b, Fc and Fs".into();
            return Err(IdentifyError::TooFewDistinct { what: format!("{what}: speeds"), needed: 3, got, parameters });
        }
        speeds += got;
    }
    if options.stribeck_speed.is_none() && speeds < 7 {
        return Err(IdentifyError::TooFewDistinct {
            what: "friction samples: speeds (both sides)".into(),
            needed: 7,
            got: speeds,
            parameters: "b, Fc, Fs per side and the Stribeck speed v_s (or give stribeck_speed)".into(),
        });
    }
    let vs = match options.stribeck_speed {
        Some(v) => positive("stribeck_speed", v)?,
        None => {
            let [lo, hi] = options.stribeck_speed_range;
            if !(lo.is_finite() && hi.is_finite() && lo > 0.0 && hi > lo) {
                return Err(ParameterError::new(
                    "stribeck_speed_range",
                    format!("[{lo}, {hi}]"),
                    "need 0 < lower < upper",
                )
                .into());
            }
            let cost = |log_v: f64| friction_at(&ext, &ret, log_v.exp(), ve, cancel).map(|r| r.0);
            // log-spaced scan, then golden section between the best point's neighbours
            let n = 40;
            let (l0, l1) = (lo.ln(), hi.ln());
            let grid: Vec<f64> = (0..=n).map(|k| l0 + (l1 - l0) * k as f64 / n as f64).collect();
            let mut best = (0, f64::INFINITY);
            for (k, g) in grid.iter().enumerate() {
                let c = cost(*g)?;
                if c < best.1 {
                    best = (k, c);
                }
            }
            let (mut a, mut b) = (grid[best.0.saturating_sub(1)], grid[(best.0 + 1).min(n)]);
            let phi = 0.5 * (5f64.sqrt() - 1.0);
            let (mut c, mut d) = (b - phi * (b - a), a + phi * (b - a));
            let (mut fc, mut fd) = (cost(c)?, cost(d)?);
            for _ in 0..60 {
                if (b - a).abs() < 1e-9 {
                    break;
                }
                if fc < fd {
                    b = d;
                    d = c;
                    fd = fc;
                    c = b - phi * (b - a);
                    fc = cost(c)?;
                } else {
                    a = c;
                    c = d;
                    fc = fd;
                    d = a + phi * (b - a);
                    fd = cost(d)?;
                }
            }
            let v = (0.5 * (a + b)).exp();
            // keep the scan's best if the refinement did not improve on it
            if cost(v.ln())? <= best.1 { v } else { grid[best.0].exp() }
        }
    };
    let (_, e, r) = friction_at(&ext, &ret, vs, ve, cancel)?;
    for (what, s) in ["extension side (speed > 0)", "retraction side (speed < 0)"].into_iter().zip([&e, &r]) {
        if s.min_gram_eigenvalue < MIN_GRAM_EIGENVALUE {
            return Err(IdentifyError::RankDeficient {
                what: format!("friction fit, {what}, at v_s = {vs:e} m/s"),
                parameters: "b, Fc and Fs - Fc".into(),
                min_eigenvalue: s.min_gram_eigenvalue,
            });
        }
    }
    let side = |s: &LsqSolution| FrictionSide { viscous: s.x[0], coulomb: s.x[1], breakaway: s.x[1] + s.x[2] };
    let friction = Friction {
        extension: side(&e),
        retraction: side(&r),
        stribeck_speed: vs,
        regularisation_speed: ve,
        model: FrictionModel::Stribeck,
    };
    let std = |s: &LsqSolution| {
        // NaN (unknown) on a bound; Fs = Fc + ΔF: the errors are combined as if independent
        let z = |j: usize| s.std_errors[j];
        [z(0), z(1), z(1).hypot(z(2))]
    };
    // the residuals of the curve returned, over the samples used
    let predicted: Vec<f64> = samples.iter().map(|s| friction.force(s.speed)).collect();
    let residuals: Vec<f64> =
        samples.iter().zip(&predicted).filter(|(s, _)| s.speed != 0.0).map(|(s, p)| s.force - p).collect();
    let (residual_rms, residual_max) = rms_and_max(&residuals);
    let (es, rs) = (std(&e), std(&r));
    let what = "friction fit";
    let [eb, ec, ef] = [friction.extension.viscous, friction.extension.coulomb, friction.extension.breakaway];
    let [rb, rc, rf] = [friction.retraction.viscous, friction.retraction.coulomb, friction.retraction.breakaway];
    check_finite(what, &[("extension b", eb), ("extension Fc", ec), ("extension Fs", ef)])?;
    check_finite(what, &[("retraction b", rb), ("retraction Fc", rc), ("retraction Fs", rf)])?;
    check_finite(what, &[("the residual", residual_rms), ("the largest residual", residual_max)])?;
    if let Some(k) = predicted.iter().position(|p| !p.is_finite()) {
        check_finite(what, &[(&format!("the force predicted at samples[{k}]"), predicted[k])])?;
    }
    check_std(what, &[("an extension standard error", es[0].max(es[1]).max(es[2]))])?;
    check_std(what, &[("a retraction standard error", rs[0].max(rs[1]).max(rs[2]))])?;
    Ok(FrictionFit {
        extension: [friction.extension.viscous, friction.extension.coulomb, friction.extension.breakaway],
        retraction: [friction.retraction.viscous, friction.retraction.coulomb, friction.retraction.breakaway],
        extension_std: es,
        retraction_std: rs,
        friction,
        stribeck_speed: vs,
        regularisation_speed: ve,
        extension_samples: ext.len(),
        retraction_samples: ret.len(),
        residual_rms,
        residual_max,
        predicted,
    })
}

// ---------------------------------------------------------------------------
// CSV

/// A column of a CSV file: accepted header names, each with the factor
/// that converts its unit to SI.
struct Column {
    names: &'static [(&'static str, f64)],
}

/// Parse a small numeric CSV: `#` starts a comment line, blank lines are
/// skipped, the first other line is the header. Returns, per data line,
/// its line number and the requested columns in SI.
fn read_csv(text: &str, columns: &[Column]) -> Result<Vec<(usize, Vec<f64>)>, DataError> {
    // the byte-order mark spreadsheet programs write before the header
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    let mut header: Option<(usize, Vec<(usize, f64)>)> = None;
    let mut ncols = 0;
    let mut out = Vec::new();
    for (k, raw) in text.lines().enumerate() {
        let line = k + 1;
        let body = raw.trim();
        if body.is_empty() || body.starts_with('#') {
            continue;
        }
        let fields: Vec<&str> = body.split(',').map(str::trim).collect();
        match &header {
            None => {
                let mut map = Vec::new();
                for col in columns {
                    let found = fields.iter().enumerate().find_map(|(i, f)| {
                        col.names.iter().find(|(n, _)| n.eq_ignore_ascii_case(f)).map(|(_, s)| (i, *s))
                    });
                    match found {
                        Some(m) => map.push(m),
                        None => {
                            let want: Vec<&str> = col.names.iter().map(|(n, _)| *n).collect();
                            return Err(DataError::new(
                                line,
                                None,
                                format!("header lacks a column {} (found: {})", want.join(" or "), fields.join(", ")),
                            ));
                        }
                    }
                }
                for (i, f) in fields.iter().enumerate() {
                    if !map.iter().any(|(c, _)| *c == i) {
                        // a known name the first match took already: the same column twice
                        if let Some(first) = fields[..i].iter().position(|g| g.eq_ignore_ascii_case(f)) {
                            return Err(DataError::new(
                                line,
                                Some(i + 1),
                                format!("column '{f}' appears twice (also column {})", first + 1),
                            ));
                        }
                        let all: Vec<&str> = columns.iter().flat_map(|c| c.names.iter().map(|(n, _)| *n)).collect();
                        return Err(DataError::new(
                            line,
                            Some(i + 1),
                            format!("unknown column '{f}'; expected {}", all.join(", ")),
                        ));
                    }
                }
                ncols = fields.len();
                header = Some((line, map));
            }
            Some((_, map)) => {
                if fields.len() != ncols {
                    return Err(DataError::new(line, None, format!("expected {ncols} fields, found {}", fields.len())));
                }
                let mut row = Vec::with_capacity(map.len());
                for (c, scale) in map {
                    let f = fields[*c];
                    let v: f64 = f
                        .parse()
                        .map_err(|_| DataError::new(line, Some(c + 1), format!("cannot read '{f}' as a number")))?;
                    if !v.is_finite() {
                        return Err(DataError::new(line, Some(c + 1), format!("'{f}' is not finite")));
                    }
                    row.push(v * scale);
                }
                out.push((line, row));
            }
        }
    }
    if header.is_none() {
        return Err(DataError::new(text.lines().count().max(1), None, "no header line"));
    }
    if out.is_empty() {
        return Err(DataError::new(text.lines().count().max(1), None, "no data lines"));
    }
    Ok(out)
}

/// Valve catalogue points from CSV with columns `pressure_drop_bar` (or
/// `pressure_drop_pa`), `command_v`, `flow_lpm` (or `flow_m3s`), in any
/// order. Pressure drops must be > 0 and flows ≥ 0.
pub fn valve_points_from_csv(text: &str) -> Result<Vec<ValvePoint>, DataError> {
    let cols = [
        Column { names: &[("pressure_drop_bar", 1e5), ("pressure_drop_pa", 1.0)] },
        Column { names: &[("command_v", 1.0)] },
        Column { names: &[("flow_lpm", M3S_PER_LPM), ("flow_m3s", 1.0)] },
    ];
    let rows = read_csv(text, &cols)?;
    let mut out = Vec::with_capacity(rows.len());
    for (line, r) in rows {
        if !(r[0] > 0.0) {
            return Err(DataError::new(line, None, format!("pressure drop {} Pa must be > 0", r[0])));
        }
        if r[2] < 0.0 {
            return Err(DataError::new(line, None, format!("flow {} m3/s must be >= 0", r[2])));
        }
        out.push(ValvePoint { pressure_drop: r[0], command: r[1], flow: r[2] });
    }
    Ok(out)
}

/// Friction samples from CSV with columns `speed_m_s` (or `speed_mm_s`) and
/// `force_n`.
pub fn friction_samples_from_csv(text: &str) -> Result<Vec<FrictionSample>, DataError> {
    let cols = [Column { names: &[("speed_m_s", 1.0), ("speed_mm_s", 1e-3)] }, Column { names: &[("force_n", 1.0)] }];
    Ok(read_csv(text, &cols)?.into_iter().map(|(_, r)| FrictionSample { speed: r[0], force: r[1] }).collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A column given twice is named as such, not as an unknown column.
    #[test]
    fn a_column_given_twice_is_named_twice() {
        let e = friction_samples_from_csv("speed_m_s,force_n,force_n\n0.1,10,10\n").unwrap_err().to_string();
        assert_eq!(e, "line 1, column 3: column 'force_n' appears twice (also column 2)");
        let e = friction_samples_from_csv("speed_m_s,force_n,extra\n0.1,10,10\n").unwrap_err().to_string();
        assert!(e.starts_with("line 1, column 3: unknown column 'extra'"), "{e}");
    }

    #[test]
    fn least_squares_with_an_active_bound() {
        // y = 2 x0 − 1 x1 exactly; forcing x1 ≥ 0 moves the optimum onto the bound
        let a = [1.0, 0.0, 0.0, 1.0, 1.0, 1.0];
        let y = [2.0, -1.0, 1.0];
        let s = constrained_least_squares(&a, 2, &y, &[f64::NEG_INFINITY; 2], &[f64::INFINITY; 2], &Cancel::never())
            .unwrap();
        assert!((s.x[0] - 2.0).abs() < 1e-9 && (s.x[1] + 1.0).abs() < 1e-9, "{s:?}");
        let s = constrained_least_squares(&a, 2, &y, &[0.0, 0.0], &[f64::INFINITY; 2], &Cancel::never()).unwrap();
        // with x1 = 0: minimise (x0 − 2)² + 1 + (x0 − 1)² → x0 = 1.5
        assert!((s.x[0] - 1.5).abs() < 1e-8 && s.x[1] == 0.0 && s.at_bound[1], "{s:?}");
    }

    #[test]
    fn csv_errors_name_line_and_column() {
        let e = valve_points_from_csv("# c\npressure_drop_bar,command_v,flow_lpm\n10,2,3\n10,x,3\n").unwrap_err();
        assert_eq!((e.line, e.column), (4, Some(2)));
        assert_eq!(e.to_string(), "line 4, column 2: cannot read 'x' as a number");
        assert_eq!(e.in_file("v.csv").to_string(), "v.csv:4:2: cannot read 'x' as a number");
        let e = valve_points_from_csv("pressure_drop_bar,command_v\n").unwrap_err();
        assert_eq!(e.line, 1);
        assert_eq!(e.clone().in_file("v.csv").to_string(), format!("v.csv:1: {}", e.reason));
        let e = friction_samples_from_csv("speed_m_s,force_n,extra\n").unwrap_err();
        assert_eq!((e.line, e.column), (1, Some(3)));
        let e = friction_samples_from_csv("speed_mm_s,force_n\n1,2\n3\n").unwrap_err();
        assert_eq!(e.line, 3);
        let s = friction_samples_from_csv("force_n, speed_mm_s\n5, 10\n").unwrap();
        assert_eq!(s, vec![FrictionSample { speed: 0.01, force: 5.0 }]);
        let with_bom = friction_samples_from_csv("\u{feff}force_n, speed_mm_s\n5, 10\n");
        assert_eq!(with_bom, Ok(s), "a byte-order mark before the header is skipped");
        let v = valve_points_from_csv("\u{feff}pressure_drop_bar,command_v,flow_lpm\n10,2,3\n").unwrap();
        assert_eq!(v.len(), 1);
    }
}
