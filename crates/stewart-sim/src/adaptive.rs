//! Error-controlled integration: embedded explicit Runge–Kutta pairs with a
//! PI step-size controller and a stiffness guard (docs/model.md §11).
//!
//! The pairs are written from their published tableaux: Dormand & Prince
//! (1980) 5(4), Tsitouras (2011) 5(4) and Bogacki & Shampine (1989) 3(2).
//! Each propagates its higher-order solution (local extrapolation) and uses
//! the difference to the embedded one as the error estimate; all three are
//! "first same as last" (FSAL): the last stage is the rate at the new state.
//!
//! The error norm is the largest of `|e_i| / (atol · n_i + rtol · max(|x_i|, |x̂_i|))`
//! over the state's scalars, with `n_i` a nominal magnitude per quantity
//! ([`Stepper::new`]); the energy integrals, which feed nothing back, are
//! left out. The step is never longer than the plant's stability bound
//! where the state is ([`local_stable_dt`]) scaled to the pair's real-axis
//! stability interval ([`Tableau::guard_factor`]): an error estimate sees a
//! growing stiff mode only once it has grown.

use stewart_core::hydraulics::SpoolDynamics;
use stewart_core::hydraulics::{RK4_REAL_STABILITY, VAPOUR_PRESSURE};
use stewart_core::kinematics::inverse_kinematics;
use stewart_core::math::{Quat, Vec3, Vec6};
use stewart_core::plant::{
    Actuation, CORE_STATE_LEN, Energy, Input, OptionalStates, Plant, STATE_LEN, State, stage_rate,
};
use stewart_core::{Pose, Twist};

/// The largest number of stages of the pairs here.
pub const MAX_STAGES: usize = 7;

/// A Butcher tableau with an embedded solution of lower order.
#[derive(Clone, Debug, PartialEq)]
pub struct Tableau {
    pub name: &'static str,
    /// number of stages `s` (the arrays hold [`MAX_STAGES`], zero past `s`)
    pub stages: usize,
    /// stage times `c_i` as fractions of the step
    pub c: [f64; MAX_STAGES],
    /// stage weights `a_ij`, `j < i`
    pub a: [[f64; MAX_STAGES]; MAX_STAGES],
    /// weights of the propagated solution, of order [`order`](Self::order)
    pub b: [f64; MAX_STAGES],
    /// weights of the embedded solution, of order [`order`](Self::order) − 1 … − 2
    pub b_hat: [f64; MAX_STAGES],
    pub order: u32,
    pub embedded_order: u32,
}

/// Pad a row to [`MAX_STAGES`].
const fn row<const K: usize>(v: [f64; K]) -> [f64; MAX_STAGES] {
    let mut r = [0.0; MAX_STAGES];
    let mut i = 0;
    while i < K {
        r[i] = v[i];
        i += 1;
    }
    r
}

/// Dormand & Prince, "A family of embedded Runge-Kutta formulae",
/// J. Comput. Appl. Math. 6 (1980), Table 2 (the pair RK5(4)7M).
pub const DORMAND_PRINCE_54: Tableau = Tableau {
    name: "dopri5",
    stages: 7,
    c: row([0.0, 1.0 / 5.0, 3.0 / 10.0, 4.0 / 5.0, 8.0 / 9.0, 1.0, 1.0]),
    a: [
        row([]),
        row([1.0 / 5.0]),
        row([3.0 / 40.0, 9.0 / 40.0]),
        row([44.0 / 45.0, -56.0 / 15.0, 32.0 / 9.0]),
        row([19372.0 / 6561.0, -25360.0 / 2187.0, 64448.0 / 6561.0, -212.0 / 729.0]),
        row([9017.0 / 3168.0, -355.0 / 33.0, 46732.0 / 5247.0, 49.0 / 176.0, -5103.0 / 18656.0]),
        row([35.0 / 384.0, 0.0, 500.0 / 1113.0, 125.0 / 192.0, -2187.0 / 6784.0, 11.0 / 84.0]),
    ],
    b: row([35.0 / 384.0, 0.0, 500.0 / 1113.0, 125.0 / 192.0, -2187.0 / 6784.0, 11.0 / 84.0, 0.0]),
    b_hat: row([
        5179.0 / 57600.0,
        0.0,
        7571.0 / 16695.0,
        393.0 / 640.0,
        -92097.0 / 339200.0,
        187.0 / 2100.0,
        1.0 / 40.0,
    ]),
    order: 5,
    embedded_order: 4,
};

