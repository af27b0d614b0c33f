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
//! Run: `cargo bench --bench closed_loop`

use criterion::{Criterion, SamplingMode, criterion_group, criterion_main};
use std::hint::black_box;
use std::path::PathBuf;
use std::time::Duration;
use stewart::sim::config::{LawName, RunConfig};
use stewart::sim::run::run_config;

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

    for (name, out) in [("paper_10s", None), ("paper_10s_mcap", Some(mcap.as_path()))] {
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

criterion_group!(benches, closed_loop);
criterion_main!(benches);
