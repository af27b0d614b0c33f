//! Many runs at once: a queue of built setups shared by a few threads.
//!
//! [`run_many`] keeps the order of its jobs: result `k` belongs to job `k`,
//! a failed or panicking run leaves its error in its place and costs no
//! other run. Storing true in `cancel` stops every run within 16 RK4 steps
//! (they end as `SimulationError::Interrupted`). Each run keeps its records
//! as its setup's options say (`SimOptions::keep_records`).

use crate::config::{RunConfig, Setup};
use crate::live::LiveServer;
use crate::run::{Failure, Outcome, run_setup_live};
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::sync::Mutex;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::time::Duration;

/// One run of a batch: its options and the setup built from them (the
/// caller may have replaced the controller or the trajectory).
pub struct Job {
    pub config: RunConfig,
    pub setup: Setup,
}

/// Why a run of a batch has no outcome.
#[derive(Debug)]
pub enum BatchError {
    /// the run stopped early
    Failed(Failure),
    /// the run panicked (a bug); the panic's message
    Panicked(String),
}

impl std::fmt::Display for BatchError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            BatchError::Failed(e) => e.fmt(f),
            BatchError::Panicked(m) => write!(f, "the run panicked: {m}"),
        }
    }
}

/// Run one job without an MCAP file (served by `live` when given), a panic
/// caught as [`BatchError::Panicked`].
pub fn run_job(
    job: Job,
    live: Option<&mut LiveServer>,
    cancel: &AtomicBool,
    progress: &mut dyn FnMut(f64),
) -> Result<Outcome, BatchError> {
    let Job { config, setup } = job;
    match catch_unwind(AssertUnwindSafe(|| run_setup_live(&config, setup, None, live, Some(cancel), progress))) {
        Ok(result) => result.map_err(BatchError::Failed),
        Err(panic) => Err(BatchError::Panicked(panic_text(panic))),
    }
}

fn panic_text(p: Box<dyn std::any::Any + Send>) -> String {
    p.downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| p.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "panic".into())
}

/// How often the calling thread calls `watch` while the workers run.
pub const WATCH_EVERY: Duration = stewart_core::cancel::POLL_EVERY;

/// Run `jobs` on at most `threads` threads (at least one, at most one per
/// job), in order of the queue. The calling thread calls `watch` every
/// [`WATCH_EVERY`] and whenever a job ends, until all are done (e.g. to
/// poll for Ctrl-C and set `cancel`, or to advance a progress bar), and once
/// more after the last job has ended; it returns as soon as the last job ends. Returns one result per job, in the order of `jobs`.
pub fn run_many(
    jobs: Vec<Job>,
    threads: usize,
    cancel: &AtomicBool,
    watch: &mut dyn FnMut(),
) -> Vec<Result<Outcome, BatchError>> {
    run_many_watched(jobs, threads, cancel, &mut |_| watch())
}

/// [`run_many`], telling `watch` how many jobs have finished so far (for a
/// progress bar): runs that ended, failed or not, but not those that the
/// cancel flag stopped.
pub fn run_many_watched(
    jobs: Vec<Job>,
    threads: usize,
    cancel: &AtomicBool,
    watch: &mut dyn FnMut(usize),
) -> Vec<Result<Outcome, BatchError>> {
    let n = jobs.len();
    let queue: Vec<Mutex<Option<Job>>> = jobs.into_iter().map(|j| Mutex::new(Some(j))).collect();
    let results: Vec<Mutex<Option<Result<Outcome, BatchError>>>> = (0..n).map(|_| Mutex::new(None)).collect();
    let workers = threads.min(n).max(1);
    let next = AtomicUsize::new(0);
    let finished = AtomicUsize::new(0);
    let finished_jobs = AtomicUsize::new(0);
    // the workers wake the watching thread when a job ends, so that the
    // batch ends with its last job rather than at the next watch tick
    let watcher = std::thread::current();
    std::thread::scope(|scope| {
        for _ in 0..workers {
            scope.spawn(|| {
                loop {
                    let k = next.fetch_add(1, Ordering::SeqCst);
                    if k >= n {
                        break;
                    }
                    let job = queue[k].lock().ok().and_then(|mut g| g.take());
                    if let Some(job) = job {
                        let ended = run_job(job, None, cancel, &mut |_| {});
                        let stopped = matches!(&ended, Err(BatchError::Failed(f))
                            if matches!(f.error, crate::simulate::SimulationError::Interrupted { .. }));
                        if let Ok(mut slot) = results[k].lock() {
                            *slot = Some(ended);
                        }
                        if !stopped {
                            finished_jobs.fetch_add(1, Ordering::SeqCst);
                        }
                        watcher.unpark();
                    }
                }
                finished.fetch_add(1, Ordering::SeqCst);
                watcher.unpark();
            });
        }
        while finished.load(Ordering::SeqCst) < workers {
            // woken early by an ended job (or spuriously): the loop checks again
            std::thread::park_timeout(WATCH_EVERY);
            watch(finished_jobs.load(Ordering::SeqCst));
        }
    });
    // the last jobs may end between a watch and the loop's check: the
    // watcher sees the final count once more, so a progress bar ends full
    watch(finished_jobs.load(Ordering::SeqCst));
    results
        .into_iter()
        .enumerate()
        .map(|(k, slot)| {
            let ended = slot.into_inner().ok().flatten();
            ended.unwrap_or_else(|| Err(BatchError::Panicked(format!("run {k} produced no result"))))
        })
        .collect()
}

