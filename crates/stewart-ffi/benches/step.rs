//! The plant's RK4 step through the C ABI against the Rust step it wraps:
//! 1000 steps of 1e-4 s from the equilibrium of `davliakos2008` under the
//! holding commands plus 1 mA (the platform rises slowly), each way.
//! The ABI's extra work per step: handle and argument checks, the finite
//! check of the new state and the copy into the handle.
//!
//! Run: `cargo bench -p stewart-ffi --bench step -- --warm-up-time 1 --measurement-time 5`

use criterion::{Criterion, criterion_group, criterion_main};
use std::hint::black_box;
use std::ptr::{null, null_mut};
use stewart_core::math::Vec6;
use stewart_core::plant::{Input, Plant};
use stewart_ffi::Status;
use stewart_ffi::plant::{stewart_plant_create, stewart_plant_pose, stewart_plant_reset, stewart_plant_step};

const STEPS: usize = 1000;
const DT: f64 = 1e-4;

fn bench(c: &mut Criterion) {
    let plant = Plant::davliakos2008();
    let (s0, hold) = plant.equilibrium(plant.geometry().neutral()).unwrap();
    let commands = hold + Vec6::repeat(1e-3);
    let input = Input::new(commands);
    let mut handle = null_mut();
    assert_eq!(unsafe { stewart_plant_create(c"davliakos2008".as_ptr(), null(), &mut handle) }, Status::Ok);

    // both ways give the same state: the bench compares like with like
    let rust_end = (0..STEPS).fold(s0, |s, _| stewart_sim::step(&plant, &s, &input, DT));
    for _ in 0..STEPS {
        assert_eq!(unsafe { stewart_plant_step(handle, commands.as_ptr(), 6, DT) }, Status::Ok);
    }
    let mut pose = [0.0; 7];
    assert_eq!(unsafe { stewart_plant_pose(handle, pose.as_mut_ptr(), 7) }, Status::Ok);
    assert_eq!(pose[2], rust_end.pose.position.z);
    assert!(rust_end.pose.position.z - s0.pose.position.z > 1e-6, "the platform moves");

    let mut g = c.benchmark_group("step_1000");
    g.bench_function("rust", |b| {
        b.iter(|| (0..STEPS).fold(black_box(s0), |s, _| stewart_sim::step(&plant, &s, black_box(&input), DT)))
    });
    g.bench_function("c_abi", |b| {
        b.iter(|| unsafe {
            stewart_plant_reset(handle, null_mut(), 0);
            for _ in 0..STEPS {
                stewart_plant_step(handle, black_box(commands.as_ptr()), 6, DT);
            }
        })
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
