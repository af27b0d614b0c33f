//! `stewart simulate`: the closed loop on a preset, written as MCAP.
//!
//! With no arguments: the paper's reference experiment (davliakos2008,
//! OEJF, observer-force-loop law, hydraulic plant, 10 s of [D&P] eq. 23) written to
//! `stewart-run.mcap`. Flags override a `--config FILE.toml`, which
//! overrides the defaults; the keys are the flag names with underscores.
//!
//! The output file: `--out` must be nothing yet (or, with `--overwrite`, a
//! regular file), and none of the run's inputs (`--config`, a `csv:`
//! scenario); anything else is refused before the run (exit 2), and the
//! finished file is never moved over a file that appeared during the run.
//! Every option is checked, and the run built, before anything is printed. Ctrl-C, SIGTERM and SIGHUP stop the
//! run and leave a finished file with the samples so far; a failure of the
//! file itself (a full disk) or a bug leaves no file. The message says which.
//!
//! The records are written as they are made and none is kept, so the
//! run's memory does not grow with its duration; Ctrl-C is seen within
//! 20 ms of wall time whatever `--dt` and `--record-rate` are.
//!
//! `--live` also serves the run's channels (those of the file) over the
//! Foxglove WebSocket protocol while it runs, paced at real time ×
//! `--speed`; the server stops at the end of the run or on Ctrl-C.

use crate::common::{CliError, Status, invalid, setup_error, stop_flag};
use clap::Args;
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::io::Write;
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::PathBuf;
use stewart_sim::config::{ControllerName, RunConfig};
use stewart_sim::live::{LiveConfig, LiveServer};
use stewart_sim::mcap_out::{Existing, check_output};
use stewart_sim::metrics::Metrics;
use stewart_sim::options::Flags;
use stewart_sim::run::{Output, input_files, run_setup_live};
use stewart_sim::simulate::SimulationError;

#[derive(Args, Debug, Clone)]
pub struct SimulateArgs {
    /// MCAP file to write; an existing file is kept and the run refused unless --overwrite
    #[arg(long, default_value = "stewart-run.mcap")]
    pub out: PathBuf,
    /// Replace the --out file when it exists (a regular file only)
    #[arg(long, conflicts_with = "no_mcap")]
    pub overwrite: bool,
    /// Do not write an MCAP file
    #[arg(long)]
    pub no_mcap: bool,
    /// TOML file with the same options (keys as the flags, with underscores)
    #[arg(long, value_name = "FILE.toml")]
    pub config: Option<PathBuf>,
    /// Print the summary as one JSON object on stdout
    #[arg(long)]
    pub json: bool,
    /// No progress bar on stderr
    #[arg(long)]
    pub no_progress: bool,
    /// Serve the run live over the Foxglove WebSocket protocol while it runs
    #[arg(long)]
    pub live: bool,
    /// The live server's options (with `--live`)
    #[command(flatten)]
    pub live_options: Flags<LiveConfig>,
    /// The options of the run (the TOML keys with dashes)
    #[command(flatten)]
    pub options: Flags<RunConfig>,
}

impl SimulateArgs {
    /// The configuration: defaults, then the file, then the flags.
    pub fn config(&self) -> Result<RunConfig, CliError> {
        let mut c = match &self.config {
            Some(p) => RunConfig::from_toml_file(p).map_err(setup_error)?,
            None => RunConfig::default(),
        };
        self.options.apply_to(&mut c).map_err(invalid)?;
        Ok(c)
    }

