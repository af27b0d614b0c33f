//! The valve signal in the plant: saturation at the rated command.

use stewart_core::hydraulics::Valve;
use stewart_core::math::Vec6;
use stewart_core::plant::{Input, Plant, derivative};

#[test]
fn currents_saturate_at_the_rated_current() {
    let plant = Plant::davliakos2008();
    let (s0, _) = plant.equilibrium(plant.geometry().neutral()).unwrap();
    let r = derivative(&plant, &s0, &Input::new(Vec6::new(0.1, -0.1, 0.02, 0.0, -0.05, 0.04)));
    assert_eq!(r.applied_commands, Vec6::new(0.04, -0.04, 0.02, 0.0, -0.04, 0.04));
    let mut p = plant.params().clone();
    if let Valve::Servo(v) = &mut p.valve {
        v.saturate = false;
    }
    let unsat = Plant::new(p).unwrap();
    let r = derivative(&unsat, &s0, &Input::new(Vec6::repeat(0.1)));
    assert_eq!(r.applied_commands, Vec6::repeat(0.1));
}
