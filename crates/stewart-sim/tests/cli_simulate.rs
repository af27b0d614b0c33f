//! `stewart simulate` end to end: files, flags, configs, errors, Ctrl-C.

use foxglove::Decode;
use foxglove::messages::{FrameTransforms, SceneUpdate};
use foxglove::prost_types::FileDescriptorSet;
use foxglove::prost_types::field_descriptor_proto::Type;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use stewart_sim::config::RunConfig;
use stewart_sim::simulate::Record;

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

/// The fields of `state.State` as the file's own schema (a protobuf
/// FileDescriptorSet) declares them: number → (name, type, repeated).
fn state_fields(schema: &[u8]) -> BTreeMap<u32, (String, Type, bool)> {
    let set = <FileDescriptorSet as prost::Message>::decode(schema).expect("a FileDescriptorSet");
    let file = set.file.iter().find(|f| f.package() == "state").expect("the package state");
    let message = file.message_type.iter().find(|m| m.name() == "State").expect("the message State");
    let field = |f: &foxglove::prost_types::FieldDescriptorProto| {
        let repeated = f.label() == foxglove::prost_types::field_descriptor_proto::Label::Repeated;
        (f.number() as u32, (f.name().to_string(), f.r#type(), repeated))
    };
    message.field.iter().map(field).collect()
}

/// A protobuf varint at the start of `b`, and the bytes after it.
fn varint(b: &[u8]) -> (u64, &[u8]) {
    let mut v = 0u64;
    for (i, byte) in b.iter().enumerate() {
        v |= u64::from(byte & 0x7f) << (7 * i);
        if byte & 0x80 == 0 {
            return (v, &b[i + 1..]);
        }
    }
    panic!("a truncated varint")
}

/// One `/state` message as field name → values, read from the wire format
/// by the file's schema: doubles, floats (packed when repeated) and bools.
fn state_values(fields: &BTreeMap<u32, (String, Type, bool)>, mut b: &[u8]) -> BTreeMap<String, Vec<f64>> {
    let mut out = BTreeMap::new();
    while !b.is_empty() {
        let (key, rest) = varint(b);
        let (name, kind, repeated) = &fields[&((key >> 3) as u32)];
        let (values, rest): (Vec<f64>, &[u8]) = match (key & 7, kind) {
            (0, Type::Bool) => {
                let (v, rest) = varint(rest);
                (vec![v as f64], rest)
            }
            (1, Type::Double) => (vec![f64::from_le_bytes(rest[..8].try_into().unwrap())], &rest[8..]),
            (5, Type::Float) => (vec![f64::from(f32::from_le_bytes(rest[..4].try_into().unwrap()))], &rest[4..]),
            (2, Type::Float) if *repeated => {
                let (n, rest) = varint(rest);
                let (packed, rest) = rest.split_at(n as usize);
                (packed.chunks(4).map(|c| f64::from(f32::from_le_bytes(c.try_into().unwrap()))).collect(), rest)
            }
            other => panic!("field {name}: unexpected wire type and type {other:?}"),
        };
        out.entry(name.clone()).or_insert_with(Vec::new).extend(values);
        b = rest;
    }
    out
}

/// Every `/state` message of a file, decoded by the schema it embeds.
fn states(bytes: &[u8]) -> Vec<BTreeMap<String, Vec<f64>>> {
    let mut fields = None;
    let mut out = Vec::new();
    for m in mcap::MessageStream::new(bytes).unwrap() {
        let m = m.unwrap();
        if m.channel.topic != "/state" {
            continue;
        }
        let schema = m.channel.schema.as_ref().expect("/state has a schema");
        assert_eq!((schema.name.as_str(), schema.encoding.as_str()), ("state.State", "protobuf"));
        let fields = fields.get_or_insert_with(|| state_fields(&schema.data));
        out.push(state_values(fields, &m.data));
    }
    out
}

/// The true and the estimated error of a `/state` message:
/// `[ex, ey, ez, erx, ery, erz, |e_p|, |e_o|]` and the same `*_est`.
fn errors(s: &BTreeMap<String, Vec<f64>>) -> [[f64; 8]; 2] {
    let get = |n: &str| s.get(n).map_or(0.0, |v| v[0]);
    let names = ["ex", "ey", "ez", "erx", "ery", "erz"];
    let mut truth = names.map(get).to_vec();
    truth.extend([get("position_error"), get("orientation_error")]);
    let mut estimated = names.map(|n| get(&format!("{n}_est"))).to_vec();
    estimated.extend([get("estimated_position_error"), get("estimated_orientation_error")]);
    [truth.try_into().unwrap(), estimated.try_into().unwrap()]
}

/// A record's errors as the file holds them, in single precision.
fn record_errors(r: &Record) -> [[f64; 8]; 2] {
    let single = |x: f64| f64::from(x as f32);
    let six = |p: &nalgebra::Vector3<f64>, o: &nalgebra::Vector3<f64>| {
        [p.x, p.y, p.z, o.x, o.y, o.z, p.norm(), o.norm()].map(single)
    };
    [six(&r.position_error, &r.orientation_error), six(&r.estimated_position_error, &r.estimated_orientation_error)]
}

#[test]
fn state_schema_keeps_its_field_numbers_and_adds_the_estimated_error() {
    let d = tmp("schema");
    let out = stewart(&["simulate", "--duration", "0.01", "--out", "run.mcap", "--no-progress"], &d);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let bytes = std::fs::read(d.join("run.mcap")).unwrap();
    let summary = mcap::Summary::read(&bytes).unwrap().unwrap();
    let schema = summary.schemas.values().find(|s| s.name == "state.State").expect("the schema state.State");
    let fields = state_fields(&schema.data);
    let names: Vec<(u32, &str)> = fields.iter().map(|(n, (name, _, _))| (*n, name.as_str())).collect();
    #[rustfmt::skip]
    let want = [
        "t", "x", "y", "z", "x_des", "y_des", "z_des", "position_error", "orientation_error",
        "ex", "ey", "ez", "erx", "ery", "erz", "leg_length", "leg_speed", "current", "leg_force",
        "p_cap", "p_rod", "q_cap", "q_rod", "supply_flow", "power", "saturated",
        // added after the others, so that their numbers stay
        "estimated_position_error", "estimated_orientation_error",
        "ex_est", "ey_est", "ez_est", "erx_est", "ery_est", "erz_est",
    ];
    let want: Vec<(u32, &str)> = want.iter().enumerate().map(|(i, n)| (i as u32 + 1, *n)).collect();
    assert_eq!(names, want);
    for (name, kind, repeated) in fields.values().filter(|(name, _, _)| name.contains("est")) {
        assert_eq!((*kind, *repeated), (Type::Float, false), "{name}");
    }
}

#[test]
fn with_a_kinematic_mismatch_the_file_holds_the_estimated_error_apart_from_the_true_one() {
    let d = tmp("estimated");
    let args = ["simulate", "--duration", "0.3", "--kinematic-mismatch", "0.05", "--out", "run.mcap", "--no-progress"];
    let out = stewart(&args, &d);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let states = states(&std::fs::read(d.join("run.mcap")).unwrap());
    // the same run through the library, its records kept
    let config = RunConfig { duration: 0.3, kinematic_mismatch: Some(0.05), ..RunConfig::default() };
    let mut setup = config.build().unwrap();
    setup.options.keep_records = true;
    let records = stewart_sim::run::run_setup(&config, setup, None, None, &mut |_| {}).unwrap().run.records;
    assert_eq!(states.len(), records.len());
    let mut apart = 0.0f64;
    for (s, r) in states.iter().zip(&records) {
        let [truth, estimated] = errors(s);
        assert_eq!([truth, estimated], record_errors(r), "t = {}", r.time);
        apart = apart.max((r.position_error - r.estimated_position_error).norm());
    }
    // the model's joints 5 % out: the estimated pose is off by millimetres
    assert!(apart > 1e-3, "the estimated error differs from the true one by at most {apart} m");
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
    // without model error the controller's estimate is the true error, to FK's tolerance
    let states = states(&bytes);
    assert_eq!(states.len(), 151);
    for s in &states {
        let [truth, estimated] = errors(s);
        for (a, b) in truth.iter().zip(estimated) {
            assert!((a - b).abs() <= 1e-9 + 1e-6 * a.abs(), "true {truth:?}, estimated {estimated:?}");
        }
    }
    assert!(states.iter().any(|s| errors(s)[0][6] > 1e-4), "the platform does move off its path");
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
    // a table where a number belongs names its key
    std::fs::write(d.join("table.toml"), "dt = 1e-4\n[duration]\nvalue = 2\n").unwrap();
    let out = stewart(&["simulate", "--config", "table.toml", "--no-mcap"], &d);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("table.toml:2:1: duration: invalid type: map, expected a number"), "{err}");
    std::fs::write(d.join("name.toml"), "duration = 0.2\nlaw = \"magic\"\n").unwrap();
    let out = stewart(&["simulate", "--config", "name.toml", "--no-mcap"], &d);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains(
            "name.toml:2:7: expected one of compressible, paper, force-loop, observer-force-loop, got \"magic\""
        ),
        "{err}"
    );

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
    // a refused value exits 2 (as clap's own refusals do), a file that cannot be read 1;
    // the reason is the first line, and nothing is printed on stdout
    for (args, field, code) in [
        (vec!["simulate", "--dt", "1e-3"], "dt", 2),
        (vec!["simulate", "--duration=-1"], "duration", 2),
        (vec!["simulate", "--scenario", "loop"], "scenario", 2),
        (vec!["simulate", "--control-rate", "often"], "control_rate", 2),
        (vec!["simulate", "--preset", "bose"], "valve", 2),
        (vec!["simulate", "--scenario", "csv:nope.csv"], "nope.csv", 1),
    ] {
        let out = stewart(&args, &d);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(code), "{args:?}: {err}");
        assert!(err.contains(field) && err.lines().count() == 1, "{args:?}: {err}");
        assert!(out.stdout.is_empty(), "{args:?}: {}", String::from_utf8_lossy(&out.stdout));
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

#[test]
fn the_summary_names_the_sensors_of_the_law() {
    let d = tmp("sensors");
    for (flags, want) in [
        (&[][..], "observer-force-loop law, ω_n"),
        (&[][..], "sensors: leg lengths, model mismatch"),
        (&["--law", "compressible"][..], "sensors: leg lengths, model mismatch"),
        (&["--law", "force-loop"][..], "sensors: leg lengths + chamber pressures, model mismatch"),
        (&["--scheme", "os"][..], "sensors: platform pose and twist, model mismatch"),
    ] {
        let out = stewart(&[&["simulate", "--duration", "0.01", "--no-mcap", "--no-progress"][..], flags].concat(), &d);
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        let text = String::from_utf8_lossy(&out.stdout);
        assert!(text.contains(want), "{flags:?}: {text}");
    }
}

/// An input that is not a regular file (a device that never ends) is
/// refused by name before it is read, by every command that reads one:
/// never read until the memory runs out.
#[test]
fn a_device_as_an_input_file_is_refused_unread() {
    let dir = std::env::temp_dir();
    for args in [
        &["simulate", "--no-mcap", "--config", "/dev/zero"][..],
        &["simulate", "--no-mcap", "--scenario", "csv:/dev/zero"],
        &["identify", "friction", "/dev/zero"],
        &["export-fmu", "--closed-loop", "--run-config", "/dev/zero", "--out", "never.fmu"],
    ] {
        let out = stewart(args, &dir);
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success() && err.contains("/dev/zero"), "{args:?}: {err}");
        assert!(err.contains("is not a regular file"), "{args:?}: {err}");
    }
}
