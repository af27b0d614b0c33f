//! `stewart design` (the sizing report after [Bose]) and `stewart identify`
//! (valve and friction parameters from data), thin layers over
//! `stewart_core::design` (with its `identify`).
//!
//! Units at this edge: bar, L/min, mm, degrees and kW in the text tables,
//! always labelled; SI in JSON unless a key names its unit (`_lpm`, `_bar`,
//! `_deg`).
//!
//! Exit status of `design`: 0 when the chosen set is adequate; 1 when the
//! report was printed but some check fails (the failing checks go to
//! stderr); 2 for bad flags or values. `identify`: 0 on success; 2 for bad
//! flags or values and for a malformed file (one line with file, line and
//! column); 1 when the file cannot be read or the fit fails (also for data
//! that cannot determine the parameters).
//!
//! Ctrl-C, SIGTERM and SIGHUP stop both within about 20 ms (the core polls
//! a flag the signal handler sets); nothing is printed on stdout then, the
//! message on stderr says so, and the exit status is 1.

use crate::common::{CliError, Status, stop_flag};
use clap::{Args, Subcommand};
use std::fmt::Write as _;
use std::io::Write;
use std::sync::atomic::Ordering;
use stewart_core::cancel::Cancel;
use stewart_core::design::identify::{
    IdentifyError, friction_samples_from_csv, identify_friction, identify_valve, valve_points_from_csv,
};
use stewart_core::design::{
    BOSE_REPORTED_PEAK_FLOW_LPM, Candidate, Check, DesignError, DesignOptions, M3S_PER_LPM, SearchOptions,
    SearchResult, SizingReport, Unit, search_geometry, size_design,
};
use stewart_core::hydraulics::{LPM_PER_SQRT_BAR, Valve};
use stewart_core::kinematics::BoseLayout;
use stewart_core::plant::Plant;
use stewart_sim::design_options::{
    DesignConfig, DesignSetup, FrictionFitConfig, PresetName, SearchConfig, ValveFitConfig,
};
use stewart_sim::design_report::{self, shown};
use stewart_sim::options::{Flags, Options};

/// Sizing report of a platform after Bose et al.
#[derive(Args, Clone, Debug)]
#[command(after_help = "Runs the six basic motions (surge, sway, heave, roll, pitch, yaw) from neutral to \
both envelope limits with trapezoidal speed profiles, through inverse kinematics, inverse dynamics with leg \
inertia and friction, and the steady valve equations; prints peaks per motion and overall and checks the \
chosen cylinder / valve / pump set.\n\nExit status: 0 when the set is adequate; 1 when some check fails (the \
report is still printed, the failing checks go to stderr); 2 for bad flags.")]
pub struct DesignArgs {
    /// The options of the report
    #[command(flatten)]
    pub options: Flags<DesignConfig>,
    /// Also search the layout (θs, disc height, stroke) and pick a design by --criterion (bose preset)
    #[arg(long)]
    pub search: bool,
    /// The options of --search
    #[command(flatten)]
    pub search_options: Flags<SearchConfig>,
    /// Print one JSON object instead of text
    #[arg(long)]
    pub json: bool,
}

/// Identify valve or friction parameters from data (constrained least squares).
#[derive(Args, Clone, Debug)]
pub struct IdentifyArgs {
    #[command(subcommand)]
    pub what: IdentifyWhat,
}

/// What to identify.
#[derive(Subcommand, Clone, Debug)]
pub enum IdentifyWhat {
    /// Valve coefficient c_v (and leakage c_l) from catalogue points, [Bose] eq. 17
    #[command(after_help = "CSV columns (any order, '#' starts a comment line): pressure_drop_bar (or \
pressure_drop_pa) = total drop across the two metered ports, command_v, flow_lpm (or flow_m3s).\n\nExample: \
stewart identify valve examples/data/valve_catalogue.csv")]
    Valve(ValveArgs),
    /// Friction parameters (viscous, Coulomb, static, Stribeck speed) from speed-force samples
    #[command(after_help = "CSV columns (any order, '#' starts a comment line): speed_m_s (or speed_mm_s), \
