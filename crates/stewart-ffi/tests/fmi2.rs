//! The plant's FMI 2.0 co-simulation functions driven as an importer
//! drives them: they step the same plant as the C ABI, refuse a
//! communication step that is not a multiple of the internal one and a bad
//! parameter, restore a saved state, reset, and keep instances apart.

use std::ffi::c_void;
use std::process::Command;
use std::ptr::{null, null_mut};
use stewart_ffi::Status;
use stewart_ffi::fmi2::*;
use stewart_ffi::plant::*;
use stewart_sim::config::RunConfig;
use stewart_sim::fmu::{ExportConfig, FmuKind, model_description};

const INPUTS: [u32; 6] = [0, 1, 2, 3, 4, 5];
const SUPPLY_PRESSURE: u32 = 6;
const DT: u32 = 10;
/// x, y, z, qw, qx, qy, qz
const POSE: [u32; 7] = [11, 12, 13, 14, 15, 16, 17];

fn instance() -> *mut c_void {
    let c = unsafe { fmi2Instantiate(c"test".as_ptr(), 1, c"{guid}".as_ptr(), null(), null(), 0, 0) };
    assert!(!c.is_null());
    c
}

fn initialised(supply: Option<f64>) -> (*mut c_void, Fmi2Status) {
    let c = instance();
    assert_eq!(fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0), FMI2_OK);
    assert_eq!(fmi2EnterInitializationMode(c), FMI2_OK);
    if let Some(p) = supply {
        assert_eq!(unsafe { fmi2SetReal(c, &SUPPLY_PRESSURE, 1, &p) }, FMI2_OK);
    }
    let status = fmi2ExitInitializationMode(c);
    (c, status)
}

fn get(c: *mut c_void, vr: &[u32]) -> Vec<f64> {
    let mut out = vec![0.0; vr.len()];
    assert_eq!(unsafe { fmi2GetReal(c, vr.as_ptr(), vr.len(), out.as_mut_ptr()) }, FMI2_OK);
    out
}

fn set_inputs(c: *mut c_void, v: &[f64; 6]) {
    assert_eq!(unsafe { fmi2SetReal(c, INPUTS.as_ptr(), 6, v.as_ptr()) }, FMI2_OK);
}

#[test]
fn the_shared_library_exports_all_34_fmi2_functions() {
    let so = std::env::current_exe().unwrap().parent().unwrap().join("libstewart_ffi.so");
    let out = Command::new("nm").args(["-D", "--defined-only"]).arg(&so).output().expect("nm runs");
    let text = String::from_utf8(out.stdout).unwrap();
    let exported: Vec<&str> = text.lines().filter_map(|l| l.split_whitespace().nth(2)).collect();
    for f in FMI2_FUNCTIONS {
        assert!(exported.contains(&f), "{f} is not exported");
    }
    assert_eq!(exported.iter().filter(|n| n.starts_with("fmi2")).count(), 34);
}

#[test]
fn the_fmu_steps_the_plant_of_the_c_abi() {
    let (c, status) = initialised(None);
    assert_eq!(status, FMI2_OK);
    let mut p = null_mut();
    assert_eq!(unsafe { stewart_plant_create(c"davliakos2008".as_ptr(), null(), &mut p) }, Status::Ok);
    let mut hold = [0.0; 6];
    assert_eq!(unsafe { stewart_plant_holding_commands(p, hold.as_mut_ptr(), 6) }, Status::Ok);
    // the inputs start at the holding commands
    assert_eq!(get(c, &INPUTS), hold.to_vec());
    let commands = hold.map(|h| h + 2e-3);
    set_inputs(c, &commands);
    // 0.05 s in communication steps of 1 ms, 10 internal steps each
    for k in 0..50 {
        assert_eq!(fmi2DoStep(c, k as f64 * 1e-3, 1e-3, 1), FMI2_OK);
    }
    for _ in 0..500 {
        assert_eq!(unsafe { stewart_plant_step(p, commands.as_ptr(), 6, 1e-4) }, Status::Ok);
    }
    let mut pose = [0.0; 7];
    assert_eq!(unsafe { stewart_plant_pose(p, pose.as_mut_ptr(), 7) }, Status::Ok);
    assert_eq!(get(c, &POSE), pose.to_vec());
    let mut lengths = [0.0; 6];
    assert_eq!(unsafe { stewart_plant_leg_lengths(p, lengths.as_mut_ptr(), 6) }, Status::Ok);
    let fmu_lengths = get(c, &[18, 19, 20, 21, 22, 23]);
    assert!(fmu_lengths.iter().zip(lengths).all(|(a, b)| (a - b).abs() < 1e-15));
    // it moved
    let start = RunConfig::default().base_plant().unwrap().geometry().neutral().position.z;
    assert!((pose[2] - start).abs() > 1e-5, "{} vs {start}", pose[2]);
    unsafe { stewart_plant_destroy(p) };
    unsafe { fmi2FreeInstance(c) };
}

