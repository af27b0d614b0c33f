//! The plant's derivative: what it reports beside the rates.

use stewart_core::math::Vec6;
use stewart_core::plant::{Input, Plant, derivative};

#[test]
fn derivative_reports_signed_flows_and_power() {
    let plant = Plant::davliakos2008();
    let (s0, hold) = plant.equilibrium(plant.geometry().neutral()).unwrap();
    let r = derivative(&plant, &s0, &Input::new(hold + Vec6::repeat(0.01)));
    for k in 0..6 {
        assert!(r.valve_flows[k][0] > 0.0 && r.valve_flows[k][1] > 0.0);
    }
    assert!(r.supply_flow > 0.0);
    assert!((r.hydraulic_power - (70e5 - 1e5) * r.supply_flow).abs() < 1e-9);
}

#[test]
fn leg_forces_are_the_slide_forces_on_massless_legs_only() {
    for plant in [Plant::davliakos2008(), Plant::bose(0.2).unwrap()] {
        let (s0, hold) = plant.equilibrium(plant.geometry().neutral()).unwrap();
        let r = derivative(&plant, &s0, &Input::new(hold + Vec6::repeat(0.01)));
        // at rest inside the stroke: no friction, no end stop
        assert_eq!(r.slide_forces, r.piston_forces - r.friction_forces);
        if plant.legs().is_massless() {
            assert_eq!(r.leg_forces, r.slide_forces);
        } else {
            // the piston body's weight along the leg is not passed on
            assert!((r.slide_forces - r.leg_forces).iter().all(|d| *d > 1.0), "{} vs {}", r.slide_forces, r.leg_forces);
        }
    }
}

/// States outside physics are refused, naming the field: a negative
/// absolute pressure, a non-finite entry, a pose no leg reaches.
#[test]
fn states_outside_physics_are_refused_naming_the_field() {
    use stewart_core::kinematics::{Pose, Twist};
    use stewart_core::math::Vec3;
    for plant in [Plant::davliakos2008(), Plant::bose(0.2).unwrap()] {
        let neutral = *plant.geometry().neutral();
        let (rest, _) = plant.equilibrium(&neutral).unwrap();
        plant.check_state(&rest).unwrap();
        let at = |pose: Pose| plant.state(pose, Twist::zero(), rest.pressures);
        let mut negative = rest;
        negative.pressures[2][1] = -1.0;
        let mut nan_pressure = rest;
        nan_pressure.pressures[0][0] = f64::NAN;
        let mut fast = rest;
        fast.twist = Twist::new(Vec3::new(0.0, f64::INFINITY, 0.0), Vec3::zeros());
        let mut energy = rest;
        energy.energy.piston_work = f64::NAN;
        let lifted = Pose::new(Vec3::new(0.0, 0.0, 100.0), neutral.orientation);
        let mut squashed = neutral;
        squashed.position.z = plant.geometry().base_joints()[0].z;
        for (state, field) in [
            (negative, "pressures[2][1]"),
            (nan_pressure, "pressures[0][0]"),
            (fast, "twist[1]"),
            (energy, "energy[4]"),
            (at(lifted), "pose"),
            (at(squashed), "pose"),
        ] {
            let e = plant.check_state(&state).unwrap_err();
            assert_eq!(e.field, field, "{e}");
        }
    }
}
