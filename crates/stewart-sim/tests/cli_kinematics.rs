//! The `stewart ik` and `stewart fk` subcommands, run as a user would run the
//! built binary.

use serde_json::Value;
use std::process::{Command, Output};

fn stewart(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_stewart")).args(args).output().expect("the stewart binary runs")
}

fn stdout(o: &Output) -> String {
    String::from_utf8(o.stdout.clone()).expect("utf-8 stdout")
}

fn stderr(o: &Output) -> String {
    String::from_utf8(o.stderr.clone()).expect("utf-8 stderr")
}

fn json(o: &Output) -> Value {
    let s = stdout(o);
    assert_eq!(s.lines().count(), 1, "one JSON object on one line: {s}");
    serde_json::from_str(&s).unwrap_or_else(|e| panic!("not JSON ({e}): {s}"))
}

fn floats(v: &Value, key: &str) -> Vec<f64> {
    v[key].as_array().unwrap_or_else(|| panic!("{key} missing in {v}")).iter().map(|x| x.as_f64().unwrap()).collect()
}

fn csv(v: &[f64]) -> String {
    v.iter().map(|x| format!("{x:e}")).collect::<Vec<_>>().join(",")
}

/// Exit status 1 with exactly one line on stderr that carries no panic or backtrace.
fn assert_one_line_failure(o: &Output) {
    assert_eq!(o.status.code(), Some(1), "stdout: {} stderr: {}", stdout(o), stderr(o));
    let err = stderr(o);
    assert_eq!(err.lines().count(), 1, "one line on stderr: {err:?}");
    assert!(!err.contains("panicked") && !err.contains("backtrace"), "{err}");
}

