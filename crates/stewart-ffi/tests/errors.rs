//! Bad input through the C ABI: every NULL pointer, wrong length, bad value,
//! unknown name and wrong handle is a status with a message naming what was
//! wrong; nothing panics and a failed create leaves no handle.

use std::ffi::{CStr, c_void};
use std::ptr::{null, null_mut};
use stewart_ffi::control::*;
use stewart_ffi::plant::*;
use stewart_ffi::{Status, StewartClosedLoop, StewartController, StewartPlant, stewart_last_error};

fn message(handle: *const c_void) -> String {
    unsafe { CStr::from_ptr(stewart_last_error(handle)) }.to_str().unwrap().to_owned()
}

fn plant() -> *mut StewartPlant {
    let mut p = null_mut();
    assert_eq!(unsafe { stewart_plant_create(c"davliakos2008".as_ptr(), null(), &mut p) }, Status::Ok);
    p
}

/// The status of `call` and the message it left on `handle` (NULL: the thread's).
fn outcome(handle: *const c_void, call: impl FnOnce() -> Status) -> (Status, String) {
    let status = call();
    (status, message(handle))
}

#[test]
fn a_plant_refuses_null_pointers_wrong_lengths_and_bad_values_by_name() {
    let p = plant();
    let h = p as *const c_void;
    let c = [0.0; 6];
    let mut out = [0.0; 12];
    let cases: Vec<(Status, Status, String, &str)> = unsafe {
        vec![
            {
                let (s, m) = outcome(null(), || stewart_plant_step(null_mut(), c.as_ptr(), 6, 1e-5));
                (s, Status::NullPointer, m, "stewart_plant handle is NULL")
            },
            {
                let (s, m) = outcome(h, || stewart_plant_step(p, null(), 6, 1e-5));
                (s, Status::NullPointer, m, "commands is NULL")
            },
            {
                let (s, m) = outcome(h, || stewart_plant_step(p, c.as_ptr(), 5, 1e-5));
                (s, Status::BadLength, m, "commands has 5 elements, expected 6")
            },
            {
                let bad = [0.0, 0.0, f64::NAN, 0.0, 0.0, 0.0];
                let (s, m) = outcome(h, || stewart_plant_step(p, bad.as_ptr(), 6, 1e-5));
                (s, Status::InvalidArgument, m, "commands[2] = NaN must be finite")
            },
            {
                let (s, m) = outcome(h, || stewart_plant_step(p, c.as_ptr(), 6, 0.0));
                (s, Status::InvalidArgument, m, "dt = 0 s must be finite, > 0")
            },
            {
                let (s, m) = outcome(h, || stewart_plant_step(p, c.as_ptr(), 6, 1.0));
                (s, Status::InvalidArgument, m, "stability bound")
            },
            {
                let (s, m) = outcome(h, || stewart_plant_pose(p, out.as_mut_ptr(), 6));
                (s, Status::BadLength, m, "out has 6 elements, expected 7")
            },
            {
                let (s, m) = outcome(h, || stewart_plant_pressures(p, out.as_mut_ptr(), 6));
                (s, Status::BadLength, m, "out has 6 elements, expected 12")
            },
            {
                let (s, m) = outcome(h, || stewart_plant_leg_forces(p, null_mut(), 6));
                (s, Status::NullPointer, m, "out is NULL")
            },
            {
                let (s, m) = outcome(h, || stewart_plant_reset(p, out.as_mut_ptr(), 7));
                (s, Status::BadLength, m, "holding has 7 elements, expected 6")
            },
        ]
    };
    for (status, expected, message, needle) in cases {
        assert_eq!(status, expected, "{message}");
        assert!(message.contains(needle), "{message:?} does not say {needle:?}");
    }
    // the failed steps took none: the plant is still at rest at time 0
    let mut t = [1.0];
    assert_eq!(unsafe { stewart_plant_time(p, t.as_mut_ptr(), 1) }, Status::Ok);
    assert_eq!(t[0], 0.0);
    unsafe { stewart_plant_destroy(p) };
}

#[test]
fn fk_refuses_bad_lengths_and_guesses_and_reports_a_failure() {
    let p = plant();
    let h = p as *const c_void;
    let mut lengths = [0.0; 6];
    let mut pose = [0.0; 7];
    unsafe {
        assert_eq!(stewart_plant_leg_lengths(p, lengths.as_mut_ptr(), 6), Status::Ok);
        assert_eq!(stewart_plant_pose(p, pose.as_mut_ptr(), 7), Status::Ok);
        let mut out = [0.0; 7];
        // a guess whose quaternion is not a rotation
        let mut guess = pose;
        guess[3] = 2.0;
        let (s, m) = outcome(h, || stewart_fk(p, lengths.as_ptr(), 6, guess.as_ptr(), 7, out.as_mut_ptr(), 7));
        assert_eq!(s, Status::InvalidArgument);
        assert!(m.contains("guess") && m.contains("norm"), "{m}");
        let (s, m) = outcome(h, || stewart_fk(p, lengths.as_ptr(), 6, pose.as_ptr(), 6, out.as_mut_ptr(), 7));
        assert_eq!(s, Status::BadLength);
        assert!(m.contains("guess has 6 elements, expected 7"), "{m}");
        // legs no platform can have
        let far = [0.1, 0.1, 0.1, 5.0, 5.0, 5.0];
        let (s, m) = outcome(h, || stewart_fk(p, far.as_ptr(), 6, null(), 0, out.as_mut_ptr(), 7));
        assert_eq!(s, Status::Failed, "{m}");
        assert!(!m.is_empty());
        let negative = [-1.0; 6];
        let (s, m) = outcome(h, || stewart_fk(p, negative.as_ptr(), 6, null(), 0, out.as_mut_ptr(), 7));
        assert_eq!(s, Status::Failed, "{m}");
        assert!(m.contains("-1"), "{m}");
        stewart_plant_destroy(p);
    }
}

