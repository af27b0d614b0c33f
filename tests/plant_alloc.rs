//! The plant derivative and the RK4 step never touch the heap.

use stewart_core::dynamics::LegInertia;
use stewart_core::hydraulics::{Friction, FrictionModel};
use stewart_core::math::Vec6;
use stewart_core::plant::{Input, Plant, derivative};

mod common;
use common::allocations_in;

#[global_allocator]
static COUNTING: common::Counting = common::Counting;

/// The [D&P] plant on massive legs with LuGre friction.
fn massive_lugre() -> Plant {
    let mut p = Plant::davliakos2008().params().clone();
    p.legs = LegInertia::bose();
    p.friction = Friction { model: FrictionModel::LuGre { stiffness: 1e6, damping: 2e3 }, ..Friction::default() };
    Plant::new(p).unwrap()
}

#[test]
fn derivative_and_step_do_not_allocate() {
    // massless legs, the ideal actuator, and massive legs (the bose preset's
    // default) with either friction model and actuation
    let bose = Plant::bose(0.2).unwrap();
    assert!(!bose.legs().is_massless());
    for plant in [Plant::davliakos2008(), Plant::davliakos2008().ideal(), bose.ideal(), bose, massive_lugre()] {
        let (s0, hold) = plant.equilibrium(plant.geometry().neutral()).unwrap();
        let input = Input::new(hold + Vec6::repeat(0.001));
        let mut s = s0;
        let (n, ()) = allocations_in(|| {
            for _ in 0..100 {
                let r = derivative(&plant, &s, &input);
                std::hint::black_box(r);
                s = stewart_sim::step(&plant, &s, &input, 1e-4);
            }
        });
        assert_eq!(n, 0, "{n} allocations");
        // the counter is live: a Vec is seen
        assert!(allocations_in(|| drop(std::hint::black_box(vec![1u8; 16]))).0 > 0);
    }
}
