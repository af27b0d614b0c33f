//! The option tables at the command line: every flag of `simulate` (with
//! the live view's),
//! `design` and `identify valve|friction` comes from its table, is listed
//! once with its real default, and a bad value names its option.

use std::process::{Command, Output};
use stewart_sim::config::RunConfig;
use stewart_sim::design_options::{
    CriterionName, DesignConfig, FrictionFitConfig, ModesConfig, SearchConfig, ValveFitConfig,
};
use stewart_sim::live::LiveConfig;
use stewart_sim::options::{OptionSpec, specs};

fn stewart(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_stewart")).args(args).output().expect("runs")
}

/// The `--help` of `command` lists the table's flags and the command's own, each once.
fn check_help(command: &[&str], table: &[OptionSpec], own: &[&str]) {
    let mut args = command.to_vec();
    args.push("--help");
    let out = stewart(&args);
    assert!(out.status.success());
    let text = String::from_utf8_lossy(&out.stdout).to_string();
    let lines: Vec<&str> = text.lines().map(str::trim_start).collect();
    let mut listed: Vec<String> = lines
        .iter()
        .filter_map(|l| l.strip_prefix("--"))
        .map(|l| l.split_whitespace().next().unwrap().to_string())
        .collect();
    listed.sort();
    let mut want: Vec<String> = table.iter().map(|s| s.field.name.replace('_', "-")).collect();
    want.extend(own.iter().map(|s| s.to_string()));
    want.sort();
    assert_eq!(listed, want, "{command:?}");
    // the help line (on the flag's line, or the next for long help) ends with the default
    for s in table {
        let k = lines.iter().position(|l| l.starts_with(&format!("{} ", s.flag())) || **l == s.flag()).unwrap();
        let line = [lines[k], lines.get(k + 1).copied().unwrap_or("")].join(" ");
        assert!(line.contains(&format!("{} (default {})", s.help().rsplit_once(" (default").unwrap().0, s.default)));
    }
}

#[test]
fn simulate_flags_are_the_run_table() {
    let mut tables = specs::<RunConfig>();
    tables.extend(specs::<LiveConfig>());
    check_help(&["simulate"], &tables, &["config", "json", "live", "no-mcap", "no-progress", "out", "overwrite"]);
}

#[test]
fn design_flags_are_the_design_table() {
    let mut tables = specs::<DesignConfig>();
    tables.extend(specs::<SearchConfig>());
    check_help(&["design"], &tables, &["json", "search"]);
}

#[test]
fn modes_flags_are_the_modes_table() {
    check_help(&["modes"], &specs::<ModesConfig>(), &["json"]);
}