    /// The MCAP file to write, once accepted by [`check_output`] against the
    /// inputs of `config` and the `--config` file; `None` with `--no-mcap`.
    fn checked_out(&self, config: &RunConfig) -> Result<Option<Output<'_>>, CliError> {
        if self.no_mcap {
            return Ok(None);
        }
        let mut inputs = input_files(config);
        inputs.extend(self.config.iter().map(|p| ("the --config file", p.clone())));
        let existing = Existing::overwrite(self.overwrite);
        check_output(&self.out, &inputs, existing).map_err(|e| invalid(e.of_option("--out", "--overwrite")))?;
        Ok(Some(Output { path: &self.out, existing }))
    }

    /// The live server, started, with `--live`.
    fn live(&self) -> Result<Option<LiveServer>, CliError> {
        let usage = |e: String| CliError::Usage(clap::error::ErrorKind::ValueValidation, e);
        if !self.live {
            return match self.live_options.given.first() {
                Some((name, _)) => Err(CliError::Usage(
                    clap::error::ErrorKind::MissingRequiredArgument,
                    format!("--{} needs --live", name.replace('_', "-")),
                )),
                None => Ok(None),
            };
        }
        let mut options = LiveConfig::default();
        self.live_options.apply_to(&mut options).map_err(|e| usage(e.to_string()))?;
        options
            .validate()
            .map_err(|e| usage(format!("--{}: {}, not {}", e.field.replace('_', "-"), e.reason, e.value)))?;
        let server = LiveServer::start(&options).map_err(|e| CliError::Failed(e.to_string()))?;
        eprintln!("live view on ws://{}:{} (Foxglove: Open connection)", options.host, server.port());
        Ok(Some(server))
    }
}

/// The text of a caught panic.
fn panic_message(payload: &(dyn std::any::Any + Send)) -> &str {
    payload
        .downcast_ref::<&str>()
        .copied()
        .or_else(|| payload.downcast_ref::<String>().map(String::as_str))
        .unwrap_or("")
}

/// The plant's hydraulic and mass parameters, at the edges' units.
fn plant_line(c: &RunConfig) -> String {
    let Ok(plant) = c.base_plant() else { return String::new() };
    let p: std::collections::BTreeMap<&str, Vec<f64>> = plant.parameters().into_iter().collect();
    let v = |k: &str| p.get(k).map_or(f64::NAN, |x| x[0]);
    let valve = match plant.valve() {
        stewart_core::hydraulics::Valve::Servo(s) => format!(
            "servovalve K1 = {:.3e} m^3.5/(A kg^0.5), K01 = {:.3e} m^3.5/kg^0.5, i_max = {} mA",
            s.k1,
            s.k01,
            s.rated_current * 1e3
        ),
        stewart_core::hydraulics::Valve::Proportional(pv) => format!(
            "proportional valve c_v = {:.3e} m³/(s V √Pa), e_max = {} V, dead band {} V",
            pv.flow_coefficient, pv.max_command, pv.dead_band
        ),
    };
    format!(
        "\nplant: mass {} kg, ps = {} bar, pT = {} bar, A1 = {:.4e} m², A2 = {:.4e} m², dead volumes {:.2e}/{:.2e} m³, \
         β = {} GPa, G_in = {:.1e} m³/(s Pa), l_min = {} m, stroke {} m, p_tr = {} bar\n{valve}",
        v("mass"),
        v("supply_pressure") / 1e5,
        v("tank_pressure") / 1e5,
        v("cap_area"),
        v("rod_area"),
        v("dead_volume_cap"),
        v("dead_volume_rod"),
        v("bulk_modulus") / 1e9,
        v("internal_leakage"),
        v("min_length"),
        v("stroke"),
        v("transition_pressure") / 1e5,
    )
}

