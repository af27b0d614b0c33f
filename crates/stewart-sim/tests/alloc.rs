//! The RK4 step, controller updates (saturated or not) and the closed loop
//! do not allocate.

use stewart_core::control::{
    Controller, ControllerModel, CurrentLaw, Measurement, Mismatch, ModelBasedController, ModelBasedOptions,
    PidController, Scheme,
};
use stewart_core::math::Vec6;
use stewart_core::plant::{Input, Plant, derivative};
use stewart_core::trajectory::{PaperTrajectory, Trajectory};
use stewart_sim::adaptive::{DEFAULT_TOLERANCES, Pair, floor_pressures, local_stable_dt, plant_rates, plant_stepper};
use stewart_sim::integrator::rk4_state;
use stewart_sim::{Integrator, SimOptions, simulate, step};

#[path = "../../stewart-core/tests/common/mod.rs"]
mod common;
use common::allocations_in;

#[global_allocator]
static COUNTING: common::Counting = common::Counting;

#[test]
fn unsaturated_controller_updates_do_not_allocate() {
    let plant = Plant::davliakos2008();
    let (s0, _) = plant.equilibrium(plant.geometry().neutral()).unwrap();
    let legs = stewart_core::inverse_kinematics(plant.geometry(), &s0.pose);
    let m = Measurement {
        lengths: legs.lengths,
        speeds: legs.rates(&s0.twist),
        pose: s0.pose,
        twist: s0.twist,
        pressures: s0.pressures,
    };
    // the desired motion at the platform's own pose: no saturation
    let desired = Trajectory::Hold(s0.pose).sample(0.0);
    for scheme in [Scheme::Oejf, Scheme::Js, Scheme::Os] {
        for law in [CurrentLaw::Paper, CurrentLaw::Compressible, CurrentLaw::ForceLoop, CurrentLaw::ObserverForceLoop] {
            let model = ControllerModel::from_plant(&plant, Mismatch::NONE).unwrap();
            let mut c =
                ModelBasedController::new(model, ModelBasedOptions { scheme, law, ..Default::default() }).unwrap();
            let (n, out) = allocations_in(|| {
                let mut last = None;
                for k in 0..50 {
                    last = Some(c.update(k as f64 * 1e-3, &desired, &m).unwrap());
                }
                last.unwrap()
            });
            assert!(!out.saturated);
            assert_eq!(n, 0, "{scheme:?} {law:?}: {n} allocations");
            // the inner loop alone (a caller's own forces: clipping never allocates)
            let forces = out.forces;
            let (n, out) = allocations_in(|| {
                let mut last = None;
                for k in 50..100 {
                    last = Some(c.follow_forces(k as f64 * 1e-3, &(forces * 10.0), &m).unwrap());
                }
                last.unwrap()
            });
            assert!(out.saturated);
            assert_eq!(n, 0, "{scheme:?} {law:?} follow_forces: {n} allocations");
        }
    }
    let mut pid = PidController::for_plant(&plant);
    let (n, _) = allocations_in(|| pid.update(0.0, &desired, &m).unwrap());
    assert_eq!(n, 0);
}

#[test]
fn closed_loop_allocates_only_its_record_buffer() {
    let plant = Plant::davliakos2008();
    let (s0, _) = plant.equilibrium(plant.geometry().neutral()).unwrap();
    let model = ControllerModel::from_plant(&plant, Mismatch::NONE).unwrap();
    let mut c = ModelBasedController::new(model, ModelBasedOptions::default()).unwrap();
    let opts = SimOptions { duration: 0.3, ..Default::default() };
    // holding still: never saturated, so one allocation (the record buffer)
    let (n, run) = allocations_in(|| simulate(&plant, &mut c, &Trajectory::Hold(s0.pose), s0, &opts).unwrap());
    assert!(run.records.iter().all(|r| !r.saturated));
    assert_eq!(n, 1, "{n} allocations");
    // keeping no records, the loop allocates nothing at all
    let quiet = SimOptions { keep_records: false, ..opts };
    let (n, run) = allocations_in(|| simulate(&plant, &mut c, &Trajectory::Hold(s0.pose), s0, &quiet).unwrap());
    assert!(run.records.is_empty());
    assert_eq!(n, 0, "{n} allocations");
    // the paper's start saturates: the saturation QP allocates nothing either
    let traj = Trajectory::Paper(PaperTrajectory::new(s0.pose));
    let model = ControllerModel::from_plant(&plant, Mismatch::NONE).unwrap();
    let mut c = ModelBasedController::new(model, ModelBasedOptions::default()).unwrap();
    let (n, run) = allocations_in(|| simulate(&plant, &mut c, &traj, s0, &opts).unwrap());
    let saturated = run.records.iter().filter(|r| r.saturated).count();
    assert!(saturated > 25, "only {saturated} saturated records");
    assert_eq!(n, 1, "{n} allocations in a run that saturates for {saturated} records");
}

