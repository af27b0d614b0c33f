//! Long and fine runs: memory that does not grow with the duration, step
//! counts refused up front, interrupts on a wall-time budget, metrics
//! accumulated record by record, non-finite commands refused.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};
use stewart_core::control::{Command, ControlError, Controller, Measurement};
use stewart_core::math::Vec6;
use stewart_core::plant::Plant;
use stewart_core::trajectory::{DesiredMotion, Trajectory};
use stewart_sim::batch::{BatchError, Job, run_many};
use stewart_sim::config::{ControllerName, RunConfig};
use stewart_sim::metrics::Metrics;
use stewart_sim::run::{run_config, run_setup};
use stewart_sim::{ControlRate, Run, SimOptions, SimulationError, simulate, simulate_with};

/// Counts the bytes live on this thread and their peak.
struct Tracking;

thread_local! {
    static LIVE: Cell<isize> = const { Cell::new(0) };
    static PEAK: Cell<isize> = const { Cell::new(0) };
}

fn track(delta: isize) {
    let _ = LIVE.try_with(|live| {
        live.set(live.get() + delta);
        let _ = PEAK.try_with(|peak| peak.set(peak.get().max(live.get())));
    });
}

unsafe impl GlobalAlloc for Tracking {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        track(layout.size() as isize);
        unsafe { System.alloc(layout) }
    }
    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        track(layout.size() as isize);
        unsafe { System.alloc_zeroed(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        track(-(layout.size() as isize));
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        track(new_size as isize - layout.size() as isize);
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static TRACKING: Tracking = Tracking;

/// The largest number of bytes live on this thread while `f` ran, above
/// those live when it started, and its result.
fn peak_bytes_in<T>(f: impl FnOnce() -> T) -> (isize, T) {
    let base = LIVE.with(|l| l.get());
    PEAK.with(|p| p.set(base));
    let out = f();
    (PEAK.with(|p| p.get()) - base, out)
}

/// The metrics as `Metrics::of` computed them before they were streamed:
/// every series collected, then reduced. The independent check.
fn batch_metrics(run: &Run, transient: f64) -> Metrics {
    fn rms(v: &[f64]) -> f64 {
        if v.is_empty() { 0.0 } else { (v.iter().map(|x| x * x).sum::<f64>() / v.len() as f64).sqrt() }
    }
    fn max(v: impl Iterator<Item = f64>) -> f64 {
        v.fold(0.0, f64::max)
    }
    fn window(v: &[f64], f: impl Fn(&[f64]) -> f64) -> f64 {
        if v.is_empty() { f64::NAN } else { f(v) }
    }
    let r = &run.records;
    let times: Vec<f64> = r.iter().map(|x| x.time).collect();
    let ep: Vec<f64> = r.iter().map(|x| x.position_error.norm()).collect();
    let eo: Vec<f64> = r.iter().map(|x| x.orientation_error.norm()).collect();
    let ep_est: Vec<f64> = r.iter().map(|x| x.estimated_position_error.norm()).collect();
    let eo_est: Vec<f64> = r.iter().map(|x| x.estimated_orientation_error.norm()).collect();
    let after = r.iter().position(|x| x.time >= transient).unwrap_or(r.len());
    let settling = match (
        stewart_sim::metrics::settling_time(&times, &ep, 0.05),
        stewart_sim::metrics::settling_time(&times, &eo, 0.05),
    ) {
        (Some(a), Some(b)) => Some(a.max(b)),
        _ => None,
    };
    let peak_flow = max(r.iter().map(|x| x.supply_flow.abs()));
    Metrics {
        rms_position_error_m: rms(&ep),
        max_position_error_m: max(ep.iter().copied()),
        rms_orientation_error_rad: rms(&eo),
        max_orientation_error_rad: max(eo.iter().copied()),
        transient_s: transient,
        rms_position_error_after_transient_m: window(&ep[after..], rms),
        max_position_error_after_transient_m: window(&ep[after..], |v| max(v.iter().copied())),
        rms_orientation_error_after_transient_rad: window(&eo[after..], rms),
        max_orientation_error_after_transient_rad: window(&eo[after..], |v| max(v.iter().copied())),
        rms_estimated_position_error_m: rms(&ep_est),
        max_estimated_position_error_m: max(ep_est.iter().copied()),
        rms_estimated_orientation_error_rad: rms(&eo_est),
        max_estimated_orientation_error_rad: max(eo_est.iter().copied()),
        rms_estimated_position_error_after_transient_m: window(&ep_est[after..], rms),
        max_estimated_position_error_after_transient_m: window(&ep_est[after..], |v| max(v.iter().copied())),
        rms_estimated_orientation_error_after_transient_rad: window(&eo_est[after..], rms),
        max_estimated_orientation_error_after_transient_rad: window(&eo_est[after..], |v| max(v.iter().copied())),
        settling_time_s: settling,
        peak_current_a: max(r.iter().flat_map(|x| x.currents.iter().map(|c| c.abs()))),
        peak_leg_force_n: max(r.iter().flat_map(|x| x.leg_forces.iter().map(|c| c.abs()))),
        peak_supply_flow_m3s: peak_flow,
        peak_supply_flow_lpm: peak_flow * 60e3,
        peak_power_w: max(r.iter().map(|x| x.power.abs())),
        mean_power_w: if r.is_empty() { 0.0 } else { r.iter().map(|x| x.power).sum::<f64>() / r.len() as f64 },
        energy_j: run.energy_in,
        saturated_time_s: r.windows(2).filter(|w| w[0].saturated).fold(0.0, |sum, w| sum + (w[1].time - w[0].time)),
        wall_time_s: run.wall_time,
        real_time_factor: if run.wall_time > 0.0 { run.duration / run.wall_time } else { f64::INFINITY },
        plant_time_fraction: if run.wall_time > 0.0 { run.plant_time / run.wall_time } else { 0.0 },
        duration_s: run.duration,
        steps: run.steps,
        rejected_steps: run.rejected_steps,
        derivative_evaluations: run.evaluations,
        record_rate_hz: run.record_rate,
        control_rate_hz: run.control_rate,
    }
}

/// The metrics without the wall-clock figures, in a form whose equality is
/// bit for bit (Debug prints each f64 exactly, and tells −0 from +0).
fn exact(m: &Metrics) -> String {
    let m = Metrics { wall_time_s: 0.0, real_time_factor: 0.0, plant_time_fraction: 0.0, ..m.clone() };
    format!("{m:?}")
}

fn configs() -> Vec<RunConfig> {
    let short = |f: fn(&mut RunConfig)| {
        let mut c = RunConfig { duration: 1.5, ..RunConfig::default() };
        f(&mut c);
        c
    };
    vec![
        // the reference run itself
        RunConfig::default(),
        short(|c| c.scenario = "step".into()),
        short(|c| c.controller = ControllerName::Pid),
        short(|c| {
            c.scenario = "sine".into();
            c.axis = "roll".into();
            c.length_noise = 1e-5;
            c.record_rate = 1000.0;
        }),
        short(|c| {
            c.preset = "bose".into();
            c.controller = ControllerName::Pid;
            c.transient = 2.0; // longer than the run: the window is empty
        }),
    ]
}

#[test]
fn streamed_metrics_are_those_of_all_records_at_once_bit_for_bit() {
    for config in configs() {
        let outcome = run_config(&config, None, None, &mut |_| {}).unwrap();
        assert!(outcome.run.records.len() > 100);
        let want = batch_metrics(&outcome.run, config.transient);
        assert_eq!(exact(&outcome.metrics), exact(&want), "{config:?}");
        assert_eq!(exact(&Metrics::of(&outcome.run, config.transient)), exact(&want));
    }
}

#[test]
fn a_run_that_keeps_no_records_has_the_same_metrics() {
    let config = RunConfig { duration: 2.0, ..RunConfig::default() };
    let kept = run_config(&config, None, None, &mut |_| {}).unwrap();
    let mut setup = config.build().unwrap();
    setup.options.keep_records = false;
    let streamed = run_setup(&config, setup, None, None, &mut |_| {}).map_err(|f| f.error).unwrap();
    assert!(streamed.run.records.is_empty());
    assert_eq!(exact(&streamed.metrics), exact(&kept.metrics));
    assert_eq!(streamed.run.final_state, kept.run.final_state);
}

#[test]
fn memory_does_not_grow_with_the_duration_without_records() {
    let peak = |duration: f64| {
        let config = RunConfig { duration, record_rate: 2000.0, ..RunConfig::default() };
        let mut setup = config.build().unwrap();
        setup.options.keep_records = false;
        let (bytes, outcome) = peak_bytes_in(|| run_setup(&config, setup, None, None, &mut |_| {}).ok().unwrap());
        assert_eq!(outcome.run.duration, duration);
        bytes
    };
    // the settling time's candidates grow while the start's error decays
    // (a few hundred, 16 B each, until about 3 s in this run), then no more
    let (short, long) = (peak(4.0), peak(8.0));
    // kept, the 8 s run's 16001 records alone would be 9.2 MB
    eprintln!("peak heap above the start: {short} B over 4 s, {long} B over 8 s");
    assert!(long < 64 * 1024, "{long} B");
    assert!(long <= short + 1024, "{short} B over 4 s, {long} B over 8 s");
}

#[test]
fn a_very_long_run_reserves_no_records_up_front() {
    // 1e6 s at 500 Hz would be 5e8 records (312 GB); interrupted at once
    let plant = Plant::davliakos2008();
    let config = RunConfig { duration: 1e6, ..RunConfig::default() };
    let mut setup = config.build().unwrap();
    let cancel = AtomicBool::new(true);
    let (bytes, ended) = peak_bytes_in(|| {
        simulate_with(
            &plant,
            setup.controller.as_mut(),
            &setup.trajectory,
            setup.initial,
            &setup.options,
            Some(&cancel),
            &mut |_| {},
            &mut |_| Ok(()),
        )
    });
    assert!(matches!(ended, Err(SimulationError::Interrupted { time: 0.0 })), "{ended:?}");
    assert!(bytes < 8 << 20, "{bytes} B reserved");
}

fn refusal(options: SimOptions) -> String {
    let plant = Plant::davliakos2008();
    match options.validate(&plant) {
        Err(e) => e.to_string(),
        Ok(()) => panic!("accepted: {options:?}"),
    }
}

#[test]
fn absurd_step_counts_are_refused_up_front_with_the_count() {
    let e = refusal(SimOptions { dt: 1e-300, ..SimOptions::default() });
    assert!(e.contains("dt") && e.contains("1e-300") && e.contains("duration 10 s"), "{e}");
    assert!(e.contains("1.000e301 RK4 steps") && e.contains("1e10"), "{e}");
    let e = refusal(SimOptions { duration: 1e7, ..SimOptions::default() });
    assert!(e.contains("1.000e11 RK4 steps"), "{e}");
    // the limit itself is accepted
    let plant = Plant::davliakos2008();
    SimOptions { duration: 1e6, ..SimOptions::default() }.validate(&plant).unwrap();
}

#[test]
fn a_duration_between_steps_and_a_record_rate_above_the_step_rate_are_refused() {
    let e = refusal(SimOptions { duration: 1.5e-4, ..SimOptions::default() });
    assert!(e.starts_with("duration = 0.00015") || e.contains("duration"), "{e}");
    assert!(e.contains("1.5 steps of dt = 0.0001 s") && e.contains("whole number"), "{e}");
    let e = refusal(SimOptions { record_rate: 1e5, ..SimOptions::default() });
    assert!(e.contains("record_rate") && e.contains("1/dt = 10000 Hz"), "{e}");
    // decimal durations whose quotient by dt is off by a rounding error are whole
    let plant = Plant::davliakos2008();
    for (duration, dt) in [(0.3, 1e-4), (0.05, 1e-4), (10.0, 1e-4), (0.7, 1e-5), (123.456, 1e-4)] {
        let options = SimOptions { duration, dt, record_rate: 1.0 / dt, ..SimOptions::default() };
        options.validate(&plant).unwrap_or_else(|e| panic!("{duration} s at {dt} s: {e}"));
    }
}

#[test]
fn the_record_count_is_that_of_the_run() {
    let plant = Plant::davliakos2008().ideal();
    let (initial, _) = plant.equilibrium(plant.geometry().neutral()).unwrap();
    for (duration, record_rate) in [(0.05, 500.0), (0.0503, 500.0), (0.01, 10_000.0), (0.05, 1.0), (0.0007, 3000.0)] {
        let options = SimOptions { duration, record_rate, ..SimOptions::default() };
        let mut c = Hold(Vec6::zeros(), None);
        let run = simulate(&plant, &mut c, &Trajectory::Hold(initial.pose), initial, &options).unwrap();
        assert_eq!(options.record_count(), run.records.len() as u64, "{duration} s at {record_rate} Hz");
    }
}

/// Holds `currents`; from `nan_from` [s] on, leg 3's command is NaN.
struct Hold(Vec6, Option<f64>);

impl Controller for Hold {
    fn update(&mut self, t: f64, desired: &DesiredMotion, _: &Measurement) -> Result<Command, ControlError> {
        let mut currents = self.0;
        if self.1.is_some_and(|from| t >= from) {
            currents[2] = f64::NAN;
        }
        Ok(Command { currents, forces: Vec6::repeat(f64::NAN), saturated: false, pose: desired.pose })
    }
}

#[test]
fn a_non_finite_valve_command_stops_the_run_naming_the_leg() {
    let plant = Plant::davliakos2008();
    let (initial, holding) = plant.equilibrium(plant.geometry().neutral()).unwrap();
    for control_rate in [ControlRate::Hz(1000.0), ControlRate::Continuous] {
        let options = SimOptions { duration: 0.1, control_rate, ..SimOptions::default() };
        let mut c = Hold(holding, Some(0.02));
        let err = simulate(&plant, &mut c, &Trajectory::Hold(initial.pose), initial, &options).unwrap_err();
        let SimulationError::Control { time, .. } = &err else { panic!("{err:?}") };
        assert!((time - 0.02).abs() < 1e-3 + options.dt, "{time}");
        let text = err.to_string();
        assert!(text.contains("valve command of L3 is NaN"), "{text}");
    }
}

/// Run `work`, store true in `cancel` after `after`, and return how long
/// the work took to end once it was stored, and its result.
fn latency<T: Send>(cancel: &AtomicBool, after: Duration, work: impl FnOnce() -> T + Send) -> (Duration, T) {
    std::thread::scope(|s| {
        let worker = s.spawn(move || {
            let out = work();
            (Instant::now(), out)
        });
        std::thread::sleep(after);
        let stored = Instant::now();
        cancel.store(true, Ordering::Relaxed);
        let (ended, out) = worker.join().unwrap();
        (ended.saturating_duration_since(stored), out)
    })
}

/// A fine step and a slow record rate: before the wall-time budget, the
/// run looked at `cancel` once per record, 10⁷ steps (minutes) apart.
fn fine() -> RunConfig {
    RunConfig { dt: 1e-7, duration: 100.0, record_rate: 1.0, ..RunConfig::default() }
}

// The bounds below are generous (the figure is 100 ms): a debug
// build on a machine shared by several builds can lose a core for a while.
const GENEROUS: Duration = Duration::from_millis(1000);

#[test]
fn cancel_stops_a_fine_run_within_its_wall_time_budget() {
    let config = fine();
    let mut setup = config.build().unwrap();
    let cancel = AtomicBool::new(false);
    let mut calls = Vec::new();
    let (took, ended) = latency(&cancel, Duration::from_millis(300), || {
        simulate_with(
            &setup.plant,
            setup.controller.as_mut(),
            &setup.trajectory,
            setup.initial,
            &setup.options,
            Some(&cancel),
            &mut |t| calls.push((Instant::now(), t)),
            &mut |_| Ok(()),
        )
    });
    eprintln!("stopped {took:?} after cancel; progress called {} times", calls.len());
    assert!(matches!(ended, Err(SimulationError::Interrupted { .. })), "{ended:?}");
    assert!(took < GENEROUS, "took {took:?}");
    // progress came on the wall-time budget, though no record was made after t = 0
    assert!(calls.len() >= 5, "{} calls", calls.len());
}

#[test]
fn cancel_stops_every_run_of_a_batch_promptly() {
    let jobs: Vec<Job> = (0..3).map(|_| fine()).map(|config| Job { setup: config.build().unwrap(), config }).collect();
    let cancel = AtomicBool::new(false);
    let (took, out) = latency(&cancel, Duration::from_millis(300), || run_many(jobs, 2, &cancel, &mut || {}));
    eprintln!("batch stopped {took:?} after cancel");
    assert!(took < GENEROUS, "took {took:?}");
    for r in out {
        assert!(
            matches!(&r, Err(BatchError::Failed(f)) if matches!(f.error, SimulationError::Interrupted { .. })),
            "{:?}",
            r.err()
        );
    }
}

#[test]
fn rates_rounded_to_whole_steps_are_reported_as_realised() {
    let config = RunConfig { duration: 0.01, control_rate: "300".into(), record_rate: 300.0, ..RunConfig::default() };
    let out = run_config(&config, None, None, &mut |_| {}).expect("a valid run");
    // 1/300 s is 33.3 steps of 1e-4 s: the run uses 33, so 303.03 Hz
    let realised = 1.0 / (33.0 * 1e-4);
    assert_eq!((out.metrics.control_rate_hz, out.metrics.record_rate_hz), (Some(realised), realised));
    let r = &out.run.records;
    assert!((r[1].time - r[0].time - 33e-4).abs() < 1e-15, "{} s apart", r[1].time - r[0].time);
    let continuous = RunConfig { control_rate: "continuous".into(), ..config };
    let out = run_config(&continuous, None, None, &mut |_| {}).expect("a valid run");
    assert_eq!(out.metrics.control_rate_hz, None);
}
