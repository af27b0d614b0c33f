//! Stepping the plant, reading it, FK, an unsaturated controller update and
//! the closed loop's steps do not allocate through the C ABI.

use std::ptr::null_mut;
use stewart_core::kinematics::inverse_kinematics;
use stewart_core::plant::Plant;
use stewart_ffi::control::*;
use stewart_ffi::plant::*;
use stewart_ffi::{Status, StewartClosedLoop, StewartController, StewartPlant};

#[path = "../../stewart-core/tests/common/mod.rs"]
#[allow(dead_code)]
mod common;
use common::allocations_in;

#[global_allocator]
static COUNTING: common::Counting = common::Counting;

fn plant(preset: &std::ffi::CStr) -> *mut StewartPlant {
    let mut p = null_mut();
    assert_eq!(unsafe { stewart_plant_create(preset.as_ptr(), std::ptr::null(), &mut p) }, Status::Ok);
    p
}

#[test]
fn the_plant_step_its_readers_and_fk_do_not_allocate() {
    for preset in [c"davliakos2008", c"bose"] {
        let p = plant(preset);
        let mut holding = [0.0; 6];
        assert_eq!(unsafe { stewart_plant_holding_commands(p, holding.as_mut_ptr(), 6) }, Status::Ok);
        let commands = holding.map(|h| h + 1e-3);
        let (n, ok) = allocations_in(|| {
            let mut buf = [0.0; 12];
            let mut ok = true;
            for _ in 0..100 {
                ok &= unsafe { stewart_plant_step(p, commands.as_ptr(), 6, 1e-5) } == Status::Ok;
            }
            unsafe {
                ok &= stewart_plant_pose(p, buf.as_mut_ptr(), 7) == Status::Ok;
                ok &= stewart_plant_twist(p, buf.as_mut_ptr(), 6) == Status::Ok;
                ok &= stewart_plant_leg_lengths(p, buf.as_mut_ptr(), 6) == Status::Ok;
                ok &= stewart_plant_leg_speeds(p, buf.as_mut_ptr(), 6) == Status::Ok;
                ok &= stewart_plant_pressures(p, buf.as_mut_ptr(), 12) == Status::Ok;
                ok &= stewart_plant_leg_forces(p, buf.as_mut_ptr(), 6) == Status::Ok;
                ok &= stewart_plant_time(p, buf.as_mut_ptr(), 1) == Status::Ok;
            }
            ok
        });
        assert!(ok);
        assert_eq!(n, 0, "{preset:?}: {n} allocations");
        // FK of the moved platform's lengths, warm-started at its pose and cold
        let (mut lengths, mut pose, mut fk) = ([0.0; 6], [0.0; 7], [0.0; 7]);
        unsafe {
            assert_eq!(stewart_plant_leg_lengths(p, lengths.as_mut_ptr(), 6), Status::Ok);
            assert_eq!(stewart_plant_pose(p, pose.as_mut_ptr(), 7), Status::Ok);
        }
        let (n, ok) = allocations_in(|| unsafe {
            stewart_fk(p, lengths.as_ptr(), 6, pose.as_ptr(), 7, fk.as_mut_ptr(), 7) == Status::Ok
                && stewart_fk(p, lengths.as_ptr(), 6, std::ptr::null(), 0, fk.as_mut_ptr(), 7) == Status::Ok
        });
        assert!(ok);
        assert_eq!(n, 0, "{preset:?}: FK made {n} allocations");
        unsafe { stewart_plant_destroy(p) };
    }
}

#[test]
fn an_unsaturated_controller_update_does_not_allocate() {
    let plant = Plant::davliakos2008();
    let neutral = *plant.geometry().neutral();
    let lengths = inverse_kinematics(plant.geometry(), &neutral).lengths;
    let q = neutral.orientation.quaternion();
    let desired = [neutral.position.x, neutral.position.y, neutral.position.z, q.w, q.i, q.j, q.k];
    let mut measured = [0.0; 12];
    measured[..6].copy_from_slice(lengths.as_slice());
    for options in [c"", c"scheme = \"js\"", c"law = \"paper\"", c"controller = \"pid\""] {
        let mut c: *mut StewartController = null_mut();
        assert_eq!(unsafe { stewart_controller_create(options.as_ptr(), &mut c) }, Status::Ok);
        let mut commands = [0.0; 6];
        let (n, ok) = allocations_in(|| {
            (0..50).all(|k| unsafe {
                stewart_controller_update(
                    c,
                    k as f64 * 1e-3,
                    desired.as_ptr(),
                    7,
                    measured.as_ptr(),
                    12,
                    commands.as_mut_ptr(),
                    6,
                ) == Status::Ok
            })
        });
        assert!(ok, "{options:?}");
        assert_eq!(n, 0, "{options:?}: {n} allocations");
        unsafe { stewart_controller_destroy(c) };
    }
}

#[test]
fn the_closed_loop_holding_still_does_not_allocate() {
    // a step far in the future: the platform is held at its neutral pose, never saturated
    let options = c"scenario = \"step\"\nstep_time = 100.0";
    let mut l: *mut StewartClosedLoop = null_mut();
    assert_eq!(unsafe { stewart_closed_loop_create(options.as_ptr(), &mut l) }, Status::Ok);
    let mut pose = [0.0; 7];
    let (n, ok) = allocations_in(|| unsafe {
        stewart_closed_loop_step(l, 2000) == Status::Ok
            && stewart_closed_loop_pose(l, pose.as_mut_ptr(), 7) == Status::Ok
    });
    assert!(ok);
    assert_eq!(n, 0, "{n} allocations");
    unsafe { stewart_closed_loop_destroy(l) };
}

#[test]
fn the_fmus_steps_and_readers_do_not_allocate() {
    use stewart_ffi::fmi2::*;
    let dir = std::env::current_exe().unwrap().parent().unwrap().join("fmu-alloc");
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("closed_loop.toml"), "").unwrap();
    let uri = std::ffi::CString::new(format!("file://{}", dir.display())).unwrap();
    // the plant (no resources: the default preset) and the closed loop held at its neutral pose
    for (resources, outputs) in [(std::ptr::null(), 11..49u32), (uri.as_ptr(), 24..49u32)] {
        let c = unsafe { fmi2Instantiate(c"alloc".as_ptr(), 1, std::ptr::null(), resources, std::ptr::null(), 0, 0) };
        assert!(!c.is_null());
        assert_eq!(fmi2EnterInitializationMode(c), FMI2_OK);
        assert_eq!(fmi2ExitInitializationMode(c), FMI2_OK);
        let refs: Vec<u32> = outputs.collect();
        let mut values = vec![0.0; refs.len()];
        let (n, ok) = allocations_in(|| {
            let mut ok = true;
            for k in 0..20 {
                ok &= fmi2DoStep(c, k as f64 * 1e-3, 1e-3, 1) == FMI2_OK;
                ok &= unsafe { fmi2GetReal(c, refs.as_ptr(), refs.len(), values.as_mut_ptr()) } == FMI2_OK;
            }
            ok
        });
        assert!(ok);
        assert_eq!(n, 0, "{n} allocations");
        assert!(values.iter().all(|v| v.is_finite()));
        unsafe { fmi2FreeInstance(c) };
    }
}
