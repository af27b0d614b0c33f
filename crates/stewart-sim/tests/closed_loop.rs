//! The closed loop against analytic results and the behaviour docs/model.md §8.1
//! documents.

use stewart_core::control::{
    ControllerModel, CurrentLaw, Mismatch, ModelBasedController, ModelBasedOptions, Saturation, Scheme,
};
use stewart_core::kinematics::Pose;
use stewart_core::math::Vec3;
use stewart_core::plant::Plant;
use stewart_core::trajectory::{PaperTrajectory, TimedPoses, Trajectory};
use stewart_sim::config::{LawName, PlantName, RunConfig};
use stewart_sim::metrics::Metrics;
use stewart_sim::run::run_config;
use stewart_sim::{ControlRate, SimOptions, simulate};

fn controller(plant: &Plant, law: CurrentLaw, mismatch: Mismatch) -> ModelBasedController {
    let model = ControllerModel::from_plant(plant, mismatch).unwrap();
    let mut c = ModelBasedController::new(model, ModelBasedOptions { law, ..Default::default() }).unwrap();
    c.reset(*plant.geometry().neutral());
    c
}

/// Ideal plant, paper law, exact model, continuous control: the heave error
/// obeys ë + Kv ė + Kp e = 0, so from e0 and ė0 it is
/// e(t) = (e0 + (ė0 + ω_n e0) t) e^(−ω_n t).
#[test]
fn ideal_heave_ramp_follows_critically_damped_response() {
    let hydraulic = Plant::davliakos2008();
    let plant = hydraulic.ideal();
    let home = *plant.geometry().neutral();
    let v = 0.1;
    let ramp =
        TimedPoses::new(vec![0.0, 2.0], vec![home, Pose::from_position(home.position + Vec3::new(0.0, 0.0, 2.0 * v))])
            .unwrap();
    let e0 = 0.005;
    let start = Pose::from_position(home.position - Vec3::new(0.0, 0.0, e0));
    let (initial, _) = plant.equilibrium(&start).unwrap();
    let mut c = controller(&hydraulic, CurrentLaw::Paper, Mismatch::None);
    c.reset(start);
    let options =
        SimOptions { duration: 0.5, control_rate: ControlRate::Continuous, record_rate: 1000.0, ..Default::default() };
    let run = simulate(&plant, &mut c, &Trajectory::Samples(ramp), initial, &options).unwrap();
    let wn = 10.0 * std::f64::consts::PI;
    let mut worst: f64 = 0.0;
    for r in &run.records {
        let t = r.time;
        let want = (e0 + (v + wn * e0) * t) * (-wn * t).exp();
        worst = worst.max((r.position_error.z - want).abs());
        // all legs extend
        if t > 0.01 {
            assert!(r.leg_speeds.iter().all(|s| *s > 0.0), "t = {t}: {}", r.leg_speeds);
        }
        assert!(r.position_error.xy().norm() < 1e-9 && r.orientation_error.norm() < 1e-9);
    }
    eprintln!("largest deviation from the analytic response {worst:e} m");
    assert!(worst < 1e-6 * e0.max(v / wn), "largest deviation from the analytic response {worst:e} m");
}

fn paper_run(law: LawName, plant: PlantName, duration: f64, f: impl FnOnce(&mut RunConfig)) -> Metrics {
    let mut cfg = RunConfig { law, plant, duration, ..RunConfig::default() };
    f(&mut cfg);
    run_config(&cfg, None, None, &mut |_| {}).unwrap().metrics
}

#[test]
fn compressible_law_tracks_the_paper_trajectory() {
    // docs/model.md §8.1: RMS about 1.5 mm / 0.40°, max 3.6 mm / 0.9° after the start-up
    let m = paper_run(LawName::Compressible, PlantName::Hydraulic, 4.0, |_| {});
    assert!(m.rms_position_error_after_transient_m < 2.5e-3, "{m:?}");
    assert!(m.rms_orientation_error_after_transient_rad < 0.6f64.to_radians(), "{m:?}");
    assert!(m.max_position_error_after_transient_m < 6e-3, "{m:?}");
    // the start from rest saturates for a fraction of a second
    assert!(m.saturated_time_s > 0.05 && m.saturated_time_s < 0.5, "{m:?}");
    assert!((m.peak_current_a - 0.04).abs() < 1e-9);
}

#[test]
fn force_loop_tracks_to_tenths_of_a_millimetre() {
    let m = paper_run(LawName::ForceLoop, PlantName::Hydraulic, 4.0, |_| {});
    assert!(m.rms_position_error_after_transient_m < 0.3e-3, "{m:?}");
    assert!(m.max_position_error_after_transient_m < 0.5e-3, "{m:?}");
    assert!(m.settling_time_s.is_some_and(|t| t < 0.5), "{m:?}");
}