#[test]
fn a_step_that_is_not_a_multiple_of_dt_and_a_bad_parameter_are_errors() {
    let (c, status) = initialised(None);
    assert_eq!(status, FMI2_OK);
    assert_eq!(fmi2DoStep(c, 0.0, 1.5e-4, 1), FMI2_ERROR);
    assert_eq!(fmi2DoStep(c, 0.0, -1e-3, 1), FMI2_ERROR);
    // from a time the instance is not at
    assert_eq!(fmi2DoStep(c, 0.5, 1e-3, 1), FMI2_ERROR);
    assert_eq!(fmi2DoStep(c, 0.0, 1e-3, 1), FMI2_OK);
    // a parameter after initialisation, an output, an unknown reference
    let v = 1e7;
    assert_eq!(unsafe { fmi2SetReal(c, &SUPPLY_PRESSURE, 1, &v) }, FMI2_ERROR);
    assert_eq!(unsafe { fmi2SetReal(c, &POSE[0], 1, &v) }, FMI2_ERROR);
    assert_eq!(unsafe { fmi2SetReal(c, &999, 1, &v) }, FMI2_ERROR);
    let nan = f64::NAN;
    assert_eq!(unsafe { fmi2SetReal(c, &INPUTS[0], 1, &nan) }, FMI2_ERROR);
    unsafe { fmi2FreeInstance(c) };
    let (c, status) = initialised(Some(-1.0));
    assert_eq!(status, FMI2_ERROR);
    unsafe { fmi2FreeInstance(c) };
    // an internal step beyond the stability bound
    let c = instance();
    assert_eq!(fmi2EnterInitializationMode(c), FMI2_OK);
    let dt = 1e-2;
    assert_eq!(unsafe { fmi2SetReal(c, &DT, 1, &dt) }, FMI2_OK);
    assert_eq!(fmi2ExitInitializationMode(c), FMI2_ERROR);
    unsafe { fmi2FreeInstance(c) };
    // model exchange is refused
    assert!(unsafe { fmi2Instantiate(c"me".as_ptr(), 0, null(), null(), null(), 0, 0) }.is_null());
}

