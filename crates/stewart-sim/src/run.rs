//! One configured run end to end: build, simulate, write MCAP, summarise.

use crate::config::{RunConfig, Setup};
use crate::live::LiveServer;
use crate::mcap_out::{Existing, McapSink, OutputError, Topics, check_output};
use crate::metrics::{Accumulator, Metrics};
use crate::simulate::{Run, SimulationError, simulate_with};
use foxglove::Context;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::AtomicBool;
use std::time::Instant;
use stewart_core::plant::Plant;

/// A value of a metadata record as plain text: text as it is (not
/// JSON-quoted), numbers, booleans, `null` and lists as JSON writes them.
fn plain(v: &serde_json::Value) -> String {
    match v {
        serde_json::Value::String(s) => s.clone(),
        other => other.to_string(),
    }
}

/// Every parameter of a run as text: the configuration and the plant's
/// parameters (SI units), plus the version.
pub fn parameter_record(config: &RunConfig, plant: &Plant) -> BTreeMap<String, String> {
    let mut m = BTreeMap::new();
    m.insert("version".into(), env!("CARGO_PKG_VERSION").into());
    if let Ok(serde_json::Value::Object(cfg)) = serde_json::to_value(config) {
        for (k, v) in cfg {
            m.insert(format!("config.{k}"), plain(&v));
        }
    }
    for (k, v) in plant.parameters() {
        let text = if v.len() == 1 { format!("{:e}", v[0]) } else { format!("{v:?}") };
        m.insert(format!("plant.{k}"), text);
    }
    m
}

/// The `summary` metadata record of a complete run: its metrics as text.
/// Wall-clock figures stay out of the file, so that equal runs give equal bytes.
pub fn summary_record(metrics: &Metrics) -> BTreeMap<String, String> {
    let mut status = BTreeMap::new();
    status.insert("status".into(), "complete".into());
    if let Ok(serde_json::Value::Object(m)) = serde_json::to_value(metrics) {
        for (k, v) in m {
            if !matches!(k.as_str(), "wall_time_s" | "real_time_factor" | "plant_time_fraction") {
                status.insert(k, plain(&v));
            }
        }
    }
    status
}

/// The files a run of `config` reads, as `(what, path)`: an output must be
/// none of them.
pub fn input_files(config: &RunConfig) -> Vec<(&'static str, PathBuf)> {
    let csv = config.scenario.strip_prefix("csv:").map(|p| ("the scenario's CSV file", PathBuf::from(p)));
    csv.into_iter().collect()
}

/// Where a run writes its MCAP file, and whether it may replace a file
/// already there.
#[derive(Clone, Copy, Debug)]
pub struct Output<'a> {
    pub path: &'a Path,
    pub existing: Existing,
}

impl<'a> Output<'a> {
    /// A new file at `path`: a file already there is kept and the run refused.
    pub fn new(path: &'a Path) -> Self {
        Self { path, existing: Existing::Keep }
    }

    /// `path`, replacing a regular file there (`--overwrite`).
    pub fn replacing(path: &'a Path) -> Self {
        Self { path, existing: Existing::Replace }
    }
}

/// The sink of a run of `config` at `out`, once [`check_output`] accepts
/// it against the run's input files.
fn open_sink(out: Output<'_>, config: &RunConfig, plant: &Plant) -> Result<McapSink, OutputError> {
    open_sink_in(out, config, plant, Context::new())
}

/// Records per scene message.
fn scene_every(config: &RunConfig) -> usize {
    (config.record_rate / config.scene_rate).round().max(1.0) as usize
}

/// The same on `context` (shared with the live server).
fn open_sink_in(
    out: Output<'_>,
    config: &RunConfig,
    plant: &Plant,
    context: Arc<Context>,
) -> Result<McapSink, OutputError> {
    check_output(out.path, &input_files(config), out.existing)?;
    McapSink::create_in(out.path, plant, scene_every(config), out.existing, context)
}

