//! The error-controlled integrator: its tableaux against the Runge–Kutta
//! order conditions, its convergence on analytic solutions, its stability
//! intervals, its step control, and closed-loop runs against a fine
//! fixed-step reference.

use stewart_core::control::{ControllerModel, Mismatch, ModelBasedController, ModelBasedOptions};
use stewart_core::hydraulics::RK4_REAL_STABILITY;
use stewart_core::plant::Plant;
use stewart_core::plant::{Input, derivative};
use stewart_core::trajectory::{PaperTrajectory, Trajectory};
use stewart_sim::adaptive::{
    BOGACKI_SHAMPINE_32, DORMAND_PRINCE_54, MAX_STAGES, Pair, Stepper, TSITOURAS_54, Tableau, Tolerances,
    embedded_step, local_stable_dt,
};
use stewart_sim::config::{IntegratorName, RunConfig};
use stewart_sim::{ControlRate, Integrator, Run, SimOptions, SimulationError, simulate};

const PAIRS: [Tableau; 3] = [DORMAND_PRINCE_54, TSITOURAS_54, BOGACKI_SHAMPINE_32];

/// A rooted tree as the list of its root's subtrees.
#[derive(Clone, Debug)]
struct Tree(Vec<Tree>);

impl Tree {
    fn nodes(&self) -> usize {
        1 + self.0.iter().map(Tree::nodes).sum::<usize>()
    }

    /// the density γ(t) = |t| Π γ(children)
    fn density(&self) -> f64 {
        self.nodes() as f64 * self.0.iter().map(Tree::density).product::<f64>()
    }

    /// the elementary weights Φ_i(t) = Π_children Σ_j a_ij Φ_j(child), per stage
    fn weights(&self, t: &Tableau) -> Vec<f64> {
        let s = t.stages;
        let mut phi = vec![1.0; s];
        for child in &self.0 {
            let w = child.weights(t);
            for (i, p) in phi.iter_mut().enumerate() {
                *p *= (0..s).map(|j| t.a[i][j] * w[j]).sum::<f64>();
            }
        }
        phi
    }
}

/// Every rooted tree of `n` nodes (some more than once: a root's children in every order).
fn trees(n: usize) -> Vec<Tree> {
    if n == 1 {
        return vec![Tree(vec![])];
    }
    // the children's node counts: the compositions of n − 1
    fn forests(n: usize) -> Vec<Vec<Tree>> {
        if n == 0 {
            return vec![vec![]];
        }
        let mut out = vec![];
        for first in 1..=n {
            for t in trees(first) {
                for mut rest in forests(n - first) {
                    rest.insert(0, t.clone());
                    out.push(rest);
                }
            }
        }
        out
    }
    forests(n - 1).into_iter().map(Tree).collect()
}

/// The largest residual `|bᵀΦ(t) − 1/γ(t)|` over the trees of `n` nodes.
fn residual(t: &Tableau, b: &[f64; MAX_STAGES], n: usize) -> f64 {
    trees(n)
        .iter()
        .map(|tree| {
            let phi = tree.weights(t);
            ((0..t.stages).map(|i| b[i] * phi[i]).sum::<f64>() - 1.0 / tree.density()).abs()
        })
        .fold(0.0, f64::max)
}

#[test]
fn the_tree_count_is_right() {
    // distinct rooted trees of 1..5 nodes: 1, 1, 2, 4, 9 (17 conditions to order 5)
    let distinct = |n: usize| {
        let mut seen: Vec<String> = trees(n).iter().map(canonical).collect();
        seen.sort();
        seen.dedup();
        seen.len()
    };
    fn canonical(t: &Tree) -> String {
        let mut c: Vec<String> = t.0.iter().map(canonical).collect();
        c.sort();
        format!("[{}]", c.join(""))
    }
    assert_eq!((1..=5).map(distinct).collect::<Vec<_>>(), [1, 1, 2, 4, 9]);
}