fn describe(c: &RunConfig) -> String {
    let controller = match c.controller {
        ControllerName::ModelBased => format!(
            "model-based ({} scheme, {} law, ω_n = {:.3} rad/s, ζ = {}, {} saturation), sensors: {}",
            c.scheme,
            c.law,
            c.natural_frequency,
            c.damping,
            c.saturation,
            c.sensors()
        ),
        ControllerName::Pid => format!("per-leg PID, sensors: {}", c.sensors()),
    };
    // `mismatch` alone as given; the kinds apart when any is set apart
    let (dynamic, kinematic) = (c.dynamic_mismatch.unwrap_or(c.mismatch), c.kinematic_mismatch.unwrap_or(c.mismatch));
    let rigid =
        if dynamic == kinematic { format!("{dynamic}") } else { format!("dynamic {dynamic}, kinematic {kinematic}") };
    let mut mismatch = match c.mismatch_seed {
        Some(s) => format!("random within ±{rigid} (seed {s})"),
        None => rigid,
    };
    for (name, f) in [("bulk modulus", c.bulk_modulus_mismatch), ("dead volume", c.dead_volume_mismatch)] {
        if f != 0.0 {
            mismatch += &format!(", {name} {f}");
        }
    }
    format!(
        "preset {}{}, plant {}, scenario {}, {} s at dt = {:e} s, control {} Hz, record {} Hz\ncontroller {controller}, model mismatch {mismatch}{}",
        c.preset,
        c.theta_s_deg.map(|t| format!(" (θs = {t}°)")).unwrap_or_default(),
        c.plant,
        c.scenario,
        c.duration,
        c.dt,
        c.control_rate.0,
        c.record_rate,
        plant_line(c),
    )
}

fn summary(m: &Metrics) -> String {
    let mm = |v: f64| if v.is_nan() { "n/a".to_string() } else { format!("{:.3} mm", v * 1e3) };
    let deg = |v: f64| if v.is_nan() { "n/a".to_string() } else { format!("{:.3}°", v.to_degrees()) };
    let settle = m.settling_time_s.map_or("never (5 % band)".to_string(), |t| format!("{t:.3} s"));
    // six significant decimals, without trailing zeros: 1000 Hz, 303.030303 Hz
    let hz = |v: f64| format!("{:.6}", v).trim_end_matches('0').trim_end_matches('.').to_string() + " Hz";
    let control = m.control_rate_hz.map_or("continuous".to_string(), hz);
    format!(
        "position error     RMS {} max {}   after {} s: RMS {} max {}\n\
         orientation error  RMS {} max {}   after {} s: RMS {} max {}\n\
         position (est.)    RMS {} max {}   after {} s: RMS {} max {}   (as the controller sees it)\n\
         orientation (est.) RMS {} max {}   after {} s: RMS {} max {}\n\
         settling time      {settle}\n\
         peak current       {:.2} mA    peak leg force {:.0} N\n\
         peak supply flow   {:.1} L/min  peak power {:.2} kW  mean power {:.2} kW  energy {:.1} kJ\n\
         saturated for      {:.3} s\n\
         rates (realised)   control {control}, record {} (whole RK4 steps)\n\
         integration        {} steps, {} rejected, {} derivative evaluations\n\
         wall time          {:.3} s ({:.0}× real time)",
        mm(m.rms_position_error_m),
        mm(m.max_position_error_m),
        m.transient_s,
        mm(m.rms_position_error_after_transient_m),
        mm(m.max_position_error_after_transient_m),
        deg(m.rms_orientation_error_rad),
        deg(m.max_orientation_error_rad),
        m.transient_s,
        deg(m.rms_orientation_error_after_transient_rad),
        deg(m.max_orientation_error_after_transient_rad),
        mm(m.rms_estimated_position_error_m),
        mm(m.max_estimated_position_error_m),
        m.transient_s,
        mm(m.rms_estimated_position_error_after_transient_m),
        mm(m.max_estimated_position_error_after_transient_m),
        deg(m.rms_estimated_orientation_error_rad),
        deg(m.max_estimated_orientation_error_rad),
        m.transient_s,
        deg(m.rms_estimated_orientation_error_after_transient_rad),
        deg(m.max_estimated_orientation_error_after_transient_rad),
        m.peak_current_a * 1e3,
        m.peak_leg_force_n,
        m.peak_supply_flow_lpm,
        m.peak_power_w / 1e3,
        m.mean_power_w / 1e3,
        m.energy_j / 1e3,
        m.saturated_time_s,
        hz(m.record_rate_hz),
        m.steps,
        m.rejected_steps,
        m.derivative_evaluations,
        m.wall_time_s,
        m.real_time_factor,
    )
}

