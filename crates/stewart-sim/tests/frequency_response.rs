//! Frequency response by sine tests: the physics of the closed loop, and
//! `stewart bode` as a user runs it.

use std::process::Command;
use std::sync::atomic::AtomicBool;
use stewart_sim::config::{LawName, RunConfig};
use stewart_sim::frequency::{SineTests, frequency_response};

/// The force-loop law on the hydraulic plant, 1 mm of heave: well below its
/// bandwidth the platform follows (gain 1 within 1 %, phase 0 within 0.5°:
/// the model's feedforward cancels the lag of the error dynamics); far
/// above it, where the oil columns and the valves cannot follow, the gain
/// falls below one half.
#[test]
fn gain_is_one_at_low_frequency_and_falls_above_the_bandwidth() {
    let base =
        RunConfig { law: LawName::ForceLoop, axis: "heave".into(), sine_amplitude: 1e-3, ..RunConfig::default() };
    let tests = SineTests { settle: 0.5, periods: 2, ..SineTests::default() };
    let points = frequency_response(&base, &[0.5, 80.0], &tests, 2, &AtomicBool::new(false), &mut || {}).unwrap();
    let (low, high) = (&points[0], &points[1]);
    assert!((low.gain - 1.0).abs() < 0.01, "{low:?}");
    assert!(low.phase_rad.abs() < 0.5f64.to_radians(), "{low:?}");
    assert!(high.gain < 0.5, "{high:?}");
    assert!(high.phase_rad < -10f64.to_radians(), "{high:?}");
    // the window: whole periods after the settle time, ending at the run's end
    assert!(low.window_s[0] >= 0.5 && (low.window_s[1] - low.window_s[0] - 4.0).abs() < 1e-9, "{low:?}");
}

#[test]
fn bad_sine_tests_are_refused_naming_the_option() {
    let go = |base: &RunConfig, f: &[f64], tests: &SineTests| {
        frequency_response(base, f, tests, 1, &AtomicBool::new(false), &mut || {}).unwrap_err().to_string()
    };
    let base = RunConfig::default();
    let tests = SineTests::default();
    assert!(go(&base, &[], &tests).contains("frequencies"));
    assert!(go(&base, &[1.0, -2.0], &tests).contains("frequencies = -2"));
    assert!(go(&base, &[f64::NAN], &tests).contains("frequencies"));
    assert!(go(&base, &[1.0], &SineTests { periods: 0, ..tests }).contains("periods"));
    assert!(go(&base, &[1.0], &SineTests { settle: -1.0, ..tests }).contains("settle"));
    let zero = RunConfig { sine_amplitude: 0.0, ..RunConfig::default() };
    assert!(go(&zero, &[1.0], &tests).contains("sine_amplitude"));
    let axis = RunConfig { axis: "up".into(), ..RunConfig::default() };
    assert!(go(&axis, &[1.0], &tests).contains("axis"));
    // a frequency too low or too high for a run is the frequency's fault, not dt's or the record rate's
    let slow = go(&base, &[1e-9], &tests);
    assert!(slow.starts_with("invalid frequencies = 0.000000001: needs a sine test of 4.000e9 s"), "{slow}");
    let fast = go(&base, &[1e6], &tests);
    assert!(fast.starts_with("invalid frequencies = 1000000: needs 20 samples per period"), "{fast}");
    assert!(fast.contains("at most 500 Hz at dt = 0.0001 s"), "{fast}");
    // the caller's own bad option keeps its name
    let dt = RunConfig { dt: -1.0, ..RunConfig::default() };
    assert!(go(&dt, &[1.0], &tests).starts_with("invalid dt = -1"));
}

#[test]
fn cli_bode_prints_the_table_and_json() {
    let bode = |extra: &[&str]| {
        let args = ["bode", "--axis", "roll", "--sine-amplitude", "0.002", "--frequencies", "1,5", "--settle", "0.2"];
        let args = [&args[..], &["--periods", "1", "--law", "force-loop"], extra].concat();
        Command::new(env!("CARGO_BIN_EXE_stewart")).args(&args).output().expect("runs")
    };
    let out = bode(&["--json"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).expect("one JSON object");
    assert_eq!(v["axis"], "roll");
    assert_eq!(v["frequency_hz"], serde_json::json!([1.0, 5.0]));
    for key in ["gain", "phase_rad", "offset"] {
        assert_eq!(v[key].as_array().map(Vec::len), Some(2), "{key}: {v}");
    }
    let gain = v["gain"][0].as_f64().unwrap();
    assert!((gain - 1.0).abs() < 0.02, "{v}");
    let text = bode(&[]);
    assert!(text.status.success());
    let text = String::from_utf8_lossy(&text.stdout);
    assert!(text.contains("roll sine tests of 0.002 rad") && text.contains("phase [deg]"), "{text}");
    assert_eq!(text.lines().count(), 4, "{text}");
    // the prediction beside, the same as the library's
    let out = bode(&["--json", "--linear"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).expect("one JSON object");
    let base =
        RunConfig { axis: "roll".into(), sine_amplitude: 0.002, law: LawName::ForceLoop, ..RunConfig::default() };
    let lin = stewart_sim::frequency::linear_response(&base, &[1.0, 5.0]).unwrap();
    for (k, p) in lin.iter().enumerate() {
        assert_eq!(v["linear_gain"][k].as_f64(), Some(p.gain), "{v}");
        assert_eq!(v["linear_phase_rad"][k].as_f64(), Some(p.phase_rad), "{v}");
    }
    let text = bode(&["--linear"]);
    let text = String::from_utf8_lossy(&text.stdout);
    assert!(text.contains("linear gain") && text.lines().count() == 4, "{text}");
    let pid = bode(&["--linear", "--controller", "pid"]);
    assert_eq!(pid.status.code(), Some(2), "{}", String::from_utf8_lossy(&pid.stderr));
    assert!(String::from_utf8_lossy(&pid.stderr).contains("controller"));
    // the options each test sets for itself are refused, not ignored
    for flag in [&["--duration", "5"][..], &["--scenario", "step"], &["--sine-frequency", "3"]] {
        let out = bode(flag);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{flag:?}: {err}");
        assert!(err.contains("is set by each sine test"), "{flag:?}: {err}");
    }
    // a loop that creeps at rest has no prediction: refused before the tests run
    let creeping = Command::new(env!("CARGO_BIN_EXE_stewart"))
        .args(["bode", "--linear", "--law", "compressible", "--frequencies", "1", "--settle", "100"])
        .output()
        .unwrap();
    assert_eq!(creeping.status.code(), Some(1), "{}", String::from_utf8_lossy(&creeping.stderr));
    let why = String::from_utf8_lossy(&creeping.stderr);
    assert!(why.contains("no linear prediction") && why.contains("law compressible"), "{why}");
    assert!(creeping.stdout.is_empty());
    let bad = Command::new(env!("CARGO_BIN_EXE_stewart")).args(["bode", "--frequencies", "1,x"]).output().unwrap();
    assert_eq!(bad.status.code(), Some(2), "{}", String::from_utf8_lossy(&bad.stderr));
}
