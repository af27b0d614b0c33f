//! The C program `tests/c/closed_loop.c`, compiled by the system `cc`
//! against `include/stewart.h` and the library cargo built for this test
//! (found beside the test executable), runs the reference run for 1 s; its
//! final poses must be those of `stewart_sim::simulate` on the same options.

use std::path::{Path, PathBuf};
use std::process::Command;
use stewart_sim::config::RunConfig;
use stewart_sim::simulate;

/// Cargo builds the library's `cdylib` and `staticlib` into the directory
/// of the test executables (`target/<profile>/deps`), whatever the target
/// directory is.
fn library_dir() -> PathBuf {
    let exe = std::env::current_exe().expect("the test executable's path");
    let dir = exe.parent().expect("the test executable's directory").to_path_buf();
    for name in ["libstewart_ffi.a", "libstewart_ffi.so"] {
        assert!(dir.join(name).is_file(), "{name} is not in {} beside the test", dir.display());
    }
    dir
}

fn crate_dir() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

/// Compile and link `tests/c/closed_loop.c`; `link` names the library.
fn compile(out: &Path, link: &[&str]) {
    compile_file(&crate_dir().join("tests/c/closed_loop.c"), out, link);
}

fn compile_file(source: &Path, out: &Path, link: &[&str]) {
    let status = Command::new("cc")
        .args(["-std=c11", "-Wall", "-Wextra", "-Wpedantic", "-Werror", "-O1"])
        .arg("-I")
        .arg(crate_dir().join("include"))
        .arg(source)
        .arg("-o")
        .arg(out)
        .args(link)
        .status()
        .expect("the system C compiler `cc` runs");
    assert!(status.success(), "cc failed on {}", source.display());
}

/// The lines `label v1 v2 ...` of the program's output.
fn values(stdout: &str, label: &str) -> Vec<f64> {
    let line = stdout.lines().find(|l| l.split_whitespace().next() == Some(label)).unwrap_or_else(|| {
        panic!("no line {label} in the program's output:\n{stdout}");
    });
    line.split_whitespace().skip(1).map(|v| v.parse().unwrap()).collect()
}

fn reference_pose() -> [f64; 7] {
    let config = RunConfig { duration: 1.0, ..RunConfig::default() };
    let mut setup = config.build().unwrap();
    let run =
        simulate(&setup.plant, setup.controller.as_mut(), &setup.trajectory, setup.initial, &setup.options).unwrap();
    let p = run.final_state.pose;
    let q = p.orientation.quaternion();
    [p.position.x, p.position.y, p.position.z, q.w, q.i, q.j, q.k]
}

fn max_difference(a: &[f64], b: &[f64]) -> f64 {
    assert_eq!(a.len(), b.len());
    a.iter().zip(b).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max)
}

fn run_and_compare(exe: &Path) {
    // cargo's LD_LIBRARY_PATH may name a stale copy of the library in the
    // profile directory; without it the program loads the library it was linked with
    let out = Command::new(exe).env_remove("LD_LIBRARY_PATH").output().expect("the compiled program runs");
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{} failed: {}\n{stdout}", exe.display(), String::from_utf8_lossy(&out.stderr));
    let reference = reference_pose();
    // the run has moved well away from rest: the comparison is not of two idle platforms
    let neutral = RunConfig::default().base_plant().unwrap().geometry().neutral().position;
    assert!((reference[2] - neutral.z).abs() > 1e-3 || (reference[0] - neutral.x).abs() > 1e-3, "{reference:?}");
    for label in ["loop", "composed"] {
        let pose = values(&stdout, label);
        let d = max_difference(&pose, &reference);
        assert!(d <= 1e-12, "{label}: {pose:?} differs from simulate's {reference:?} by {d:e}");
    }
    // FK of the final leg lengths gives back the final pose
    let d = max_difference(&values(&stdout, "fk"), &values(&stdout, "composed"));
    assert!(d <= 1e-9, "FK differs from the pose by {d:e}");
}