#[test]
fn paper_law_locks_the_hydraulic_plant() {
    // docs/model.md §8.1: the legs never move, so the error is the trajectory itself
    let cfg = RunConfig { law: LawName::Paper, duration: 2.0, ..RunConfig::default() };
    let out = run_config(&cfg, None, None, &mut |_| {}).unwrap();
    let peak_speed = out.run.records.iter().flat_map(|r| r.leg_speeds.iter().map(|v| v.abs())).fold(0.0, f64::max);
    assert!(peak_speed < 1e-3, "legs moved at up to {peak_speed} m/s");
    let drift = (out.run.final_state.pose.position - Plant::davliakos2008().geometry().neutral().position).norm();
    assert!(drift < 1e-3, "platform moved {drift} m");
    assert!(out.metrics.rms_position_error_after_transient_m > 0.1);
}

#[test]
fn paper_law_tracks_the_ideal_plant_at_integration_noise() {
    let m = paper_run(LawName::Paper, PlantName::Ideal, 2.0, |c| c.control_rate = "continuous".into());
    assert!(m.rms_position_error_after_transient_m < 1e-6, "{m:?}");
    assert!(m.rms_orientation_error_after_transient_rad < 1e-6, "{m:?}");
}

#[test]
fn held_currents_cost_millimetres_on_the_ideal_plant() {
    // docs/model.md §8: about 3 mm at 1 kHz hold
    let m = paper_run(LawName::Paper, PlantName::Ideal, 2.0, |_| {});
    assert!(m.max_position_error_after_transient_m > 1e-4 && m.max_position_error_after_transient_m < 1e-2, "{m:?}");
}

#[test]
fn five_percent_mismatch_stays_bounded() {
    // a 5 % joint error is a static kinematic offset of a couple of centimetres in OEJF
    for seed in [None, Some(3)] {
        let m = paper_run(LawName::Compressible, PlantName::Hydraulic, 3.0, |c| {
            c.mismatch = 0.05;
            c.mismatch_seed = seed;
        });
        assert!(m.max_position_error_after_transient_m < 0.08, "{seed:?}: {m:?}");
        assert!(m.max_orientation_error_after_transient_rad < 0.1, "{seed:?}: {m:?}");
    }
}

#[test]
fn runs_are_deterministic() {
    let cfg = RunConfig { duration: 0.5, length_noise: 1e-5, sensor_seed: 9, ..RunConfig::default() };
    let a = run_config(&cfg, None, None, &mut |_| {}).unwrap().run.records;
    let b = run_config(&cfg, None, None, &mut |_| {}).unwrap().run.records;
    assert_eq!(a, b);
}

#[test]
fn qp_saturation_is_no_worse_than_clipping_on_the_start_up() {
    let plant = Plant::davliakos2008();
    let traj = Trajectory::Paper(PaperTrajectory::new(*plant.geometry().neutral()));
    let (s0, _) = plant.equilibrium(plant.geometry().neutral()).unwrap();
    let opts = SimOptions { duration: 1.0, ..Default::default() };
    // the paper's start saturates the legs: the rms position error over it
    let [qp, clip] = [Saturation::Qp, Saturation::Clip].map(|saturation| {
        let model = ControllerModel::from_plant(&plant, Mismatch::None).unwrap();
        let o = ModelBasedOptions { saturation, scheme: Scheme::Oejf, ..Default::default() };
        let mut c = ModelBasedController::new(model, o).unwrap();
        let run = simulate(&plant, &mut c, &traj, s0, &opts).unwrap();
        assert!(run.records.iter().any(|r| r.saturated));
        Metrics::of(&run, 0.5).rms_position_error_m
    });
    assert!(qp <= clip, "QP {qp:e} m against clipping {clip:e} m");
}

#[test]
fn bad_options_are_rejected_with_the_field() {
    for (f, bad) in [
        ("dt", RunConfig { dt: 1e-3, ..RunConfig::default() }),
        ("duration", RunConfig { duration: -1.0, ..RunConfig::default() }),
        ("control_rate", RunConfig { control_rate: "fast".into(), ..RunConfig::default() }),
        ("control_rate", RunConfig { control_rate: "1e6".into(), ..RunConfig::default() }),
        ("scenario", RunConfig { scenario: "loop".into(), ..RunConfig::default() }),
        ("preset", RunConfig { preset: "x".into(), ..RunConfig::default() }),
        ("mismatch", RunConfig { mismatch: -2.0, ..RunConfig::default() }),
    ] {
        let e = run_config(&bad, None, None, &mut |_| {}).err().expect("rejected");
        assert!(e.to_string().contains(f), "{f}: {e}");
    }
}