/// The number of threads to use when the caller does not say: one per CPU.
pub fn default_threads() -> usize {
    std::thread::available_parallelism().map_or(1, |p| p.get())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::simulate::SimulationError;

    fn job(config: RunConfig) -> Job {
        let setup = config.build().unwrap();
        Job { config, setup }
    }

    fn short(duration: f64) -> RunConfig {
        RunConfig { duration, record_rate: 100.0, ..RunConfig::default() }
    }

    #[test]
    fn keeps_the_order_and_each_result_in_its_place() {
        let durations = [0.05, 0.02, 0.04];
        let mut jobs: Vec<Job> = durations.iter().map(|&d| job(short(d))).collect();
        // a divergent controller in the middle: huge sensor noise makes FK fail
        jobs.insert(1, job(RunConfig { length_noise: 0.5, ..short(0.05) }));
        let cancel = AtomicBool::new(false);
        let out = run_many(jobs, 2, &cancel, &mut || {});
        assert_eq!(out.len(), 4);
        assert!(matches!(&out[1], Err(BatchError::Failed(f)) if matches!(f.error, SimulationError::Control { .. })));
        let got: Vec<f64> = [0, 2, 3].iter().map(|&k| out[k].as_ref().unwrap().run.duration).collect();
        assert_eq!(got, durations);
    }

    /// However the last jobs' ends fall against the watcher's wake-ups, its
    /// last call sees every job finished (a progress bar ends full).
    #[test]
    fn the_watcher_last_sees_every_job_ended() {
        for threads in [1, 2, 4] {
            for _ in 0..20 {
                let jobs: Vec<Job> = (0..4).map(|_| job(short(0.001))).collect();
                let mut seen = Vec::new();
                // a slow watcher (as a Python progress bar is) widens the window
                run_many_watched(jobs, threads, &AtomicBool::new(false), &mut |n| {
                    seen.push(n);
                    std::thread::sleep(Duration::from_millis(3));
                });
                assert_eq!(seen.last(), Some(&4), "{threads} threads: {seen:?}");
            }
        }
    }

    #[test]
    fn cancel_stops_every_run() {
        let jobs: Vec<Job> = (0..3).map(|_| job(short(1000.0))).collect();
        let cancel = AtomicBool::new(false);
        let mut seen = Vec::new();
        let out = run_many_watched(jobs, 2, &cancel, &mut |n| {
            seen.push(n);
            if seen.len() == 3 {
                cancel.store(true, Ordering::Relaxed);
            }
        });
        assert_eq!(out.len(), 3);
        // a progress bar does not count the stopped runs as done
        assert_eq!(seen.last(), Some(&0), "{seen:?}");
        for r in out {
            assert!(
                matches!(&r, Err(BatchError::Failed(f)) if matches!(f.error, SimulationError::Interrupted { .. })),
                "{:?}",
                r.err()
            );
        }
    }

    #[test]
    fn no_jobs_no_results() {
        assert!(run_many(Vec::new(), 4, &AtomicBool::new(false), &mut || {}).is_empty());
    }
}
