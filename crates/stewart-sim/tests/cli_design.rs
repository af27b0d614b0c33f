//! `stewart design` and `stewart identify` under signals and on degenerate
//! data: Ctrl-C, SIGTERM and SIGHUP stop them promptly with a message and
//! exit 1; a sample step too fine for a report is refused before any work;
//! data that cannot determine the parameters fail naming the cause.

use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::time::{Duration, Instant};

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("stewart-design-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn spawn(args: &[&str], dir: &Path) -> Child {
    Command::new(env!("CARGO_BIN_EXE_stewart"))
        .args(args)
        .current_dir(dir)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap()
}

/// The output of `child` once it has ended, killing it after `limit`.
fn wait(mut child: Child, limit: Duration) -> (Output, Duration) {
    let start = Instant::now();
    while child.try_wait().unwrap().is_none() {
        if start.elapsed() > limit {
            let _ = child.kill();
            break;
        }
        std::thread::sleep(Duration::from_millis(5));
    }
    let took = start.elapsed();
    (child.wait_with_output().unwrap(), took)
}

/// Send `signal` to a command that runs for many seconds, 0.5 s after its
/// start (its handler is installed within milliseconds), and check that it
/// stops with the message and exit status 1.
fn stops_on(signal: &str, args: &[&str], dir: &Path) {
    let child = spawn(args, dir);
    std::thread::sleep(Duration::from_millis(500));
    assert!(Command::new("kill").args([signal, &child.id().to_string()]).status().unwrap().success());
    // the work left takes many seconds; 2 s is generous for a poll every 20 ms
    let (out, took) = wait(child, Duration::from_secs(60));
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{signal}: ended by the handler, not by the signal: {err}");
    assert!(err.contains("interrupted by a signal: nothing was printed"), "{signal}: {err}");
    assert!(out.stdout.is_empty(), "{signal}: {}", String::from_utf8_lossy(&out.stdout));
    assert!(took < Duration::from_secs(2), "{signal}: took {took:?} to stop");
}

#[test]
fn design_stops_on_sigint_sigterm_and_sighup() {
    let d = tmp("design");
    // 0.1 ms samples: seconds even in a release build, a minute in a debug one
    for signal in ["-INT", "-TERM", "-HUP"] {
        stops_on(signal, &["design", "--dt", "1e-4", "--json"], &d);
    }
    // the layout search too, at 2 ms samples
    stops_on("-INT", &["design", "--preset", "bose", "--search", "--search-dt", "2e-3", "--json"], &d);
}

#[test]
fn identification_stops_on_sigint() {
    let d = tmp("identify");
    let mut f = std::fs::File::create(d.join("big.csv")).unwrap();
    writeln!(f, "speed_m_s,force_n").unwrap();
    for k in 0..300_000 {
        let v = (if k % 2 == 0 { 1.0 } else { -1.0 }) * 1e-4 * (1.0 + k as f64 * 1e-5);
        writeln!(f, "{v},{}", 500.0 * v + 40.0 * v.signum()).unwrap();
    }
    drop(f);
    stops_on("-INT", &["identify", "friction", "big.csv"], &d);
}

#[test]
fn a_sample_step_too_fine_for_a_report_is_refused_up_front() {
    let d = tmp("fine");
    // 1 µs samples: 5.9 million of them, ~6 GB; it ran for minutes and grew past 2.5 GB
    let (out, took) = wait(spawn(&["design", "--dt", "1e-6"], &d), Duration::from_secs(60));
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains("dt") && err.contains("more than the 250000 a report keeps"), "{err}");
    assert!(out.stdout.is_empty());
    // refused before any sample is made: far less than the report's own time (a generous bound)
    assert!(took < Duration::from_secs(3), "took {took:?}");
}

#[test]
fn degenerate_data_fail_naming_the_cause() {
    let d = tmp("degenerate");
    let run = |args: &[&str]| wait(spawn(args, &d), Duration::from_secs(60)).0;
    // one speed per side (three samples each)
    std::fs::write(d.join("one.csv"), "speed_m_s,force_n\n0.1,100\n0.1,101\n0.1,99\n-0.1,-50\n-0.1,-51\n-0.1,-49\n")
        .unwrap();
    let out = run(&["identify", "friction", "one.csv"]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(
        err.contains("one.csv: extension samples (speed > 0): speeds: 1 distinct values, need at least 3"),
        "{err}"
    );
    assert!(out.stdout.is_empty());
    // three identical catalogue points
    std::fs::write(d.join("same.csv"), "pressure_drop_bar,command_v,flow_lpm\n70,6,12\n70,6,12\n70,6,12\n").unwrap();
    let out = run(&["identify", "valve", "same.csv"]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(err.contains("same.csv: valve fit: command openings") && err.contains("c_v and c_l"), "{err}");
    // flows near 1e300 L/min: fitted, not NaN
    let mut text = String::from("pressure_drop_bar,command_v,flow_lpm\n");
    for (dp, e) in [(10.0f64, 2.0), (10.0, 8.0), (50.0, 2.0), (50.0, 8.0), (100.0, 5.0)] {
        // c_v = 1e298 L/min/V/√bar, c_l = 5e296 L/min/√bar, dead band 0.5 V
        text += &format!("{dp},{e},{:e}\n", (1e298 * (e - 0.5) + 1e297) * (dp / 2.0).sqrt());
    }
    std::fs::write(d.join("huge.csv"), text).unwrap();
    let out = run(&["identify", "valve", "huge.csv", "--json"]);
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let (cv, cl) = (v["c_v_lpm_per_v_sqrt_bar"].as_f64(), v["c_l_lpm_per_sqrt_bar"].as_f64());
    // to the interior-point solver's tolerance
    assert!((cv.expect("a number") / 1e298 - 1.0).abs() < 1e-7, "{v}");
    assert!((cl.expect("a number") / 5e296 - 1.0).abs() < 1e-7, "{v}");
}

/// A rating that overflows once converted to SI is refused under the
/// option the user gave and the value as given, not the internal field.
#[test]
fn a_rating_out_of_range_in_si_names_the_users_option() {
    let d = tmp("ratings");
    for (flag, value) in [("--cylinder-rated-pressure-bar", "1e308"), ("--pump-flow-lpm", "1e-320")] {
        let out =
            Command::new(env!("CARGO_BIN_EXE_stewart")).args(["design", flag, value]).current_dir(&d).output().unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{flag}: {err}");
        let field = flag.trim_start_matches("--").replace('-', "_");
        assert!(err.contains(&format!("{field} = {value}")) && err.contains("out of range"), "{flag}: {err}");
        assert!(!err.contains("cylinder_rated_pressure =") && !err.contains("pump_max_flow"), "{flag}: {err}");
        assert!(out.stdout.is_empty());
    }
}