/// Run `stewart simulate`.
pub fn simulate(args: &SimulateArgs, out: &mut dyn Write) -> Result<Status, CliError> {
    let config = args.config()?;
    let path = args.checked_out(&config)?;
    // every option is checked and the run built before anything is printed
    let setup = catch_unwind(AssertUnwindSafe(|| config.build()))
        .map_err(|panic| {
            CliError::Failed(format!("internal error (please report): {}", panic_message(panic.as_ref())))
        })?
        .map_err(setup_error)?;
    let mut live = args.live()?;
    let cancel = stop_flag();
    if !args.json {
        // a closed stdout (`stewart simulate | true`) does not stop the run:
        // its product is the file
        match writeln!(out, "{}", describe(&config)) {
            Err(e) if e.kind() != std::io::ErrorKind::BrokenPipe => return Err(e.into()),
            _ => {}
        }
    }
    let bar = if args.no_progress {
        ProgressBar::hidden()
    } else {
        let b = ProgressBar::with_draw_target(
            Some((config.duration * 1000.0).max(1.0) as u64),
            ProgressDrawTarget::stderr(),
        );
        if let Ok(style) = ProgressStyle::with_template("{spinner} [{elapsed_precise}] {wide_bar} {msg} (eta {eta})") {
            b.set_style(style);
        }
        b
    };
    let mut progress = |t: f64| {
        bar.set_position((t * 1000.0) as u64);
        bar.set_message(format!("t = {t:.2} s"));
    };
    // a bug must not end the process before the partial file is removed and the user told
    let result = catch_unwind(AssertUnwindSafe(|| {
        let mut setup = setup;
        // the records stream to the file and into the metrics: none is kept
        setup.options.keep_records = false;
        run_setup_live(&config, setup, path, live.as_mut(), Some(cancel), &mut progress)
    }));
    bar.finish_and_clear();
    // the clients see the channels close
    if let Some(l) = live {
        l.stop();
    }
    let none_left = if path.is_some() { "; no MCAP file was written" } else { "" };
    let result = result.map_err(|panic| {
        CliError::Failed(format!("internal error (please report): {}{none_left}", panic_message(panic.as_ref())))
    })?;
    match result {
        Ok(outcome) => {
            if args.json {
                let mut v = serde_json::to_value(&outcome.metrics).map_err(|e| CliError::Failed(e.to_string()))?;
                if let (Some(obj), Some(p)) = (v.as_object_mut(), &outcome.mcap) {
                    obj.insert("mcap".into(), serde_json::Value::String(p.display().to_string()));
                }
                writeln!(out, "{v}")?;
            } else {
                writeln!(out, "{}", summary(&outcome.metrics))?;
                if let Some(p) = &outcome.mcap {
                    writeln!(out, "wrote {}", p.display())?;
                }
            }
            Ok(Status::Ok)
        }
        Err(f) => {
            let kept_by_the_error = matches!(&f.error, SimulationError::Output { source, .. } if source.kept.is_some());
            let file = match (f.mcap, path) {
                // the error itself names where the finished file is
                (Some(_), _) if kept_by_the_error => String::new(),
                (Some(p), _) => format!(" (finished file with the samples so far: {})", p.display()),
                (None, Some(_)) => " (no MCAP file was written)".into(),
                (None, None) => String::new(),
            };
            match f.error {
                // refused before the run: no file was started
                SimulationError::Parameter(e) => Err(invalid(e)),
                SimulationError::Setup(e) => Err(setup_error(e)),
                // the file was refused when it was opened (e.g. it appeared since the check)
                SimulationError::Output { source, time } if time == 0.0 && source.already_exists() => {
                    Err(invalid(source.of_option("--out", "--overwrite")))
                }
                e => Err(CliError::Failed(format!("{e}{file}"))),
            }
        }
    }
}