#[test]
fn a_saved_state_restores_and_a_reset_starts_over_and_instances_are_independent() {
    let (a, _) = initialised(None);
    let (b, _) = initialised(None);
    let start = get(a, &POSE);
    let hold: [f64; 6] = get(a, &INPUTS).try_into().unwrap();
    set_inputs(a, &hold.map(|h| h + 3e-3));
    for k in 0..10 {
        assert_eq!(fmi2DoStep(a, k as f64 * 1e-3, 1e-3, 1), FMI2_OK);
    }
    let mut saved = null_mut();
    assert_eq!(unsafe { fmi2GetFMUstate(a, &mut saved) }, FMI2_OK);
    assert_eq!(fmi2DoStep(a, 0.01, 0.01, 1), FMI2_OK);
    let first = get(a, &POSE);
    assert_eq!(unsafe { fmi2SetFMUstate(a, saved) }, FMI2_OK);
    assert_eq!(fmi2DoStep(a, 0.01, 0.01, 1), FMI2_OK);
    assert_eq!(get(a, &POSE), first);
    assert_ne!(first, start);
    assert_eq!(unsafe { fmi2FreeFMUstate(a, &mut saved) }, FMI2_OK);
    assert!(saved.is_null());
    // b was not moved by a
    assert_eq!(get(b, &POSE), start);
    // reset: instantiated again, then initialised at rest
    assert_eq!(fmi2Reset(a), FMI2_OK);
    assert_eq!(fmi2EnterInitializationMode(a), FMI2_OK);
    assert_eq!(fmi2ExitInitializationMode(a), FMI2_OK);
    assert_eq!(get(a, &POSE), start);
    unsafe {
        fmi2FreeInstance(a);
        fmi2FreeInstance(b);
    }
}

#[test]
fn the_model_description_lists_every_variable_once_in_order() {
    let xml = model_description(FmuKind::Plant, &RunConfig::default(), "{0-1-2}").unwrap();
    assert!(xml.contains("fmiVersion=\"2.0\"") && xml.contains("modelIdentifier=\"stewart_plant\""));
    let refs: Vec<usize> = xml
        .match_indices("valueReference=\"")
        .map(|(i, m)| xml[i + m.len()..].split('"').next().unwrap().parse().unwrap())
        .collect();
    assert_eq!(refs, (0..refs.len()).collect::<Vec<_>>());
    assert_eq!(refs.len(), 49);
    assert_eq!(xml.matches("causality=\"input\"").count(), 6);
    assert_eq!(xml.matches("causality=\"output\"").count(), 38);
    // an importer reads it: write it where the tests' FMU check can zip it
    let dir = std::env::current_exe().unwrap().parent().unwrap().join("fmu-plant");
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("modelDescription.xml"), xml).unwrap();
}

#[test]
fn the_written_fmu_is_a_zip_whose_resources_choose_the_preset() {
    let deps = std::env::current_exe().unwrap().parent().unwrap().to_path_buf();
    let fmu = deps.join("bose_plant.fmu");
    let _ = std::fs::remove_file(&fmu);
    let export = ExportConfig {
        preset: "bose".into(),
        theta_s_deg: Some(12.0),
        out: fmu.display().to_string(),
        library: Some(deps.join("libstewart_ffi.so").display().to_string()),
        ..ExportConfig::default()
    };
    export.export(None).unwrap();
    // Python's zipfile reads it back: names, sizes and CRCs
    let dir = deps.join("bose_plant");
    let _ = std::fs::remove_dir_all(&dir);
    let script = "import sys, zipfile\nz = zipfile.ZipFile(sys.argv[1])\nassert z.testzip() is None\n\
                  print('\\n'.join(sorted(z.namelist())))\nz.extractall(sys.argv[2])";
    let out = Command::new("python3").args(["-c", script]).arg(&fmu).arg(&dir).output().expect("python3 runs");
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let names = String::from_utf8(out.stdout).unwrap();
    assert_eq!(
        names.lines().collect::<Vec<_>>(),
        ["binaries/linux64/stewart_plant.so", "modelDescription.xml", "resources/plant.toml"]
    );
    let xml = std::fs::read_to_string(dir.join("modelDescription.xml")).unwrap();
    assert!(xml.contains("guid=\"{") && xml.contains("modelIdentifier=\"stewart_plant\""));
    // another parameter set, another GUID
    let other = model_description(FmuKind::Plant, &RunConfig::default(), "").unwrap();
    let guid_of = |x: &str| x.split("guid=\"").nth(1).unwrap().split('"').next().unwrap().to_owned();
    assert_ne!(guid_of(&xml), guid_of(&other));
    // the instance reads the preset from its resources: the bose platform's neutral pose
    let uri = std::ffi::CString::new(format!("file://{}", dir.join("resources").display())).unwrap();
    let c = unsafe { fmi2Instantiate(c"bose".as_ptr(), 1, null(), uri.as_ptr(), null(), 0, 0) };
    assert!(!c.is_null());
    assert_eq!(fmi2EnterInitializationMode(c), FMI2_OK);
    assert_eq!(fmi2ExitInitializationMode(c), FMI2_OK);
    let bose = stewart_core::plant::Plant::bose(12f64.to_radians()).unwrap();
    assert_eq!(get(c, &POSE)[2], bose.geometry().neutral().position.z);
    assert_ne!(
        bose.geometry().neutral().position.z,
        RunConfig::default().base_plant().unwrap().geometry().neutral().position.z
    );
    unsafe { fmi2FreeInstance(c) };
}

