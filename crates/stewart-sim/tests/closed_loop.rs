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
    let mut c = controller(&hydraulic, CurrentLaw::Paper, Mismatch::NONE);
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

/// The start from rest saturates from the first record on: over a run
/// shorter than that, saturated the whole time, the saturated time is the
/// duration, whatever the record rate (it counted one record too many: the
/// last record spans no time).
#[test]
fn a_run_saturated_throughout_is_saturated_for_its_duration() {
    for record_rate in [500.0, 10.0] {
        let m = paper_run(LawName::Compressible, PlantName::Hydraulic, 0.05, |c| c.record_rate = record_rate);
        assert!((m.saturated_time_s - 0.05).abs() < 1e-12, "{record_rate} Hz: {m:?}");
    }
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
        let model = ControllerModel::from_plant(&plant, Mismatch::NONE).unwrap();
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

/// Without a kinematic model error the error the controller sees (OEJF:
/// FK of the measured lengths through its own joint vectors) is the true
/// error to FK's tolerance, at every record, a dynamic error or not.
#[test]
fn without_kinematic_error_the_estimated_error_is_the_true_one() {
    for dynamic in [0.0, 0.05] {
        let cfg = RunConfig { duration: 1.0, dynamic_mismatch: Some(dynamic), ..RunConfig::default() };
        let out = run_config(&cfg, None, None, &mut |_| {}).unwrap();
        for r in &out.run.records {
            assert!((r.estimated_position_error - r.position_error).norm() < 1e-9, "{r:?}");
            assert!((r.estimated_orientation_error - r.orientation_error).norm() < 1e-9, "{r:?}");
        }
        let m = &out.metrics;
        assert!((m.rms_estimated_position_error_m - m.rms_position_error_m).abs() < 1e-9, "{m:?}");
        assert!(m.rms_position_error_m > 1e-3, "the start-up's error: {m:?}");
    }
}

/// With every joint vector × s in the controller's copy, holding the
/// neutral pose. On the symmetric 6-6 layout (joints at z = 0, each leg a
/// horizontal reach r at zero rotation) the motion stays a pure heave, and
/// the controller's FK of the true lengths `l² = r² + z²` through its own
/// joints `l² = s² r² + z'²` puts the platform at `z'² = z² − (s² − 1) r²`:
/// at every record, `z = √(z'² + (s² − 1) r²)` with `z' = z_d − ê`. Once
/// the controller has driven its estimate to `z_d`, the true heave error is
/// `z_d − √(z_d² + (s² − 1) r²)` while the estimated one vanishes.
#[test]
fn a_kinematic_error_is_an_offset_the_controller_does_not_see() {
    let s: f64 = 1.05;
    // the force loop holds a static pose firmly (the compressible law's current follows the leg speed)
    let cfg =
        RunConfig { duration: 2.0, kinematic_mismatch: Some(s - 1.0), law: LawName::ForceLoop, ..RunConfig::default() };
    let mut setup = cfg.build().unwrap();
    let home = *setup.plant.geometry().neutral();
    setup.trajectory = Trajectory::Hold(home);
    let g = setup.plant.geometry();
    let reach: Vec<f64> = (0..6).map(|i| (g.platform_joints()[i] - g.base_joints()[i]).xy().norm()).collect();
    assert!(reach.iter().all(|r| (r - reach[0]).abs() < 1e-12), "{reach:?}");
    let r = reach[0];
    let z_d = home.position.z;
    let out = stewart_sim::run::run_setup(&cfg, setup, None, None, &mut |_| {}).unwrap();
    for rec in &out.run.records {
        let z_estimated = z_d - rec.estimated_position_error.z;
        let z = (z_estimated * z_estimated + (s * s - 1.0) * r * r).sqrt();
        assert!((rec.pose.position.z - z).abs() < 1e-9, "t = {}: z {} against {z}", rec.time, rec.pose.position.z);
        assert!(rec.estimated_position_error.xy().norm() < 1e-9 && rec.estimated_orientation_error.norm() < 1e-9);
    }
    let want = z_d - (z_d * z_d + (s * s - 1.0) * r * r).sqrt();
    assert!(want < -0.015, "the offset is centimetres: {want}");
    let last = out.run.records.last().unwrap();
    assert!(last.estimated_position_error.norm() < 1e-3, "{last:?}");
    assert!((last.position_error.z - want).abs() < 1e-3, "{} m against {want} m", last.position_error.z);
    let m = &out.metrics;
    assert!(m.rms_estimated_position_error_after_transient_m < 2e-3, "{m:?}");
    assert!(m.rms_position_error_after_transient_m > 0.015, "{m:?}");
}

/// A scenario whose desired motion leaves any platform's range while it runs
/// (two `csv:` samples a picosecond apart: 1e12 m/s) ends the run at once
/// with the scenario named, not a NaN reference reported as zero error nor a
/// controller blamed for NaN; a step, amplitude or frequency beyond that
/// range is refused before the run, by its option.
#[test]
fn a_scenario_that_overflows_ends_the_run_naming_the_scenario() {
    use stewart_sim::SimulationError;
    use stewart_sim::run::run_config;
    let dir = std::env::temp_dir().join(format!("stewart-fast-csv-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let csv = dir.join("jump.csv");
    std::fs::write(&csv, "t,x,y,z,qw,qx,qy,qz\n0,0,0,1.26,1,0,0,0\n1e-12,0,0,2.26,1,0,0,0\n").unwrap();
    let scenario = format!("csv:{}", csv.display());
    let config = RunConfig { scenario, duration: 0.01, ..RunConfig::default() };
    let Err(failure) = run_config(&config, None, None, &mut |_| {}) else { panic!("{config:?} ran") };
    assert!(matches!(failure.error, SimulationError::Scenario { .. }), "{}", failure.error);
    assert!(
        failure
            .error
            .to_string()
            .starts_with("the scenario's desired motion at t = 0.0000 s is not finite or beyond ±1e9"),
        "{}",
        failure.error
    );
    std::fs::remove_dir_all(&dir).unwrap();
    // just inside the range, the run goes on: 0.05 m at 20 Hz is 790 m/s²
    let config = RunConfig { scenario: "sine".into(), sine_frequency: 20.0, duration: 0.01, ..RunConfig::default() };
    run_config(&config, None, None, &mut |_| {}).expect("a fast sine runs");
    for (config, option) in [
        (
            RunConfig { scenario: "step".into(), axis: "roll".into(), step_size: 1e308, ..RunConfig::default() },
            "step_size",
        ),
        (RunConfig { scenario: "step".into(), step_size: -2e9, ..RunConfig::default() }, "step_size"),
        (RunConfig { scenario: "sine".into(), sine_amplitude: 1e300, ..RunConfig::default() }, "sine_amplitude"),
        (RunConfig { scenario: "sine".into(), sine_frequency: 1e308, ..RunConfig::default() }, "sine_frequency"),
        // 0.05 m at 1e10 Hz: 3e9 m/s
        (RunConfig { scenario: "sine".into(), sine_frequency: 1e10, ..RunConfig::default() }, "sine_frequency"),
    ] {
        let Err(failure) = run_config(&RunConfig { duration: 0.01, ..config }, None, None, &mut |_| {}) else {
            panic!("{option} ran")
        };
        let text = failure.error.to_string();
        assert!(text.contains(option) && text.contains("±1e9"), "{option}: {text}");
    }
}
