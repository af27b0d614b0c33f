//! The plant, FK and the closed loop through the C ABI against independent
//! truths: the equilibrium holds still and its leg forces carry the
//! platform's weight; FK inverts the inverse kinematics; the ABI's step is
//! the Rust step; a reset loop repeats its run.

use std::ptr::{null, null_mut};
use stewart_core::dynamics::GRAVITY;
use stewart_core::kinematics::{Pose, inverse_kinematics};
use stewart_core::math::{Quat, Vec3, Vec6};
use stewart_core::plant::{Input, Plant};
use stewart_ffi::control::*;
use stewart_ffi::plant::*;
use stewart_ffi::{Status, StewartClosedLoop, StewartPlant};

fn plant(preset: &std::ffi::CStr, theta_s: Option<f64>) -> *mut StewartPlant {
    let mut p = null_mut();
    let theta = theta_s.as_ref().map_or(null(), |t| t as *const f64);
    assert_eq!(unsafe { stewart_plant_create(preset.as_ptr(), theta, &mut p) }, Status::Ok);
    p
}

fn read<const N: usize>(
    p: *mut StewartPlant,
    f: unsafe extern "C" fn(*mut StewartPlant, *mut f64, usize) -> Status,
) -> [f64; N] {
    let mut out = [0.0; N];
    assert_eq!(unsafe { f(p, out.as_mut_ptr(), N) }, Status::Ok);
    out
}

#[test]
fn the_equilibrium_holds_still_and_its_leg_forces_carry_the_weight() {
    for (preset, theta, rust) in
        [(c"davliakos2008", None, Plant::davliakos2008()), (c"bose", Some(0.2), Plant::bose(0.2).unwrap())]
    {
        let p = plant(preset, theta);
        let holding: [f64; 6] = read(p, stewart_plant_holding_commands);
        let start: [f64; 7] = read(p, stewart_plant_pose);
        // at rest at the neutral pose
        let neutral = rust.geometry().neutral();
        assert!((Vec3::new(start[0], start[1], start[2]) - neutral.position).norm() < 1e-15);
        // the legs' forces along their directions balance gravity on a platform at rest
        let forces: [f64; 6] = read(p, stewart_plant_leg_forces);
        let legs = inverse_kinematics(rust.geometry(), neutral);
        let net: Vec3 = (0..6).map(|i| legs.directions[i] * forces[i]).sum();
        let weight = rust.body().mass() * GRAVITY;
        let massless = rust.legs().is_massless();
        if massless {
            assert!((net - Vec3::new(0.0, 0.0, weight)).norm() < 1e-6 * weight, "{net} vs {weight}");
        }
        // 0.05 s under the holding commands: it stays where it was
        let dt = 1e-5;
        for _ in 0..5000 {
            assert_eq!(unsafe { stewart_plant_step(p, holding.as_ptr(), 6, dt) }, Status::Ok);
        }
        let end: [f64; 7] = read(p, stewart_plant_pose);
        let speeds: [f64; 6] = read(p, stewart_plant_leg_speeds);
        let moved = (0..7).map(|i| (end[i] - start[i]).abs()).fold(0.0, f64::max);
        assert!(moved < 1e-9, "{preset:?} moved by {moved:e}");
        assert!(speeds.iter().all(|v| v.abs() < 1e-8), "{speeds:?}");
        let t: [f64; 1] = read(p, stewart_plant_time);
        assert!((t[0] - 0.05).abs() < 1e-12);
        // a reset comes back to the start at time 0
        assert_eq!(unsafe { stewart_plant_reset(p, null_mut(), 0) }, Status::Ok);
        assert_eq!(read::<1>(p, stewart_plant_time), [0.0]);
        assert_eq!(read::<7>(p, stewart_plant_pose), start);
        unsafe { stewart_plant_destroy(p) };
    }
}

