//! The pressure observer of the observer-force-loop law (docs/control.md):
//! its estimate converges to the plant's pressures, the law reads nothing
//! but leg lengths and speeds, and it tracks the reference run.

use stewart_core::control::{
    Command, ControlError, Controller, ControllerModel, CurrentLaw, Measurement, Mismatch, ModelBasedController,
    ModelBasedOptions,
};
use stewart_core::kinematics::{Pose, Twist};
use stewart_core::math::{Quat, Vec3};
use stewart_core::plant::Plant;
use stewart_core::trajectory::{DesiredMotion, PaperTrajectory, Trajectory};
use stewart_sim::config::{LawName, RunConfig};
use stewart_sim::metrics::Metrics;
use stewart_sim::run::run_config;
use stewart_sim::{Run, SimOptions, simulate};

/// Passes the measurement on, with everything but the leg lengths and
/// speeds replaced by NaN when `blind`, and records the largest gap between
/// the observer's estimate and the plant's pressures at each update.
struct Probe {
    inner: ModelBasedController,
    blind: bool,
    /// (time, largest |p̂ − p| over the twelve chambers [Pa])
    gaps: Vec<(f64, f64)>,
}

impl Controller for Probe {
    fn update(&mut self, t: f64, desired: &DesiredMotion, m: &Measurement) -> Result<Command, ControlError> {
        let mut seen = *m;
        if self.blind {
            let nan = f64::NAN;
            seen.pressures = [[nan; 2]; 6];
            seen.pose =
                Pose::new(Vec3::repeat(nan), Quat::new_unchecked(nalgebra::Quaternion::new(nan, nan, nan, nan)));
            seen.twist = Twist::new(Vec3::repeat(nan), Vec3::repeat(nan));
        }
        let out = self.inner.update(t, desired, &seen)?;
        let est = self.inner.estimated_pressures();
        let gap = (0..6).flat_map(|i| (0..2).map(move |k| (i, k))).map(|(i, k)| (est[i][k] - m.pressures[i][k]).abs());
        self.gaps.push((t, gap.fold(0.0, f64::max)));
        Ok(out)
    }
}

fn probe(plant: &Plant, model: ControllerModel, options: ModelBasedOptions, blind: bool) -> Probe {
    let mut inner = ModelBasedController::new(model, options).unwrap();
    inner.reset(*plant.geometry().neutral());
    Probe { inner, blind, gaps: Vec::new() }
}

fn paper_run(plant: &Plant, c: &mut Probe, duration: f64) -> Run {
    let traj = Trajectory::Paper(PaperTrajectory::new(*plant.geometry().neutral()));
    let (s0, _) = plant.equilibrium(plant.geometry().neutral()).unwrap();
    simulate(plant, c, &traj, s0, &SimOptions { duration, ..Default::default() }).unwrap()
}

fn observer() -> ModelBasedOptions {
    ModelBasedOptions { law: CurrentLaw::ObserverForceLoop, ..Default::default() }
}

#[test]
fn estimate_converges_to_the_plant_pressures_with_the_exact_model() {
    // docs/control.md: started 20 bar off in every chamber, through the
    // saturated start-up of the reference run, the estimate is within 0.1 bar
    // of the plant's pressures from 0.1 s on (measured: 0.043 bar with the
    // force injection, 0.019 bar without from 0.05 s on), with and without
    // the injection (the chamber model contracts by itself)
    let plant = Plant::davliakos2008();
    for bandwidth in [observer().observer_bandwidth, 0.0] {
        let options = ModelBasedOptions { observer_bandwidth: bandwidth, ..observer() };
        let mut c = probe(&plant, ControllerModel::from_plant(&plant, Mismatch::NONE).unwrap(), options, false);
        let (s0, _) = plant.equilibrium(plant.geometry().neutral()).unwrap();
        c.inner.set_estimated_pressures(s0.pressures.map(|[p1, p2]| [p1 + 20e5, p2 - 20e5]));
        paper_run(&plant, &mut c, 1.0);
        assert!(c.gaps[0].1 > 19e5, "the start is off: {:?}", c.gaps[0]);
        let late = c.gaps.iter().filter(|(t, _)| *t >= 0.1).map(|g| g.1).fold(0.0, f64::max);
        assert!(late < 0.1e5, "λ_o = {bandwidth}: the estimate is {late} Pa off after 0.1 s");
    }
}