/// Tsitouras, "Runge–Kutta pairs of order 5(4) satisfying only the first
/// column simplifying assumption", Comput. Math. Appl. 62 (2011), Table 1
/// (the embedded weights as `b − b̂`, with the last one's sign as corrected
/// since: `+1/66` for `b̂₇`).
pub const TSITOURAS_54: Tableau = {
    let b =
        [0.09646076681806523, 0.01, 0.4798896504144996, 1.379008574103742, -3.290069515436081, 2.324710524099774, 0.0];
    let e = [
        -0.00178001105222577714,
        -0.0008164344596567469,
        0.007880878010261995,
        -0.1447110071732629,
        0.5823571654525552,
        -0.45808210592918697,
        1.0 / 66.0,
    ];
    let mut b_hat = [0.0; MAX_STAGES];
    let mut i = 0;
    while i < 7 {
        b_hat[i] = b[i] - e[i];
        i += 1;
    }
    Tableau {
        name: "tsit5",
        stages: 7,
        c: row([0.0, 0.161, 0.327, 0.9, 0.9800255409045097, 1.0, 1.0]),
        a: [
            row([]),
            row([0.161]),
            row([-0.008480655492356989, 0.335480655492357]),
            row([2.897153057105493, -6.359448489975075, 4.3622954328695815]),
            row([5.325864828439257, -11.748883564062828, 7.4955393428898365, -0.09249506636175525]),
            row([5.86145544294642, -12.92096931784711, 8.159367898576159, -0.071584973281401, -0.028269050394068383]),
            row([b[0], b[1], b[2], b[3], b[4], b[5]]),
        ],
        b,
        b_hat,
        order: 5,
        embedded_order: 4,
    }
};

/// Bogacki & Shampine, "A 3(2) pair of Runge-Kutta formulas", Appl. Math.
/// Lett. 2 (1989).
pub const BOGACKI_SHAMPINE_32: Tableau = Tableau {
    name: "bs3",
    stages: 4,
    c: row([0.0, 0.5, 0.75, 1.0]),
    a: [row([]), row([0.5]), row([0.0, 0.75]), row([2.0 / 9.0, 1.0 / 3.0, 4.0 / 9.0]), row([]), row([]), row([])],
    b: row([2.0 / 9.0, 1.0 / 3.0, 4.0 / 9.0, 0.0]),
    b_hat: row([7.0 / 24.0, 0.25, 1.0 / 3.0, 0.125]),
    order: 3,
    embedded_order: 2,
};

impl Tableau {
    /// The stability function `R(z)` on the real axis: one step of
    /// `y' = λ y` from `y = 1` with `z = λ h`.
    pub fn stability(&self, z: f64) -> f64 {
        let mut k = [0.0; MAX_STAGES];
        for i in 0..self.stages {
            let y = 1.0 + z * (0..i).map(|j| self.a[i][j] * k[j]).sum::<f64>();
            k[i] = y;
        }
        1.0 + z * (0..self.stages).map(|i| self.b[i] * k[i]).sum::<f64>()
    }

    /// The real-axis stability interval: the largest `x` with `|R(−ξ)| ≤ 1`
    /// for every `ξ` in `[0, x]` (RK4: 2.785), found by a scan in steps of
    /// 1e-3 and a bisection.
    pub fn real_stability_interval(&self) -> f64 {
        let stable = |x: f64| self.stability(-x).abs() <= 1.0;
        let mut x = 0.0;
        while stable(x + 1e-3) {
            x += 1e-3;
        }
        let (mut lo, mut hi) = (x, x + 1e-3);
        for _ in 0..60 {
            let mid = 0.5 * (lo + hi);
            if stable(mid) { lo = mid } else { hi = mid }
        }
        lo
    }

    /// The factor on [`Plant::max_stable_dt`] (an RK4 bound, `2.78 / |λ|`)
    /// that gives this pair's bound on the same eigenvalue: its real-axis
    /// stability interval over [`RK4_REAL_STABILITY`].
    pub fn guard_factor(&self) -> f64 {
        self.real_stability_interval() / RK4_REAL_STABILITY
    }
}

