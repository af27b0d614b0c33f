//! The linearised closed loop against the sine tests at small amplitude
//! (docs/analysis.md, "The linearised closed loop").

use std::sync::atomic::AtomicBool;
use stewart_sim::config::RunConfig;
use stewart_sim::frequency::{SineTests, frequency_response, linear_response, linearize_loop_with_step};

/// The default law (observer-force-loop) at 0.1 mm of heave and 0.1 mrad of
/// roll: the sine tests' gain agrees with the linear prediction to 3 % and
/// the phase to 2° at 1-2 Hz heave and 1-5 Hz roll (measured: at most
/// 1.7 % and 1.4°). Above 3 Hz in heave they part (docs/analysis.md).
#[test]
fn sine_tests_at_small_amplitude_agree_with_the_linearised_loop() {
    let tests = SineTests { settle: 0.5, periods: 4, ..SineTests::default() };
    for (axis, amplitude, freqs) in [("heave", 1e-4, [1.0, 2.0]), ("roll", 1e-4, [1.0, 5.0])] {
        let base = RunConfig { axis: axis.into(), sine_amplitude: amplitude, ..RunConfig::default() };
        let lin = linear_response(&base, &freqs).unwrap();
        let sim = frequency_response(&base, &freqs, &tests, 2, &AtomicBool::new(false), &mut || {}).unwrap();
        for (l, s) in lin.iter().zip(&sim) {
            assert!((s.gain / l.gain - 1.0).abs() < 0.03, "{axis}: {l:?} {s:?}");
            assert!((s.phase_rad - l.phase_rad).abs() < 2f64.to_radians(), "{axis}: {l:?} {s:?}");
        }
    }
}

/// The prediction does not hang on the difference step: steps of 1e-5 and
/// 1e-4 of each entry's scale give `H` at 5 Hz within 0.5 % of each other.
#[test]
fn the_prediction_is_independent_of_the_difference_step() {
    let base = RunConfig { axis: "roll".into(), ..RunConfig::default() };
    let a = linearize_loop_with_step(&base, 1e-5).unwrap().response(5.0);
    let b = linearize_loop_with_step(&base, 1e-4).unwrap().response(5.0);
    assert!((a - b).norm() < 5e-3 * b.norm(), "{a} {b}");
}

#[test]
fn bad_options_are_refused_naming_the_field() {
    let base = RunConfig::default();
    assert!(linear_response(&base, &[]).unwrap_err().to_string().contains("frequencies"));
    assert!(linear_response(&base, &[-1.0]).unwrap_err().to_string().contains("frequencies"));
    let pid = RunConfig { controller: stewart_sim::config::ControllerName::Pid, ..RunConfig::default() };
    assert!(linear_response(&pid, &[1.0]).unwrap_err().to_string().contains("controller"));
    let axis = RunConfig { axis: "up".into(), ..RunConfig::default() };
    assert!(linear_response(&axis, &[1.0]).unwrap_err().to_string().contains("axis"));
}