#[test]
fn creating_from_bad_names_and_options_fails_with_the_message_on_the_thread() {
    let mut p: *mut StewartPlant = null_mut();
    let mut c: *mut StewartController = null_mut();
    let mut l: *mut StewartClosedLoop = null_mut();
    unsafe {
        assert_eq!(stewart_plant_create(c"nonesuch".as_ptr(), null(), &mut p), Status::InvalidArgument);
        assert!(p.is_null());
        assert!(message(null()).contains("nonesuch"), "{}", message(null()));
        let theta = 2.0;
        assert_eq!(stewart_plant_create(c"bose".as_ptr(), &theta, &mut p), Status::InvalidArgument);
        assert!(message(null()).contains("theta_s"), "{}", message(null()));
        assert_eq!(stewart_plant_create(null(), null(), &mut p), Status::NullPointer);
        assert!(message(null()).contains("preset is NULL"));
        assert_eq!(stewart_plant_create(c"davliakos2008".as_ptr(), null(), null_mut()), Status::NullPointer);
        assert!(message(null()).contains("out"));

        assert_eq!(stewart_controller_create(c"damping = -1.0".as_ptr(), &mut c), Status::InvalidArgument);
        assert!(c.is_null());
        let m = message(null());
        assert!(m.contains("damping") && m.contains("-1"), "{m}");
        assert_eq!(stewart_controller_create(c"dampnig = 1.0".as_ptr(), &mut c), Status::InvalidArgument);
        let m = message(null());
        assert!(m.contains("dampnig") && m.contains("line 1"), "{m}");
        assert_eq!(stewart_closed_loop_create(c"dt = 1.0\nduration = 2.0".as_ptr(), &mut l), Status::InvalidArgument);
        assert!(l.is_null());
        let m = message(null());
        assert!(m.contains("dt") && m.contains("stability bound"), "{m}");
        assert_eq!(
            stewart_closed_loop_create(c"scenario = \"loop-the-loop\"".as_ptr(), &mut l),
            Status::InvalidArgument
        );
        assert!(message(null()).contains("loop-the-loop"));
    }
}

#[test]
fn a_controller_refuses_a_short_measurement_when_its_law_needs_more() {
    let mut c: *mut StewartController = null_mut();
    unsafe {
        assert_eq!(stewart_controller_create(c"law = \"force-loop\"".as_ptr(), &mut c), Status::Ok);
        let h = c as *const c_void;
        let desired = [0.0, 0.0, 1.0, 1.0, 0.0, 0.0, 0.0];
        let measured = [1.0; 12];
        let mut out = [0.0; 6];
        let (s, m) = outcome(h, || {
            stewart_controller_update(c, 0.0, desired.as_ptr(), 7, measured.as_ptr(), 12, out.as_mut_ptr(), 6)
        });
        assert_eq!(s, Status::BadLength);
        assert!(m.contains("force-loop") && m.contains("37"), "{m}");
        let (s, m) = outcome(h, || {
            stewart_controller_update(c, 0.0, desired.as_ptr(), 8, measured.as_ptr(), 12, out.as_mut_ptr(), 6)
        });
        assert_eq!(s, Status::BadLength);
        assert!(m.contains("desired has 8 elements, expected 7 or 19"), "{m}");
        let (s, m) = outcome(h, || {
            stewart_controller_update(c, f64::INFINITY, desired.as_ptr(), 7, measured.as_ptr(), 12, out.as_mut_ptr(), 6)
        });
        assert_eq!(s, Status::InvalidArgument);
        assert!(m.contains("t = inf"), "{m}");
        stewart_controller_destroy(c);
    }
}

#[test]
fn a_handle_of_another_kind_is_refused() {
    let mut c: *mut StewartController = null_mut();
    unsafe {
        assert_eq!(stewart_controller_create(null(), &mut c), Status::Ok);
        let mut pose = [0.0; 7];
        let status = stewart_plant_pose(c.cast(), pose.as_mut_ptr(), 7);
        assert_eq!(status, Status::WrongHandle);
        assert!(message(null()).contains("not a live stewart_plant"), "{}", message(null()));
        assert_eq!(stewart_closed_loop_step(c.cast(), 1), Status::WrongHandle);
        // NULL destroys are accepted
        stewart_plant_destroy(null_mut());
        stewart_controller_destroy(null_mut());
        stewart_closed_loop_destroy(null_mut());
        stewart_controller_destroy(c);
    }
}
