//! The output-file contract of `stewart simulate` and of a run's MCAP sink:
//! a target that is not a regular file, or that is one of the run's inputs,
//! is refused before the run with the path named; after a failure or a
//! signal the path holds either a finished MCAP file or nothing, never a
//! `.partial`.

use std::os::unix::fs::FileTypeExt;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::time::{Duration, Instant};

fn stewart(args: &[&str], dir: &Path) -> Output {
    Command::new(env!("CARGO_BIN_EXE_stewart")).args(args).current_dir(dir).output().expect("runs")
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("stewart-out-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// The names in `dir`, sorted.
/// `stewart simulate ARGS --out NAME --no-progress` started in `dir`, once
/// it has opened its partial file (its signal handler is installed before).
fn started_run(dir: &Path, args: &[&str], name: &str) -> Child {
    let child = Command::new(env!("CARGO_BIN_EXE_stewart"))
        .arg("simulate")
        .args(args)
        .args(["--out", name, "--no-progress"])
        .current_dir(dir)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let start = Instant::now();
    while !dir.join(format!("{name}.partial")).exists() {
        assert!(start.elapsed() < Duration::from_secs(20), "the run never opened its file");
        std::thread::sleep(Duration::from_millis(10));
    }
    child
}

/// The `status` of the `summary` metadata record of a finished MCAP file.
fn summary_status(bytes: &[u8]) -> String {
    let summary = mcap::Summary::read(bytes).unwrap().expect("a finished file has a summary");
    let index = summary.metadata_indexes.iter().find(|m| m.name == "summary").expect("a summary record");
    mcap::read::metadata(bytes, index).unwrap().metadata["status"].clone()
}

fn listing(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> =
        std::fs::read_dir(dir).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
    names.sort();
    names
}

/// A usage error (exit 2) naming `name` in one line of reason, with nothing run.
fn assert_refused(out: &Output, name: &str, reason: &str) {
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    let first = err.lines().next().unwrap_or_default();
    assert!(first.contains(name) && first.contains(reason), "{err}");
    assert!(out.stdout.is_empty(), "the run must not start: {}", String::from_utf8_lossy(&out.stdout));
}

/// A symbolic link to a file is refused even with `--overwrite` (the move
/// into place would replace the link itself: `/dev/stdout` with stdout sent
/// to a file is one), and so is a path whose folder is missing or a file,
/// or that ends with `/`: all before the run, naming `--out`.
#[test]
fn a_symlink_a_missing_folder_and_a_folder_name_are_refused_before_the_run() {
    let d = tmp("paths");
    std::fs::write(d.join("real.mcap"), "my data").unwrap();
    std::os::unix::fs::symlink("real.mcap", d.join("link.mcap")).unwrap();
    let simulate = |out: &str, extra: &[&str]| {
        let mut args = vec!["simulate", "--duration", "0.05", "--no-progress", "--out", out];
        args.extend_from_slice(extra);
        stewart(&args, &d)
    };
    assert_refused(&simulate("link.mcap", &["--overwrite"]), "--out: cannot replace link.mcap", "symbolic link");
    assert_refused(&simulate("nodir/x.mcap", &[]), "--out: cannot find the folder nodir", "No such file or directory");
    assert_refused(&simulate("real.mcap/x.mcap", &[]), "--out: cannot use the folder real.mcap", "Not a directory");
    assert_refused(&simulate("out/", &[]), "--out: cannot check out/", "it ends with /");
    assert_eq!(std::fs::read_to_string(d.join("real.mcap")).unwrap(), "my data");
    assert!(std::fs::symlink_metadata(d.join("link.mcap")).unwrap().file_type().is_symlink());
    assert_eq!(listing(&d), ["link.mcap", "real.mcap"]);
}

/// stdout closed before the banner (`stewart simulate | true`): the run
/// goes on and writes its file.
#[test]
fn a_closed_stdout_does_not_stop_the_run() {
    let d = tmp("closed-stdout");
    let mut child = Command::new(env!("CARGO_BIN_EXE_stewart"))
        .args(["simulate", "--duration", "0.05", "--no-progress", "--out", "run.mcap"])
        .current_dir(&d)
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stdout.take());
    let out = child.wait_with_output().unwrap();
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(mcap::Summary::read(&std::fs::read(d.join("run.mcap")).unwrap()).unwrap().is_some());
}

#[test]
fn a_fifo_a_directory_and_a_symlink_to_a_device_are_refused_before_the_run() {
    let d = tmp("kinds");
    assert!(Command::new("mkfifo").arg(d.join("pipe")).status().unwrap().success());
    std::fs::create_dir(d.join("existing_dir")).unwrap();
    std::fs::write(d.join("existing_dir").join("keep.txt"), "mine").unwrap();
    std::os::unix::fs::symlink("/dev/null", d.join("null")).unwrap();
    let before = listing(&d);

    let run = |out: &str| stewart(&["simulate", "--duration", "0.05", "--no-progress", "--out", out], &d);
    assert_refused(&run("pipe"), "pipe", "named pipe");
    assert_refused(&run("existing_dir"), "existing_dir", "directory");
    assert_refused(&run("null"), "null", "character device");

    // nothing was written, replaced or left beside them
    assert_eq!(listing(&d), before);
    assert!(std::fs::symlink_metadata(d.join("pipe")).unwrap().file_type().is_fifo());
    assert_eq!(listing(&d.join("existing_dir")), ["keep.txt"]);
    assert_eq!(std::fs::read_link(d.join("null")).unwrap(), Path::new("/dev/null"));
    assert!(std::fs::metadata("/dev/null").unwrap().file_type().is_char_device());
}

#[test]
fn an_input_of_the_run_is_refused_as_the_output_however_it_is_spelled() {
    let d = tmp("inputs");
    std::fs::create_dir(d.join("sub")).unwrap();
    let config = "duration = 0.05\n";
    std::fs::write(d.join("cfg.toml"), config).unwrap();
    std::os::unix::fs::symlink("cfg.toml", d.join("link.toml")).unwrap();
    std::fs::hard_link(d.join("cfg.toml"), d.join("hard.toml")).unwrap();
    let poses = "t,x,y,z,qw,qx,qy,qz\n0,0,0,1.26,1,0,0,0\n1,0,0,1.30,1,0,0,0\n";
    std::fs::write(d.join("poses.csv"), poses).unwrap();
    let before = listing(&d);

    for out in ["cfg.toml", "./sub/../cfg.toml", "link.toml", "hard.toml"] {
        let o = stewart(&["simulate", "--config", "cfg.toml", "--no-progress", "--out", out], &d);
        // a symbolic link is refused as such, before what it points to is looked at
        assert_refused(&o, out, if out == "link.toml" { "symbolic link" } else { "--config" });
    }
    let o = stewart(&["simulate", "--scenario", "csv:poses.csv", "--duration", "0.05", "--out", "poses.csv"], &d);
    assert_refused(&o, "poses.csv", "scenario");

    assert_eq!(listing(&d), before);
    assert_eq!(std::fs::read_to_string(d.join("cfg.toml")).unwrap(), config);
    assert_eq!(std::fs::read_to_string(d.join("poses.csv")).unwrap(), poses);
}

#[test]
fn an_existing_file_is_kept_unless_overwrite_is_given() {
    let d = tmp("existing");
    std::fs::write(d.join("notes.txt"), "my notes").unwrap();
    let run = |extra: &[&str]| {
        let mut args = vec!["simulate", "--duration", "0.05", "--no-progress", "--out", "notes.txt"];
        args.extend_from_slice(extra);
        stewart(&args, &d)
    };
    let o = run(&[]);
    assert_refused(&o, "--out: notes.txt exists; pass --overwrite to replace it", "");
    assert_eq!(std::fs::read_to_string(d.join("notes.txt")).unwrap(), "my notes");
    assert_eq!(listing(&d), ["notes.txt"]);
    // the same for a dangling symbolic link: something is there
    std::os::unix::fs::symlink("nowhere", d.join("dangling")).unwrap();
    let o = stewart(&["simulate", "--duration", "0.05", "--no-progress", "--out", "dangling"], &d);
    assert_refused(&o, "--out: dangling exists", "--overwrite");
    std::fs::remove_file(d.join("dangling")).unwrap();
    // asked for, the file is replaced by a finished MCAP file
    let o = run(&["--overwrite"]);
    assert_eq!(o.status.code(), Some(0), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(listing(&d), ["notes.txt"]);
    assert!(mcap::Summary::read(&std::fs::read(d.join("notes.txt")).unwrap()).unwrap().is_some());
    // an empty file holds nothing to lose (a temporary-file helper makes one): it is filled
    std::fs::write(d.join("empty.mcap"), "").unwrap();
    let o = stewart(&["simulate", "--duration", "0.05", "--no-progress", "--out", "empty.mcap"], &d);
    assert_eq!(o.status.code(), Some(0), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(mcap::Summary::read(&std::fs::read(d.join("empty.mcap")).unwrap()).unwrap().is_some());
    // --overwrite means nothing without a file
    let o = stewart(&["simulate", "--duration", "0.05", "--no-mcap", "--overwrite"], &d);
    assert_eq!(o.status.code(), Some(2), "{}", String::from_utf8_lossy(&o.stderr));
}

#[test]
fn a_file_that_appears_during_the_run_is_not_replaced_and_the_run_is_kept_beside_it() {
    let d = tmp("appears");
    let child = started_run(&d, &["--duration", "30"], "late.mcap");
    std::fs::write(d.join("late.mcap"), "written by someone else meanwhile").unwrap();
    assert!(Command::new("kill").args(["-TERM", &child.id().to_string()]).status().unwrap().success());
    let out = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(err.contains("finished file with the samples so far: late.1.mcap"), "{err}");
    assert_eq!(std::fs::read_to_string(d.join("late.mcap")).unwrap(), "written by someone else meanwhile");
    assert_eq!(listing(&d), ["late.1.mcap", "late.mcap"], "no partial file is left");
    assert!(mcap::Summary::read(&std::fs::read(d.join("late.1.mcap")).unwrap()).unwrap().is_some());
}

#[test]
fn an_invalid_option_is_refused_before_anything_is_printed() {
    let d = tmp("banner");
    for args in [
        &["simulate", "--dt", "-1"][..],
        &["simulate", "--natural-frequency", "1e9"],
        &["simulate", "--scenario", "nope"],
    ] {
        let o = stewart(args, &d);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert!(o.stdout.is_empty(), "{args:?} printed: {}", String::from_utf8_lossy(&o.stdout));
    }
    assert!(listing(&d).is_empty(), "{:?}", listing(&d));
}

#[test]
fn sigterm_stops_the_run_like_ctrl_c_and_leaves_a_finished_file() {
    let d = tmp("sigterm");
    let child = started_run(&d, &["--duration", "30"], "long.mcap");
    std::thread::sleep(Duration::from_millis(500));
    assert!(Command::new("kill").args(["-TERM", &child.id().to_string()]).status().unwrap().success());
    let out = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "ended by the handler, not by the signal: {err}");
    assert!(
        err.contains("interrupted at t = ") && err.contains("finished file with the samples so far: long.mcap"),
        "{err}"
    );
    assert_eq!(listing(&d), ["long.mcap"]);
    let bytes = std::fs::read(d.join("long.mcap")).unwrap();
    let summary = mcap::Summary::read(&bytes).unwrap().expect("a finished file has a summary");
    let states = summary.stats.expect("statistics").channel_message_counts;
    assert!(states.values().all(|&n| n > 0), "{states:?}");
    let status = summary_status(&bytes);
    assert!(status.starts_with("stopped: interrupted at t = "), "{status}");
}

/// SIGINT and SIGTERM during a run at a fine step and a slow record rate:
/// the run used to look at its flag once per record, 10⁷ RK4 steps
/// (minutes) apart. It now stops on a 20 ms wall-time budget; the bound
/// below is generous (a debug build on a machine busy with other builds,
/// and the process's exit and the file's finishing on top).
#[test]
fn a_signal_stops_a_fine_run_promptly_and_leaves_a_finished_file() {
    for signal in ["-INT", "-TERM"] {
        let d = tmp(&format!("fine{signal}"));
        let args = ["--dt", "1e-7", "--record-rate", "1", "--duration", "100"];
        let child = started_run(&d, &args, "fine.mcap");
        std::thread::sleep(Duration::from_millis(300));
        let sent = Instant::now();
        assert!(Command::new("kill").args([signal, &child.id().to_string()]).status().unwrap().success());
        let out = child.wait_with_output().unwrap();
        let took = sent.elapsed();
        let err = String::from_utf8_lossy(&out.stderr);
        eprintln!("{signal}: exited {took:?} after the signal");
        assert!(took < Duration::from_secs(2), "{signal}: took {took:?} to stop");
        assert_eq!(out.status.code(), Some(1), "{err}");
        assert!(err.contains("finished file with the samples so far: fine.mcap"), "{err}");
        assert_eq!(listing(&d), ["fine.mcap"]);
        let status = summary_status(&std::fs::read(d.join("fine.mcap")).unwrap());
        assert!(status.starts_with("stopped: interrupted at t = "), "{status}");
        std::fs::remove_dir_all(&d).unwrap();
    }
}

#[test]
fn a_write_failure_during_the_run_leaves_no_file_and_says_so() {
    // a file size limit makes the operating system fail a write as a full
    // disk does (EFBIG instead of ENOSPC; SIGXFSZ ignored so that the
    // write returns the error)
    let d = tmp("full");
    let out = Command::new("sh")
        .args([
            "-c",
            "trap '' XFSZ; ulimit -f 64 && exec \"$0\" simulate --duration 10 --out big.mcap --no-progress",
            env!("CARGO_BIN_EXE_stewart"),
        ])
        .current_dir(&d)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(err.contains("File too large") && err.contains("no MCAP file was written"), "{err}");
    assert!(listing(&d).is_empty(), "{:?}", listing(&d));
}

mod panics {
    use super::tmp;
    use stewart_core::control::{Command, ControlError, Controller, Measurement};
    use stewart_core::trajectory::DesiredMotion;
    use stewart_sim::config::RunConfig;
    use stewart_sim::run::run_setup;

    /// A controller with a bug: it panics after `after` seconds.
    struct Panics {
        inner: Box<dyn Controller + Send>,
        after: f64,
    }

    impl Controller for Panics {
        fn update(&mut self, t: f64, d: &DesiredMotion, m: &Measurement) -> Result<Command, ControlError> {
            assert!(t < self.after, "a bug in a controller");
            self.inner.update(t, d, m)
        }
    }

    #[test]
    fn a_panic_during_the_run_leaves_no_partial_file() {
        let d = tmp("panic");
        let config = RunConfig { duration: 0.5, ..RunConfig::default() };
        let mut setup = config.build().unwrap();
        setup.controller = Box::new(Panics { inner: setup.controller, after: 0.2 });
        let path = d.join("run.mcap");
        let ran = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
            run_setup(&config, setup, Some(stewart_sim::run::Output::new(&path)), None, &mut |_| {})
        }));
        assert!(ran.is_err(), "the controller panics");
        assert!(super::listing(&d).is_empty(), "{:?}", super::listing(&d));
    }
}