/// The embedded pairs by name.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Pair {
    DormandPrince54,
    Tsitouras54,
    BogackiShampine32,
}

impl Pair {
    pub fn tableau(self) -> Tableau {
        match self {
            Pair::DormandPrince54 => DORMAND_PRINCE_54,
            Pair::Tsitouras54 => TSITOURAS_54,
            Pair::BogackiShampine32 => BOGACKI_SHAMPINE_32,
        }
    }
}

/// Tolerances of the error control, both > 0 and finite.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Tolerances {
    /// relative tolerance [-]
    pub rtol: f64,
    /// absolute tolerance, per nominal magnitude of each quantity ([`Stepper::new`]) [-]
    pub atol: f64,
}

/// The default tolerances: with [`BOGACKI_SHAMPINE_32`] within 10 µm and
/// 0.001° of RK4 at dt = 1e-5 s at every record sample of the reference
/// run, with a tenfold margin (BENCHMARKS.md, "Adaptive integrator").
pub const DEFAULT_TOLERANCES: Tolerances = Tolerances { rtol: 1e-5, atol: 1e-7 };

/// Step-size control constants: the step grows by at most [`MAX_GROWTH`],
/// shrinks by at most [`MIN_SHRINK`] per step, aiming at
/// [`SAFETY`] × the step the estimate allows.
pub const SAFETY: f64 = 0.9;
pub const MAX_GROWTH: f64 = 5.0;
pub const MIN_SHRINK: f64 = 0.2;

/// A step shorter than this [s] ends the run ([`StepFailure::TooSmall`]).
pub const MIN_STEP: f64 = 1e-12;

/// Rejections of one step after which the run ends
/// ([`StepFailure::TooManyRejections`]).
pub const MAX_REJECTIONS: u32 = 50;

/// How an adaptive step failed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum StepFailure {
    /// the controller asked for a step below [`MIN_STEP`] at `time` [s]
    TooSmall { time: f64, step: f64 },
    /// a step starting at `time` [s] was rejected [`MAX_REJECTIONS`] times
    TooManyRejections { time: f64, step: f64 },
}

/// Work done by a [`Stepper`].
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Counters {
    pub accepted: u64,
    pub rejected: u64,
    /// evaluations of the plant's rates
    pub evaluations: u64,
}

/// The plant's rates as the integrator needs them, the integrated ones
/// alone (no intermediates): every evaluation of the adaptive path goes
/// through here.
#[inline]
pub fn plant_rates(plant: &Plant, state: &State, input: &Input) -> [f64; STATE_LEN] {
    stage_rate(plant, state, input).to_array()
}

/// One step of `tableau` from `x` with first stage `k[0] = f(x)`: fills
/// the other stages of `k` and returns the propagated solution and the
/// error estimate `x̂ − x_new` (as `h Σ (b_j − b̂_j) k_j`). With a FSAL pair
/// the last stage is `f` at the returned solution.
///
/// Each weighted sum `Σ_j w_j k_j` is accumulated stage by stage over the
/// whole array (`j` outer, the scalar inner), so the inner loops run over
/// contiguous scalars; for every scalar the terms are added in the order
/// of `j`, as a sum over `j` would add them.
#[inline]
pub fn embedded_step<const N: usize>(
    tableau: &Tableau,
    x: &[f64; N],
    k: &mut [[f64; N]; MAX_STAGES],
    h: f64,
    f: impl FnMut(&[f64; N]) -> [f64; N],
) -> ([f64; N], [f64; N]) {
    let (mut y, mut e) = ([0.0; N], [0.0; N]);
    embedded_step_into(tableau, x, k, h, f, N, &mut y, &mut e);
    (y, e)
}