#[test]
fn outputs_are_those_of_the_parameters_set_so_far_in_initialisation_mode() {
    let c = instance();
    assert_eq!(fmi2EnterInitializationMode(c), FMI2_OK);
    let pressures: Vec<u32> = (30..42).collect();
    let before = get(c, &pressures);
    assert!(before.iter().all(|p| p.is_finite() && *p > 0.0), "{before:?}");
    // a higher supply pressure: the equilibrium's chamber pressures rise
    let supply = get(c, &[SUPPLY_PRESSURE])[0] * 1.5;
    assert_eq!(unsafe { fmi2SetReal(c, &SUPPLY_PRESSURE, 1, &supply) }, FMI2_OK);
    let during = get(c, &pressures);
    assert!(during.iter().zip(&before).all(|(a, b)| a > b), "{during:?} vs {before:?}");
    assert_eq!(fmi2ExitInitializationMode(c), FMI2_OK);
    assert_eq!(get(c, &pressures), during);
    unsafe { fmi2FreeInstance(c) };
}

/// A closed-loop instance of the run options `toml`, through resources
/// written as the exported FMU has them.
fn closed_loop_instance(toml: &str, dir_name: &str) -> *mut c_void {
    let dir = std::env::current_exe().unwrap().parent().unwrap().join(dir_name);
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("closed_loop.toml"), toml).unwrap();
    let uri = std::ffi::CString::new(format!("file://{}", dir.display())).unwrap();
    let c = unsafe { fmi2Instantiate(c"loop".as_ptr(), 1, null(), uri.as_ptr(), null(), 0, 0) };
    assert!(!c.is_null());
    c
}

/// The closed-loop FMU's value references: inputs 0..19, dt 19, control_rate 20,
/// natural_frequency 21, damping 22, outputs from 24 (pose, errors, commands, lengths).
const LOOP_DESIRED: std::ops::Range<u32> = 0..19;
const LOOP_DAMPING: u32 = 22;
const LOOP_POSE: std::ops::Range<u32> = 24..31;
const LOOP_COMMANDS: std::ops::Range<u32> = 37..43;

