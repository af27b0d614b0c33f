//! Shared by the allocation tests of stewart-core and stewart-sim: a
//! counting global allocator and the plants they run.
//!
//! The counting global allocator: Each test binary
//! that uses it installs it with
//! `#[global_allocator] static A: common::Counting = common::Counting;`.
//! The counter is per thread, so tests running in parallel do not see each
//! other's allocations.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use stewart_core::dynamics::LegInertia;
use stewart_core::hydraulics::{Friction, FrictionModel};
use stewart_core::plant::Plant;

pub struct Counting;

thread_local! { static ALLOCATIONS: Cell<usize> = const { Cell::new(0) }; }

fn count() {
    // `try_with`: the counter may already be gone while the thread shuts down
    let _ = ALLOCATIONS.try_with(|n| n.set(n.get() + 1));
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        count();
        unsafe { System.alloc(layout) }
    }
    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        count();
        unsafe { System.alloc_zeroed(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        count();
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

/// Heap allocations made on this thread while `f` runs, and its result.
pub fn allocations_in<T>(f: impl FnOnce() -> T) -> (usize, T) {
    let before = ALLOCATIONS.with(|n| n.get());
    let out = f();
    (ALLOCATIONS.with(|n| n.get()) - before, out)
}

/// The plants whose hot paths must not allocate: massless legs, the ideal
/// actuator, and massive legs (the bose preset's default) with either
/// friction model and actuation.
pub fn plants() -> Vec<Plant> {
    let bose = Plant::bose(0.2).unwrap();
    assert!(!bose.legs().is_massless());
    let mut massive_lugre = Plant::davliakos2008().params().clone();
    massive_lugre.legs = LegInertia::bose();
    massive_lugre.friction =
        Friction { model: FrictionModel::LuGre { stiffness: 1e6, damping: 2e3 }, ..Friction::default() };
    vec![Plant::davliakos2008(), Plant::davliakos2008().ideal(), bose.ideal(), bose, Plant::new(massive_lugre).unwrap()]
}
