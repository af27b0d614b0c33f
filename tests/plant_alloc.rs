//! The plant derivative and the RK4 step never touch the heap.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use stewart_core::dynamics::LegInertia;
use stewart_core::friction::{Friction, FrictionModel};
use stewart_core::math::Vec6;
use stewart_core::plant::{Input, Plant, derivative};

struct Counting;
thread_local! { static ALLOCATIONS: Cell<usize> = const { Cell::new(0) }; }

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        let _ = ALLOCATIONS.try_with(|n| n.set(n.get() + 1));
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        let _ = ALLOCATIONS.try_with(|n| n.set(n.get() + 1));
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static COUNTING: Counting = Counting;

fn allocations_in(f: impl FnOnce()) -> usize {
    let before = ALLOCATIONS.with(|n| n.get());
    f();
    ALLOCATIONS.with(|n| n.get()) - before
}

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
        let n = allocations_in(|| {
            for _ in 0..100 {
                let r = derivative(&plant, &s, &input);
                std::hint::black_box(r);
                s = stewart_sim::step(&plant, &s, &input, 1e-4);
            }
        });
        assert_eq!(n, 0, "{n} allocations");
        // the counter is live: a Vec is seen
        assert!(allocations_in(|| drop(std::hint::black_box(vec![1u8; 16]))) > 0);
    }
}