#[test]
fn the_abi_step_is_the_rust_step() {
    let p = plant(c"davliakos2008", None);
    let rust = Plant::davliakos2008();
    let (mut s, hold) = rust.equilibrium(rust.geometry().neutral()).unwrap();
    for k in 0..200 {
        // a command that moves the platform
        let c = hold + Vec6::from_fn(|i, _| 0.01 * ((k + i) as f64 * 0.1).sin());
        assert_eq!(unsafe { stewart_plant_step(p, c.as_ptr(), 6, 5e-5) }, Status::Ok);
        s = stewart_sim::step(&rust, &s, &Input::new(c), 5e-5);
    }
    let q = s.pose.orientation.quaternion();
    assert_eq!(
        read::<7>(p, stewart_plant_pose),
        [s.pose.position.x, s.pose.position.y, s.pose.position.z, q.w, q.i, q.j, q.k]
    );
    assert_eq!(read::<6>(p, stewart_plant_twist).as_slice(), s.twist.to_vec6().as_slice());
    let pressures: Vec<f64> = s.pressures.iter().flatten().copied().collect();
    assert_eq!(read::<12>(p, stewart_plant_pressures).as_slice(), pressures.as_slice());
    assert!((read::<7>(p, stewart_plant_pose)[2] - rust.geometry().neutral().position.z).abs() > 1e-6);
    unsafe { stewart_plant_destroy(p) };
}

#[test]
fn fk_inverts_the_inverse_kinematics_cold_and_warm() {
    let p = plant(c"davliakos2008", None);
    let rust = Plant::davliakos2008();
    let neutral = rust.geometry().neutral();
    let target = Pose::new(
        neutral.position + Vec3::new(0.03, -0.02, 0.05),
        Quat::from_euler_angles(0.05, -0.04, 0.1) * neutral.orientation,
    );
    let lengths = inverse_kinematics(rust.geometry(), &target).lengths;
    let q = target.orientation.quaternion();
    let want = [target.position.x, target.position.y, target.position.z, q.w, q.i, q.j, q.k];
    let mut guess = want;
    guess[0] += 1e-3;
    for g in [null(), guess.as_ptr()] {
        let mut out = [0.0; 7];
        let n_guess = if g.is_null() { 0 } else { 7 };
        assert_eq!(unsafe { stewart_fk(p, lengths.as_ptr(), 6, g, n_guess, out.as_mut_ptr(), 7) }, Status::Ok);
        // the quaternion's sign is free: compare the rotation
        let sign = if out[3] * want[3] < 0.0 { -1.0 } else { 1.0 };
        for i in 0..7 {
            let w = if i >= 3 { sign * want[i] } else { want[i] };
            assert!((out[i] - w).abs() < 1e-10, "{out:?} vs {want:?}");
        }
    }
    unsafe { stewart_plant_destroy(p) };
}

#[test]
fn a_reset_closed_loop_repeats_its_run_and_follows_the_desired_motion() {
    let mut l: *mut StewartClosedLoop = null_mut();
    assert_eq!(unsafe { stewart_closed_loop_create(null(), &mut l) }, Status::Ok);
    let pose_after = |l: *mut StewartClosedLoop| {
        assert_eq!(unsafe { stewart_closed_loop_step(l, 3000) }, Status::Ok);
        let mut pose = [0.0; 7];
        assert_eq!(unsafe { stewart_closed_loop_pose(l, pose.as_mut_ptr(), 7) }, Status::Ok);
        pose
    };
    let first = pose_after(l);
    let mut t = [0.0];
    assert_eq!(unsafe { stewart_closed_loop_time(l, t.as_mut_ptr(), 1) }, Status::Ok);
    assert!((t[0] - 0.3).abs() < 1e-12);
    assert_eq!(unsafe { stewart_closed_loop_reset(l) }, Status::Ok);
    assert_eq!(pose_after(l), first);
    // the platform tracks the desired motion of the reference run
    let mut desired = [0.0; 19];
    assert_eq!(unsafe { stewart_closed_loop_desired(l, 0.3, desired.as_mut_ptr(), 19) }, Status::Ok);
    let error = (0..3).map(|i| (desired[i] - first[i]).abs()).fold(0.0, f64::max);
    assert!(error < 5e-3, "{error}");
    let mut dt = 0.0;
    let mut every = 0;
    assert_eq!(unsafe { stewart_closed_loop_timing(l, &mut dt, &mut every) }, Status::Ok);
    assert_eq!((dt, every), (1e-4, 10));
    unsafe { stewart_closed_loop_destroy(l) };
}