#[test]
fn modes_prints_the_core_frequencies_and_refuses_bad_poses() {
    use stewart_core::kinematics::quat_from_rpy;
    use stewart_core::math::Vec3;
    use stewart_core::plant::Plant;
    let out = stewart(&["modes", "--preset", "bose", "--pose", "0.01,0,0.95,0,5,0", "--json"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let pose = stewart_core::Pose::new(Vec3::new(0.01, 0.0, 0.95), quat_from_rpy([0.0, 5f64.to_radians(), 0.0]));
    let want = Plant::bose(stewart_core::BOSE_DEFAULT_THETA_S).unwrap().natural_frequencies(&pose).unwrap();
    for k in 0..6 {
        assert!((v["frequencies_hz"][k].as_f64().unwrap() - want.frequencies[k]).abs() < 1e-9 * want.frequencies[k]);
        assert_eq!(v["dominant"][k], want.dominant[k]);
    }
    assert_eq!(v["massive_legs"], true);
    let massless = stewart(&["modes", "--preset", "bose", "--massless-legs", "--json"]);
    let m: serde_json::Value = serde_json::from_slice(&massless.stdout).unwrap();
    assert_eq!(m["massive_legs"], false);
    // the legs' mass adds a positive semi-definite term to M, which lowers every frequency (Courant–Fischer)
    let bose = Plant::bose(stewart_core::BOSE_DEFAULT_THETA_S).unwrap();
    let massive = bose.natural_frequencies(bose.geometry().neutral()).unwrap();
    for k in 0..6 {
        assert!(m["frequencies_hz"][k].as_f64().unwrap() > massive.frequencies[k], "mode {k}");
    }
    for (args, code, needle) in [
        (vec!["modes", "--pose", "1,2"], 2, "invalid pose = 1,2"),
        (vec!["modes", "--pose", "0,0,x"], 2, "invalid pose = 0,0,x"),
        (vec!["modes", "--pose", "0,0,5"], 1, "no leg reaches it"),
        (vec!["modes", "--theta-s-deg", "5"], 2, "invalid theta_s_deg = 5"),
    ] {
        let out = stewart(&args);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(code), "{args:?}: {err}");
        assert!(err.contains(needle), "{args:?}: {err}");
        assert!(out.stdout.is_empty());
    }
}

#[test]
fn identify_flags_are_the_fit_tables() {
    check_help(&["identify", "valve"], &specs::<ValveFitConfig>(), &["json"]);
    check_help(&["identify", "friction"], &specs::<FrictionFitConfig>(), &["json"]);
}

#[test]
fn bad_design_options_are_usage_errors_naming_the_option() {
    for (args, field) in [
        (vec!["design", "--dt", "0.2"], "invalid dt = 0.2"),
        (vec!["design", "--theta-s-deg", "75"], "invalid theta_s_deg = 75"),
        (vec!["design", "--preset", "davliakos2008", "--theta-s-deg", "5"], "invalid theta_s_deg = 5"),
        (vec!["design", "--pump-flow-lpm", "0"], "invalid pump_flow_lpm = 0"),
        (vec!["design", "--control-bandwidth-hz", "-1"], "invalid control_bandwidth_hz = -1"),
        (vec!["design", "--frequency-ratio", "0"], "invalid frequency_ratio = 0"),
        (vec!["design", "--preset", "davliakos2008", "--search"], "--search applies only"),
        (vec!["design", "--search-joint-radii"], "--search-joint-radii applies only with --search"),
        (vec!["design", "--search", "--search-dt", "0"], "invalid search_dt = 0"),
        (vec!["design", "--search", "--leg-diameter", "-1"], "invalid leg_diameter = -1"),
        (vec!["identify", "valve", "x.csv", "--flow-coefficient-min", "-1"], "invalid flow_coefficient_min = -1"),
        (
            vec!["identify", "valve", "x.csv", "--flow-coefficient-min", "1e300"],
            "invalid flow_coefficient_min = 1e300: must be at most 1e-2",
        ),
        (vec!["identify", "friction", "x.csv", "--stribeck-speed-min", "0"], "invalid stribeck_speed_min = 0"),
    ] {
        let out = stewart(&args);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(field), "{args:?}: {err}");
    }
}

#[test]
fn a_bad_criterion_is_a_usage_error_naming_the_accepted_ones() {
    let out = stewart(&["design", "--search", "--criterion", "cheapest"]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains("cheapest") && err.contains(&CriterionName::NAMES.join(", ")), "{err}");
}

#[test]
fn a_design_option_given_on_the_command_line_reaches_the_report() {
    let out = stewart(&["design", "--dt", "0.05", "--pump-flow-lpm", "60", "--json"]);
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let pump = v["checks"].as_array().unwrap().iter().find(|c| c["name"].as_str().unwrap().contains("pump")).unwrap();
    assert!((pump["available"].as_f64().unwrap() - 60.0 * 1e-3 / 60.0).abs() < 1e-15, "{pump}");
    assert!(!v["checks"].as_array().unwrap().iter().any(|c| c["unit"] == "Hz"), "no bandwidth, no check");
}

