//! N plant steps (dt = 1e-4 s, holding commands plus 1 mA, from the
//! equilibrium of davliakos2008) through the C ABI or the Rust step, for a
//! repeatable instruction count of the ABI's overhead:
//!
//! ```text
//! cargo build --release -p stewart-ffi --example step_count
//! valgrind --tool=callgrind target/release/examples/step_count rust 2000   # and: abi 2000, rust 0, abi 0
//! ```
//!
//! (count at 2000 minus count at 0) / 2000 is the cost of one step. Prints
//! the final height, the same both ways.

use std::ptr::{null, null_mut};
use stewart_core::math::Vec6;
use stewart_core::plant::{Input, Plant};
use stewart_ffi::plant::{stewart_plant_create, stewart_plant_pose, stewart_plant_step};
fn main() {
    let mut a = std::env::args().skip(1);
    let way = a.next().unwrap();
    let n: usize = a.next().unwrap().parse().unwrap();
    let plant = Plant::davliakos2008();
    let (s0, hold) = plant.equilibrium(plant.geometry().neutral()).unwrap();
    let c = hold + Vec6::repeat(1e-3);
    let input = Input::new(c);
    let mut h = null_mut();
    unsafe { stewart_plant_create(c"davliakos2008".as_ptr(), null(), &mut h) };
    let z = if way == "rust" {
        (0..n).fold(s0, |s, _| stewart_sim::step(&plant, &s, std::hint::black_box(&input), 1e-4)).pose.position.z
    } else {
        for _ in 0..n {
            unsafe { stewart_plant_step(h, std::hint::black_box(c.as_ptr()), 6, 1e-4) };
        }
        let mut p = [0.0; 7];
        unsafe { stewart_plant_pose(h, p.as_mut_ptr(), 7) };
        p[2]
    };
    println!("{z}");
}