#[test]
fn the_closed_loop_fmu_fed_the_run_s_trajectory_is_the_simulated_run() {
    let config = RunConfig { duration: 0.2, record_rate: 1000.0, ..RunConfig::default() };
    let setup = config.build().unwrap();
    let run = stewart_sim::simulate(
        &setup.plant,
        &mut *config.build().unwrap().controller,
        &setup.trajectory,
        setup.initial,
        &setup.options,
    )
    .unwrap();
    let c = closed_loop_instance(&config.to_toml(), "fmu-loop-a");
    assert_eq!(fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0), FMI2_OK);
    assert_eq!(fmi2EnterInitializationMode(c), FMI2_OK);
    assert_eq!(fmi2ExitInitializationMode(c), FMI2_OK);
    let desired_refs: Vec<u32> = LOOP_DESIRED.collect();
    for (k, pair) in run.records.windows(2).enumerate() {
        // the run's clock: ten RK4 steps of 0.1 ms per record
        let t = (10 * k) as f64 * 1e-4;
        let d = setup.trajectory.sample(t);
        let q = d.pose.orientation.quaternion();
        let mut inputs = vec![d.pose.position.x, d.pose.position.y, d.pose.position.z, q.w, q.i, q.j, q.k];
        for v in [d.twist.linear, d.twist.angular, d.linear_acceleration, d.angular_acceleration] {
            inputs.extend_from_slice(v.as_slice());
        }
        assert_eq!(unsafe { fmi2SetReal(c, desired_refs.as_ptr(), 19, inputs.as_ptr()) }, FMI2_OK);
        assert_eq!(fmi2DoStep(c, t, 1e-3, 1), FMI2_OK);
        // the held command of the last step is the one recorded at its start
        let commands = get(c, &LOOP_COMMANDS.collect::<Vec<_>>());
        assert_eq!(commands, pair[0].currents.as_slice(), "at t = {t}");
        let pose = get(c, &LOOP_POSE.collect::<Vec<_>>());
        let r = &pair[1];
        let q = r.pose.orientation.quaternion();
        assert_eq!(
            pose,
            [r.pose.position.x, r.pose.position.y, r.pose.position.z, q.w, q.i, q.j, q.k],
            "at {}",
            r.time
        );
    }
    // it tracked the moving trajectory: not at rest
    let z0 = setup.initial.pose.position.z;
    assert!((get(c, &[26])[0] - z0).abs() > 1e-4);
    // no saved state for the closed loop; a reset starts over at rest
    let mut saved = null_mut();
    assert_eq!(unsafe { fmi2GetFMUstate(c, &mut saved) }, FMI2_ERROR);
    assert_eq!(fmi2Reset(c), FMI2_OK);
    assert_eq!(fmi2EnterInitializationMode(c), FMI2_OK);
    assert_eq!(fmi2ExitInitializationMode(c), FMI2_OK);
    assert_eq!(get(c, &[26])[0], z0);
    unsafe { fmi2FreeInstance(c) };
}

#[test]
fn the_closed_loop_fmu_refuses_a_bad_parameter_a_bad_step_and_a_bad_quaternion() {
    let toml = RunConfig::default().to_toml();
    let c = closed_loop_instance(&toml, "fmu-loop-b");
    assert_eq!(fmi2EnterInitializationMode(c), FMI2_OK);
    let damping = -1.0;
    assert_eq!(unsafe { fmi2SetReal(c, &LOOP_DAMPING, 1, &damping) }, FMI2_OK);
    assert_eq!(fmi2ExitInitializationMode(c), FMI2_ERROR);
    unsafe { fmi2FreeInstance(c) };

    let c = closed_loop_instance(&toml, "fmu-loop-b");
    let other = closed_loop_instance(&toml, "fmu-loop-b");
    for i in [c, other] {
        assert_eq!(fmi2EnterInitializationMode(i), FMI2_OK);
        assert_eq!(fmi2ExitInitializationMode(i), FMI2_OK);
    }
    let start = get(other, &LOOP_POSE.collect::<Vec<_>>());
    assert_eq!(fmi2DoStep(c, 0.0, 1.5e-4, 1), FMI2_ERROR);
    // 2 cm up
    let z = 3u32;
    let up = start[2] + 0.02;
    assert_eq!(unsafe { fmi2SetReal(c, &2, 1, &up) }, FMI2_OK);
    assert_eq!(fmi2DoStep(c, 0.0, 0.5, 1), FMI2_OK);
    let z_now = get(c, &[26])[0];
    assert!(z_now > start[2] + 0.01, "{z_now} from {}", start[2]);
    // the other instance did not move
    assert_eq!(get(other, &LOOP_POSE.collect::<Vec<_>>()), start);
    // a desired quaternion of norm 2
    let two = 2.0;
    assert_eq!(unsafe { fmi2SetReal(c, &z, 1, &two) }, FMI2_OK);
    assert_eq!(fmi2DoStep(c, 0.5, 1e-3, 1), FMI2_ERROR);
    unsafe {
        fmi2FreeInstance(c);
        fmi2FreeInstance(other);
    }
}