#[test]
fn a_control_bandwidth_adds_the_natural_frequency_check() {
    // the lowest natural frequency over the motions against 3 x 2 Hz and 3 x 5 Hz
    for (bandwidth, ok) in [("2", true), ("5", false)] {
        let out = stewart(&["design", "--dt", "0.05", "--control-bandwidth-hz", bandwidth, "--json"]);
        let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
        let n = &v["natural_frequencies"];
        let lowest = n["lowest_hz"].as_f64().unwrap();
        let check = v["checks"].as_array().unwrap().iter().find(|c| c["unit"] == "Hz").unwrap();
        assert_eq!(check["required"].as_f64().unwrap(), lowest);
        assert_eq!(check["available"].as_f64().unwrap(), 3.0 * bandwidth.parse::<f64>().unwrap());
        assert_eq!(check["ok"], ok, "{check}");
        assert_eq!(out.status.code(), Some(if ok { 0 } else { 1 }));
        assert!(lowest <= n["neutral_hz"][0].as_f64().unwrap());
        assert!((n["max_control_bandwidth_hz"].as_f64().unwrap() - lowest / 3.0).abs() < 1e-12);
    }
}

/// One exit-status convention in every subcommand: 2 when the command is
/// refused before it starts (a bad value, a malformed input file), 1 when it
/// ran and gave no result; the reason on stderr and nothing on stdout.
#[test]
fn every_subcommand_exits_2_for_a_bad_value_and_1_for_a_failed_run() {
    let dir = std::env::temp_dir().join(format!("stewart-exit-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let malformed = dir.join("malformed.csv");
    std::fs::write(&malformed, "pressure_drop_bar,command_v,flow_lpm\n70,x,12\n").unwrap();
    let same = dir.join("same.csv");
    std::fs::write(&same, "pressure_drop_bar,command_v,flow_lpm\n70,6,12\n70,6,12\n70,6,12\n").unwrap();
    let (malformed, same) = (malformed.to_str().unwrap(), same.to_str().unwrap());
    let missing = format!("csv:{}", dir.join("missing.csv").display());
    let lengths = "1.4387,1.4387,1.4387,1.4387,1.4387,1.4387";
    let cases: Vec<(Vec<&str>, i32, &str)> = vec![
        (vec!["ik", "--position", "0,0,1.3", "--theta-s-deg", "5"], 2, "--theta-s-deg"),
        (vec!["fk", "--lengths", lengths, "--max-iterations", "100000"], 2, "max_iterations"),
        (vec!["simulate", "--no-mcap", "--dt", "-1"], 2, "dt"),
        (vec!["simulate", "--no-mcap", "--natural-frequency", "1e9"], 2, "natural_frequency"),
        (vec!["design", "--dt", "-1"], 2, "dt"),
        (vec!["identify", "valve", malformed], 2, "malformed.csv:2:2"),
        (vec!["export-fmu", "--preset", "nope", "--out", "never.fmu"], 2, "preset"),
        (vec!["modes", "--pose", "0,0"], 2, "pose"),
        (vec!["bode", "--sine-amplitude", "0"], 2, "sine_amplitude"),
        (vec!["bode", "--dt", "-1"], 2, "dt"),
        (vec!["fk", "--lengths", "0.05,0.05,0.05,0.05,0.05,0.05"], 1, "no pose"),
        (vec!["simulate", "--no-mcap", "--scenario", &missing], 1, "missing.csv"),
        (vec!["identify", "valve", same], 1, "same.csv"),
        (vec!["modes", "--pose", "0,0,-1.26"], 1, "pose"),
    ];
    for (args, code, named) in cases {
        let out = Command::new(env!("CARGO_BIN_EXE_stewart")).args(&args).current_dir(&dir).output().unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(code), "{args:?}: {err}");
        assert!(err.lines().next().unwrap_or_default().contains(named), "{args:?}: {err}");
        assert!(out.stdout.is_empty(), "{args:?}: {}", String::from_utf8_lossy(&out.stdout));
    }
    assert!(!dir.join("never.fmu").exists());
    std::fs::remove_dir_all(&dir).unwrap();
}