force_n (the friction force, signed like the speed).\n\nExample: stewart identify friction \
examples/data/friction_samples.csv")]
    Friction(FrictionArgs),
}

/// `stewart identify valve`.
#[derive(Args, Clone, Debug)]
pub struct ValveArgs {
    /// CSV file of catalogue points
    #[arg(value_name = "FILE.csv")]
    pub file: std::path::PathBuf,
    /// The options of the fit
    #[command(flatten)]
    pub options: Flags<ValveFitConfig>,
    /// Print one JSON object instead of text
    #[arg(long)]
    pub json: bool,
}

/// `stewart identify friction`.
#[derive(Args, Clone, Debug)]
pub struct FrictionArgs {
    /// CSV file of (speed, force) samples
    #[arg(value_name = "FILE.csv")]
    pub file: std::path::PathBuf,
    /// The options of the fit
    #[command(flatten)]
    pub options: Flags<FrictionFitConfig>,
    /// Print one JSON object instead of text
    #[arg(long)]
    pub json: bool,
}

fn failed(e: impl std::fmt::Display) -> CliError {
    CliError::Failed(e.to_string())
}

/// What a stop by signal prints.
const INTERRUPTED: &str = "interrupted by a signal: nothing was printed";

/// A design failure: a bad value of the report's options is a usage error
/// (exit 2), a stop by signal says so.
fn design_failed(e: DesignError) -> CliError {
    match e {
        DesignError::Parameter(p) => CliError::Usage(clap::error::ErrorKind::ValueValidation, p.to_string()),
        DesignError::Interrupted(_) => failed(INTERRUPTED),
        e => failed(e),
    }
}

/// An identification failure, prefixed with the file.
fn identify_failed(file: &std::path::Path, e: IdentifyError) -> CliError {
    match e {
        IdentifyError::Interrupted(_) => failed(INTERRUPTED),
        e => failed(format!("{}: {e}", file.display())),
    }
}

/// `value ± error` with `digits` decimals; an unknown error (NaN) as `n/a`.
fn plus_minus(value: f64, error: f64, digits: usize) -> String {
    if error.is_nan() { format!("{value:.digits$} +/- n/a") } else { format!("{value:.digits$} +/- {error:.digits$}") }
}

// ---------------------------------------------------------------------------
// design

struct Setup {
    preset: PresetName,
    plant: Plant,
    options: DesignOptions,
    theta_s: Option<f64>,
    search: SearchConfig,
}

/// The options of a table given as flags (a bad value is a usage error, exit 2).
fn table_options<T: Options>(flags: &Flags<T>) -> Result<T, CliError> {
    let mut c = T::default();
    flags.apply_to(&mut c).map_err(|e| CliError::Usage(clap::error::ErrorKind::ValueValidation, e.to_string()))?;
    Ok(c)
}

fn setup(args: &DesignArgs) -> Result<Setup, CliError> {
    let config = table_options(&args.options)?;
    let search = table_options(&args.search_options)?;
    if let Some((name, _)) = args.search_options.given.first().filter(|_| !args.search) {
        return Err(CliError::Usage(
            clap::error::ErrorKind::MissingRequiredArgument,
            format!("--{} applies only with --search", name.replace('_', "-")),
        ));
    }
    if args.search && config.preset != PresetName::Bose {
        return Err(CliError::Usage(
            clap::error::ErrorKind::ArgumentConflict,
            "--search applies only to --preset bose (it varies the bose layout)".into(),
        ));
    }
    let DesignSetup { plant, options, theta_s } =
        config.build().map_err(|e| CliError::Usage(clap::error::ErrorKind::ValueValidation, e.to_string()))?;
    Ok(Setup { preset: config.preset, plant, options, theta_s, search })
}

