//! Plant benchmarks on the `davliakos2008` hydraulic plant:
//! the right-hand side `derivative`, one RK4 step at 1e-4 s, and the
//! model-based controller update (OEJF, compressible law, QP saturation).
//!
//! The states are those of the paper run (`RunConfig::default()` with the compressible law: eq. 23
//! from rest, 1 kHz controller with zero-order hold, RK4 at 1e-4 s),
//! reproduced here step by step and checked against `simulate`:
//!
//! - `derivative`, `stage_rate`, `step`: the state at t = 1 s (moving: |v| = 0.72 m/s,
//!   |ω| = 0.67 rad/s; five legs sliding at 0.28–0.66 m/s and one near rest
//!   at −4 mm/s, on the Stribeck part of the friction curve) under the
//!   currents held there;
//! - `derivative_1000_states`: cycling through the 1000 controller-sample
//!   states of t ∈ [1, 2) s with their currents (no branch history to learn);
//! - `controller`: the update on the 1000 consecutive measurements of
//!   t ∈ [1, 2) s, in order (FK warm-started from the previous sample, as in
//!   the loop; the wrap from 2 s back to 1 s costs one longer FK per lap).
//!   None of them saturates, so this is the unsaturated path;
//! - `controller_saturated`: the same on the start-up samples t ∈ [0, 0.1)
//!   s, every one of which saturates and goes through the allocation QP
//!   (the active-set method);
//! - `plant_parts/*`: the stages of `derivative` and of the RK4 step one by
//!   one, through their public functions, at the t = 1 s state.
//!
//! The bench writes the t = 1 s state to
//! `target/criterion/plant/state_1s.json` for `benches/compare/plant_numpy.py`.
//!
//! Run: `cargo bench --bench plant -- --warm-up-time 1 --measurement-time 3`

use criterion::measurement::{Measurement as Clocks, ValueFormatter, WallTime};
use criterion::{Criterion, criterion_group, criterion_main};
use std::hint::black_box;
use std::time::{Duration, Instant};
use stewart::core::control::{
    Command, Controller, ControllerModel, Measurement, Mismatch, ModelBasedController, ModelBasedOptions,
};
use stewart::core::dynamics::platform_acceleration;
use stewart::core::plant::{Input, Plant, StageRate, State, StateRate, derivative, stage_rate};
use stewart::core::trajectory::{DesiredMotion, Trajectory};
use stewart::core::{Pose, inverse_kinematics};
use stewart::sim::config::{LawName, RunConfig};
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
    let model = ControllerModel::from_plant(plant, Mismatch::NONE).expect("servovalve plant");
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