#[test]
fn a_full_measurement_reaches_the_controller_in_its_layout() {
    use stewart_core::control::Measurement;
    use stewart_core::trajectory::DesiredMotion;
    use stewart_ffi::StewartController;
    use stewart_sim::config::RunConfig;
    // a moving state, so every part of the measurement matters
    let rust = Plant::davliakos2008();
    let (s0, hold) = rust.equilibrium(rust.geometry().neutral()).unwrap();
    let s = (0..300).fold(s0, |s, k| {
        let c = hold + Vec6::from_fn(|i, _| 0.02 * ((k + 7 * i) as f64 * 0.05).sin());
        stewart_sim::step(&rust, &s, &Input::new(c), 1e-4)
    });
    let legs = inverse_kinematics(rust.geometry(), &s.pose);
    let m = Measurement {
        lengths: legs.lengths,
        speeds: legs.rates(&s.twist),
        pose: s.pose,
        twist: s.twist,
        pressures: s.pressures,
    };
    let q = s.pose.orientation.quaternion();
    let mut measured = Vec::new();
    measured.extend_from_slice(m.lengths.as_slice());
    measured.extend_from_slice(m.speeds.as_slice());
    measured.extend_from_slice(&[s.pose.position.x, s.pose.position.y, s.pose.position.z, q.w, q.i, q.j, q.k]);
    measured.extend_from_slice(s.twist.to_vec6().as_slice());
    measured.extend(s.pressures.iter().flatten());
    assert_eq!(measured.len(), 37);
    let neutral = rust.geometry().neutral();
    let target = Pose::new(neutral.position + Vec3::new(0.0, 0.0, 0.01), neutral.orientation);
    let desired = DesiredMotion { pose: target, ..stewart_core::trajectory::Trajectory::Hold(target).sample(0.0) };
    let tq = target.orientation.quaternion();
    let d = [target.position.x, target.position.y, target.position.z, tq.w, tq.i, tq.j, tq.k];
    for options in ["scheme = \"os\"", "law = \"force-loop\"", "scheme = \"js\"\nlaw = \"paper\""] {
        let mut setup = RunConfig::from_toml(options).unwrap().build().unwrap();
        let want = setup.controller.update(0.0, &desired, &m).unwrap().currents;
        let text = std::ffi::CString::new(options).unwrap();
        let mut c: *mut StewartController = null_mut();
        assert_eq!(unsafe { stewart_controller_create(text.as_ptr(), &mut c) }, Status::Ok);
        let mut got = [0.0; 6];
        let status =
            unsafe { stewart_controller_update(c, 0.0, d.as_ptr(), 7, measured.as_ptr(), 37, got.as_mut_ptr(), 6) };
        assert_eq!(status, Status::Ok, "{options}");
        assert_eq!(got.as_slice(), want.as_slice(), "{options}");
        assert!(want.iter().any(|v| v.abs() > 1e-6), "{options}: {want}");
        unsafe { stewart_controller_destroy(c) };
    }
}

#[test]
fn a_parameter_struct_with_a_bad_field_is_refused_naming_it() {
    use stewart_ffi::StewartPlantParameters;
    let base = stewart_core::plant::Plant::davliakos2008();
    let good = StewartPlantParameters::of(&base);
    // the preset's own parameters give the preset back
    assert_eq!(good.apply(&base).ok().unwrap(), base);
    type Spoil = fn(&mut StewartPlantParameters);
    let cases: [(Spoil, &str); 6] = [
        (|p| p.mass = f64::NAN, "mass = NaN"),
        (|p| p.inertia[1] = f64::INFINITY, "inertia[1] = inf"),
        (|p| p.bulk_modulus = -1.0, "bulk_modulus"),
        (|p| p.dead_volume_rod = 0.0, "dead_volume_rod"),
        (|p| p.base_joints[2] = p.base_joints[1], "base_joints[2]"),
        (|p| p.min_length = -0.5, "min_length"),
    ];
    for (spoil, field) in cases {
        let mut p = good;
        spoil(&mut p);
        let Err(failure) = p.apply(&base) else { panic!("{field}: accepted") };
        assert!(failure.message.contains(field), "{field}: {}", failure.message);
        assert_eq!(failure.status, stewart_ffi::Status::InvalidArgument);
    }
    // another stroke moves the neutral pose with it (legs at mid-stroke)
    let mut p = good;
    p.stroke *= 0.8;
    let shorter = p.apply(&base).ok().unwrap();
    assert!(shorter.geometry().neutral().position.z < base.geometry().neutral().position.z);
}
