//! The 10 s paper scenario end to end with the compressible law: `RunConfig::default()`
//! — `davliakos2008` hydraulic plant, RK4 at dt = 1e-4 s, 1 kHz OEJF
//! model-based controller with the compressible law and the QP saturation,
//! [D&P] eq. 23 from rest, 500 Hz records, metrics — through
//! `stewart_sim::run::run_config`, the function behind `stewart simulate`.
//!
//! - `paper_10s`: without output;
//! - `paper_10s_mcap`: writing the MCAP file (lz4 chunks, 50 Hz scene) to
//!   a temporary file, removed afterwards.
//!
//! Each sample is one run (flat sampling, 10 samples), so the reported time
//! is per 10 s run; the real-time factor is 10 s over it. The runs' own
//! `plant_time_fraction` (share of the loop's wall time in the RK4 plant
//! steps) is printed as the median over the runs made here.
//!
//! `batch/run_many_8x{1,5}s_{1,2}_threads`: eight 1 s or 5 s runs of the
//! default options (the observer-force-loop law) through
//! `stewart_sim::batch::run_many`, what `stewart.simulate_many` and the
//! sine tests use, on one thread, then on two; the setups are built outside
//! the timing. The ratio of the median wall times is printed: wall time is
//! what a parallel batch is for, so the figure means something only on a
//! machine with two idle CPUs.
//!
//! Run: `cargo bench --bench closed_loop` (`-- batch` for the batch alone)

use criterion::{Criterion, SamplingMode, criterion_group, criterion_main};
use std::hint::black_box;
use std::path::PathBuf;
use std::sync::atomic::AtomicBool;
use std::time::{Duration, Instant};
use stewart::sim::batch::{Job, run_many};
use stewart::sim::config::{LawName, RunConfig};
use stewart::sim::run::{Output, run_config};

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n == 0 {
        f64::NAN
    } else if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

fn closed_loop(c: &mut Criterion) {
    // the compressible law, as the figures of BENCHMARKS.md were measured
    let config = RunConfig { law: LawName::Compressible, ..RunConfig::default() };
    let mcap: PathBuf = std::env::temp_dir().join(format!("stewart-bench-{}.mcap", std::process::id()));

    let mut group = c.benchmark_group("closed_loop");
    group.sampling_mode(SamplingMode::Flat);
    group.sample_size(10);
    group.warm_up_time(Duration::from_millis(500));
    group.measurement_time(Duration::from_secs(10));

    for (name, out) in [("paper_10s", None), ("paper_10s_mcap", Some(Output::replacing(&mcap)))] {
        let mut fractions = Vec::new();
        let mut factors = Vec::new();
        group.bench_function(name, |b| {
            b.iter(|| {
                let outcome = run_config(black_box(&config), out, None, &mut |_| {}).expect("the paper run succeeds");
                fractions.push(outcome.metrics.plant_time_fraction);
                factors.push(outcome.metrics.real_time_factor);
                outcome.metrics.rms_position_error_m
            })
        });
        // nothing to say of a bench the filter left out
        if fractions.is_empty() {
            continue;
        }
        println!(
            "{name}: {} runs, median plant_time_fraction {:.3}, median real-time factor {:.1}",
            fractions.len(),
            median(fractions),
            median(factors)
        );
    }
    group.finish();
    let _ = std::fs::remove_file(&mcap);
}

/// Eight runs on one thread and on two, and the speed-up: short runs (1 s),
/// where the batch's own cost shows, and longer ones (5 s).
fn batch(c: &mut Criterion) {
    let cancel = AtomicBool::new(false);
    let mut group = c.benchmark_group("batch");
    group.sampling_mode(SamplingMode::Flat);
    group.sample_size(10);
    group.warm_up_time(Duration::from_millis(500));
    group.measurement_time(Duration::from_secs(10));
    for duration in [1.0, 5.0] {
        let config = RunConfig { duration, ..RunConfig::default() };
        let jobs = || -> Vec<Job> {
            let job = || Job { config: config.clone(), setup: config.build().expect("the default options build") };
            (0..8).map(|_| job()).collect()
        };
        let mut walls: [Vec<f64>; 2] = [Vec::new(), Vec::new()];
        for (k, threads) in [1_usize, 2].into_iter().enumerate() {
            group.bench_function(format!("run_many_8x{duration}s_{threads}_threads"), |b| {
                b.iter_custom(|iterations| {
                    let mut total = Duration::ZERO;
                    for _ in 0..iterations {
                        let jobs = jobs();
                        let started = Instant::now();
                        let ended = run_many(black_box(jobs), threads, &cancel, &mut || {});
                        let wall = started.elapsed();
                        assert!(ended.iter().all(Result::is_ok), "every run of the batch succeeds");
                        walls[k].push(wall.as_secs_f64());
                        total += wall;
                    }
                    total
                })
            });
        }
        if walls.iter().all(|w| !w.is_empty()) {
            let [one, two] = walls.map(median);
            println!(
                "batch: 8 runs of {duration} s, median wall {one:.3} s on 1 thread, {two:.3} s on 2: speed-up {:.2}",
                one / two
            );
        }
    }
    group.finish();
}

criterion_group!(benches, closed_loop, batch);
criterion_main!(benches);
