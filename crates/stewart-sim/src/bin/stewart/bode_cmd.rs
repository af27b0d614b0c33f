//! `stewart bode`: the frequency response of one axis by sine tests.
//!
//! One run of the `sine` scenario per frequency (in parallel), each
//! `--settle` seconds and then `--periods` whole periods long; the gain and
//! phase of the actual against the desired motion along `--axis` are the
//! least-squares fit of a sinusoid at the test frequency over those periods
//! (`stewart_sim::frequency`). The amplitude is `--sine-amplitude`; the
//! other run options are those of `stewart simulate`, and the test sets the
//! scenario, the duration and the sine frequency itself. `--linear` adds
//! the linearised closed loop's prediction at each frequency
//! (`stewart_sim::frequency::linear_response`).

use crate::common::{CliError, Status, invalid, setup_error, stop_flag};
use clap::Args;
use std::io::Write;
use std::path::PathBuf;
use stewart_sim::batch::default_threads;
use stewart_sim::config::RunConfig;
use stewart_sim::frequency::{
    LinearPoint, ResponseError, SineTests, check_not_set_by_the_tests, frequency_response, linear_response,
};
use stewart_sim::options::Flags;

#[derive(Args, Debug, Clone)]
pub struct BodeArgs {
    /// Test frequencies [Hz], comma-separated
    #[arg(long, value_delimiter = ',', default_value = "0.2,0.5,1,2,5,10")]
    pub frequencies: Vec<f64>,
    /// Time left out at the start of each test [s]
    #[arg(long, default_value_t = SineTests::default().settle)]
    pub settle: f64,
    /// Whole periods fitted after the settle time
    #[arg(long, default_value_t = SineTests::default().periods)]
    pub periods: u32,
    /// Threads of the batch (default: one per CPU)
    #[arg(long)]
    pub threads: Option<usize>,
    /// TOML file with the run options (keys as the flags, with underscores)
    #[arg(long, value_name = "FILE.toml")]
    pub config: Option<PathBuf>,
    /// Print the table as one JSON object on stdout
    #[arg(long)]
    pub json: bool,
    /// Add the linearised closed loop's gain and phase beside the sine tests'
    /// (the model-based controller at a rate in Hz only)
    #[arg(long)]
    pub linear: bool,
    /// The options of the runs (the TOML keys with dashes)
    #[command(flatten)]
    pub options: Flags<RunConfig>,
}

/// A refused option (exit 2) or a test that gave no result (exit 1).
fn response_error(e: ResponseError) -> CliError {
    match e {
        ResponseError::Setup(e) => setup_error(e),
        e => CliError::Failed(e.to_string()),
    }
}

/// Run `stewart bode`.
pub fn bode(args: &BodeArgs, out: &mut dyn Write) -> Result<Status, CliError> {
    let mut config = match &args.config {
        Some(p) => RunConfig::from_toml_file(p).map_err(setup_error)?,
        None => RunConfig::default(),
    };
    args.options.apply_to(&mut config).map_err(invalid)?;
    check_not_set_by_the_tests(&config)
        .map_err(|e| CliError::Usage(clap::error::ErrorKind::ValueValidation, e.to_string()))?;
    let tests = SineTests { settle: args.settle, periods: args.periods, ..SineTests::default() };
    let threads = match args.threads {
        Some(0) => {
            return Err(CliError::Usage(
                clap::error::ErrorKind::ValueValidation,
                "--threads: must be at least 1".into(),
            ));
        }
        Some(n) => n,
        None => default_threads(),
    };
    // first: it is quick and refuses what it cannot linearise before the tests run
    let linear: Option<Vec<LinearPoint>> =
        if args.linear { Some(linear_response(&config, &args.frequencies).map_err(response_error)?) } else { None };
    let points = frequency_response(&config, &args.frequencies, &tests, threads, stop_flag(), &mut || {})
        .map_err(response_error)?;
    if args.json {
        let mut v = serde_json::json!({
            "axis": config.axis,
            "amplitude": config.sine_amplitude,
            "settle_s": tests.settle,
            "periods": tests.periods,
            "frequency_hz": points.iter().map(|p| p.frequency_hz).collect::<Vec<_>>(),
            "gain": points.iter().map(|p| p.gain).collect::<Vec<_>>(),
            "phase_rad": points.iter().map(|p| p.phase_rad).collect::<Vec<_>>(),
            "offset": points.iter().map(|p| p.offset).collect::<Vec<_>>(),
        });
        if let Some(lin) = &linear {
            v["linear_gain"] = lin.iter().map(|p| p.gain).collect();
            v["linear_phase_rad"] = lin.iter().map(|p| p.phase_rad).collect();
        }
        writeln!(out, "{v}")?;
        return Ok(Status::Ok);
    }
    let unit = if stewart_core::trajectory::Axis::from_name(&config.axis).is_some_and(|a| a.is_rotation()) {
        "rad"
    } else {
        "m"
    };
    writeln!(
        out,
        "{} sine tests of {} {unit} on {}, {} s settle + {} periods each",
        config.axis, config.sine_amplitude, config.preset, tests.settle, tests.periods
    )?;
    write!(out, "{:>12} {:>10} {:>10} {:>12}", "f [Hz]", "gain", "gain [dB]", "phase [deg]")?;
    if linear.is_some() {
        write!(out, " {:>12} {:>14}", "linear gain", "linear [deg]")?;
    }
    writeln!(out)?;
    for (k, p) in points.iter().enumerate() {
        write!(
            out,
            "{:>12} {:>10.5} {:>10.3} {:>12.3}",
            p.frequency_hz,
            p.gain,
            20.0 * p.gain.log10(),
            p.phase_rad.to_degrees()
        )?;
        if let Some(lin) = &linear {
            write!(out, " {:>12.5} {:>14.3}", lin[k].gain, lin[k].phase_rad.to_degrees())?;
        }
        writeln!(out)?;
    }
    Ok(Status::Ok)
}