/// Write the records of a finished run to `out` as MCAP, with the
/// `parameters` record (plus `extra` entries) and the `summary` record, as
/// [`run_setup`] writes them while it runs. `out` is checked first as
/// [`check_output`] does, against the run's input files; on an error no
/// partial file is left. `stop()` is called at the first record and then
/// every [`PROGRESS_EVERY`](crate::simulate::PROGRESS_EVERY) of wall time (e.g.
/// to poll for signals); when it returns true the file is abandoned and the
/// error's source is `ErrorKind::Interrupted`.
pub fn write_run(
    out: Output<'_>,
    config: &RunConfig,
    plant: &Plant,
    records: &[crate::simulate::Record],
    metrics: &Metrics,
    extra: BTreeMap<String, String>,
    stop: &mut dyn FnMut() -> bool,
) -> Result<PathBuf, OutputError> {
    let path = out.path;
    let mut sink = open_sink(out, config, plant)?;
    let written = (|| {
        let mut parameters = parameter_record(config, plant);
        parameters.extend(extra);
        sink.metadata("parameters", parameters)?;
        let mut polled: Option<Instant> = None;
        for (k, r) in records.iter().enumerate() {
            if k % 64 == 0 && polled.is_none_or(|p| p.elapsed() >= crate::simulate::PROGRESS_EVERY) {
                polled = Some(Instant::now());
                if stop() {
                    let source = std::io::Error::new(std::io::ErrorKind::Interrupted, "interrupted");
                    return Err(OutputError { action: "write", path: path.to_path_buf(), source, kept: None });
                }
            }
            sink.write(r)?;
        }
        sink.metadata("summary", summary_record(metrics))
    })();
    // on an error the sink is dropped unfinished, which removes its partial file
    written.and_then(|()| sink.finish())
}

/// A finished run.
pub struct Outcome {
    pub run: Run,
    pub metrics: Metrics,
    /// the MCAP file written, if asked
    pub mcap: Option<PathBuf>,
}

/// A run that stopped early, with whatever file it left: a finished, valid
/// MCAP file holding the samples up to the failure, or none (no partial
/// file either) when the file itself failed or could not be finished.
#[derive(Debug)]
pub struct Failure {
    pub error: SimulationError,
    /// the finished file with the samples so far, if one was written
    pub mcap: Option<PathBuf>,
}

impl std::fmt::Display for Failure {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        self.error.fmt(f)
    }
}

/// Build and run `config`, writing MCAP to `out` when given.
pub fn run_config(
    config: &RunConfig,
    out: Option<Output<'_>>,
    cancel: Option<&AtomicBool>,
    progress: &mut dyn FnMut(f64),
) -> Result<Outcome, Failure> {
    let setup = config.build().map_err(|e| Failure { error: e.into(), mcap: None })?;
    run_setup(config, setup, out, cancel, progress)
}

/// Run a built setup (e.g. one whose controller was replaced by the
/// caller's) under `config`'s recording options. `out` is refused before
/// the run as [`check_output`] refuses it (with the run's input files).
/// After a failure `out` holds a finished file with the samples so far, or
/// nothing when the failure was the file's (a write error: its content
/// cannot be trusted); never a partial file, not even after a panic.
/// The metrics are accumulated record by record; the records are kept in
/// the outcome's run only when `setup.options.keep_records` says so.
pub fn run_setup(
    config: &RunConfig,
    setup: Setup,
    out: Option<Output<'_>>,
    cancel: Option<&AtomicBool>,
    progress: &mut dyn FnMut(f64),
) -> Result<Outcome, Failure> {
    run_setup_live(config, setup, out, None, cancel, progress)
}

