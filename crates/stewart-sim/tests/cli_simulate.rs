//! `stewart simulate` end to end: files, flags, configs, errors, Ctrl-C.

use foxglove::Decode;
use foxglove::messages::{FrameTransforms, SceneUpdate};
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn stewart(args: &[&str], dir: &Path) -> Output {
    Command::new(env!("CARGO_BIN_EXE_stewart")).args(args).current_dir(dir).output().expect("runs")
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("stewart-cli-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn topic_counts(bytes: &[u8]) -> std::collections::BTreeMap<String, usize> {
    let mut counts = std::collections::BTreeMap::new();
    for m in mcap::MessageStream::new(bytes).unwrap() {
        let m = m.unwrap();
        *counts.entry(m.channel.topic.clone()).or_insert(0) += 1;
        assert_eq!(m.channel.message_encoding, "protobuf");
        match m.channel.topic.as_str() {
            "/tf" => drop(FrameTransforms::decode(&m.data[..]).expect("a FrameTransforms message")),
            "/scene" => drop(SceneUpdate::decode(&m.data[..]).expect("a SceneUpdate message")),
            _ => {}
        }
    }
    counts
}

#[test]
fn writes_a_readable_mcap_with_the_expected_topics() {
    let d = tmp("mcap");
    let out = stewart(&["simulate", "--duration", "0.3", "--out", "run.mcap", "--no-progress"], &d);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.contains("position error") && text.contains("wrote run.mcap"), "{text}");
    let bytes = std::fs::read(d.join("run.mcap")).unwrap();
    let summary = mcap::Summary::read(&bytes).unwrap().expect("a finished file has a summary");
    let names: Vec<(String, String)> = summary.schemas.values().map(|s| (s.name.clone(), s.encoding.clone())).collect();
    for want in ["foxglove.FrameTransforms", "foxglove.SceneUpdate", "state.State"] {
        assert!(names.contains(&(want.to_string(), "protobuf".to_string())), "{names:?}");
    }
    let counts = topic_counts(&bytes);
    // 0.3 s at 500 Hz plus the final sample; one scene per 10 records
    assert_eq!(counts["/tf"], 151);
    assert_eq!(counts["/state"], 151);
    assert_eq!(counts["/scene"], 16);
    assert!(!d.join("run.mcap.partial").exists());
    let meta: Vec<String> = summary.metadata_indexes.iter().map(|m| m.name.clone()).collect();
    assert!(meta.contains(&"parameters".to_string()) && meta.contains(&"summary".to_string()), "{meta:?}");
}

#[test]
fn json_summary_has_every_key() {
    let d = tmp("json");
    let out = stewart(&["simulate", "--duration", "0.2", "--no-mcap", "--json"], &d);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).expect("one JSON object");
    for k in [
        "rms_position_error_m",
        "max_position_error_m",
        "rms_orientation_error_rad",
        "max_orientation_error_rad",
        "settling_time_s",
        "peak_current_a",
        "peak_leg_force_n",
        "peak_supply_flow_m3s",
        "peak_supply_flow_lpm",
        "peak_power_w",
        "wall_time_s",
        "real_time_factor",
        "transient_s",
        "rms_position_error_after_transient_m",
        "max_position_error_after_transient_m",
        "rms_orientation_error_after_transient_rad",
        "max_orientation_error_after_transient_rad",
        "rms_estimated_position_error_m",
        "max_estimated_position_error_m",
        "rms_estimated_orientation_error_rad",
        "max_estimated_orientation_error_rad",
        "rms_estimated_position_error_after_transient_m",
        "max_estimated_position_error_after_transient_m",
        "rms_estimated_orientation_error_after_transient_rad",
        "max_estimated_orientation_error_after_transient_rad",
    ] {
        assert!(v.get(k).is_some(), "missing {k}");
    }
    assert!(!d.join("stewart-run.mcap").exists());
}

#[test]
fn equal_runs_write_equal_files() {
    let d = tmp("det");
    for name in ["a.mcap", "b.mcap"] {
        let out = stewart(&["simulate", "--duration", "0.2", "--out", name, "--no-progress"], &d);
        assert!(out.status.success());
    }
    assert_eq!(std::fs::read(d.join("a.mcap")).unwrap(), std::fs::read(d.join("b.mcap")).unwrap());
}

