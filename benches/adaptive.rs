//! Accuracy and cost of the integrators on the 10 s reference run
//! (`RunConfig::default()` with the compressible law: `davliakos2008`
//! hydraulic plant, [D&P] eq. 23, 1 kHz control, 500 Hz records), each against fixed
//! RK4 at dt = 1e-5 s: the largest position and orientation deviation at
//! any record sample, the plant derivative evaluations (the records'
//! included), the wall time of the run (best of `STEWART_BENCH_RUNS`,
//! default 3) and the share of it spent in plant steps (the rest:
//! controller, trajectory, records), all in one process. Dormand–Prince and
//! Tsitouras 5(4) are measured beside the `bs3` integrator, through the
//! library.
//!
//! Run: `cargo bench --bench adaptive`

use std::time::Instant;
use stewart::sim::adaptive::{Pair, Tolerances};
use stewart::sim::config::{LawName, RunConfig};
use stewart::sim::run::run_setup;
use stewart::sim::{Integrator, Record, Run};

/// The run of `config` under `integrator`, best wall time of `repeats`
/// (setup excluded, as in `Metrics::wall_time_s`; loop, controller and
/// records included).
fn run(config: &RunConfig, integrator: Integrator, repeats: usize) -> (Run, f64) {
    let mut best = f64::INFINITY;
    let mut last = None;
    for _ in 0..repeats.max(1) {
        let mut setup = config.build().expect("the reference run builds");
        setup.options.integrator = integrator;
        let t = Instant::now();
        let run = run_setup(config, setup, None, None, &mut |_| {}).expect("the reference run completes").run;
        best = best.min(t.elapsed().as_secs_f64());
        last = Some(run);
    }
    (last.unwrap(), best)
}

fn deviation(a: &[Record], b: &[Record]) -> (f64, f64) {
    assert_eq!(a.len(), b.len(), "record counts");
    a.iter().zip(b).fold((0.0, 0.0), |(p, q), (x, y)| {
        assert!((x.time - y.time).abs() < 1e-9, "record times {} and {}", x.time, y.time);
        let dp = (x.pose.position - y.pose.position).norm();
        let dq = x.pose.orientation.angle_to(&y.pose.orientation);
        (f64::max(p, dp), f64::max(q, dq))
    })
}

fn main() {
    let repeats = std::env::var("STEWART_BENCH_RUNS").ok().and_then(|v| v.parse().ok()).unwrap_or(3);
    // the compressible law, as the figures of BENCHMARKS.md were measured
    let base = RunConfig { law: LawName::Compressible, ..RunConfig::default() };
    let (reference, ref_wall) = run(&RunConfig { dt: 1e-5, ..base.clone() }, Integrator::Rk4, 1);
    println!("reference: rk4 at dt = 1e-5 s, {} evaluations, {ref_wall:.3} s", reference.evaluations);
    println!();
    println!(
        "| integrator | rtol | atol | steps (rejected) | evaluations | fewer than rk4 | max position deviation | max orientation deviation | wall time | real time | in plant steps |"
    );
    println!("|---|---|---|---|---|---|---|---|---|---|---|");
    let tolerances: Vec<Tolerances> = match std::env::var("STEWART_BENCH_TOLERANCES") {
        Ok(v) => v
            .split(',')
            .map(|pair| {
                let (r, a) = pair.split_once('/').expect("rtol/atol");
                Tolerances { rtol: r.parse().expect("rtol"), atol: a.parse().expect("atol") }
            })
            .collect(),
        Err(_) => vec![
            Tolerances { rtol: 1e-4, atol: 1e-6 },
            Tolerances { rtol: base.rtol, atol: base.atol },
            Tolerances { rtol: 1e-6, atol: 1e-8 },
        ],
    };
    let mut rows = vec![("rk4 (dt = 1e-4 s)", Integrator::Rk4)];
    for (name, pair) in
        [("bs3", Pair::BogackiShampine32), ("dopri5", Pair::DormandPrince54), ("tsit5", Pair::Tsitouras54)]
    {
        for &tolerances in &tolerances {
            rows.push((name, Integrator::Adaptive { pair, tolerances }));
        }
    }
    let mut rk4_evaluations = None;
    for (name, integrator) in rows {
        let (run, wall) = run(&base, integrator, repeats);
        let rk4 = *rk4_evaluations.get_or_insert(run.evaluations);
        let (dp, dq) = deviation(&run.records, &reference.records);
        let (rtol, atol) = match integrator {
            Integrator::Adaptive { tolerances: t, .. } => (format!("{:e}", t.rtol), format!("{:e}", t.atol)),
            Integrator::Rk4 => ("-".into(), "-".into()),
        };
        println!(
            "| {name} | {rtol} | {atol} | {} ({}) | {} | {:.2}× | {:.2} µm | {:.1e}° | {:.1} ms | {:.0}× | {:.0} % |",
            run.steps,
            run.rejected_steps,
            run.evaluations,
            rk4 as f64 / run.evaluations as f64,
            dp * 1e6,
            dq.to_degrees(),
            wall * 1e3,
            run.duration / wall,
            100.0 * run.plant_time / run.wall_time,
        );
    }
}