/// [`embedded_step`] on the first `len` scalars, into the caller's `y`
/// (the solution, also the stages' scratch) and `e` (the error estimate);
/// the scalars from `len` on are left as they are in `y` and `e` (the
/// caller holds them: their rates are zero).
#[allow(clippy::too_many_arguments)]
#[inline]
fn embedded_step_into<const N: usize>(
    tableau: &Tableau,
    x: &[f64; N],
    k: &mut [[f64; N]; MAX_STAGES],
    h: f64,
    mut f: impl FnMut(&[f64; N]) -> [f64; N],
    len: usize,
    y: &mut [f64; N],
    e: &mut [f64; N],
) {
    let s = tableau.stages;
    let x = &x[..len];
    for i in 1..s {
        let stage = &mut y[..len];
        weighted_sum(stage, &tableau.a[i], k, i);
        for (o, x) in stage.iter_mut().zip(x) {
            *o = x + h * *o;
        }
        k[i] = f(y);
    }
    let difference: [f64; MAX_STAGES] = std::array::from_fn(|j| tableau.b[j] - tableau.b_hat[j]);
    let (y, e) = (&mut y[..len], &mut e[..len]);
    weighted_sum(y, &tableau.b, k, s);
    weighted_sum(e, &difference, k, s);
    for ((y, e), x) in y.iter_mut().zip(e.iter_mut()).zip(x) {
        *y = x + h * *y;
        *e *= h;
    }
}

/// `Σ_j w_j k_j` over the first `n` stages (`n ≥ 1`), into `out` (the
/// first `out.len()` scalars).
#[inline]
fn weighted_sum<const N: usize>(out: &mut [f64], w: &[f64; MAX_STAGES], k: &[[f64; N]; MAX_STAGES], n: usize) {
    for (o, k0) in out.iter_mut().zip(&k[0]) {
        *o = w[0] * k0;
    }
    for j in 1..n {
        for (o, kj) in out.iter_mut().zip(&k[j]) {
            *o += w[j] * kj;
        }
    }
}

/// An adaptive integrator of `ẋ = f(x)` on `[f64; N]`: pair, tolerances,
/// stiffness guard and the controller's memory (the proposed step, the last
/// accepted error). The PI gains are Gustafsson's as Söderlind gives them
/// (PI.3.4): `k_I = 0.3/k`, `k_P = 0.4/k`, `k` the embedded order + 1, so
/// an accepted step of error norm `ε` (after one of `ε_prev`) proposes
/// `h' = h · 0.9 · ε^−(k_I + k_P) · ε_prev^k_P`, within `[0.2 h, 5 h]`; a
/// rejected one retries with `h · max(0.2, 0.9 ε^(−1/k))`, and a step that
/// follows rejections does not grow.
#[derive(Clone, Debug)]
pub struct Stepper<const N: usize> {
    tableau: Tableau,
    tolerances: Tolerances,
    /// `atol` times this, per scalar; 0 leaves the scalar out of the norm
    nominal: [f64; N],
    /// the stiffness guard [s]
    max_step: f64,
    /// the next step to try [s]
    proposed: f64,
    /// the last accepted error norm (≥ 1e-4)
    previous_error: f64,
    /// [`Tableau::guard_factor`]
    guard_factor: f64,
    /// `k_I + k_P` and `k_P`
    alpha: f64,
    beta: f64,
    pub counters: Counters,
    /// the scalars integrated, the first this many (the others are held)
    integrated: usize,
    /// the stages of the step in progress (scratch)
    stages: [[f64; N]; MAX_STAGES],
    /// its solution and error estimate (scratch)
    solution: [f64; N],
    error: [f64; N],
}

/// A stepper of the plant's state ([`State::to_array`]) with the guard
/// `max_stable_dt · guard_factor`. Nominal magnitudes of `atol`: 1 m, 1 (the
/// quaternion), 1 m/s, 1 rad/s, 1 m (bristles), the supply pressure for
/// every pressure, the rated valve command for the spool and its rate (per
/// second); the energy integrals are left out.
pub fn plant_stepper(plant: &Plant, tableau: Tableau, tolerances: Tolerances) -> Stepper<STATE_LEN> {
    let ps = plant.supply().pressure;
    let command = plant.valve().rated_command();
    let ones = Vec3::repeat(1.0);
    let nominal = State {
        pose: Pose { position: ones, orientation: Quat::new_unchecked(nalgebra::Quaternion::new(1.0, 1.0, 1.0, 1.0)) },
        twist: Twist::new(ones, ones),
        pressures: [[ps; 2]; 6],
        spool: Vec6::repeat(command),
        spool_rate: Vec6::repeat(command),
        supply_pressure: ps,
        bristles: Vec6::repeat(1.0),
        energy: Energy::default(),
    }
    .to_array();
    let guard = plant.max_stable_dt() * tableau.guard_factor();
    // the optional quantities come last in the array; a plant without them holds them (zero rates)
    let integrated = if plant.optional_states() == OptionalStates::NONE { CORE_STATE_LEN } else { STATE_LEN };
    Stepper::new(tableau, tolerances, nominal, guard).integrating_first(integrated)
}