fn plant_benches<M: Clocks>(c: &mut Criterion<M>) {
    // the compressible law, as the figures of BENCHMARKS.md were measured
    let config = RunConfig { law: LawName::Compressible, ..RunConfig::default() };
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
    // the rates stay in place (black_box of a reference): returning the
    // 1 KB StateRate by value would time criterion's copy of it as well
    group.bench_function("derivative", |b| {
        b.iter(|| {
            let r = derivative(black_box(&plant), black_box(&state), black_box(&input));
            black_box(&r);
        })
    });
    group.bench_function("stage_rate", |b| {
        b.iter(|| {
            let r = stage_rate(black_box(&plant), black_box(&state), black_box(&input));
            black_box(&r);
        })
    });
    let inputs: Vec<(State, Input)> = window.iter().map(|s| (s.state, Input::new(s.command.currents))).collect();
    let mut k = 0;
    group.bench_function("derivative_1000_states", |b| {
        b.iter(|| {
            k = (k + 1) % inputs.len();
            let (s, i) = &inputs[k];
            let r = derivative(black_box(&plant), black_box(s), black_box(i));
            black_box(&r);
        })
    });
    group.bench_function("step", |b| {
        b.iter(|| {
            let s = step(black_box(&plant), black_box(&state), black_box(&input), black_box(dt));
            black_box(&s);
        })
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
    parts(c, &plant, &state, &input, dt);
}

/// The stages of `derivative` and of the RK4 step one by one, through their
/// public functions, at the same state: where the time goes (each part
/// loops over the six legs where the plant does).
fn parts<M: Clocks>(c: &mut Criterion<M>, plant: &Plant, state: &State, input: &Input, dt: f64) {
    let g = plant.geometry();
    let cyl = *plant.cylinder();
    let valve = *plant.valve();
    let supply = *plant.supply();
    let friction = *plant.friction();
    let rate = derivative(plant, state, input);
    let legs = inverse_kinematics(g, &state.pose);
    let speeds = legs.rates(&state.twist);
    let mut group = c.benchmark_group("plant_parts");
    group.bench_function("ik", |b| b.iter(|| inverse_kinematics(black_box(g), black_box(&state.pose))));
    group.bench_function("leg_rates", |b| b.iter(|| black_box(&legs).rates(black_box(&state.twist))));
    group.bench_function("bridge_chambers_6", |b| {
        b.iter(|| {
            let (legs, speeds, s) = (black_box(&legs), black_box(&speeds), black_box(state));
            let mut out = [[0.0; 2]; 6];
            for i in 0..6 {
                let (p1, p2) = (s.pressures[i][0], s.pressures[i][1]);
                let f = valve.flows(valve.applied(input.commands[i]), p1, p2, &supply, supply.pressure);
                let x = legs.lengths[i] - g.min_length();
                let [a, b] = cyl.pressure_rates(p1, p2, x, speeds[i], f.cap_in, f.rod_out).pressure_rates;
                out[i] = [a + f.loss, b + f.supply];
            }
            out
        })
    });
    group.bench_function("friction_stops_6", |b| {
        b.iter(|| {
            let (legs, speeds) = (black_box(&legs), black_box(&speeds));
            let mut out = [0.0; 6];
            for i in 0..6 {
                let x = legs.lengths[i] - g.min_length();
                out[i] = friction.force(speeds[i]) - cyl.end_stop_force(x, speeds[i]);
            }
            out
        })
    });
    group.bench_function("wrench_newton_euler", |b| {
        b.iter(|| {
            let w = black_box(&legs).wrench(black_box(&rate.leg_forces));
            platform_acceleration(plant.body(), black_box(&state.pose), black_box(&state.twist), &w)
        })
    });
    group.bench_function("state_advanced", |b| {
        b.iter(|| {
            let s = black_box(state).advanced(black_box(&rate), black_box(0.5 * dt));
            black_box(&s);
        })
    });
    group.bench_function("rk4_mean", |b| {
        b.iter(|| {
            let r = StateRate::rk4_mean(black_box(&rate), black_box(&rate), black_box(&rate), black_box(&rate));
            black_box(&r);
        })
    });
    // the lean step's bookkeeping: the plant's integrated quantities only
    let (stage, used) = (rate.stage(), plant.optional_states());
    group.bench_function("stage_advanced", |b| {
        b.iter(|| {
            let s = black_box(state).advanced_stage(black_box(&stage), black_box(0.5 * dt), used);
            black_box(&s);
        })
    });
    group.bench_function("stage_rk4_mean", |b| {
        b.iter(|| {
            let (k, u) = (black_box(&stage), black_box(used));
            let r = StageRate::rk4_mean(k, k, k, k, u);
            black_box(&r);
        })
    });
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

/// The machine's floating-point rates, for the floor of the derivative
/// (BENCHMARKS.md, "Limit"): each iteration runs `MACHINE_ROUNDS` rounds of
/// eight independent chains (so throughput, not latency, bounds it) of one
/// operation, scalar (`*_sd`) or on SSE2's two lanes (`*_pd`, what the
/// release build may use without `target-cpu`): `mul_add` is a multiply and
/// an add (2 flops per lane), `sqrt` and `div` one root or quotient per
/// lane. Time per iteration / (8 · MACHINE_ROUNDS · lanes) is the cost of one
/// lane's operation.
#[cfg(target_arch = "x86_64")]
fn machine<M: Clocks>(c: &mut Criterion<M>) {
    use std::arch::x86_64::*;
    let mut group = c.benchmark_group("machine");
    macro_rules! rate {
        ($name:literal, $set:ident, $op:expr) => {
            group.bench_function($name, |b| {
                b.iter(|| {
                    // SAFETY: SSE2 is part of x86_64, so every x86_64 CPU has these instructions
                    unsafe {
                        let x = $set(black_box(1.000_000_1));
                        let y = $set(black_box(0.999_999_9));
                        // eight chains in eight named registers (an array
                        // of them is kept in memory, timing its loads)
                        let (mut a0, mut a1, mut a2, mut a3) = black_box(($set(1.5), $set(1.6), $set(1.7), $set(1.8)));
                        let (mut a4, mut a5, mut a6, mut a7) = black_box(($set(1.9), $set(2.0), $set(2.1), $set(2.2)));
                        for _ in 0..MACHINE_ROUNDS {
                            a0 = $op(a0, x, y);
                            a1 = $op(a1, x, y);
                            a2 = $op(a2, x, y);
                            a3 = $op(a3, x, y);
                            a4 = $op(a4, x, y);
                            a5 = $op(a5, x, y);
                            a6 = $op(a6, x, y);
                            a7 = $op(a7, x, y);
                        }
                        black_box((a0, a1, a2, a3, a4, a5, a6, a7))
                    }
                })
            });
        };
    }
    rate!("mul_add_sd", _mm_set_sd, |v, x, y| _mm_add_sd(_mm_mul_sd(v, x), y));
    rate!("mul_add_pd", _mm_set1_pd, |v, x, y| _mm_add_pd(_mm_mul_pd(v, x), y));
    rate!("sqrt_sd", _mm_set_sd, |v, _x, y| _mm_sqrt_sd(y, _mm_add_sd(v, y)));
    rate!("sqrt_pd", _mm_set1_pd, |v, _x, y| _mm_sqrt_pd(_mm_add_pd(v, y)));
    rate!("div_sd", _mm_set_sd, |v, x, _y| _mm_div_sd(x, v));
    rate!("div_pd", _mm_set1_pd, |v, x, _y| _mm_div_pd(x, v));
    group.finish();
}

#[cfg(not(target_arch = "x86_64"))]
fn machine<M: Clocks>(_: &mut Criterion<M>) {}

/// Rounds of the `machine` loops per iteration.
const MACHINE_ROUNDS: usize = 1000;

/// The bench's clock: wall time, or with `STEWART_BENCH_CLOCK=thread-cpu`
/// the CPU time of the benchmarking thread (Linux), which leaves out the
/// time the thread waits for a CPU on a machine shared with other work.
struct Clock {
    thread_cpu: bool,
    /// lends its formatter
    wall: WallTime,
}

#[repr(C)]
struct Timespec {
    tv_sec: i64,
    tv_nsec: i64,
}

unsafe extern "C" {
    fn clock_gettime(clock: i32, tp: *mut Timespec) -> i32;
}

/// `CLOCK_THREAD_CPUTIME_ID` of Linux
const THREAD_CPUTIME: i32 = 3;

fn thread_cpu_time() -> Duration {
    let mut t = Timespec { tv_sec: 0, tv_nsec: 0 };
    // SAFETY: `t` is a valid timespec for the call to fill in
    let rc = unsafe { clock_gettime(THREAD_CPUTIME, &mut t) };
    assert_eq!(rc, 0, "clock_gettime(CLOCK_THREAD_CPUTIME_ID) failed");
    Duration::new(t.tv_sec as u64, t.tv_nsec as u32)
}

impl Clocks for Clock {
    type Intermediate = (Instant, Duration);
    type Value = Duration;
    fn start(&self) -> Self::Intermediate {
        if self.thread_cpu { (Instant::now(), thread_cpu_time()) } else { (Instant::now(), Duration::ZERO) }
    }
    fn end(&self, (wall, cpu): Self::Intermediate) -> Duration {
        if self.thread_cpu { thread_cpu_time() - cpu } else { wall.elapsed() }
    }
    fn add(&self, a: &Duration, b: &Duration) -> Duration {
        *a + *b
    }
    fn zero(&self) -> Duration {
        Duration::ZERO
    }
    fn to_f64(&self, v: &Duration) -> f64 {
        v.as_nanos() as f64
    }
    fn formatter(&self) -> &dyn ValueFormatter {
        self.wall.formatter()
    }
}

fn config() -> Criterion<Clock> {
    let thread_cpu = match std::env::var("STEWART_BENCH_CLOCK").as_deref() {
        Ok("thread-cpu") if cfg!(target_os = "linux") => true,
        Ok("wall") | Err(_) => false,
        Ok(other) => panic!("STEWART_BENCH_CLOCK is {other:?}; use wall or thread-cpu (Linux)"),
    };
    Criterion::default().with_measurement(Clock { thread_cpu, wall: WallTime })
}

criterion_group! {
    name = benches;
    config = config();
    targets = plant_benches, machine
}
criterion_main!(benches);