#[test]
fn a_c_program_linked_statically_runs_the_reference_run_as_simulate_does() {
    let lib = library_dir();
    let exe = lib.join("closed_loop_static");
    let archive = lib.join("libstewart_ffi.a");
    // the system libraries the README and stewart.h name for the static library
    compile(&exe, &[archive.to_str().unwrap(), "-lpthread", "-ldl", "-lm"]);
    run_and_compare(&exe);
}

#[test]
fn a_c_program_linked_dynamically_runs_the_reference_run_as_simulate_does() {
    let lib = library_dir();
    let exe = lib.join("closed_loop_shared");
    // by its path: the library has no soname, so the program records this path
    let shared = lib.join("libstewart_ffi.so");
    compile(&exe, &[shared.to_str().unwrap(), "-lm"]);
    run_and_compare(&exe);
}

#[test]
fn the_readme_c_example_compiles_links_and_runs() {
    let readme = std::fs::read_to_string(crate_dir().join("../../README.md")).unwrap();
    let start = readme.find("```c\n").expect("a C block in README.md") + 5;
    let example = &readme[start..start + readme[start..].find("```").unwrap()];
    let lib = library_dir();
    let source = lib.join("readme_example.c");
    std::fs::write(&source, example).unwrap();
    let exe = lib.join("readme_example");
    compile_file(&source, &exe, &[lib.join("libstewart_ffi.a").to_str().unwrap(), "-lpthread", "-ldl", "-lm"]);
    let out = Command::new(&exe).output().unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(stdout.starts_with("z = "), "{stdout}");
}

#[test]
fn a_c_program_makes_a_plant_from_a_parameter_struct() {
    use std::mem::{offset_of, size_of};
    use stewart_core::plant::Plant;
    use stewart_ffi::StewartPlantParameters as P;
    let dir = library_dir();
    let exe = dir.join("c_parameters");
    let shared = dir.join("libstewart_ffi.so");
    compile_file(&crate_dir().join("tests/c/parameters.c"), &exe, &[shared.to_str().unwrap(), "-lm"]);
    let out = Command::new(&exe).env("LD_LIBRARY_PATH", &dir).output().expect("the program runs");
    let stdout = String::from_utf8_lossy(&out.stdout).to_string();
    assert!(out.status.success(), "{stdout}\n{}", String::from_utf8_lossy(&out.stderr));
    // the C compiler lays the struct out as Rust does
    let layout = [size_of::<P>(), offset_of!(P, inertia), offset_of!(P, stroke), offset_of!(P, base_joints)];
    let c_layout = values(&stdout, "layout");
    assert_eq!(c_layout[..4], layout.map(|v| v as f64));
    assert_eq!(c_layout[4], offset_of!(P, platform_joints) as f64);
    let preset = Plant::davliakos2008();
    let p = preset.params();
    let read = values(&stdout, "preset");
    assert_eq!(read, [p.body.mass(), p.supply.pressure, p.cylinder.bulk_modulus, p.geometry.base_joints()[5].y]);
    assert_eq!(values(&stdout, "back"), [1.5 * p.body.mass(), 100e5, 0.5 * p.cylinder.bulk_modulus]);
    // the holding commands of the same plant built in Rust from the preset's parameters
    let mut q = p.clone();
    q.supply.pressure = 100e5;
    q.cylinder.bulk_modulus *= 0.5;
    let mut inertia = *q.body.inertia_p();
    for k in 0..3 {
        inertia[(k, k)] = p.body.inertia_p()[(k, k)];
    }
    q.body = stewart_core::dynamics::MassProperties::new(1.5 * p.body.mass(), inertia).unwrap();
    let plant = Plant::new(q).unwrap();
    let (_, holding) = plant.equilibrium(plant.geometry().neutral()).unwrap();
    assert_eq!(values(&stdout, "holding"), holding.as_slice());
    // a heavier platform needs other holding commands than the preset's
    let (_, preset_holding) = preset.equilibrium(preset.geometry().neutral()).unwrap();
    assert_ne!(holding, preset_holding);
    let refused = stdout.lines().find(|l| l.starts_with("refused ")).unwrap();
    assert!(refused.starts_with("refused 3 ") && refused.contains("rod_area"), "{refused}");
}