#[test]
fn every_tableau_meets_the_order_conditions_of_its_orders_and_no_more() {
    for t in &PAIRS {
        // row sums: c_i = Σ_j a_ij (the Tsitouras pair's coefficients are given to 16 digits)
        for i in 0..t.stages {
            let sum: f64 = t.a[i].iter().sum();
            assert!((sum - t.c[i]).abs() < 1e-14, "{} row {i}: {sum} vs c = {}", t.name, t.c[i]);
        }
        for n in 1..=t.order as usize {
            let r = residual(t, &t.b, n);
            assert!(r < 1e-13, "{}: b fails an order-{n} condition by {r:e}", t.name);
        }
        for n in 1..=t.embedded_order as usize {
            let r = residual(t, &t.b_hat, n);
            assert!(r < 1e-13, "{}: b̂ fails an order-{n} condition by {r:e}", t.name);
        }
        let above = residual(t, &t.b, t.order as usize + 1);
        assert!(above > 1e-4, "{}: b meets the order-{} conditions too ({above:e})", t.name, t.order + 1);
        let above = residual(t, &t.b_hat, t.embedded_order as usize + 1);
        assert!(above > 1e-4, "{}: b̂ meets the order-{} conditions too", t.name, t.embedded_order + 1);
        // first same as last: the last stage is the new solution
        let last = t.stages - 1;
        assert_eq!(t.a[last][..last], t.b[..last], "{}", t.name);
        assert_eq!((t.c[last], t.b[last]), (1.0, 0.0), "{}", t.name);
    }
}

#[test]
fn the_real_stability_intervals_are_the_known_ones() {
    // |R(−x)| ≤ 1 on [0, x]: literature values (Hairer & Wanner, Fig. IV.2.1; RK4 2.785)
    let rk4 = Tableau {
        name: "rk4",
        stages: 4,
        c: [0.0, 0.5, 0.5, 1.0, 0.0, 0.0, 0.0],
        a: {
            let mut a = [[0.0; MAX_STAGES]; MAX_STAGES];
            a[1][0] = 0.5;
            a[2][1] = 0.5;
            a[3][2] = 1.0;
            a
        },
        b: [1.0 / 6.0, 1.0 / 3.0, 1.0 / 3.0, 1.0 / 6.0, 0.0, 0.0, 0.0],
        b_hat: [0.0; MAX_STAGES],
        order: 4,
        embedded_order: 3,
    };
    let x = rk4.real_stability_interval();
    assert!((x - 2.7853).abs() < 1e-4, "rk4 {x}");
    // RK4's stability polynomial 1 + z + z²/2 + z³/6 + z⁴/24, by hand, at its interval's end
    let p = |z: f64| 1.0 + z + z * z / 2.0 + z.powi(3) / 6.0 + z.powi(4) / 24.0;
    assert!((rk4.stability(-x) - p(-x)).abs() < 1e-14 && (p(-x).abs() - 1.0).abs() < 1e-9);
    // bs3: R = 1 + z + z²/2 + z³/6 exactly (3 stages of order 3) → 2.5127
    let x = BOGACKI_SHAMPINE_32.real_stability_interval();
    assert!((x - 2.5127).abs() < 1e-4, "bs3 {x}");
    let x = DORMAND_PRINCE_54.real_stability_interval();
    assert!((x - 3.3066).abs() < 1e-3, "dopri5 {x}");
    let x = TSITOURAS_54.real_stability_interval();
    assert!(x > 3.0 && x < 4.0, "tsit5 {x}");
    for t in &PAIRS {
        let f = t.guard_factor();
        assert!((f - t.real_stability_interval() / 2.78).abs() < 1e-15);
    }
}

/// `y' = (−y₂, y₁, y₃²)` from `(1, 0, 1)`: `(cos t, sin t, 1/(1 − t))`.
/// The global error of the third, nonlinear component changes sign along
/// the way (its errors at 8, 16 and 32 steps are not in a steady ratio), so
/// the observed order is read on the oscillator; the nonlinear trees are
/// the order conditions' test.
fn analytic(y: &[f64; 3]) -> [f64; 3] {
    [-y[1], y[0], y[2] * y[2]]
}

