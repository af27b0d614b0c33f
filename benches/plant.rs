//! Plant benchmarks on the `davliakos2008` hydraulic plant (issue #3 item 7):
//! the right-hand side `derivative`, one RK4 step at 1e-4 s, and the
//! model-based controller update (OEJF, compressible law, QP saturation).
//!
//! The states are those of the paper run (`RunConfig::default()`: eq. 23
//! from rest, 1 kHz controller with zero-order hold, RK4 at 1e-4 s),
//! reproduced here step by step and checked against `simulate`:
//!
//! - `derivative`, `step`: the state at t = 1 s (moving: about 0.3 m/s and
//!   0.3 rad/s, every leg sliding) under the current held there;
//! - `derivative_1000_states`: cycling through the 1000 controller-sample
//!   states of t ∈ [1, 2) s with their currents (no branch history to learn);
//! - `controller`: the update on the 1000 consecutive measurements of
//!   t ∈ [1, 2) s, in order (FK warm-started from the previous sample, as in
//!   the loop; the wrap from 2 s back to 1 s costs one longer FK per lap).
//!   None of them saturates, so this is the unsaturated path;
//! - `controller_saturated`: the same on the start-up samples t ∈ [0, 0.1)
//!   s, every one of which saturates and goes through the allocation QP
//!   (Clarabel).
//!
//! The bench writes the t = 1 s state to
//! `target/criterion/plant/state_1s.json` for `benches/compare/plant_numpy.py`.
//!
//! Run: `cargo bench --bench plant -- --warm-up-time 1 --measurement-time 3`

use criterion::{Criterion, criterion_group, criterion_main};
use std::hint::black_box;
use stewart::core::control::{
    Command, Controller, ControllerModel, Measurement, Mismatch, ModelBasedController, ModelBasedOptions,
};
use stewart::core::plant::{Input, Plant, State, derivative};
use stewart::core::trajectory::{DesiredMotion, Trajectory};
use stewart::core::{Pose, inverse_kinematics};
use stewart::sim::config::RunConfig;
use stewart::sim::{simulate, step};

/// RK4 steps per controller sample (1e-4 s plant step, 1 kHz controller).
const CONTROL_EVERY: usize = 10;

/// One controller sample of the paper run.
#[derive(Clone, Copy)]
struct Sample {
    time: f64,
    state: State,
    desired: DesiredMotion,
    measurement: Measurement,
    command: Command,
}

/// Exact sensors (the defaults of the run): lengths and speeds by IK.
fn measure(plant: &Plant, s: &State) -> Measurement {
    let legs = inverse_kinematics(plant.geometry(), &s.pose);
    Measurement {
        lengths: legs.lengths,
        speeds: legs.rates(&s.twist),
        pose: s.pose,
        twist: s.twist,
        pressures: s.pressures,
    }
}

fn controller_of(plant: &Plant) -> ModelBasedController {
    let model = ControllerModel::from_plant(plant, Mismatch::None).expect("servovalve plant");
    let mut c = ModelBasedController::new(model, ModelBasedOptions::default()).expect("default options");
    c.reset(*plant.geometry().neutral());
    c
}

/// The paper run's closed loop (the loop of `simulate_with` without the
/// records): every controller sample up to `until` [s].
fn paper_run(plant: &Plant, trajectory: &Trajectory, initial: State, dt: f64, until: f64) -> Vec<Sample> {
    let mut controller = controller_of(plant);
    let mut state = initial;
    let mut samples = Vec::new();
    let steps = (until / dt).round() as usize;
    let mut command = None;
    for k in 0..steps {
        let t = k as f64 * dt;
        if k % CONTROL_EVERY == 0 {
            let desired = trajectory.sample(t);
            let measurement = measure(plant, &state);
            let c = controller.update(t, &desired, &measurement).expect("the paper run does not fail");
            samples.push(Sample { time: t, state, desired, measurement, command: c });
            command = Some(c);
        }
        state = step(plant, &state, &Input::new(command.expect("set at k = 0").currents), dt);
    }
    samples
}