/// The θs sweep at the preset's height and stroke (the trade-off of the report).
fn theta_sweep(setup: &Setup, cancel: &Cancel) -> Result<Option<(BoseLayout, Vec<Candidate>)>, CliError> {
    let Some(ts) = setup.theta_s else { return Ok(None) };
    let sweep = design_report::theta_sweep(&setup.plant, ts, setup.options.legs, cancel);
    Ok(Some((BoseLayout::bose(ts), sweep.map_err(|_| failed(INTERRUPTED))?)))
}

/// `stewart design`.
pub fn design(args: &DesignArgs, out: &mut impl Write) -> Result<Status, CliError> {
    let setup = setup(args)?;
    let stop = stop_flag();
    let hook = || stop.load(Ordering::Relaxed);
    let cancel = Cancel::new(&hook);
    let report = size_design(&setup.plant, &setup.options, &cancel).map_err(design_failed)?;
    let sweep = theta_sweep(&setup, &cancel)?;
    let search = if args.search {
        let ts = setup.theta_s.expect("bose preset");
        let layout = BoseLayout::bose(ts);
        let opts = setup
            .search
            .search_options(&layout, setup.options.legs)
            .map_err(|e| CliError::Usage(clap::error::ErrorKind::ValueValidation, e.to_string()))?;
        Some((search_geometry(&setup.plant, &layout, &opts, &cancel).map_err(design_failed)?, opts))
    } else {
        None
    };
    if args.json {
        let v = design_report::report_json(
            setup.preset.name(),
            setup.theta_s,
            &setup.plant,
            &report,
            sweep.as_ref().map(|s| s.1.as_slice()),
            search.as_ref().map(|s| &s.0),
        )
        .map_err(failed)?;
        writeln!(out, "{}", serde_json::to_string_pretty(&v).map_err(failed)?)?;
    } else {
        let mut s = String::new();
        write_design_text(&mut s, &setup, &report, sweep.as_ref(), search.as_ref());
        out.write_all(s.as_bytes())?;
    }
    let bad: Vec<String> = report
        .checks
        .iter()
        .filter(|c| !c.ok)
        .map(|c| {
            let (k, unit) = shown(c.unit);
            format!("{} {:.3} {unit} vs {:.3} {unit}", c.name, c.required * k, c.available * k)
        })
        .collect();
    if bad.is_empty() {
        Ok(Status::Ok)
    } else {
        Ok(Status::OutOfLimits(format!("the chosen set is not adequate: {}", bad.join("; "))))
    }
}

