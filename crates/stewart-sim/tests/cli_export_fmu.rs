//! `stewart export-fmu`: its flags are its table, it packs the library it
//! is given with the description and resources of the kind asked for, it
//! names what to build when the library is missing, and it replaces an
//! existing file only when told to.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use stewart_sim::config::RunConfig;
use stewart_sim::fmu::{ExportConfig, FmuKind, model_description};
use stewart_sim::options::specs;

fn stewart(args: &[&str], dir: &Path) -> Output {
    Command::new(env!("CARGO_BIN_EXE_stewart")).args(args).current_dir(dir).output().expect("runs")
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("stewart-fmu-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// The library found beside the executable (no `--library`) is an input of
/// the export like a named one: `--out` at it is refused, even with
/// `--overwrite`, and it is kept. Run from a copy of the executable, so
/// that the build's own library is never at stake.
#[test]
fn the_default_library_is_never_the_output() {
    let dir = tmp("default-library");
    let exe = dir.join("stewart");
    std::fs::copy(env!("CARGO_BIN_EXE_stewart"), &exe).unwrap();
    let library = dir.join(stewart_sim::fmu::LIBRARY_NAME);
    std::fs::write(&library, b"\x7fELF and the rest of a library").unwrap();
    let name = stewart_sim::fmu::LIBRARY_NAME;
    let out = Command::new(&exe).args(["export-fmu", "--out", name, "--overwrite"]).current_dir(&dir).output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains("the stewart-ffi library the FMU is built from"), "{err}");
    assert_eq!(std::fs::read(&library).unwrap(), b"\x7fELF and the rest of a library");
    std::fs::remove_dir_all(&dir).unwrap();
}

/// A signal while the FMU is written waits for the file, which is then
/// whole; killed in the middle, the export left a truncated partial file.
/// A large library makes the export take long enough to be signalled.
#[test]
fn a_signal_during_the_export_leaves_a_whole_file_or_none() {
    let dir = tmp("signal");
    let mut library = b"\x7fELF".to_vec();
    library.resize(96 << 20, 7);
    std::fs::write(dir.join("big.so"), &library).unwrap();
    let child = Command::new(env!("CARGO_BIN_EXE_stewart"))
        .args(["export-fmu", "--library", "big.so", "--out", "big.fmu"])
        .current_dir(&dir)
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    std::thread::sleep(std::time::Duration::from_millis(150));
    assert!(Command::new("kill").args(["-INT", &child.id().to_string()]).status().unwrap().success());
    let out = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    let mut names: Vec<String> =
        std::fs::read_dir(&dir).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
    names.sort();
    assert!(!names.iter().any(|n| n.ends_with(".partial")), "{names:?}: {err}");
    if out.status.code() == Some(1) {
        // signalled while it worked: the file is there, whole
        assert!(err.contains("interrupted; the FMU was finished before it stopped"), "{err}");
        let zip = std::fs::read(dir.join("big.fmu")).unwrap();
        assert!(entries(&zip).iter().any(|(name, bytes)| name.ends_with(".so") && bytes.len() == library.len()));
    } else {
        // done before the signal came
        assert_eq!(out.status.code(), Some(0), "{err}");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

/// The stored entries of a zip written by the exporter: (name, bytes), read
/// by walking the local headers (sizes at offsets 18 and 22, name length 26).
fn entries(zip: &[u8]) -> Vec<(String, Vec<u8>)> {
    let mut out = Vec::new();
    let mut at = 0;
    let u16_at = |i: usize| u16::from_le_bytes([zip[i], zip[i + 1]]) as usize;
    let u32_at = |i: usize| u32::from_le_bytes(zip[i..i + 4].try_into().unwrap()) as usize;
    while u32_at(at) == 0x0403_4b50 {
        let (size, name_len) = (u32_at(at + 18), u16_at(at + 26));
        let name = String::from_utf8(zip[at + 30..at + 30 + name_len].to_vec()).unwrap();
        let data = zip[at + 30 + name_len..at + 30 + name_len + size].to_vec();
        at += 30 + name_len + size;
        out.push((name, data));
    }
    out
}

#[test]
fn the_flags_are_the_export_table() {
    let out = stewart(&["export-fmu", "--help"], &std::env::temp_dir());
    let text = String::from_utf8_lossy(&out.stdout);
    for s in specs::<ExportConfig>() {
        let line =
            text.lines().find(|l| l.trim_start().starts_with(&s.flag())).unwrap_or_else(|| panic!("{}", s.flag()));
        assert!(line.ends_with(&format!("(default {})", s.default)), "{line}");
    }
}

#[test]
fn the_fmu_holds_the_library_the_description_and_the_options() {
    let dir = tmp("pack");
    std::fs::write(dir.join("lib.so"), b"\x7fELF, not really a library").unwrap();
    let out = stewart(&["export-fmu", "--closed-loop", "--library", "lib.so", "--out", "loop.fmu"], &dir);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(String::from_utf8_lossy(&out.stdout).contains("wrote loop.fmu"));
    let zip = std::fs::read(dir.join("loop.fmu")).unwrap();
    let e = entries(&zip);
    let names: Vec<&str> = e.iter().map(|(n, _)| n.as_str()).collect();
    assert_eq!(
        names,
        ["modelDescription.xml", "binaries/linux64/stewart_closed_loop.so", "resources/closed_loop.toml"]
    );
    assert_eq!(e[1].1, b"\x7fELF, not really a library");
    let xml = String::from_utf8(e[0].1.clone()).unwrap();
    // the description of the default run options, with its GUID filled in
    let guid = xml.split("guid=\"").nth(1).unwrap().split('"').next().unwrap();
    let expected = model_description(FmuKind::ClosedLoop, &RunConfig::default(), guid).unwrap();
    assert_eq!(xml, expected);
    assert_eq!(RunConfig::from_toml(std::str::from_utf8(&e[2].1).unwrap()).unwrap(), RunConfig::default());
    // the plant of another preset: another GUID; the same options: the same bytes
    let out = stewart(&["export-fmu", "--preset", "bose", "--library", "lib.so", "--out", "bose.fmu"], &dir);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let bose = entries(&std::fs::read(dir.join("bose.fmu")).unwrap());
    assert_eq!(bose[2], ("resources/plant.toml".to_string(), b"preset = \"bose\"\n".to_vec()));
    let bose_xml = String::from_utf8(bose[0].1.clone()).unwrap();
    assert!(!bose_xml.contains(guid));
    // its proportional valves take volts
    let command = bose_xml.split("name=\"valve_command_1\"").nth(1).unwrap().split("</ScalarVariable>").next().unwrap();
    assert!(command.contains("unit=\"V\""), "{command}");
    assert!(xml.split("name=\"valve_command_1\"").nth(1).unwrap().contains("unit=\"A\""));
    let out = stewart(&["export-fmu", "--preset", "bose", "--library", "lib.so", "--out", "bose2.fmu"], &dir);
    assert!(out.status.success());
    assert_eq!(std::fs::read(dir.join("bose2.fmu")).unwrap(), std::fs::read(dir.join("bose.fmu")).unwrap());
    // run options of the closed loop: their gain is the parameter's start value
    std::fs::write(dir.join("run.toml"), "natural_frequency = 7.5\nlaw = \"paper\"\n").unwrap();
    let args = ["export-fmu", "--closed-loop", "--run-config", "run.toml", "--library", "lib.so", "--out", "g.fmu"];
    assert!(stewart(&args, &dir).status.success());
    let g = entries(&std::fs::read(dir.join("g.fmu")).unwrap());
    let xml = String::from_utf8(g[0].1.clone()).unwrap();
    let nf = xml.split("name=\"natural_frequency\"").nth(1).unwrap().split("</ScalarVariable>").next().unwrap();
    assert!(nf.contains("start=\"7.5\""), "{nf}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn refusals_name_what_is_wrong_and_write_nothing() {
    let dir = tmp("refuse");
    std::fs::write(dir.join("lib.so"), b"\x7fELF").unwrap();
    std::fs::write(dir.join("taken.fmu"), b"keep me").unwrap();
    std::fs::write(dir.join("preset.toml"), "preset = \"bose\"\n").unwrap();
    std::fs::write(dir.join("continuous.toml"), "control_rate = \"continuous\"\n").unwrap();
    std::fs::create_dir(dir.join("adir")).unwrap();
    for (args, code, message) in [
        (vec!["--out", "taken.fmu"], 2, "taken.fmu exists; pass --overwrite"),
        (vec!["--out", "adir"], 2, "adir"),
        (vec!["--out", "lib.so", "--overwrite"], 2, "the --library file"),
        (vec!["--preset", "nope", "--out", "a.fmu"], 2, "nope"),
        (vec!["--preset", "davliakos2008", "--theta-s-deg", "5", "--out", "a.fmu"], 2, "theta_s"),
        (vec!["--run-config", "preset.toml", "--out", "a.fmu"], 2, "--run-config applies only with --closed-loop"),
        (vec!["--closed-loop", "--run-config", "preset.toml", "--out", "a.fmu"], 2, "set by --preset"),
        (vec!["--closed-loop", "--run-config", "continuous.toml", "--out", "a.fmu"], 2, "continuous"),
        (vec!["--closed-loop", "--run-config", "missing.toml", "--out", "a.fmu"], 1, "missing.toml"),
    ] {
        let mut all = vec!["export-fmu", "--library", "lib.so"];
        all.extend(&args);
        let out = stewart(&all, &dir);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(code), "{args:?}: {err}");
        assert!(err.contains(message), "{args:?}: {err}");
    }
    assert_eq!(std::fs::read(dir.join("taken.fmu")).unwrap(), b"keep me");
    // a file that is not a shared library is refused before anything is written
    std::fs::write(dir.join("notes.txt"), b"root:x:0:0").unwrap();
    let out = stewart(&["export-fmu", "--library", "notes.txt", "--out", "a.fmu"], &dir);
    assert_eq!(out.status.code(), Some(2), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(String::from_utf8_lossy(&out.stderr).contains("is not a shared library"));
    std::fs::remove_file(dir.join("notes.txt")).unwrap();
    // a missing library names the command that builds it
    let out = stewart(&["export-fmu", "--library", "none.so", "--out", "a.fmu"], &dir);
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("cargo build --release -p stewart-ffi"));
    let mut names: Vec<String> =
        std::fs::read_dir(&dir).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
    names.sort();
    assert_eq!(names, ["adir", "continuous.toml", "lib.so", "preset.toml", "taken.fmu"]);
    // asked to: replaced
    let out = stewart(&["export-fmu", "--library", "lib.so", "--out", "taken.fmu", "--overwrite"], &dir);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert_ne!(std::fs::read(dir.join("taken.fmu")).unwrap(), b"keep me");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn without_a_library_flag_the_one_beside_the_executable_is_taken() {
    let exe = PathBuf::from(env!("CARGO_BIN_EXE_stewart"));
    let config = ExportConfig::default();
    let beside = exe.parent().unwrap().join(stewart_sim::fmu::LIBRARY_NAME);
    match config.library_path(Some(&exe)) {
        Ok(p) => assert_eq!(p, beside),
        Err(e) => assert!(e.to_string().contains(&beside.display().to_string()), "{e}"),
    }
}

#[test]
fn the_readme_lists_the_variables_of_both_fmus() {
    let readme = std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("../../README.md")).unwrap();
    for kind in [FmuKind::Plant, FmuKind::ClosedLoop] {
        let table = stewart_sim::fmu::markdown_table(kind);
        assert!(readme.contains(&table), "README.md lacks the table of {kind:?}:\n{table}");
    }
}