fn exact(t: f64) -> [f64; 3] {
    [t.cos(), t.sin(), 1.0 / (1.0 - t)]
}

fn max_error(a: &[f64; 3], b: &[f64; 3]) -> f64 {
    (0..3).map(|i| (a[i] - b[i]).abs()).fold(0.0, f64::max)
}

fn oscillator_error(a: &[f64; 3], b: &[f64; 3]) -> f64 {
    (a[0] - b[0]).hypot(a[1] - b[1])
}

/// Fixed steps of `t` to `t_end`: the global error, and the first step's error estimate.
fn fixed_steps(t: &Tableau, steps: usize, t_end: f64) -> (f64, f64) {
    let h = t_end / steps as f64;
    let mut x = exact(0.0);
    let mut k = [[0.0; 3]; MAX_STAGES];
    let mut estimate = None;
    for _ in 0..steps {
        k[0] = analytic(&x);
        let (y, e) = embedded_step(t, &x, &mut k, h, analytic);
        estimate.get_or_insert(e.iter().map(|v| v.abs()).fold(0.0, f64::max));
        x = y;
    }
    let estimate = estimate.unwrap();
    (oscillator_error(&x, &exact(t_end)), estimate)
}

#[test]
fn each_pair_converges_at_its_order_and_estimates_at_the_embedded_order() {
    for t in &PAIRS {
        // coarse enough that rounding stays far below the errors (1e-6 … 1e-13)
        let (coarse, est_coarse) = fixed_steps(t, 8, 0.5);
        let (fine, est_fine) = fixed_steps(t, 16, 0.5);
        assert!(fine > 1e-14, "{}: {fine:e}", t.name);
        let order = (coarse / fine).log2();
        assert!((order - f64::from(t.order)).abs() < 0.3, "{}: observed order {order}", t.name);
        // the estimate is a local error: h^(p̂+1) (of the first step, at h = 1/16 and 1/32)
        let local = (est_coarse / est_fine).log2();
        let expected = f64::from(t.embedded_order + 1);
        assert!((local - expected).abs() < 0.3, "{}: estimate order {local}", t.name);
    }
}

#[test]
fn the_step_control_meets_the_tolerance_lands_on_the_end_and_counts_its_work() {
    for t in PAIRS {
        let name = t.name;
        let stages = t.stages as u64;
        for tol in [1e-4, 1e-7, 1e-10] {
            let tolerances = Tolerances { rtol: tol, atol: tol };
            let mut stepper = Stepper::new(t.clone(), tolerances, [1.0; 3], 0.05);
            stepper.propose(1e-3);
            let x0 = exact(0.0);
            let mut x = x0;
            let mut k1 = analytic(&x);
            let mut evaluations = 1;
            // ten segments, as between controller ticks
            for seg in 0..10 {
                let (t0, t1) = (seg as f64 * 0.05, (seg + 1) as f64 * 0.05);
                let (y, last) = stepper.advance(&x, &k1, t0, t1, analytic, |_| true).unwrap();
                x = y;
                // the FSAL stage is f at the solution, bit for bit
                k1 = last.expect("no projection moved the state");
                assert_eq!(k1, analytic(&x));
            }
            let err = max_error(&x, &exact(0.5));
            // a global error within a small multiple of the tolerance per unit time
            assert!(err < 10.0 * tol && err > 0.0, "{name} tol {tol:e}: error {err:e}");
            let c = stepper.counters;
            evaluations += c.evaluations;
            // FSAL: stages − 1 per attempted step
            assert_eq!(c.evaluations, (stages - 1) * (c.accepted + c.rejected), "{name} {c:?}");
            assert!(c.accepted >= 10 && evaluations > 0);
        }
    }
}

