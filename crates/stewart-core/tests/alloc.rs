//! The kinematics hot paths and the plant derivative make no heap allocation.
//!
//! This test binary installs the counting global allocator of
//! `tests/common` and checks that the count does not move across each call.

use std::hint::black_box;
use stewart_core::math::{Lu6, Quat, Vec3, Vec6};
use stewart_core::plant::{Input, StageRate, derivative, stage_rate};
use stewart_core::{
    FkOptions, Geometry, Pose, Twist, check_limits, check_stroke, forward_kinematics, inverse_kinematics, jacobian,
    joint_angles, leg_lengths, leg_rates, statics,
};

mod common;

#[global_allocator]
static ALLOCATOR: common::Counting = common::Counting;

/// Heap allocations made on this thread by `f`.
fn allocations<T>(f: impl FnOnce() -> T) -> usize {
    common::allocations_in(|| black_box(f())).0
}

fn test_pose() -> Pose {
    Pose::new(Vec3::new(0.12, -0.08, 1.31), Quat::from_scaled_axis(Vec3::new(0.2, -0.3, 0.25)))
}

#[test]
fn the_counter_sees_allocations() {
    assert!(allocations(|| vec![1.0_f64; 16]) >= 1);
    assert_eq!(allocations(|| [1.0_f64; 16]), 0);
}

#[test]
fn kinematics_do_not_allocate() {
    // geometries are built (and allowed to allocate on errors) outside the checks
    for g in [Geometry::davliakos2008(), Geometry::bose(10f64.to_radians()).unwrap()] {
        let pose = Pose::new(g.neutral().position + Vec3::new(0.01, -0.02, 0.03), test_pose().orientation);
        let twist = Twist::new(Vec3::new(0.1, -0.2, 0.3), Vec3::new(0.4, 0.5, -0.6));
        let forces = Vec6::new(100.0, -200.0, 300.0, 400.0, -500.0, 600.0);
        let (g, pose) = (black_box(&g), black_box(&pose));
        assert_eq!(allocations(|| inverse_kinematics(g, pose)), 0, "inverse_kinematics");
        assert_eq!(allocations(|| leg_lengths(g, pose)), 0, "leg_lengths");
        assert_eq!(allocations(|| jacobian(g, pose)), 0, "jacobian");
        assert_eq!(allocations(|| inverse_kinematics(g, pose).jacobian()), 0, "Legs::jacobian");
        assert_eq!(allocations(|| leg_rates(g, pose, &twist)), 0, "leg_rates");
        assert_eq!(allocations(|| statics(g, pose, &forces)), 0, "statics");
        assert_eq!(allocations(|| joint_angles(g, pose)), 0, "joint_angles");
        assert_eq!(allocations(|| check_stroke(g, &leg_lengths(g, pose))), 0, "check_stroke");
        assert_eq!(allocations(|| check_limits(g, pose)), 0, "check_limits");
        let j = jacobian(g, pose);
        assert_eq!(allocations(|| Lu6::new(&j).map(|lu| (lu.solve(&forces), lu.solve_transpose(&forces)))), 0, "Lu6");
    }
}

#[test]
fn forward_kinematics_does_not_allocate() {
    let g = Geometry::davliakos2008();
    let opts = FkOptions::default();
    let pose = test_pose();
    let lengths = leg_lengths(&g, &pose);
    let guess = Pose::new(
        pose.position + Vec3::new(1e-3, 0.0, -1e-3),
        Quat::from_scaled_axis(Vec3::new(0.0, 1e-3, 0.0)) * pose.orientation,
    );
    let (g, lengths) = (black_box(&g), black_box(&lengths));
    // cold start from the neutral pose
    let mut result = None;
    assert_eq!(allocations(|| result = Some(forward_kinematics(g, lengths, None, &opts))), 0, "cold start");
    assert!(result.unwrap().unwrap().iterations > 2);
    // warm start from a nearby pose
    let mut result = None;
    assert_eq!(allocations(|| result = Some(forward_kinematics(g, lengths, Some(&guess), &opts))), 0, "warm start");
    assert!(result.unwrap().is_ok());
    // failures are plain values too
    let short = Vec6::repeat(0.05);
    let mut result = None;
    assert_eq!(allocations(|| result = Some(forward_kinematics(g, &short, None, &opts))), 0, "failure");
    assert!(result.unwrap().is_err());
    let mut bad = *lengths;
    bad[2] = f64::NAN;
    assert_eq!(allocations(|| forward_kinematics(g, &bad, None, &opts)), 0, "invalid length");
}

#[test]
fn the_plant_derivative_does_not_allocate() {
    for plant in common::plants() {
        let (s0, hold) = plant.equilibrium(plant.geometry().neutral()).unwrap();
        let input = Input::new(hold + Vec6::repeat(0.001));
        assert_eq!(allocations(|| derivative(&plant, &s0, &input)), 0, "derivative");
        assert_eq!(allocations(|| stage_rate(&plant, &s0, &input)), 0, "stage_rate");
        let rate = stage_rate(&plant, &s0, &input);
        let used = plant.optional_states();
        assert_eq!(allocations(|| s0.advanced_stage(&rate, 1e-4, used)), 0, "advanced_stage");
        assert_eq!(allocations(|| StageRate::rk4_mean(&rate, &rate, &rate, &rate, used)), 0, "StageRate::rk4_mean");
    }
}
