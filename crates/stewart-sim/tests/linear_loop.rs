//! The linearised closed loop against the sine tests at small amplitude.

use std::sync::atomic::AtomicBool;
use stewart_sim::config::{LawName, RunConfig};
use stewart_sim::frequency::{SineTests, frequency_response, linear_response, linearize_loop};

fn compare(base: &RunConfig, freqs: &[f64], tests: &SineTests) -> Vec<(f64, f64, f64, f64, f64)> {
    let lin = linear_response(base, freqs).unwrap();
    let sim = frequency_response(base, freqs, tests, 2, &AtomicBool::new(false), &mut || {}).unwrap();
    lin.iter()
        .zip(&sim)
        .map(|(l, s)| (l.frequency_hz, s.gain, l.gain, s.phase_rad.to_degrees(), l.phase_rad.to_degrees()))
        .collect()
}

#[test]
#[ignore]
fn measure() {
    let freqs: Vec<f64> = std::env::var("FREQS").unwrap_or("1,5,10,20,40,80".into()).split(',').map(|s| s.parse().unwrap()).collect();
    let law = std::env::var("LAW").unwrap_or("observer-force-loop".into());
    let axis = std::env::var("AXIS").unwrap_or("heave".into());
    let amp: f64 = std::env::var("AMP").unwrap_or("1e-4".into()).parse().unwrap();
    let law = match law.as_str() { "force-loop" => LawName::ForceLoop, _ => LawName::ObserverForceLoop };
    let base = RunConfig { law, axis, sine_amplitude: amp, ..RunConfig::default() };
    for step in [1e-6, 1e-5, 1e-4, 1e-3] { let l = stewart_sim::frequency::linearize_loop_with_step(&base, step).unwrap(); println!("step {step:e} rho {:?} H(5) {}", l.spectral_radius(), l.response(5.0)); }
    let l = linearize_loop(&base).unwrap();
    println!("n {} plant {} rho {:?}", l.phi.nrows(), l.plant_states, l.spectral_radius());
    let n = l.phi.nrows();
    let mut v = nalgebra::DVector::<f64>::from_element(n, 1.0);
    for _ in 0..400 { v = &l.phi * &v; v /= v.norm(); }
    let mut idx: Vec<usize> = (0..n).collect();
    idx.sort_by(|a, b| v[*b].abs().partial_cmp(&v[*a].abs()).unwrap());
    println!("dominant {:?}", idx[..8].iter().map(|&i| (i, v[i])).collect::<Vec<_>>());
    for j in 24..n { let col = l.phi.column(j); let (mi, mv) = col.iter().enumerate().max_by(|a,b| a.1.abs().partial_cmp(&b.1.abs()).unwrap()).unwrap(); print!("{j}:{:.3}/{mi}:{mv:.3e} ", l.phi[(j,j)]); }
    println!();
    let tests = SineTests { settle: 0.5, periods: 4, ..SineTests::default() };
    for r in compare(&base, &freqs, &tests) {
        println!("{:6.1} Hz gain sim {:.4} lin {:.4} ({:+.2} %)  phase sim {:8.2} lin {:8.2} ({:+.2} deg)", r.0, r.1, r.2, 100.0 * (r.1 / r.2 - 1.0), r.3, r.4, r.3 - r.4);
    }
}