#[test]
fn the_rk4_step_does_not_allocate() {
    for plant in common::plants() {
        let (s0, hold) = plant.equilibrium(plant.geometry().neutral()).unwrap();
        let input = Input::new(hold + Vec6::repeat(0.001));
        let (n, _) = allocations_in(|| (0..100).fold(s0, |s, _| step(&plant, &s, &input, 1e-4)));
        assert_eq!(n, 0, "{n} allocations");
        // the full-derivative RK4 of the continuous control law
        let (n, _) =
            allocations_in(|| (0..100).fold(s0, |s, _| rk4_state(&s, 1e-4, |_, x| derivative(&plant, x, &input))));
        assert_eq!(n, 0, "{n} allocations in rk4_state");
    }
}

#[test]
fn the_adaptive_step_and_its_guard_do_not_allocate() {
    for plant in common::plants() {
        let (s0, hold) = plant.equilibrium(plant.geometry().neutral()).unwrap();
        let input = Input::new(hold + Vec6::repeat(0.001));
        let mut stepper = plant_stepper(&plant, Pair::BogackiShampine32.tableau(), DEFAULT_TOLERANCES);
        let other = plant.ideal().max_stable_dt();
        let (n, _) = allocations_in(|| {
            let mut x = s0.to_array();
            for tick in 0..20 {
                let state = stewart_core::plant::State::from_array(&x);
                stepper.guard_from_rk4_bound(local_stable_dt(&plant, &state, &input, other));
                let k1 = plant_rates(&plant, &state, &input);
                let rate = |a: &[f64; stewart_core::plant::STATE_LEN]| {
                    plant_rates(&plant, &stewart_core::plant::State::from_array(a), &input)
                };
                let t = tick as f64 * 1e-3;
                x = stepper.advance(&x, &k1, t, t + 1e-3, rate, floor_pressures).unwrap().0;
            }
            x
        });
        assert_eq!(n, 0, "{n} allocations");
        assert!(stepper.counters.accepted >= 20);
    }
}

/// Once per run, the guard's friction and end-stop bounds come from a copy
/// of the plant made ideal; nothing else but the record buffer allocates.
#[test]
fn the_adaptive_closed_loop_allocates_only_its_record_buffer_and_the_guards_plant_copy() {
    let plant = Plant::davliakos2008();
    let (s0, _) = plant.equilibrium(plant.geometry().neutral()).unwrap();
    let model = ControllerModel::from_plant(&plant, Mismatch::NONE).unwrap();
    let mut c = ModelBasedController::new(model, ModelBasedOptions::default()).unwrap();
    let integrator = Integrator::Adaptive { pair: Pair::BogackiShampine32, tolerances: DEFAULT_TOLERANCES };
    let opts = SimOptions { duration: 0.3, integrator, ..Default::default() };
    let (copy, _) = allocations_in(|| plant.ideal());
    let (n, run) = allocations_in(|| simulate(&plant, &mut c, &Trajectory::Hold(s0.pose), s0, &opts).unwrap());
    assert!(run.records.iter().all(|r| !r.saturated));
    assert!(run.steps >= 300, "{} steps", run.steps);
    assert_eq!(n, 1 + copy, "{n} allocations");
    let quiet = SimOptions { keep_records: false, ..opts };
    let (n, _) = allocations_in(|| simulate(&plant, &mut c, &Trajectory::Hold(s0.pose), s0, &quiet).unwrap());
    assert_eq!(n, copy, "{n} allocations");
}
