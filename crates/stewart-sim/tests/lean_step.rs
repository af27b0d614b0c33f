//! The lean stage path is the full derivative without its intermediates:
//! `stage_rate` gives the integrated rates of `derivative` bit for bit, and
//! `step` (RK4 on `stage_rate`, advancing only the quantities the plant
//! integrates) the state of `rk4_state` on `derivative` (every quantity
//! advanced) bit for bit, on every kind of plant: servo and proportional
//! valves, no, first- and second-order spool, accumulator, Stribeck and
//! LuGre friction, massless and massive legs, hydraulic and ideal actuation.

use stewart_core::Twist;
use stewart_core::dynamics::LegInertia;
use stewart_core::hydraulics::{Accumulator, Friction, FrictionModel, SpoolDynamics, Valve};
use stewart_core::math::{Vec3, Vec6};
use stewart_core::plant::{Input, OptionalStates, Plant, PlantParameters, State, derivative, stage_rate};
use stewart_sim::integrator::rk4_state;
use stewart_sim::step;

fn with(plant: &Plant, f: impl FnOnce(&mut PlantParameters)) -> Plant {
    let mut p = plant.params().clone();
    f(&mut p);
    Plant::new(p).expect("valid plant")
}

fn spool(plant: &Plant, s: SpoolDynamics) -> Plant {
    with(plant, |p| match &mut p.valve {
        Valve::Servo(v) => v.spool = s,
        Valve::Proportional(v) => v.spool = s,
    })
}

fn lugre(p: &mut PlantParameters) {
    p.friction = Friction { model: FrictionModel::LuGre { stiffness: 1e6, damping: 2e3 }, ..Friction::default() };
}

fn accumulator(p: &mut PlantParameters) {
    p.supply.accumulator = Some(Accumulator { capacitance: 5e-10, pump_max_flow: 50.0 / 60e3, regulation_band: 2e5 });
}

/// Each plant with the optional states it must report.
fn plants() -> Vec<(&'static str, Plant, OptionalStates)> {
    let none = OptionalStates { spool: false, spool_rate: false, supply_pressure: false, bristles: false };
    let d = Plant::davliakos2008();
    let bose = Plant::bose(0.2).unwrap();
    let first = SpoolDynamics::FirstOrder { time_constant: 2e-3 };
    let second = SpoolDynamics::SecondOrder { natural_frequency: 600.0, damping: 0.7 };
    vec![
        ("davliakos2008", d.clone(), none),
        ("ideal", d.ideal(), none),
        ("first-order spool", spool(&d, first), OptionalStates { spool: true, ..none }),
        ("second-order spool", spool(&d, second), OptionalStates { spool: true, spool_rate: true, ..none }),
        ("accumulator", with(&d, accumulator), OptionalStates { supply_pressure: true, ..none }),
        ("LuGre", with(&d, lugre), OptionalStates { bristles: true, ..none }),
        ("bose (proportional valve, massive legs)", bose.clone(), none),
        ("bose ideal", bose.ideal(), none),
        (
            "everything",
            with(&spool(&d, second), |p| {
                accumulator(p);
                lugre(p);
                p.legs = LegInertia::bose();
            }),
            OptionalStates::ALL,
        ),
        ("bose, first-order spool", spool(&bose, first), OptionalStates { spool: true, ..none }),
    ]
}

/// A moving state with every optional quantity away from rest, and a
/// command that is not the hold.
fn moving(plant: &Plant) -> (State, Input) {
    let (mut s, hold) = plant.equilibrium(plant.geometry().neutral()).unwrap();
    s.twist = Twist::new(Vec3::new(0.05, -0.2, 0.3), Vec3::new(0.1, 0.05, -0.2));
    s.spool = hold + Vec6::new(1e-3, -2e-3, 3e-3, 0.0, 5e-4, -1e-3) * plant.valve().rated_command() / 0.04;
    s.spool_rate = Vec6::new(0.1, -0.2, 0.0, 0.3, -0.1, 0.05);
    s.bristles = Vec6::new(1e-5, -2e-5, 0.0, 3e-5, 1e-6, -1e-6);
    s.energy.hydraulic_in = 10.0;
    let commands = hold + Vec6::new(2e-3, -1e-3, 4e-3, -3e-3, 0.0, 1e-3) * plant.valve().rated_command() / 0.04;
    (s, Input::new(commands))
}

#[test]
fn the_plants_report_their_optional_states() {
    for (name, plant, want) in plants() {
        assert_eq!(plant.optional_states(), want, "{name}");
    }
}

#[test]
fn stage_rate_is_the_derivative_without_intermediates() {
    for (name, plant, _) in plants() {
        let (mut s, input) = moving(&plant);
        for k in 0..50 {
            let full = derivative(&plant, &s, &input);
            let lean = stage_rate(&plant, &s, &input);
            assert_eq!(lean, full.stage(), "{name}, step {k}");
            assert_eq!(lean.to_array().map(f64::to_bits), full.to_array().map(f64::to_bits), "{name}, step {k}");
            s = s.advanced(&full, 1e-4);
        }
    }
}

#[test]
fn the_lean_step_is_rk4_on_the_full_derivative_to_the_bit() {
    for (name, plant, _) in plants() {
        let (s0, input) = moving(&plant);
        let (mut lean, mut full) = (s0, s0);
        for k in 0..300 {
            lean = step(&plant, &lean, &input, 1e-4);
            full = rk4_state(&full, 1e-4, |_, s| derivative(&plant, s, &input));
            assert_eq!(lean.to_array().map(f64::to_bits), full.to_array().map(f64::to_bits), "{name}, step {k}");
        }
        // the run moved every quantity the plant integrates
        let (a, b) = (s0.to_array(), lean.to_array());
        let moved = a.iter().zip(&b).filter(|(x, y)| x != y).count();
        let used = plant.optional_states();
        let want = 13
            + 12 * usize::from(plant.actuation() == stewart_core::plant::Actuation::Hydraulic)
            + 6 * usize::from(used.spool)
            + 6 * usize::from(used.spool_rate)
            + usize::from(used.supply_pressure)
            + 6 * usize::from(used.bristles);
        assert!(moved >= want, "{name}: {moved} of the state's numbers moved, want at least {want}");
    }
}