#[test]
fn fk_neutral_lengths_give_neutral_pose() {
    let o = stewart(&["fk", "--preset", "davliakos2008", "--lengths", "1.4387,1.4387,1.4387,1.4387,1.4387,1.4387"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = stdout(&o);
    assert!(text.contains("position [m]") && text.contains("z = 1.26"), "{text}");
    for label in ["quaternion (w, x, y, z)", "Euler Z-Y-Z", "[deg]", "[rad]", "roll, pitch, yaw", "iterations"] {
        assert!(text.contains(label), "missing {label:?} in {text}");
    }

    let o = stewart(&[
        "fk",
        "--preset",
        "davliakos2008",
        "--lengths",
        "1.4387,1.4387,1.4387,1.4387,1.4387,1.4387",
        "--json",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v = json(&o);
    let p = floats(&v, "position_m");
    assert!(p[0].abs() < 1e-9 && p[1].abs() < 1e-9 && (p[2] - 1.26).abs() < 1e-4, "{p:?}");
    let q = floats(&v, "quaternion_wxyz");
    assert!((q[0].abs() - 1.0).abs() < 1e-12, "{q:?}");
    assert!(v["residual_m"].as_f64().unwrap() <= 1e-12);
    assert!(v["iterations"].as_u64().is_some());
    assert_eq!(v["within_stroke"], Value::Bool(true));
    for key in ["euler_zyz_rad", "euler_zyz_deg", "rpy_rad", "rpy_deg", "leg_lengths_m"] {
        assert!(v[key].is_array(), "{key} in {v}");
    }
}

#[test]
fn ik_then_fk_round_trip_through_json() {
    let o = stewart(&["ik", "--position", "0.05,-0.1,1.3", "--euler-zyz", "20,-12,5", "--deg", "--json"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let ik = json(&o);
    let lengths = floats(&ik, "leg_lengths_m");
    assert_eq!(lengths.len(), 6);
    assert_eq!(ik["within_stroke"], Value::Bool(true));
    // the paper's branch has q < 0; the printed principal branch is the equivalent (p + π, −q, r + π)
    let zyz = floats(&ik, "euler_zyz_rad");
    assert!((zyz[1] - 12f64.to_radians()).abs() < 1e-12, "{zyz:?}");

    let o = stewart(&["fk", "--lengths", &csv(&lengths), "--json"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let fk = json(&o);
    let (p0, p1) = (floats(&ik, "position_m"), floats(&fk, "position_m"));
    for k in 0..3 {
        assert!((p0[k] - p1[k]).abs() < 1e-9, "{p0:?} vs {p1:?}");
    }
    let (q0, q1) = (floats(&ik, "quaternion_wxyz"), floats(&fk, "quaternion_wxyz"));
    let dot: f64 = q0.iter().zip(&q1).map(|(a, b)| a * b).sum();
    assert!(1.0 - dot.abs() < 1e-12, "{q0:?} vs {q1:?}");
    let l1 = floats(&fk, "leg_lengths_m");
    assert_eq!(l1.len(), 6);

    // the other orientation flags describe the same rotation
    let rpy = floats(&ik, "rpy_rad");
    let o = stewart(&["ik", "--position", "0.05,-0.1,1.3", "--rpy", &csv(&rpy), "--json"]);
    let again = floats(&json(&o), "leg_lengths_m");
    let o = stewart(&["ik", "--position", "0.05,-0.1,1.3", "--quaternion", &csv(&q0), "--json"]);
    let again_q = floats(&json(&o), "leg_lengths_m");
    for i in 0..6 {
        assert!((again[i] - lengths[i]).abs() < 1e-12 && (again_q[i] - lengths[i]).abs() < 1e-12);
    }

    // warm start from a nearby guess
    let guess = format!("0.051,-0.099,1.301,{}", csv(&q0));
    let o = stewart(&["fk", "--lengths", &csv(&lengths), "--guess", &guess, "--json"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let p2 = floats(&json(&o), "position_m");
    assert!((p2[2] - 1.3).abs() < 1e-9);
}

#[test]
fn impossible_lengths_fail_with_one_line() {
    let o = stewart(&["fk", "--lengths", "0.05,0.05,0.05,0.05,0.05,0.05"]);
    assert_one_line_failure(&o);
    assert!(stdout(&o).is_empty());
    assert!(stderr(&o).starts_with("error: "), "{}", stderr(&o));
    let o = stewart(&["fk", "--lengths", "0.05,0.05,0.05,0.05,0.05,0.05", "--json"]);
    assert_one_line_failure(&o);
    assert!(stdout(&o).is_empty());
}

#[test]
fn out_of_stroke_pose_prints_lengths_and_warns() {
    let o = stewart(&["ik", "--position", "0,0,1.9", "--json"]);
    assert_one_line_failure(&o);
    let v = json(&o);
    assert_eq!(v["within_stroke"], Value::Bool(false));
    assert_eq!(floats(&v, "leg_lengths_m").len(), 6);
    let err = stderr(&o);
    assert!(err.starts_with("warning: ") && err.contains("stroke") && err.contains("L1"), "{err}");
    // FK of lengths beyond the stroke: the pose is printed, with the same warning
    let l = floats(&v, "leg_lengths_m");
    let o = stewart(&["fk", "--lengths", &csv(&l)]);
    assert_one_line_failure(&o);
    assert!(stdout(&o).contains("z = 1.9"), "{}", stdout(&o));
}

#[test]
fn bose_preset() {
    let o = stewart(&["ik", "--preset", "bose", "--theta-s-deg", "10", "--position", "0,0,1.1", "--json"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v = json(&o);
    assert_eq!(v["preset"], "bose");
    assert_eq!(v["within_joint_limits"], Value::Bool(true));
    let l = floats(&v, "leg_lengths_m");
    let o = stewart(&["fk", "--preset", "bose", "--theta-s-deg", "10", "--lengths", &csv(&l), "--json"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!((floats(&json(&o), "position_m")[2] - 1.1).abs() < 1e-9);
    // the design angle changes the layout
    let o = stewart(&["ik", "--preset", "bose", "--theta-s-deg", "20", "--position", "0,0,1.1", "--json"]);
    assert!((floats(&json(&o), "leg_lengths_m")[0] - l[0]).abs() > 1e-4);
}

#[test]
fn bad_flags_are_usage_errors() {
    let bad: &[&[&str]] = &[
        &["fk", "--lengths", "1,2,3"],
        &["fk", "--lengths", "1.4,1.4,1.4,1.4,1.4,abc"],
        &["fk", "--lengths", "1.4,1.4,1.4,1.4,1.4,-1"],
        &["fk", "--lengths", "1.4,1.4,1.4,1.4,1.4,nan"],
        &["fk", "--lengths", "1.4,1.4,1.4,1.4,1.4,1.4", "--guess", "0,0"],
        &["fk", "--lengths", "1.4,1.4,1.4,1.4,1.4,1.4", "--tolerance", "0"],
        // more Newton updates than any solve needs: refused, not minutes of iterating
        &["fk", "--lengths", "1.4,1.4,1.4,1.4,1.4,1.4", "--max-iterations", "4294967295"],
        &["ik", "--position", "0,0"],
        &["ik", "--position", "0,0,1.26", "--rpy", "1,2,3", "--euler-zyz", "1,2,3"],
        &["ik", "--position", "0,0,1.26", "--quaternion", "1,1,0,0"],
        &["ik", "--position", "0,0,1.26", "--quaternion", "1,0,0,0", "--deg"],
        &["ik", "--position", "0,0,1.26", "--theta-s-deg", "10"],
        &["ik", "--preset", "bose", "--theta-s-deg", "75", "--position", "0,0,1"],
        &["ik", "--preset", "nope", "--position", "0,0,1"],
        &["ik", "--position", "0,0,1", "--no-such-flag"],
        &["ik"],
        &["nope"],
    ];
    for args in bad {
        let o = stewart(args);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {}", stderr(&o));
        let err = stderr(&o);
        assert!(err.starts_with("error: "), "{args:?}: {err}");
        assert!(!err.contains("panicked"), "{args:?}: {err}");
        assert!(stdout(&o).is_empty(), "{args:?}");
    }
    // negative numbers are values, not flags
    let o = stewart(&["ik", "--position", "-0.1,0,1.26", "--rpy", "-5,2,0", "--deg"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stewart(&["--help"]).status.success());
}

#[test]
fn huge_or_unreachable_lengths_fail_with_a_typed_message() {
    let huge = csv(&[1e308; 6]);
    for args in [vec!["fk", "--lengths", &huge], vec!["fk", "--lengths", &huge, "--json"]] {
        let o = stewart(&args);
        assert_one_line_failure(&o);
        assert!(stdout(&o).is_empty(), "{}", stdout(&o));
        assert!(stderr(&o).contains("L1 length is 1e308 m") && stderr(&o).contains("at most 1e6 m"), "{}", stderr(&o));
    }
    let o = stewart(&["fk", "--lengths", "1.4,1.4,1.4,4.5,1.4,1.4"]);
    assert_one_line_failure(&o);
    assert!(stderr(&o).contains("L1 and L4 differ by 3.1"), "{}", stderr(&o));
}

/// IK of a pose in the mirror assembly (platform below the base) is
/// computed, but reported: exit 1, the lengths printed, the reason on stderr.
#[test]
fn ik_reports_a_pose_outside_the_physical_assembly() {
    let o = stewart(&["ik", "--position", "0,0,-1.3", "--json"]);
    assert_one_line_failure(&o);
    let v = json(&o);
    assert_eq!(v["physical_assembly"], Value::Bool(false));
    assert_eq!(v["within_stroke"], Value::Bool(true));
    let err = stderr(&o);
    assert!(err.starts_with("warning: ") && err.contains("physical assembly"), "{err}");
    // upside down above the base is not physical either; the neutral pose is
    let o = stewart(&["ik", "--position", "0,0,1.26", "--rpy", "180,0,0", "--deg"]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    let o = stewart(&["ik", "--position", "0,0,1.26", "--json"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(json(&o)["physical_assembly"], Value::Bool(true));
}

/// Negative numbers are values of numeric flags, and a huge bad value is
/// cut in the message rather than echoed whole.
#[test]
fn negative_values_are_accepted_and_long_values_cut() {
    let out = std::env::temp_dir().join(format!("stewart-negative-{}.mcap", std::process::id()));
    let out_text = out.display().to_string();
    let o =
        stewart(&["simulate", "--scenario", "step", "--step-size", "-0.05", "--duration", "0.002", "--out", &out_text]);
    assert!(o.status.success(), "{}", stderr(&o));
    let _ = std::fs::remove_file(&out);
    // (one argument can hold at most 128 KiB)
    let huge = "x".repeat(100_000);
    for args in [
        vec!["simulate", "--scenario", &huge as &str],
        vec!["simulate", "--scheme", &huge],
        vec!["simulate", "--duration", &huge],
        vec!["ik", "--position", &huge],
        vec!["simulate", &huge],
    ] {
        let o = stewart(&args);
        assert!(!o.status.success());
        let err = stderr(&o);
        assert!(err.len() < 3000, "{} bytes on stderr for {}", err.len(), args[1]);
        assert!(err.contains("(100000 characters)") || err.contains("(100002 characters)"), "{err}");
    }
}

/// A negative number is a value of its flag, refused by the flag's own
/// rule and named (clap took "-1" for an unknown flag on these), and a
/// list starting with a minus is a value too.
#[test]
fn negative_values_are_values_refused_by_their_own_rules() {
    let lengths = "1.44,1.44,1.44,1.44,1.44,1.44";
    for (args, message) in [
        (&["fk", "--lengths", "-1.4,1.4,1.4,1.4,1.4,1.4"][..], "L1 = -1.4: leg lengths must be > 0 m"),
        (&["fk", "--lengths", lengths, "--tolerance", "-1"], "'--tolerance <M>': -1 must be > 0"),
        (&["fk", "--lengths", lengths, "--max-iterations", "-1"], "'-1' for '--max-iterations <N>'"),
        (&["simulate", "--no-mcap", "--sensor-seed", "-3"], "'-3' for '--sensor-seed <INT>'"),
    ] {
        let out = stewart(args);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(message) && !err.contains("unexpected argument"), "{args:?}: {err}");
    }
    let rate = stewart(&["simulate", "--no-mcap", "--control-rate", "-5"]);
    assert!(String::from_utf8_lossy(&rate.stderr).contains("invalid control_rate = -5: must be finite and > 0"));
    let modes = stewart(&["modes", "--pose", "-0.01,0,1.26", "--json"]);
    assert!(modes.status.success(), "{}", String::from_utf8_lossy(&modes.stderr));
}

/// `modes` at a pose no platform takes (below the base, upside down) is
/// refused as `ik` refuses it, not answered with a zero-frequency mode.
#[test]
fn modes_refuses_a_pose_the_platform_cannot_take() {
    for pose in ["0,0,-1.26", "0,0,1.26,180,0,0"] {
        let out = stewart(&["modes", &format!("--pose={pose}")]);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{pose}: {err}");
        assert!(err.contains("invalid pose") && err.contains("is not a pose the platform can take"), "{pose}: {err}");
    }
}

/// A finite position so far away that the leg lengths overflow is refused
/// naming the option, not printed as infinite lengths.
#[test]
fn ik_refuses_a_position_whose_lengths_overflow() {
    for json in [false, true] {
        let mut args = vec!["ik", "--position", "0,0,1e300"];
        if json {
            args.push("--json");
        }
        let o = Command::new(env!("CARGO_BIN_EXE_stewart")).args(&args).output().unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{err}");
        assert!(err.contains("--position: 0,0,1e300 m gives the leg length L1 = inf m"), "{err}");
        assert!(o.stdout.is_empty(), "{}", String::from_utf8_lossy(&o.stdout));
    }
}