fn write_design_text(
    s: &mut String,
    setup: &Setup,
    r: &SizingReport,
    sweep: Option<&(BoseLayout, Vec<Candidate>)>,
    search: Option<&(SearchResult, SearchOptions)>,
) {
    let p = setup.plant.params();
    let g = &p.geometry;
    let c = &p.cylinder;
    let legs = &setup.options.legs;
    let (cmd_scale, cmd_unit) = shown(r.command_unit);
    let _ = write!(s, "stewart design: preset {}", setup.preset.name());
    if let Some(t) = setup.theta_s {
        let _ = write!(s, ", theta_s {:.2} deg", t.to_degrees());
    }
    let _ = writeln!(s, " (sizing after Bose et al.: inverse kinematics, inverse dynamics, steady valve flows)");
    let _ = writeln!(s, "\nPlatform and components");
    if let Some(t) = setup.theta_s {
        let l = BoseLayout::bose(t);
        let _ = writeln!(
            s,
            "  layout       base circle {:.3} m, disc circle {:.3} m, disc {:.3} m above the base, joint arms {:.3} m",
            l.base_radius, l.platform_radius, l.height, l.arm
        );
    }
    let _ = writeln!(
        s,
        "  legs         {:.4}-{:.4} m between joint centres (stroke {:.1} mm, mid-stroke at neutral){}",
        g.min_length(),
        g.max_length(),
        g.stroke() * 1e3,
        g.joint_limits().map_or(String::new(), |j| format!(
            "; joint limits {:.1} deg base, {:.1} deg platform",
            j.base.to_degrees(),
            j.platform.to_degrees()
        ))
    );
    let _ = writeln!(
        s,
        "  masses       moving body {:.1} kg; per leg: cylinder body {:.2} kg, piston body {:.2} kg",
        p.body.mass(),
        legs.cylinder_mass,
        legs.piston_mass
    );
    let _ = writeln!(
        s,
        "  cylinder     cap area {:.3} cm^2, rod-side area {:.3} cm^2, rated {:.0} bar",
        c.cap_area * 1e4,
        c.rod_area * 1e4,
        setup.options.components.cylinder_rated_pressure * 1e-5
    );
    match p.valve {
        Valve::Proportional(v) => {
            let _ = writeln!(
                s,
                "  valve        proportional: c_v {:.4} L/min/V/sqrt(bar), c_l {:.4} L/min/sqrt(bar), e_max {:.1} V, dead band {:.2} V",
                v.flow_coefficient / LPM_PER_SQRT_BAR,
                v.leakage_coefficient / LPM_PER_SQRT_BAR,
                v.max_command,
                v.dead_band
            );
        }
        Valve::Servo(v) => {
            let _ = writeln!(
                s,
                "  valve        servovalve bridge: K1 {:.3e}, K01 {:.3e}, i_max {:.1} mA",
                v.k1,
                v.k01,
                v.rated_current * 1e3
            );
        }
    }
    let _ = writeln!(
        s,
        "  power pack   {:.1} bar (tank {:.1} bar), pump rated {:.1} L/min",
        r.supply_pressure_pa * 1e-5,
        r.tank_pressure_pa * 1e-5,
        setup.options.components.pump_max_flow / M3S_PER_LPM
    );

    let dirs = if setup.options.both_directions { "to both limits" } else { "to +limit" };
    let _ = writeln!(s, "\nSizing per motion (from neutral {dirs})");
    let _ = writeln!(
        s,
        "  {:<8} {:>7} {:>7} {:>8} {:>8} {:>7} {:>7} {:>7} {:>8} {:>8} {:>7}",
        "motion", "stroke", "joint", "|F| leg", "|F| pist", "p max", "p min", "|cmd|", "Q pump", "Q displ", "power"
    );
    let _ = writeln!(
        s,
        "  {:<8} {:>7} {:>7} {:>8} {:>8} {:>7} {:>7} {:>7} {:>8} {:>8} {:>7}",
        "",
        "[mm]",
        "[deg]",
        "[N]",
        "[N]",
        "[bar]",
        "[bar]",
        format!("[{cmd_unit}]"),
        "[L/min]",
        "[L/min]",
        "[kW]"
    );
    for m in r.motions.iter().chain(std::iter::once(&r.overall)) {
        let _ = writeln!(
            s,
            "  {:<8} {:>7.1} {:>7.2} {:>8.0} {:>8.0} {:>7.2} {:>7.2} {:>7.2} {:>8.2} {:>8.2} {:>7.3}{}",
            m.name,
            m.stroke_m * 1e3,
            m.max_joint_angle_rad.to_degrees(),
            m.peak_leg_force_n,
            m.peak_piston_force_n,
            m.peak_pressure_pa * 1e-5,
            m.min_pressure_pa * 1e-5,
            m.peak_valve_command * cmd_scale,
            m.peak_supply_flow_m3s / M3S_PER_LPM,
            m.peak_displaced_flow_m3s / M3S_PER_LPM,
            m.peak_hydraulic_power_w * 1e-3,
            if m.all_reachable { "" } else { "  (some force unreachable)" }
        );
    }
    let _ = writeln!(
        s,
        "  Q pump: power pack flow with the valves' leakage; Q displ: flow the motion displaces, no leakage ([Bose]'s figure)"
    );
    let _ = writeln!(s, "\nPeak axial force per leg [N]; joints and legs");
    let _ = writeln!(
        s,
        "  {:<8} {:>7} {:>7} {:>7} {:>7} {:>7} {:>7} {:>9} {:>9} {:>9} {:>9}",
        "motion", "L1", "L2", "L3", "L4", "L5", "L6", "|F_t| [N]", "|F_top|", "|F_base|", "|ldot|"
    );
    let _ = writeln!(
        s,
        "  {:<8} {:>7} {:>7} {:>7} {:>7} {:>7} {:>7} {:>9} {:>9} {:>9} {:>9}",
        "", "", "", "", "", "", "", "transv.", "[N]", "[N]", "[m/s]"
    );
    for m in r.motions.iter().chain(std::iter::once(&r.overall)) {
        let f = m.peak_leg_forces_n;
        let _ = writeln!(
            s,
            "  {:<8} {:>7.0} {:>7.0} {:>7.0} {:>7.0} {:>7.0} {:>7.0} {:>9.1} {:>9.0} {:>9.0} {:>9.3}",
            m.name,
            f[0],
            f[1],
            f[2],
            f[3],
            f[4],
            f[5],
            m.peak_transverse_force_n,
            m.peak_platform_joint_force_n,
            m.peak_base_joint_force_n,
            m.peak_leg_speed_m_s
        );
    }

    let n = &r.natural_frequencies;
    let _ = writeln!(s, "\nHydraulic natural frequencies (undamped oil springs against the moving mass)");
    let _ = writeln!(
        s,
        "  at neutral   {}",
        n.neutral_hz
            .iter()
            .zip(n.neutral_dominant)
            .map(|(f, d)| format!("{f:.2} Hz {d}"))
            .collect::<Vec<_>>()
            .join(", ")
    );
    let _ = writeln!(
        s,
        "  lowest       {:.2} Hz ({}) over the motions, in {} at {:.3} s ({} poses per run at most)",
        n.lowest_hz,
        n.lowest_dominant,
        n.lowest_motion,
        n.lowest_time,
        stewart_core::design::MODE_POSES_PER_RUN
    );
    let _ = writeln!(
        s,
        "  allows a control bandwidth up to {:.2} Hz at {} x{}",
        n.max_control_bandwidth_hz,
        setup.options.frequency_ratio,
        match setup.options.control_bandwidth {
            Some(b) => format!(" (required {b} Hz: checked below)"),
            None => " (no bandwidth required: --control-bandwidth-hz sets one)".into(),
        }
    );

    let _ = writeln!(s, "\nAdequacy of the chosen set");
    let _ = writeln!(s, "  {:<40} {:>12} {:>12} {:>12} {:>7}", "check", "required", "available", "margin", "");
    for ch in &r.checks {
        write_check(s, ch);
    }
    let passed = r.checks.iter().filter(|c| c.ok).count();
    let _ = writeln!(
        s,
        "  => {} ({passed} of {} checks pass)",
        if r.adequate { "adequate" } else { "NOT adequate" },
        r.checks.len()
    );

    if setup.theta_s.is_some()
        && let Some(h) = r.motion("heave")
    {
        let _ = writeln!(s, "\nComparison with [Bose] §VI");
        let _ = writeln!(
            s,
            "  heave peak pump flow without valve leakage: {:.2} L/min; [Bose] reports {:.2} L/min ({:+.2} %)",
            h.peak_displaced_flow_m3s / M3S_PER_LPM,
            BOSE_REPORTED_PEAK_FLOW_LPM,
            100.0 * (h.peak_displaced_flow_m3s / M3S_PER_LPM / BOSE_REPORTED_PEAK_FLOW_LPM - 1.0)
        );
        let _ = writeln!(
            s,
            "  with the valves' leakage the pump delivers {:.2} L/min: [Bose]'s figure counts no leakage",
            h.peak_supply_flow_m3s / M3S_PER_LPM
        );
    }

    if let Some((layout, cands)) = sweep {
        let _ = writeln!(
            s,
            "\ntheta_s trade-off (disc {:.3} m, stroke {:.3} m; the layout at 60 - theta_s mirrors the one at theta_s)",
            layout.height, layout.stroke
        );
        write_candidates(s, cands.iter());
    }

    if let Some((res, opts)) = search {
        let feasible = res.candidates.iter().filter(|c| c.feasible).count();
        let _ = writeln!(
            s,
            "\nLayout search: {} candidates (theta_s x disc height x stroke{}), {feasible} feasible; criterion {}",
            res.candidates.len(),
            if setup.search.search_joint_radii { " x joint circles" } else { "" },
            res.criterion.name()
        );
        let _ = writeln!(
            s,
            "  constraints: stroke ends, joint limits, retracted length >= stroke + {:.0} mm, legs >= {:.0} mm apart, piston force inside the stall band",
            opts.dead_length * 1e3,
            opts.leg_diameter * 1e3
        );
        let _ = writeln!(s, "  best feasible design per theta_s:");
        write_candidates(s, design_report::best_per_theta(res).into_iter());
        match res.best {
            Some(k) => {
                let b = &res.candidates[k];
                let _ = writeln!(
                    s,
                    "  chosen: theta_s {:.1} deg, joint circles {:.2}/{:.2} m, disc height {:.3} m, stroke {:.3} m: pump flow {:.2} L/min (no leakage), stroke used {:.1} mm, joints {:.1}/{:.1} deg, piston force {:.0} N",
                    b.layout.theta_s.to_degrees(),
                    b.layout.base_radius,
                    b.layout.platform_radius,
                    b.layout.height,
                    b.layout.stroke,
                    b.peak_displaced_flow_m3s / M3S_PER_LPM,
                    b.stroke_used_m * 1e3,
                    b.max_base_joint_angle_rad.to_degrees(),
                    b.max_platform_joint_angle_rad.to_degrees(),
                    b.peak_piston_force_n
                );
            }
            None => {
                let _ = writeln!(s, "  no feasible design in the search space");
            }
        }
    }

    let _ = writeln!(s, "\nAssumptions");
    for a in design_report::all_assumptions(&setup.plant, &setup.options, setup.theta_s) {
        let _ = writeln!(s, "  - {a}");
    }
}