/// The stiffness guard of the plant at `state` under `input`: the RK4
/// bound of the chambers' pressure eigenvalues as they are there (the
/// [`Plant::max_stable_dt`] formula, docs/model.md §6.2, with the chamber
/// volumes at the pistons' positions, the orifices opened by the applied
/// command, and the slope of each orifice at its pressure drop) and the
/// plant's bounds of friction and end stops (`other`, as
/// [`Plant::max_stable_dt`] of the ideal plant gives them), never below
/// the worst case [`Plant::max_stable_dt`] itself. [s]
pub fn local_stable_dt(plant: &Plant, state: &State, input: &Input, other: f64) -> f64 {
    let worst = plant.max_stable_dt();
    if plant.actuation() == Actuation::Ideal {
        return worst;
    }
    let (c, valve) = (plant.cylinder(), plant.valve());
    let p_tr = valve.transition_pressure();
    let (ps, pt) = (state.supply_pressure, plant.supply().tank_pressure);
    // ∂Q/∂Δp of an orifice of conductance k at drop dp: the laminar blend's slope, then the square root's
    let slope = |k: f64, dp: f64| if dp.abs() < p_tr { k / p_tr.sqrt() } else { k / (2.0 * dp.abs().sqrt()) };
    let lengths = inverse_kinematics(plant.geometry(), &state.pose).lengths;
    let mut rate: f64 = 0.0;
    for i in 0..6 {
        let signal = match valve.spool() {
            SpoolDynamics::None => valve.applied(input.commands[i]),
            _ => state.spool[i],
        };
        let (k13, k24) = valve.openings(signal);
        let (v1, v2) = c.volumes(lengths[i] - plant.geometry().min_length());
        let [p1, p2] = state.pressures[i];
        let g = c.internal_leakage;
        let cap = (slope(k13, ps - p1) + slope(k24, p1 - pt) + g) / v1;
        let rod = (slope(k24, ps - p2) + slope(k13, p2 - pt) + g) / v2;
        rate = rate.max(c.bulk_modulus * cap.max(rod));
    }
    let hydraulic = if rate > 0.0 { RK4_REAL_STABILITY / rate } else { f64::INFINITY };
    hydraulic.min(other).max(worst)
}

/// Keep a plant state's chamber pressures at or above the vapour floor, as
/// the RK4 step does (the quaternion is renormalised by
/// [`State::from_array`]); true when nothing moved.
pub fn floor_pressures(x: &mut [f64; STATE_LEN]) -> bool {
    let mut s = State::from_array(x);
    let mut unchanged = true;
    for p in s.pressures.iter_mut().flatten() {
        if *p < VAPOUR_PRESSURE {
            *p = VAPOUR_PRESSURE;
            unchanged = false;
        }
    }
    *x = s.to_array();
    unchanged
}

/// Error norm of the estimate `e` of the step from `x` to `y`: the largest
/// `|e_i| / (atol · n_i + rtol · max(|x_i|, |y_i|))` over the scalars of
/// nominal magnitude `n_i > 0`; a NaN anywhere gives infinity.
#[inline]
fn error_norm(tolerances: &Tolerances, nominal: &[f64], x: &[f64], y: &[f64], e: &[f64]) -> f64 {
    let Tolerances { rtol, atol } = *tolerances;
    let mut worst: f64 = 0.0;
    for i in 0..nominal.len() {
        if nominal[i] > 0.0 {
            let r = e[i].abs() / (atol * nominal[i] + rtol * x[i].abs().max(y[i].abs()));
            // a NaN rejects the step
            worst = if r.is_nan() { f64::INFINITY } else { worst.max(r) };
        }
    }
    worst
}

impl<const N: usize> Stepper<N> {
    pub fn new(tableau: Tableau, tolerances: Tolerances, nominal: [f64; N], max_step: f64) -> Self {
        let k = f64::from(tableau.embedded_order + 1);
        Self {
            guard_factor: tableau.guard_factor(),
            tableau,
            tolerances,
            nominal,
            max_step,
            proposed: max_step,
            previous_error: 1e-4,
            alpha: 0.7 / k,
            beta: 0.4 / k,
            counters: Counters::default(),
            integrated: N,
            stages: [[0.0; N]; MAX_STAGES],
            solution: [0.0; N],
            error: [0.0; N],
        }
    }