#[test]
fn the_guard_caps_the_step_and_a_hopeless_tolerance_fails_cleanly() {
    // the guard: a tolerance that allows any step still takes steps of at most max_step
    let mut s = Stepper::new(DORMAND_PRINCE_54, Tolerances { rtol: 1e3, atol: 1e3 }, [1.0; 3], 0.01);
    let x = exact(0.0);
    s.advance(&x, &analytic(&x), 0.0, 0.5, analytic, |_| true).unwrap();
    assert_eq!(s.counters.accepted, 50);
    assert_eq!(s.counters.rejected, 0);
    // a tolerance below the rounding of the solution: the step shrinks to the minimum, and the error says so
    let mut s = Stepper::new(DORMAND_PRINCE_54, Tolerances { rtol: 1e-300, atol: 1e-300 }, [1.0; 3], 0.01);
    let failure = s.advance(&x, &analytic(&x), 0.0, 0.5, analytic, |_| true).unwrap_err();
    assert!(
        matches!(failure, stewart_sim::adaptive::StepFailure::TooSmall { step, .. } | stewart_sim::adaptive::StepFailure::TooManyRejections { step, .. } if step < 1e-3),
        "{failure:?}"
    );
    // a rate that is NaN past t = 0.1: rejected until the run gives up, never a hang
    let mut s = Stepper::new(DORMAND_PRINCE_54, Tolerances { rtol: 1e-6, atol: 1e-6 }, [1.0; 3], 0.01);
    let poisoned = |y: &[f64; 3]| if y[1] > 0.1 { [f64::NAN; 3] } else { analytic(y) };
    let failure = s.advance(&x, &analytic(&x), 0.0, 0.5, poisoned, |_| true).unwrap_err();
    let text = SimulationError::Step(failure).to_string();
    assert!(text.contains("adaptive integrator") && text.contains("rtol/atol"), "{text}");
}

fn paper_run(options: &SimOptions) -> Result<Run, SimulationError> {
    let plant = Plant::davliakos2008();
    let (s0, _) = plant.equilibrium(plant.geometry().neutral()).unwrap();
    let model = ControllerModel::from_plant(&plant, Mismatch::NONE).unwrap();
    let mut c = ModelBasedController::new(model, ModelBasedOptions::default()).unwrap();
    c.reset(s0.pose);
    let traj = Trajectory::Paper(PaperTrajectory::new(s0.pose));
    simulate(&plant, &mut c, &traj, s0, options)
}

/// The adaptive integrator as `--integrator bs3` gives it, default tolerances.
fn bs3() -> Integrator {
    let config = RunConfig { integrator: IntegratorName::Bs3, ..RunConfig::default() };
    let integrator = config.sim_options().unwrap().integrator;
    assert_eq!(
        integrator,
        Integrator::Adaptive { pair: Pair::BogackiShampine32, tolerances: stewart_sim::adaptive::DEFAULT_TOLERANCES }
    );
    integrator
}

/// Largest position [m] and orientation [rad] deviation between two runs' records.
fn deviation(a: &Run, b: &Run) -> (f64, f64) {
    assert_eq!(a.records.len(), b.records.len());
    let mut worst: (f64, f64) = (0.0, 0.0);
    for (x, y) in a.records.iter().zip(&b.records) {
        // the fine run's sample times are multiples of 1e-5 s: equal within rounding
        assert!((x.time - y.time).abs() < 1e-12, "{} and {}", x.time, y.time);
        worst.0 = worst.0.max((x.pose.position - y.pose.position).norm());
        worst.1 = worst.1.max(x.pose.orientation.angle_to(&y.pose.orientation));
    }
    worst
}

