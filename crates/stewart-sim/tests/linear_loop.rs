//! The linearised closed loop against the sine tests at small amplitude
//! (docs/analysis.md, "The linearised closed loop").

use std::f64::consts::PI;
use std::sync::atomic::AtomicBool;
use stewart_core::plant::{Plant, PlantParameters};
use stewart_core::trajectory::Axis;
use stewart_sim::batch::{Job, run_many};
use stewart_sim::config::RunConfig;
use stewart_sim::frequency::{
    LOOP_STEP, SineTests, frequency_response, linear_response, linearize_loop_around, linearize_loop_with_step,
    response_of, test_config,
};

/// The default law (observer-force-loop) at 0.1 mm of heave and 0.1 mrad of
/// roll: the sine tests' gain agrees with the linear prediction to 3 % and
/// the phase to 2° at 1-2 Hz heave and 1-5 Hz roll (measured: at most
/// 1.7 % and 1.4°). From about 2 Hz in heave the legs slide past the
/// friction's regularisation speed and they part (docs/analysis.md).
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
/// 1e-4 of each entry's scale give `H` at 5 Hz within 0.5 % of each other,
/// and the same stable loop (LAPACK's balanced eigenvalues of the same `Φ`:
/// 0.99251 at rest; without balancing the Schur iteration reported 5 to 7).
#[test]
fn the_prediction_is_independent_of_the_difference_step() {
    let base = RunConfig { axis: "roll".into(), ..RunConfig::default() };
    let (fine, coarse) =
        (linearize_loop_with_step(&base, 1e-5).unwrap(), linearize_loop_with_step(&base, 1e-4).unwrap());
    let (a, b) = (fine.response(5.0), coarse.response(5.0));
    assert!((a - b).norm() < 5e-3 * b.norm(), "{a} {b}");
    let (ra, rb) = (fine.spectral_radius().unwrap(), coarse.spectral_radius().unwrap());
    assert!(ra < 1.0 && rb < 1.0 && (ra - rb).abs() < 1e-5, "{ra} {rb}");
}

/// The paper's plant with its friction made the same both ways (the
/// retraction side given the extension side's values): the slope at rest
/// is then one number, the loop is smooth there, and sine tests of 1 µm and
/// 1 µrad agree with the linearised loop to 1 % in gain and 0.5° in phase
/// from 2 to 20 Hz (measured: at most 0.3 % and 0.15°). With the paper's
/// friction the two slopes at rest differ by 16 % and they part by up to
/// 7 % (docs/analysis.md).
#[test]
fn with_friction_alike_both_ways_small_sine_tests_agree_with_the_linearised_loop() {
    let mut parameters: PlantParameters = Plant::davliakos2008().into();
    parameters.friction.retraction = parameters.friction.extension;
    let plant = Plant::new(parameters).unwrap();
    let tests = SineTests { settle: 1.0, periods: 4, ..SineTests::default() };
    let freqs = [2.0, 5.0, 20.0];
    for (axis, name) in [(Axis::Heave, "heave"), (Axis::Roll, "roll")] {
        let base = RunConfig { axis: name.into(), sine_amplitude: 1e-6, ..RunConfig::default() };
        let lin = linearize_loop_around(&base, &plant, LOOP_STEP).unwrap();
        let jobs = freqs
            .iter()
            .map(|&f| {
                let config = test_config(&base, f, &tests).unwrap();
                let setup = config.build_around(plant.clone()).unwrap();
                Job { config, setup }
            })
            .collect();
        let home = *plant.geometry().neutral();
        for (ended, f) in run_many(jobs, 2, &AtomicBool::new(false), &mut || {}).into_iter().zip(freqs) {
            let sim = response_of(&ended.unwrap().run.records, axis, &home, f, tests.settle).unwrap();
            let h = lin.response(f);
            assert!((sim.gain / h.norm() - 1.0).abs() < 0.01, "{name} {f} Hz: {sim:?} {h}");
            let phase = (sim.phase_rad - h.arg() + PI).rem_euclid(2.0 * PI) - PI;
            assert!(phase.abs() < 0.5f64.to_radians(), "{name} {f} Hz: {sim:?} {h}");
        }
    }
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
    // a rate so slow that one period would run for ages is refused, not run
    let slow = RunConfig { control_rate: serde_json::from_value(serde_json::json!("1e-308")).unwrap(), ..base.clone() };
    let e = linear_response(&slow, &[1.0]).unwrap_err().to_string();
    assert!(e.starts_with("invalid control_rate = 1e-308: is too slow for the linearised closed loop"), "{e}");
    // above the control rate's Nyquist frequency the sampled loop has no response of its own
    let e = linear_response(&base, &[501.0]).unwrap_err().to_string();
    assert!(e.starts_with("invalid frequencies = 501: is above the Nyquist frequency"), "{e}");
    assert!(linear_response(&base, &[1e308]).is_err());
}

