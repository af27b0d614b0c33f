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