fn write_check(s: &mut String, c: &Check) {
    let (k, u) = shown(c.unit);
    let (req, avail) = (c.required * k, c.available * k);
    if c.unit == Unit::Dimensionless {
        let _ = writeln!(
            s,
            "  {:<40} {:>12} {:>12} {:>12} {:>7}",
            c.name,
            if c.ok { "yes" } else { "no" },
            "",
            "",
            if c.ok { "ok" } else { "FAIL" }
        );
        return;
    }
    let fmt = |v: f64| format!("{v:.2} {u}");
    let _ = writeln!(
        s,
        "  {:<40} {:>12} {:>12} {:>12} {:>7}",
        c.name,
        fmt(req),
        fmt(avail),
        format!("{:+.0} %", 100.0 * c.relative_margin),
        if c.ok { "ok" } else { "FAIL" }
    );
}

fn write_candidates<'a>(s: &mut String, cands: impl Iterator<Item = &'a Candidate>) {
    let _ = writeln!(
        s,
        "  {:>7} {:>5} {:>5} {:>7} {:>7} {:>8} {:>8} {:>8} {:>9} {:>9} {:>8} {:>8}  {}",
        "theta_s",
        "r_b",
        "r_t",
        "height",
        "stroke",
        "used",
        "joint B",
        "joint P",
        "Q displ",
        "|F| pist",
        "l_min",
        "leg gap",
        "limits broken"
    );
    let _ = writeln!(
        s,
        "  {:>7} {:>5} {:>5} {:>7} {:>7} {:>8} {:>8} {:>8} {:>9} {:>9} {:>8} {:>8}",
        "[deg]", "[m]", "[m]", "[m]", "[m]", "[mm]", "[deg]", "[deg]", "[L/min]", "[N]", "[m]", "[mm]"
    );
    for c in cands {
        let _ = writeln!(
            s,
            "  {:>7.1} {:>5.2} {:>5.2} {:>7.3} {:>7.3} {:>8.1} {:>8.2} {:>8.2} {:>9.2} {:>9.0} {:>8.3} {:>8.1}  {}",
            c.layout.theta_s.to_degrees(),
            c.layout.base_radius,
            c.layout.platform_radius,
            c.layout.height,
            c.layout.stroke,
            c.stroke_used_m * 1e3,
            c.max_base_joint_angle_rad.to_degrees(),
            c.max_platform_joint_angle_rad.to_degrees(),
            c.peak_displaced_flow_m3s / M3S_PER_LPM,
            c.peak_piston_force_n,
            c.retracted_length_m,
            c.min_leg_distance_m * 1e3,
            if c.feasible { "-".to_string() } else { c.violations.join("; ") }
        );
    }
}