#[test]
fn the_law_reads_only_leg_lengths_and_speeds() {
    // the same run with the pressures, pose and twist hidden (NaN) from the
    // controller: bit for bit the same records
    let plant = Plant::davliakos2008();
    let model = ControllerModel::from_plant(&plant, Mismatch::NONE).unwrap();
    let mut seeing = probe(&plant, model.clone(), observer(), false);
    let mut blind = probe(&plant, model, observer(), true);
    let a = paper_run(&plant, &mut seeing, 0.3);
    let b = paper_run(&plant, &mut blind, 0.3);
    assert_eq!(a.records, b.records);
    // and the force-loop law on measured pressures does read them
    let model = ControllerModel::from_plant(&plant, Mismatch::NONE).unwrap();
    let options = ModelBasedOptions { law: CurrentLaw::ForceLoop, ..observer() };
    let mut c = probe(&plant, model, options, true);
    let traj = Trajectory::Paper(PaperTrajectory::new(*plant.geometry().neutral()));
    let (s0, _) = plant.equilibrium(plant.geometry().neutral()).unwrap();
    let run = simulate(&plant, &mut c, &traj, s0, &SimOptions { duration: 0.3, ..Default::default() });
    assert!(run.map_or(true, |r| r.records != a.records), "the force-loop law ignored hidden pressures");
}

fn config_run(f: impl FnOnce(&mut RunConfig)) -> Metrics {
    let mut cfg = RunConfig { law: LawName::ObserverForceLoop, duration: 4.0, ..RunConfig::default() };
    f(&mut cfg);
    run_config(&cfg, None, None, &mut |_| {}).unwrap().metrics
}

#[test]
fn observer_force_loop_tracks_from_leg_lengths_alone() {
    // docs/control.md: on the 10 s reference run 0.086 / 0.123 mm, 0.014 / 0.021°,
    // settling 0.234 s; targets 0.5 mm, 0.1°, 0.5 s
    let m = config_run(|_| {});
    assert!(m.rms_position_error_after_transient_m < 0.25e-3, "{m:?}");
    assert!(m.max_position_error_after_transient_m < 0.5e-3, "{m:?}");
    assert!(m.rms_orientation_error_after_transient_rad < 0.05f64.to_radians(), "{m:?}");
    assert!(m.settling_time_s.is_some_and(|t| t < 0.4), "{m:?}");
}

#[test]
fn observer_force_loop_holds_under_mass_and_bulk_modulus_errors() {
    // docs/control.md: the controller's mass and inertia × 1.05 and β × 1.2
    // (and × 0.95, × 0.8): about 0.4 mm / 0.03° RMS; targets 2 mm / 0.3°
    let plant = Plant::davliakos2008();
    for (body, beta) in [(0.05, 0.2), (-0.05, -0.2)] {
        let mismatch = Mismatch { dynamic: body, bulk_modulus: beta, ..Mismatch::NONE };
        let model = ControllerModel::from_plant(&plant, mismatch).unwrap();
        let mut c = probe(&plant, model, observer(), true);
        let run = paper_run(&plant, &mut c, 4.0);
        let m = Metrics::of(&run, 1.0);
        assert!(m.rms_position_error_after_transient_m < 1e-3, "{body} {beta}: {m:?}");
        assert!(m.rms_orientation_error_after_transient_rad < 0.15f64.to_radians(), "{body} {beta}: {m:?}");
    }
}
