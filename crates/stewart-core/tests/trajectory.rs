//! Sampling a desired motion at any time: a finite time gives a finite
//! motion, a non-finite one an error from `try_sample` and never a panic.

use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};
use stewart_core::kinematics::Pose;
use stewart_core::math::{Vec3, so3_exp};
use stewart_core::trajectory::{Axis, DesiredMotion, Envelope, PaperTrajectory, Sine, Step, TimedPoses, Trajectory};

fn every_kind() -> Vec<Trajectory> {
    let home = Pose::from_position(Vec3::new(0.0, 0.0, 1.26));
    let times: Vec<f64> = (0..5).map(|k| k as f64 * 0.25).collect();
    let poses = times
        .iter()
        .map(|t| Pose::new(home.position + Vec3::new(0.1 * t, 0.0, 0.0), so3_exp(&Vec3::new(0.0, 0.0, 0.2 * t))))
        .collect();
    vec![
        Trajectory::Paper(PaperTrajectory::new(home)),
        Trajectory::Basic(Envelope::default().basic_motion(home, Axis::Heave, 0.1)),
        Trajectory::Step(Step::new(home, Axis::Yaw, 0.1, 0.5).unwrap()),
        Trajectory::Sine(Sine::new(home, Axis::Surge, 0.05, 2.0).unwrap()),
        Trajectory::Samples(TimedPoses::new(times, poses).unwrap()),
        Trajectory::Hold(home),
    ]
}

fn is_finite(m: &DesiredMotion) -> bool {
    m.pose.is_finite()
        && m.twist.linear.iter().chain(m.twist.angular.iter()).all(|v| v.is_finite())
        && m.linear_acceleration.iter().chain(m.angular_acceleration.iter()).all(|v| v.is_finite())
}

fn is_all_nan(m: &DesiredMotion) -> bool {
    m.pose.position.iter().chain(m.pose.orientation.coords.iter()).all(|v| v.is_nan())
        && m.twist.linear.iter().chain(m.twist.angular.iter()).all(|v| v.is_nan())
        && m.linear_acceleration.iter().chain(m.angular_acceleration.iter()).all(|v| v.is_nan())
}

#[test]
fn a_non_finite_time_is_an_error_naming_t_and_never_a_panic() {
    for traj in every_kind() {
        for t in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            let e = traj.try_sample(t).unwrap_err();
            assert_eq!(e.field, "t", "{traj:?} at {t}");
            assert!(e.to_string().contains("finite"), "{e}");
        }
        // unchecked, a NaN time gives a NaN motion in every field
        let m = traj.sample(f64::NAN);
        assert!(is_all_nan(&m), "{traj:?}: {m:?}");
    }
    let Trajectory::Samples(s) = &every_kind()[4] else { unreachable!() };
    assert!(is_all_nan(&s.sample(f64::NAN)));
}

#[test]
fn random_finite_times_give_finite_motions_equal_to_the_unchecked_sample() {
    let mut rng = StdRng::seed_from_u64(6);
    let kinds = every_kind();
    for case in 0..20_000 {
        // mostly around the samples, some far out, some at the sample times exactly
        let t = match case % 4 {
            0 => rng.random_range(-1.0..2.0),
            1 => rng.random_range(-1e6..1e6),
            2 => f64::from(rng.random_range(0..5u8)) * 0.25,
            _ => rng.random_range(-1e300..1e300),
        };
        for traj in &kinds {
            let m = traj.try_sample(t).unwrap();
            assert_eq!(m, traj.sample(t));
            // a sine or the paper's trajectory loses every digit of its phase far out, still finite
            assert!(is_finite(&m), "{traj:?} at {t}: {m:?}");
        }
    }
}