// ---------------------------------------------------------------------------
// identify

fn read_file(path: &std::path::Path) -> Result<String, CliError> {
    stewart_sim::input::read_text(path).map_err(|e| CliError::Failed(format!("{}: cannot read: {e}", path.display())))
}

/// `stewart identify valve|friction FILE.csv`.
pub fn identify(args: &IdentifyArgs, out: &mut impl Write) -> Result<Status, CliError> {
    // before the file is read: a large file takes a while
    let stop = stop_flag();
    let hook = || stop.load(Ordering::Relaxed);
    let cancel = Cancel::new(&hook);
    match &args.what {
        IdentifyWhat::Valve(a) => identify_valve_cmd(a, &cancel, out),
        IdentifyWhat::Friction(a) => identify_friction_cmd(a, &cancel, out),
    }
}

/// A malformed line of the data file: refused input (exit 2), as a malformed
/// options or scenario file is.
fn csv_error(path: &std::path::Path, e: &stewart_core::DataError) -> CliError {
    crate::common::invalid(e.clone().in_file(path.display().to_string()))
}

fn identify_valve_cmd(a: &ValveArgs, cancel: &Cancel, out: &mut impl Write) -> Result<Status, CliError> {
    // the options first: a bad flag is a usage error whatever the file
    let config = table_options(&a.options)?;
    let options =
        config.fit_options().map_err(|e| CliError::Usage(clap::error::ErrorKind::ValueValidation, e.to_string()))?;
    let text = read_file(&a.file)?;
    let points = valve_points_from_csv(&text).map_err(|e| csv_error(&a.file, &e))?;
    let fit = identify_valve(&points, &options, cancel).map_err(|e| identify_failed(&a.file, e))?;
    if a.json {
        let file = a.file.display().to_string();
        let v = design_report::valve_fit_json(Some(&file), points.len(), &fit, config.leakage_fraction.is_some());
        writeln!(out, "{}", serde_json::to_string_pretty(&v).map_err(failed)?)?;
    } else {
        let mut s = String::new();
        let _ = writeln!(
            s,
            "valve identification ([Bose] eq. 17, constrained least squares): {} points from {}",
            points.len(),
            a.file.display()
        );
        let _ = writeln!(
            s,
            "  model     Q = (c_v (|e| - e0)+ + 2 c_l) sqrt(dp_v / 2), e0 {:.2} V, e_max {:.1} V, c_v >= 0, c_l >= 0",
            fit.dead_band, fit.max_command
        );
        let _ = writeln!(
            s,
            "  c_v       {} L/min/V/sqrt(bar)   ({:.4e} m^3/(s V sqrt(Pa)))",
            plus_minus(fit.flow_coefficient / LPM_PER_SQRT_BAR, fit.flow_coefficient_std / LPM_PER_SQRT_BAR, 4),
            fit.flow_coefficient
        );
        let tied = if config.leakage_fraction.is_some() { " (tied to c_v by the leakage fraction)" } else { "" };
        let _ = writeln!(
            s,
            "  c_l       {} L/min/sqrt(bar)     ({:.4e} m^3/(s sqrt(Pa))){tied}",
            plus_minus(fit.leakage_coefficient / LPM_PER_SQRT_BAR, fit.leakage_coefficient_std / LPM_PER_SQRT_BAR, 4),
            fit.leakage_coefficient
        );
        let _ = writeln!(s, "  leakage   {:.1} % of rated flow", 100.0 * fit.leakage_fraction);
        let _ = writeln!(
            s,
            "  residual  RMS {:.3} L/min, largest {:.3} L/min",
            fit.residual_rms / M3S_PER_LPM,
            fit.residual_max / M3S_PER_LPM
        );
        out.write_all(s.as_bytes())?;
    }
    Ok(Status::Ok)
}