    /// Integrate the first `len` scalars alone (at most `N`) and hold the
    /// others: for a system whose rates there are zero, the same solution
    /// with less work (from a `-0.0` there the full step would give `+0.0`).
    pub fn integrating_first(mut self, len: usize) -> Self {
        self.integrated = len.min(N);
        self
    }

    /// Set the guard from a stability bound of RK4 [s], scaled to this pair.
    pub fn guard_from_rk4_bound(&mut self, rk4_bound: f64) {
        self.max_step = rk4_bound * self.guard_factor;
    }

    /// Set the first step to try (else the guard).
    pub fn propose(&mut self, h: f64) {
        self.proposed = h;
    }

    /// Integrate from `x` at `t0` to exactly `t1` [s] under `f`, `k1` being
    /// `f(x)` (counted by the caller). `project` acts on every accepted
    /// solution (the plant's pressure floor) and says whether `f` there is
    /// still the last stage's. Returns the solution at `t1` and `f` there
    /// when the last stage still holds it (FSAL).
    pub fn advance(
        &mut self,
        x: &[f64; N],
        k1: &[f64; N],
        t0: f64,
        t1: f64,
        mut f: impl FnMut(&[f64; N]) -> [f64; N],
        mut project: impl FnMut(&mut [f64; N]) -> bool,
    ) -> Result<([f64; N], Option<[f64; N]>), StepFailure> {
        let stages = self.tableau.stages;
        let k_exp = f64::from(self.tableau.embedded_order + 1);
        let mut t = t0;
        let mut x = *x;
        self.stages[0] = *k1;
        // the held scalars: the stages and the solution keep them as they are
        let len = self.integrated;
        self.solution[len..].copy_from_slice(&x[len..]);
        self.error[len..].fill(0.0);
        let mut fresh = true;
        while t < t1 {
            let remaining = t1 - t;
            let proposed = self.proposed.min(self.max_step);
            // land on t1 in equal steps rather than leave a sliver
            let n = (remaining / proposed * (1.0 - 1e-9)).ceil().max(1.0);
            let mut h = if n <= 1.0 { remaining } else { remaining / n };
            let mut rejections = 0;
            loop {
                if h < MIN_STEP {
                    return Err(StepFailure::TooSmall { time: t, step: h });
                }
                if !fresh {
                    self.stages[0] = f(&x);
                    self.counters.evaluations += 1;
                    fresh = true;
                }
                let counters = &mut self.counters;
                let (y, e) = (&mut self.solution, &mut self.error);
                embedded_step_into(
                    &self.tableau,
                    &x,
                    &mut self.stages,
                    h,
                    |s| {
                        counters.evaluations += 1;
                        f(s)
                    },
                    len,
                    y,
                    e,
                );
                let err = error_norm(&self.tolerances, &self.nominal[..len], &x[..len], &y[..len], &e[..len]);
                if err <= 1.0 {
                    self.counters.accepted += 1;
                    let err = err.max(1e-10);
                    let factor = SAFETY * err.powf(-self.alpha) * self.previous_error.powf(self.beta);
                    let factor = factor.clamp(MIN_SHRINK, if rejections > 0 { 1.0 } else { MAX_GROWTH });
                    self.previous_error = err.max(1e-4);
                    let next = h * factor;
                    // a step shortened to land on t1 says nothing against the proposal
                    self.proposed = if h < proposed && rejections == 0 { next.max(proposed) } else { next };
                    t = if h >= remaining { t1 } else { t + h };
                    fresh = project(y);
                    x = *y;
                    if fresh {
                        self.stages[0] = self.stages[stages - 1];
                    }
                    break;
                }
                self.counters.rejected += 1;
                rejections += 1;
                if rejections >= MAX_REJECTIONS {
                    return Err(StepFailure::TooManyRejections { time: t, step: h });
                }
                let factor = if err.is_finite() { SAFETY * err.powf(-1.0 / k_exp) } else { 0.0 };
                h *= factor.max(MIN_SHRINK);
                self.proposed = h;
            }
        }
        Ok((x, fresh.then_some(self.stages[0])))
    }
}