/// Item 3 of the accuracy claim on a debug-build horizon: the first 0.3 s
/// of the reference run (the saturated start-up included) against fixed
/// RK4 at dt = 1e-5 s; the 10 s comparison is the `adaptive` bench
/// (BENCHMARKS.md, "Adaptive integrator").
#[test]
fn the_default_tolerance_stays_within_10_um_and_a_thousandth_of_a_degree_of_fine_rk4() {
    let horizon = SimOptions { duration: 0.3, ..SimOptions::default() };
    let fine = paper_run(&SimOptions { dt: 1e-5, ..horizon }).unwrap();
    let rk4 = paper_run(&horizon).unwrap();
    let adaptive = paper_run(&SimOptions { integrator: bs3(), ..horizon }).unwrap();
    let (dp, dq) = deviation(&adaptive, &fine);
    assert!(dp < 10e-6, "position {dp:e} m");
    assert!(dq < 1e-3f64.to_radians(), "orientation {:e} deg", dq.to_degrees());
    // records at the same times as RK4's
    let times = |r: &Run| r.records.iter().map(|x| x.time).collect::<Vec<_>>();
    assert_eq!(times(&adaptive), times(&rk4));
    assert_eq!(rk4.evaluations, 4 * rk4.steps + rk4.records.len() as u64);
}

/// The cost half of the claim on the whole 10 s reference run: at least 3×
/// fewer plant evaluations than RK4 at dt = 1e-4 s (whose count, 4 per step
/// and one per record, is checked above). The start-up alone, saturated,
/// needs short steps: over its first 0.3 s the ratio is about 2.3.
#[test]
fn the_reference_run_needs_a_third_of_rk4s_evaluations() {
    let options = SimOptions { integrator: bs3(), ..SimOptions::default() };
    let run = paper_run(&options).unwrap();
    let rk4 = 4 * options.steps() + options.record_count();
    assert!(run.evaluations * 3 <= rk4, "{} evaluations against RK4's {rk4}", run.evaluations);
    assert_eq!(run.records.len() as u64, options.record_count());
    // every controller tick starts an interval with a fresh first stage, and each step costs 3 more (FSAL)
    assert!(
        run.evaluations >= 4 * 10_000 && run.steps >= 10_000,
        "{} steps, {} evaluations",
        run.steps,
        run.evaluations
    );
}

#[test]
fn the_options_are_validated_and_a_continuous_law_is_refused() {
    let base = SimOptions { duration: 0.01, ..SimOptions::default() };
    for (field, rtol, atol) in
        [("rtol", 0.0, 1e-8), ("rtol", f64::NAN, 1e-8), ("atol", 1e-6, -1.0), ("atol", 1e-6, f64::INFINITY)]
    {
        let integrator = Integrator::Adaptive { pair: Pair::DormandPrince54, tolerances: Tolerances { rtol, atol } };
        let err = paper_run(&SimOptions { integrator, ..base }).unwrap_err();
        let text = err.to_string();
        assert!(text.contains(field) && text.contains("must be finite and > 0"), "{text}");
    }
    let err = paper_run(&SimOptions { integrator: bs3(), control_rate: ControlRate::Continuous, ..base }).unwrap_err();
    assert!(err.to_string().contains("control_rate") && err.to_string().contains("rk4"), "{err}");
    // the ideal actuator's force jumps at rest: refused, naming the option
    let plant = Plant::davliakos2008().ideal();
    let err = SimOptions { integrator: bs3(), ..base }.validate(&plant).unwrap_err();
    assert!(err.to_string().contains("integrator") && err.to_string().contains("plant ideal"), "{err}");
    assert!(base.validate(&plant).is_ok());
    // through the option table: the names, and the values checked by RunConfig::validate
    let mut config = RunConfig { rtol: -1.0, ..RunConfig::default() };
    assert!(config.validate().unwrap_err().to_string().contains("rtol"));
    config.rtol = 1e-6;
    config.atol = f64::NAN;
    assert!(config.validate().unwrap_err().to_string().contains("atol"));
}

