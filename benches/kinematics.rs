//! Kinematics benchmarks on the `davliakos2008` preset: inverse kinematics,
//! the twist Jacobian, and forward kinematics warm- and cold-started.
//!
//! FK runs over a fixed, seeded set of random workspace poses (|x|, |y| ≤
//! 0.2 m, |z − 1.26| ≤ 0.1 m, rotations up to 30° about a random axis); each
//! criterion iteration is one solve, so the reported time is per solve.
//! `benches/compare/fk_scipy.py` reads the medians these write to
//! `target/criterion/kinematics/*/new/estimates.json`.
//!
//! Run: `cargo bench --bench kinematics -- --warm-up-time 1 --measurement-time 3`

use criterion::{Criterion, criterion_group, criterion_main};
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};
use std::hint::black_box;
use stewart::core::math::{Quat, Vec3, Vec6};
use stewart::core::{FkOptions, Geometry, Pose, forward_kinematics, inverse_kinematics, jacobian};

/// Number of random poses the FK benchmarks cycle through.
const POSES: usize = 1024;
/// Seed of the pose set (the SciPy comparison uses the same sampling, not the same numbers).
const SEED: u64 = 2008;

/// A uniformly random pose in the workspace box: position uniform in the
/// box, rotation by an angle uniform in [0, 30°] about a uniform random axis.
fn random_pose(rng: &mut StdRng) -> Pose {
    let p = Vec3::new(rng.random_range(-0.2..=0.2), rng.random_range(-0.2..=0.2), 1.26 + rng.random_range(-0.1..=0.1));
    let axis = loop {
        let v = Vec3::new(rng.random_range(-1.0..=1.0), rng.random_range(-1.0..=1.0), rng.random_range(-1.0..=1.0));
        let n = v.norm();
        if n > 1e-3 && n <= 1.0 {
            break v / n;
        }
    };
    let angle = rng.random_range(0.0..=30f64.to_radians());
    Pose::new(p, Quat::from_scaled_axis(axis * angle))
}

/// A pose 1 mm and 0.1° away from `pose`, in random directions.
fn nearby(rng: &mut StdRng, pose: &Pose) -> Pose {
    let dir = |rng: &mut StdRng| loop {
        let v = Vec3::new(rng.random_range(-1.0..=1.0), rng.random_range(-1.0..=1.0), rng.random_range(-1.0..=1.0));
        let n = v.norm();
        if n > 1e-3 && n <= 1.0 {
            break v / n;
        }
    };
    let dp = 1e-3 * dir(rng);
    let dr = 0.1f64.to_radians() * dir(rng);
    Pose::new(pose.position + dp, Quat::from_scaled_axis(dr) * pose.orientation)
}

fn kinematics(c: &mut Criterion) {
    let g = Geometry::davliakos2008();
    let opts = FkOptions::default();
    let mut rng = StdRng::seed_from_u64(SEED);
    let poses: Vec<Pose> = (0..POSES).map(|_| random_pose(&mut rng)).collect();
    let lengths: Vec<Vec6> = poses.iter().map(|p| inverse_kinematics(&g, p).lengths).collect();
    let guesses: Vec<Pose> = poses.iter().map(|p| nearby(&mut rng, p)).collect();

    write_problems(&g, &poses, &lengths);

    // every problem must converge, or the timings would be meaningless
    for (k, l) in lengths.iter().enumerate() {
        forward_kinematics(&g, l, None, &opts).unwrap_or_else(|e| panic!("cold start, pose {k}: {e}"));
        forward_kinematics(&g, l, Some(&guesses[k]), &opts).unwrap_or_else(|e| panic!("warm start, pose {k}: {e}"));
    }

    let mut group = c.benchmark_group("kinematics");
    let pose = poses[0];
    group.bench_function("ik", |b| b.iter(|| inverse_kinematics(black_box(&g), black_box(&pose))));
    let legs = inverse_kinematics(&g, &pose);
    group.bench_function("jacobian", |b| b.iter(|| black_box(&legs).jacobian()));
    group.bench_function("ik_jacobian", |b| b.iter(|| jacobian(black_box(&g), black_box(&pose))));

    let jm = legs.jacobian();
    group.bench_function("lu6_factor", |b| b.iter(|| stewart::core::math::Lu6::new(black_box(&jm))));
    let lu = stewart::core::math::Lu6::new(&jm).unwrap();
    let rhs = legs.lengths;
    group.bench_function("lu6_solve", |b| b.iter(|| black_box(&lu).solve(black_box(&rhs))));
    let mut k = 0;
    group.bench_function("fk_warm", |b| {
        b.iter(|| {
            k = (k + 1) % POSES;
            forward_kinematics(black_box(&g), black_box(&lengths[k]), Some(black_box(&guesses[k])), &opts)
        })
    });
    let mut k = 0;
    group.bench_function("fk_cold", |b| {
        b.iter(|| {
            k = (k + 1) % POSES;
            forward_kinematics(black_box(&g), black_box(&lengths[k]), None, &opts)
        })
    });
    group.finish();

    // convergence and iteration counts, for BENCHMARKS.md
    for (name, warm) in [("fk_warm", true), ("fk_cold", false)] {
        let mut its = 0u64;
        let mut worst = 0.0_f64;
        for (k, l) in lengths.iter().enumerate() {
            let s = forward_kinematics(&g, l, warm.then_some(&guesses[k]), &opts).expect("checked above");
            its += u64::from(s.iterations);
            let dp = (s.pose.position - poses[k].position).norm();
            let dr = s.pose.orientation.angle_to(&poses[k].orientation);
            worst = worst.max(dp).max(dr);
        }
        println!(
            "{name}: {POSES}/{POSES} converged, mean {:.2} iterations, worst pose error {worst:.1e}",
            its as f64 / POSES as f64
        );
    }
}

/// The FK problems as JSON, for `benches/compare/fk_scipy.py` to solve the
/// same ones: `<criterion home>/kinematics/fk_problems.json`.
fn write_problems(g: &Geometry, poses: &[Pose], lengths: &[Vec6]) {
    let home = std::env::var_os("CRITERION_HOME").map(std::path::PathBuf::from).unwrap_or_else(|| {
        std::env::var_os("CARGO_TARGET_DIR").map_or_else(|| "target".into(), std::path::PathBuf::from).join("criterion")
    });
    let dir = home.join("kinematics");
    let xyz = |v: &Vec3| [v.x, v.y, v.z];
    let problems = serde_json::json!({
        "preset": "davliakos2008",
        "seed": SEED,
        "base_joints_m": g.base_joints().iter().map(xyz).collect::<Vec<_>>(),
        "platform_joints_m": g.platform_joints().iter().map(xyz).collect::<Vec<_>>(),
        "neutral_position_m": xyz(&g.neutral().position),
        "lengths_m": lengths.iter().map(|l| l.as_slice().to_vec()).collect::<Vec<_>>(),
        "position_m": poses.iter().map(|p| xyz(&p.position)).collect::<Vec<_>>(),
        "quaternion_wxyz": poses.iter().map(|p| p.quaternion_wxyz()).collect::<Vec<_>>(),
    });
    let written =
        std::fs::create_dir_all(&dir).and_then(|()| std::fs::write(dir.join("fk_problems.json"), problems.to_string()));
    if let Err(e) = written {
        eprintln!("could not write {}: {e}", dir.join("fk_problems.json").display());
    }
}

criterion_group!(benches, kinematics);
criterion_main!(benches);