#[test]
fn config_files_apply_and_bad_ones_are_rejected_with_position() {
    let d = tmp("config");
    std::fs::write(d.join("ok.toml"), "duration = 0.2\nlaw = \"force-loop\"\n").unwrap();
    let out = stewart(&["simulate", "--config", "ok.toml", "--no-mcap", "--json"], &d);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert!((v["duration_s"].as_f64().unwrap() - 0.2).abs() < 1e-12);
    // a flag overrides the file
    let out = stewart(&["simulate", "--config", "ok.toml", "--duration", "0.1", "--no-mcap", "--json"], &d);
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert!((v["duration_s"].as_f64().unwrap() - 0.1).abs() < 1e-12);

    std::fs::write(d.join("typo.toml"), "duration = 0.2\nduraton = 3\n").unwrap();
    let out = stewart(&["simulate", "--config", "typo.toml", "--no-mcap"], &d);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success());
    assert!(err.contains("typo.toml:2:1: unknown field `duraton`"), "{err}");

    std::fs::write(d.join("type.toml"), "law = 3\n").unwrap();
    let out = stewart(&["simulate", "--config", "type.toml", "--no-mcap"], &d);
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("type.toml:1:7: law: invalid type: integer `3`, expected a string"), "{err}");
    std::fs::write(d.join("name.toml"), "duration = 0.2\nlaw = \"magic\"\n").unwrap();
    let out = stewart(&["simulate", "--config", "name.toml", "--no-mcap"], &d);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("name.toml:2:7: expected one of compressible, paper, force-loop, got \"magic\""), "{err}");

    // the operating system's reason, not a rebuilt one
    let out = stewart(&["simulate", "--config", "missing.toml", "--no-mcap"], &d);
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("cannot read missing.toml: No such file or directory"), "{err}");
}

#[test]
fn bad_flags_exit_non_zero_with_a_reason_and_leave_no_file() {
    let d = tmp("flags");
    let out = stewart(&["simulate", "--law", "magic"], &d);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("possible values"));
    for (args, field) in [
        (vec!["simulate", "--dt", "1e-3"], "dt"),
        (vec!["simulate", "--duration=-1"], "duration"),
        (vec!["simulate", "--scenario", "loop"], "scenario"),
        (vec!["simulate", "--control-rate", "often"], "control_rate"),
        (vec!["simulate", "--scenario", "csv:nope.csv"], "nope.csv"),
        (vec!["simulate", "--preset", "bose"], "valve"),
    ] {
        let out = stewart(&args, &d);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{args:?}: {err}");
        assert!(err.contains(field) && err.lines().count() == 1, "{args:?}: {err}");
    }
    assert!(std::fs::read_dir(&d).unwrap().next().is_none(), "no file may be left behind");
}

#[test]
fn csv_scenario_and_pid_controller_run() {
    let d = tmp("csv");
    std::fs::write(
        d.join("poses.csv"),
        "t,x,y,z,qw,qx,qy,qz\n0,0,0,1.26,1,0,0,0\n0.5,0,0,1.30,1,0,0,0\n1.0,0.02,0,1.30,1,0,0,0\n",
    )
    .unwrap();
    let out = stewart(&["simulate", "--scenario", "csv:poses.csv", "--duration", "0.4", "--no-mcap", "--json"], &d);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let out = stewart(
        &["simulate", "--controller", "pid", "--scenario", "heave", "--duration", "0.4", "--no-mcap", "--json"],
        &d,
    );
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    std::fs::write(d.join("bad.csv"), "t,x,y,z,qw,qx,qy,qz\n0,0,0,1.26,1,0,0,zero\n").unwrap();
    let out = stewart(&["simulate", "--scenario", "csv:bad.csv", "--no-mcap"], &d);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success() && err.contains("bad.csv:2:8"), "{err}");
}

#[cfg(unix)]
#[test]
fn ctrl_c_leaves_a_finished_file() {
    let d = tmp("sigint");
    let child = Command::new(env!("CARGO_BIN_EXE_stewart"))
        .args(["simulate", "--duration", "1000", "--out", "long.mcap", "--no-progress"])
        .current_dir(&d)
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    std::thread::sleep(std::time::Duration::from_millis(1500));
    let status = Command::new("kill").args(["-INT", &child.id().to_string()]).status().unwrap();
    assert!(status.success());
    let out = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success() && err.contains("interrupted"), "{err}");
    let bytes = std::fs::read(d.join("long.mcap")).expect("the file was finished");
    assert!(mcap::Summary::read(&bytes).unwrap().is_some());
    assert!(topic_counts(&bytes)["/state"] > 0);
}