/// `∂ṗ/∂p` of every chamber by central differences of the plant's rates.
fn chamber_eigenvalues(plant: &Plant, state: &stewart_core::plant::State, input: &Input) -> Vec<f64> {
    let mut out = vec![];
    for leg in 0..6 {
        for side in 0..2 {
            let d = 1.0; // Pa: the rates are piecewise smooth on the scale of the laminar band (0.5 bar)
            let at = |dp: f64| {
                let mut s = *state;
                s.pressures[leg][side] += dp;
                derivative(plant, &s, input).pressure_rates[leg][side]
            };
            out.push((at(d) - at(-d)) / (2.0 * d));
        }
    }
    out
}

#[test]
fn the_local_guard_is_the_chambers_stability_bound_where_they_are_and_never_below_the_plants() {
    let plant = Plant::davliakos2008();
    let (s0, hold) = plant.equilibrium(plant.geometry().neutral()).unwrap();
    let other = plant.ideal().max_stable_dt();
    let worst = plant.max_stable_dt();
    let ps = plant.supply().pressure;
    let p_tr = plant.valve().transition_pressure();
    let rated = plant.valve().rated_command();
    // at rest under the holding commands; then leg 1 fully open with its cap chamber within the laminar band of the supply
    let mut open = s0;
    open.pressures[0][0] = ps - 0.3 * p_tr;
    let mut commands = hold;
    commands[0] = rated;
    let cases = [(s0, Input::new(hold)), (open, Input::new(commands))];
    for (state, input) in cases {
        let bound = local_stable_dt(&plant, &state, &input, other);
        assert!(bound >= worst, "{bound:e} below the worst case {worst:e}");
        let fastest = chamber_eigenvalues(&plant, &state, &input).into_iter().map(f64::abs).fold(0.0, f64::max);
        let from_differences = (RK4_REAL_STABILITY / fastest).min(other).max(worst);
        assert!(
            (bound - from_differences).abs() < 1e-4 * from_differences,
            "local bound {bound:e} against {from_differences:e} from the rates' differences"
        );
    }
    // the open chamber: its own bound, between the worst case and the friction's
    let bound = local_stable_dt(&plant, &open, &Input::new(commands), other);
    assert!(bound > 1.5 * worst && bound < other, "{bound:e}");
    // the ideal plant has no chambers: its bound is the plant's
    let ideal = plant.ideal();
    assert_eq!(local_stable_dt(&ideal, &s0, &Input::new(hold), other), ideal.max_stable_dt());
}

#[test]
fn the_guard_holds_a_loose_tolerance_at_the_plants_bound() {
    // a tolerance that would allow any step: every step within the guard, so ≥ duration / (local bound · factor) steps
    let loose = Integrator::Adaptive { pair: Pair::BogackiShampine32, tolerances: Tolerances { rtol: 1e3, atol: 1e3 } };
    let options = SimOptions { duration: 0.05, integrator: loose, ..SimOptions::default() };
    let run = paper_run(&options).unwrap();
    let plant = Plant::davliakos2008();
    let longest = plant.ideal().max_stable_dt() * BOGACKI_SHAMPINE_32.guard_factor();
    assert!(run.steps as f64 >= 0.05 / longest, "{} steps", run.steps);
    assert!(run.steps >= 50, "at least one step per controller tick: {}", run.steps);
}

#[test]
fn accepted_states_keep_the_vapour_floor_and_say_when_it_moved_them() {
    use stewart_core::hydraulics::VAPOUR_PRESSURE;
    use stewart_sim::adaptive::floor_pressures;
    let plant = Plant::davliakos2008();
    let (s0, _) = plant.equilibrium(plant.geometry().neutral()).unwrap();
    let mut x = s0.to_array();
    assert!(floor_pressures(&mut x), "an equilibrium is above the floor");
    let mut low = s0;
    low.pressures[2][1] = -5e5;
    let mut x = low.to_array();
    assert!(!floor_pressures(&mut x));
    let floored = stewart_core::plant::State::from_array(&x);
    assert_eq!(floored.pressures[2][1], VAPOUR_PRESSURE);
    assert_eq!(floored.pressures[2][0], s0.pressures[2][0]);
}