fn plant_benches(c: &mut Criterion) {
    let config = RunConfig::default();
    let setup = config.build().expect("default config");
    let plant = setup.plant.clone();
    let dt = setup.options.dt;
    assert_eq!((dt, setup.options.control_rate), (1e-4, stewart::sim::ControlRate::Hz(1000.0)));

    let samples = paper_run(&plant, &setup.trajectory, setup.initial, dt, 2.0);
    let at = |t: f64| samples.iter().position(|s| (s.time - t).abs() < 0.5 * dt).expect("sample time");
    let (k1, k2) = (at(1.0), at(2.0 - 1e-3) + 1);
    let moving = samples[k1];

    // the states are the paper run's: the same loop through `simulate` reaches the same state at 1 s
    {
        let mut opts = setup.options;
        opts.duration = 1.0;
        let mut ctrl = controller_of(&plant);
        let run = simulate(&plant, &mut ctrl, &setup.trajectory, setup.initial, &opts).expect("paper run");
        assert_eq!(run.final_state.to_array(), moving.state.to_array(), "bench loop differs from simulate");
    }
    let window = &samples[k1..k2];
    assert_eq!(window.len(), 1000);
    assert!(window.iter().all(|s| !s.command.saturated), "the controller saturates in [1, 2) s");
    let startup: Vec<Sample> = samples.iter().copied().filter(|s| s.time < 0.1).collect();
    assert!(startup.iter().all(|s| s.command.saturated), "the start-up does not saturate throughout");

    let speeds = derivative(&plant, &moving.state, &Input::new(moving.command.currents)).leg_speeds;
    println!(
        "state at t = 1 s: |v| = {:.3} m/s, |ω| = {:.3} rad/s, leg speeds {:.3?} m/s, currents {:.2?} mA",
        moving.state.twist.linear.norm(),
        moving.state.twist.angular.norm(),
        speeds.as_slice(),
        (moving.command.currents * 1e3).as_slice()
    );
    write_state(&moving);

    let mut group = c.benchmark_group("plant");
    let input = Input::new(moving.command.currents);
    let state = moving.state;
    group.bench_function("derivative", |b| {
        b.iter(|| derivative(black_box(&plant), black_box(&state), black_box(&input)))
    });
    let inputs: Vec<(State, Input)> = window.iter().map(|s| (s.state, Input::new(s.command.currents))).collect();
    let mut k = 0;
    group.bench_function("derivative_1000_states", |b| {
        b.iter(|| {
            k = (k + 1) % inputs.len();
            let (s, i) = &inputs[k];
            derivative(black_box(&plant), black_box(s), black_box(i))
        })
    });
    group.bench_function("step", |b| {
        b.iter(|| step(black_box(&plant), black_box(&state), black_box(&input), black_box(dt)))
    });

    // the controller as the loop leaves it at the sample before each window
    for (name, window, first) in [("controller", window, k1), ("controller_saturated", &startup[..], 0)] {
        let mut ctrl = controller_of(&plant);
        for s in &samples[..first] {
            ctrl.update(s.time, &s.desired, &s.measurement).expect("replay");
        }
        let span = window.len() as f64 * 1e-3;
        let (mut k, mut lap) = (0usize, 0.0);
        group.bench_function(name, |b| {
            b.iter(|| {
                let s = &window[k];
                // time moves on by one sample period across the wrap, so the force rate stays defined
                let r = ctrl.update(black_box(s.time + lap), black_box(&s.desired), black_box(&s.measurement));
                k += 1;
                if k == window.len() {
                    k = 0;
                    lap += span;
                }
                r
            })
        });
    }
    group.finish();
}

/// The t = 1 s state and its currents as JSON for the numpy comparison:
/// `<criterion home>/plant/state_1s.json`.
fn write_state(s: &Sample) {
    let home = std::env::var_os("CRITERION_HOME").map(std::path::PathBuf::from).unwrap_or_else(|| {
        std::env::var_os("CARGO_TARGET_DIR").map_or_else(|| "target".into(), std::path::PathBuf::from).join("criterion")
    });
    let dir = home.join("plant");
    let pose: &Pose = &s.state.pose;
    let json = serde_json::json!({
        "preset": "davliakos2008",
        "time_s": s.time,
        "position_m": pose.position.as_slice(),
        "quaternion_wxyz": pose.quaternion_wxyz(),
        "twist": s.state.twist.to_vec6().as_slice(),
        "pressures_pa": s.state.pressures,
        "currents_a": s.command.currents.as_slice(),
    });
    let written =
        std::fs::create_dir_all(&dir).and_then(|()| std::fs::write(dir.join("state_1s.json"), json.to_string()));
    if let Err(e) = written {
        eprintln!("could not write {}: {e}", dir.join("state_1s.json").display());
    }
}

criterion_group!(benches, plant_benches);
criterion_main!(benches);