/// At control rates above 1 kHz the difference step shrinks with the
/// period (a position step `h` reads as a speed `h/T`, which must stay
/// below the friction's regularisation speed): at 5 and 10 kHz the
/// prediction at 1 Hz is the same for steps 10× apart (to 0.5 %), stable,
/// and the 1 µm sine test's to 1 % (measured 0.02 %); with the step of
/// 1 kHz it was 0.14 at 10 kHz against the sine test's 1.004.
#[test]
fn at_faster_control_rates_the_prediction_is_the_sine_tests() {
    let tests = SineTests { settle: 1.0, periods: 2, ..SineTests::default() };
    for rate in ["5000", "10000"] {
        let control_rate = serde_json::from_value(serde_json::json!(rate)).unwrap();
        let base = RunConfig { axis: "heave".into(), sine_amplitude: 1e-6, control_rate, ..RunConfig::default() };
        let (a, b) = (
            linearize_loop_with_step(&base, LOOP_STEP).unwrap(),
            linearize_loop_with_step(&base, 0.1 * LOOP_STEP).unwrap(),
        );
        let (ha, hb) = (a.response(1.0), b.response(1.0));
        assert!((ha - hb).norm() < 5e-3 * hb.norm(), "{rate} Hz: {ha} {hb}");
        assert!(a.spectral_radius().unwrap() < 1.0, "{rate} Hz");
        let lin = linear_response(&base, &[1.0]).unwrap();
        let sim = frequency_response(&base, &[1.0], &tests, 2, &AtomicBool::new(false), &mut || {}).unwrap();
        assert!((sim[0].gain / lin[0].gain - 1.0).abs() < 0.01, "{rate} Hz: {lin:?} {sim:?}");
        assert!((sim[0].phase_rad - lin[0].phase_rad).abs() < 1f64.to_radians(), "{rate} Hz: {lin:?} {sim:?}");
    }
}

/// A loop with no steady response is refused, not predicted: one that
/// creeps (the compressible and the paper law) or sinks (the ideal plant,
/// or gains past stability) at neutral, saying why; the laws at rest are
/// predicted, the force loop's unused observer modes on the unit circle
/// included.
#[test]
fn a_loop_without_a_rest_or_unstable_has_no_prediction() {
    use stewart_sim::config::LawName;
    use stewart_sim::frequency::ResponseError;
    let ideal = serde_json::from_value(serde_json::json!("ideal")).unwrap();
    for (config, what) in [
        (RunConfig { law: LawName::Compressible, ..RunConfig::default() }, "law compressible"),
        (RunConfig { law: LawName::Paper, ..RunConfig::default() }, "law paper"),
        (RunConfig { plant: ideal, ..RunConfig::default() }, "plant ideal"),
        (RunConfig { natural_frequency: 1e6, ..RunConfig::default() }, "observer-force-loop"),
    ] {
        let err = linear_response(&config, &[1.0]).unwrap_err();
        assert!(matches!(err, ResponseError::NoPrediction(_)), "{what}: {err}");
        let text = err.to_string();
        assert!(text.starts_with("no linear prediction: the closed loop (") && text.contains(what), "{text}");
    }
    for law in [LawName::ObserverForceLoop, LawName::ForceLoop] {
        let lin = linear_response(&RunConfig { law, ..RunConfig::default() }, &[1.0]).unwrap();
        assert!((lin[0].gain - 1.0).abs() < 0.1, "{law:?}: {lin:?}");
    }
}