#[test]
fn a_tolerance_no_step_can_meet_ends_the_run_with_a_step_error() {
    let hopeless =
        Integrator::Adaptive { pair: Pair::BogackiShampine32, tolerances: Tolerances { rtol: 1e-300, atol: 1e-300 } };
    let err = paper_run(&SimOptions { duration: 0.01, integrator: hopeless, ..SimOptions::default() }).unwrap_err();
    assert!(matches!(err, SimulationError::Step(_)), "{err:?}");
    assert_eq!(err.time(), Some(0.0));
    let text = err.to_string();
    assert!(text.contains("at t = 0.0000 s") && text.contains("loosen rtol/atol or use integrator rk4"), "{text}");
}

/// A plant without spool dynamics, accumulator or LuGre friction has zero
/// rates past the first `CORE_STATE_LEN` scalars, so the plant's stepper
/// integrates those alone: the same states, steps and evaluations, bit for
/// bit, as a stepper integrating every scalar of the array; and it does
/// advance the optional states of a plant that has them.
#[test]
fn the_plant_stepper_holds_only_the_states_its_plant_does_not_integrate() {
    use stewart_core::Twist;
    use stewart_core::hydraulics::{FrictionModel, SpoolDynamics, Valve};
    use stewart_core::math::{Vec3, Vec6};
    use stewart_core::plant::{CORE_STATE_LEN, STATE_LEN, State};
    use stewart_sim::adaptive::{DEFAULT_TOLERANCES, floor_pressures, plant_rates, plant_stepper};
    let d = Plant::davliakos2008();
    let with = |f: &dyn Fn(&mut stewart_core::plant::PlantParameters)| {
        let mut p = d.params().clone();
        f(&mut p);
        Plant::new(p).unwrap()
    };
    let spool = with(&|p| {
        if let Valve::Servo(v) = &mut p.valve {
            v.spool = SpoolDynamics::FirstOrder { time_constant: 2e-3 };
        }
    });
    let lugre = with(&|p| p.friction.model = FrictionModel::LuGre { stiffness: 1e6, damping: 2e3 });
    for (name, plant, optional) in [
        ("davliakos2008", d.clone(), false),
        ("bose", Plant::bose(0.2).unwrap(), false),
        ("spool", spool, true),
        ("LuGre", lugre, true),
    ] {
        let (mut s0, hold) = plant.equilibrium(plant.geometry().neutral()).unwrap();
        s0.twist = Twist::new(Vec3::new(0.05, -0.2, 0.3), Vec3::new(0.1, 0.05, -0.2));
        let input = Input::new(hold + Vec6::new(2e-3, -1e-3, 4e-3, -3e-3, 0.0, 1e-3));
        let run = |mut stepper: Stepper<STATE_LEN>| {
            let mut x = s0.to_array();
            for tick in 0..20 {
                let k1 = plant_rates(&plant, &State::from_array(&x), &input);
                let rate = |a: &[f64; STATE_LEN]| plant_rates(&plant, &State::from_array(a), &input);
                let t = tick as f64 * 1e-3;
                x = stepper.advance(&x, &k1, t, t + 1e-3, rate, floor_pressures).unwrap().0;
            }
            (x.map(f64::to_bits), stepper.counters)
        };
        let lean = plant_stepper(&plant, BOGACKI_SHAMPINE_32, DEFAULT_TOLERANCES);
        let full = plant_stepper(&plant, BOGACKI_SHAMPINE_32, DEFAULT_TOLERANCES).integrating_first(STATE_LEN);
        let (a, b) = (run(lean), run(full));
        assert_eq!(a, b, "{name}");
        let moved =
            a.0[CORE_STATE_LEN..].iter().zip(&s0.to_array()[CORE_STATE_LEN..]).any(|(x, x0)| *x != x0.to_bits());
        assert_eq!(moved, optional, "{name}: the optional states moved: {moved}");
    }
}