/// [`run_setup`], also served by `live` (its channels on the server's
/// context, shared with the MCAP file) and paced by it.
pub fn run_setup_live(
    config: &RunConfig,
    mut setup: Setup,
    out: Option<Output<'_>>,
    mut live: Option<&mut LiveServer>,
    cancel: Option<&AtomicBool>,
    progress: &mut dyn FnMut(f64),
) -> Result<Outcome, Failure> {
    let fail = |error: SimulationError| Failure { error, mcap: None };
    let context = live.as_ref().map_or_else(Context::new, |l| l.context().clone());
    let mut sink = match out {
        Some(out) => {
            let mut s = open_sink_in(out, config, &setup.plant, context.clone())
                .map_err(|source| fail(SimulationError::Output { time: 0.0, source }))?;
            s.metadata("parameters", parameter_record(config, &setup.plant))
                .map_err(|source| fail(SimulationError::Output { time: 0.0, source }))?;
            Some(s)
        }
        None => None,
    };
    // without a file, the live server's channels of their own
    let mut topics = match (&sink, &live) {
        (None, Some(_)) => Some(Topics::new(&setup.plant, scene_every(config), context)),
        _ => None,
    };
    // the metrics are accumulated as the records are made: none need be kept
    let mut metrics = Accumulator::new(config.transient);
    // the progress hook also runs while the live view waits (it may poll for signals)
    let progress = std::cell::RefCell::new(progress);
    let result = {
        let mut write = |r: &crate::simulate::Record| {
            metrics.push(r);
            if let Some(l) = live.as_deref_mut() {
                l.pace(r.time, cancel, &mut |t| (progress.borrow_mut())(t));
            }
            if let Some(t) = topics.as_mut() {
                t.log(r);
            }
            match sink.as_mut() {
                Some(s) => s.write(r),
                None => Ok(()),
            }
        };
        simulate_with(
            &setup.plant,
            setup.controller.as_mut(),
            &setup.trajectory,
            setup.initial,
            &setup.options,
            cancel,
            &mut |t| (progress.borrow_mut())(t),
            &mut write,
        )
    };
    match result {
        Ok(run) => {
            let metrics = metrics.finish(&run);
            let mcap = match sink {
                Some(mut s) => {
                    let meta = s.metadata("summary", summary_record(&metrics));
                    let done = meta.and_then(|_| s.finish());
                    Some(done.map_err(|source| Failure {
                        mcap: source.kept.clone(),
                        error: SimulationError::Output { time: run.duration, source },
                    })?)
                }
                None => None,
            };
            Ok(Outcome { run, metrics, mcap })
        }
        // a failed write leaves nothing: the writer's state after it is unknown
        Err(error @ SimulationError::Output { .. }) => Err(fail(error)),
        Err(error) => {
            // leave a finished file with the samples so far, marked as stopped
            let mcap = sink.and_then(|mut s| {
                let mut status = BTreeMap::new();
                status.insert("status".into(), format!("stopped: {error}"));
                s.metadata("summary", status).ok()?;
                // a path taken meanwhile: the file is kept under another name
                s.finish().map_or_else(|e| e.kept, Some)
            });
            Err(Failure { error, mcap })
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn write_run_stops_when_asked_and_leaves_nothing() {
        let config = RunConfig { duration: 0.2, ..RunConfig::default() };
        let outcome = run_config(&config, None, None, &mut |_| {}).map_err(|f| f.error).unwrap();
        let dir = std::env::temp_dir().join(format!("stewart-write-run-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("stopped.mcap");
        let plant = config.base_plant().unwrap();
        let write = |out, records: &[crate::simulate::Record], stop: &mut dyn FnMut() -> bool| {
            write_run(out, &config, &plant, records, &outcome.metrics, BTreeMap::new(), stop)
        };
        let mut asked = 0;
        let err = write(Output::new(&path), &outcome.run.records, &mut || {
            asked += 1;
            true
        })
        .unwrap_err();
        assert_eq!(asked, 1);
        assert_eq!(err.source.kind(), std::io::ErrorKind::Interrupted);
        assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 0, "no file and no partial file");
        // not stopped, the same call writes the file
        write(Output::new(&path), &outcome.run.records, &mut || false).unwrap();
        assert!(path.is_file());
        // written again, the file is kept unless replacing it is asked for
        let before = std::fs::read(&path).unwrap();
        let again = |out| write(out, &outcome.run.records[..10], &mut || false);
        let e = again(Output::new(&path)).unwrap_err();
        assert!(e.already_exists(), "{e}");
        assert_eq!(e.source.kind(), std::io::ErrorKind::AlreadyExists);
        assert_eq!(std::fs::read(&path).unwrap(), before);
        again(Output::replacing(&path)).unwrap();
        assert_ne!(std::fs::read(&path).unwrap(), before);
        assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 1, "no partial file");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