fn identify_friction_cmd(a: &FrictionArgs, cancel: &Cancel, out: &mut impl Write) -> Result<Status, CliError> {
    // the options first: a bad flag is a usage error whatever the file
    let config = table_options(&a.options)?;
    let options =
        config.fit_options().map_err(|e| CliError::Usage(clap::error::ErrorKind::ValueValidation, e.to_string()))?;
    let text = read_file(&a.file)?;
    let samples = friction_samples_from_csv(&text).map_err(|e| csv_error(&a.file, &e))?;
    let fit = identify_friction(&samples, &options, cancel).map_err(|e| identify_failed(&a.file, e))?;
    if a.json {
        let file = a.file.display().to_string();
        let v = design_report::friction_fit_json(Some(&file), samples.len(), &fit);
        writeln!(out, "{}", serde_json::to_string_pretty(&v).map_err(failed)?)?;
    } else {
        let mut s = String::new();
        let _ = writeln!(
            s,
            "friction identification (docs/model.md §7 curve, constrained least squares): {} samples from {}",
            samples.len(),
            a.file.display()
        );
        let _ = writeln!(
            s,
            "  model      F = b v + (Fc + (Fs - Fc) exp(-(v/v_s)^2)) tanh(v/v_eps) per side; b, Fc >= 0, Fs >= Fc"
        );
        let _ = writeln!(
            s,
            "  {:<11} {:>20} {:>16} {:>16} {:>8}",
            "side", "viscous b [N s/m]", "Coulomb Fc [N]", "static Fs [N]", "samples"
        );
        for (name, p, e, n) in [
            ("extension", fit.extension, fit.extension_std, fit.extension_samples),
            ("retraction", fit.retraction, fit.retraction_std, fit.retraction_samples),
        ] {
            let _ = writeln!(
                s,
                "  {:<11} {:>20} {:>16} {:>16} {:>8}",
                name,
                plus_minus(p[0], e[0], 1),
                plus_minus(p[1], e[1], 1),
                plus_minus(p[2], e[2], 1),
                n
            );
        }
        let how = if config.stribeck_speed.is_some() { "given" } else { "searched" };
        let _ = writeln!(
            s,
            "  v_s        {:.2} mm/s ({how}); v_eps {:.2} mm/s (given)",
            fit.stribeck_speed * 1e3,
            fit.regularisation_speed * 1e3
        );
        let _ = writeln!(s, "  residual   RMS {:.2} N, largest {:.2} N", fit.residual_rms, fit.residual_max);
        out.write_all(s.as_bytes())?;
    }
    Ok(Status::Ok)
}
