//! The JSON layout of the sizing report (`stewart design --json`), the
//! layout search and the identifications (`stewart identify valve|friction
//! --json`), shared by the CLI and the Python bindings.
//!
//! SI unless a key names its unit (`_lpm`, `_bar`, `_deg`). Objects are
//! `serde_json::Value`s; the callers print them or turn them into dicts.
//!
//! The report's prose lives here too: the assumptions behind the numbers in
//! words ([`assumptions`], [`bose_assumptions`]) and the units a reader sees
//! (mm, deg, bar, L/min, mA: [`shown`]); the core's report is SI only.

use serde_json::{Map, Value, json};
use stewart_core::cancel::{Cancel, Interrupted};
use stewart_core::design::identify::{FrictionFit, ValveFit};
use stewart_core::design::{
    BOSE_REPORTED_PEAK_FLOW_LPM, COMMAND_SEARCH_FACTOR, Candidate, DesignOptions, M3S_PER_LPM, MotionSizing,
    SearchOptions, SearchResult, SearchSpace, SizingReport, Unit, evaluate_layout,
};
use stewart_core::dynamics::{GRAVITY, LegInertia};
use stewart_core::hydraulics::{LPM_PER_SQRT_BAR, Valve};
use stewart_core::kinematics::{BOSE_DEFAULT_THETA_S, BoseLayout};
use stewart_core::plant::Plant;

/// How a quantity in `unit` is shown to a reader: the SI value times the
/// factor, in the named unit (mm, deg, N, bar, L/min, V, mA; "" for a
/// yes/no check).
pub fn shown(unit: Unit) -> (f64, &'static str) {
    match unit {
        Unit::Metre => (1e3, "mm"),
        Unit::Radian => (180.0 / std::f64::consts::PI, "deg"),
        Unit::Newton => (1.0, "N"),
        Unit::Pascal => (1e-5, "bar"),
        Unit::CubicMetrePerSecond => (1.0 / M3S_PER_LPM, "L/min"),
        Unit::Volt => (1.0, "V"),
        Unit::Ampere => (1e3, "mA"),
        Unit::Hertz => (1.0, "Hz"),
        Unit::Dimensionless => (1.0, ""),
    }
}

/// The key of a motion's peak valve command: `_a` for a servovalve, `_v`
/// for the proportional valve.
pub fn command_key(unit: Unit) -> &'static str {
    if unit == Unit::Ampere { "peak_valve_command_a" } else { "peak_valve_command_v" }
}

/// A motion's peaks: every field of `MotionSizing` but `name`, the command
/// keyed by its unit (see [`command_key`]), with the flows in L/min, the
/// pressure in bar and the joint angle in degrees added.
pub fn motion_json(m: &MotionSizing, unit: Unit) -> Result<Value, serde_json::Error> {
    let mut v = serde_json::to_value(m)?;
    if let Value::Object(o) = &mut v {
        o.remove("name");
        o.remove("peak_valve_command");
        o.insert(command_key(unit).into(), json!(m.peak_valve_command));
        o.insert("peak_supply_flow_lpm".into(), json!(m.peak_supply_flow_m3s / M3S_PER_LPM));
        o.insert("peak_displaced_flow_lpm".into(), json!(m.peak_displaced_flow_m3s / M3S_PER_LPM));
        o.insert("peak_pressure_bar".into(), json!(m.peak_pressure_pa * 1e-5));
        o.insert("max_joint_angle_deg".into(), json!(m.max_joint_angle_rad.to_degrees()));
    }
    Ok(v)
}

/// One evaluated layout of the θs sweep or the search.
pub fn candidate_json(c: &Candidate) -> Value {
    json!({
        "theta_s_deg": c.layout.theta_s.to_degrees(),
        "height_m": c.layout.height,
        "stroke_m": c.layout.stroke,
        "base_radius_m": c.layout.base_radius,
        "platform_radius_m": c.layout.platform_radius,
        "feasible": c.feasible,
        "violations": c.violations,
        "stroke_used_m": c.stroke_used_m,
        "min_clearance_m": c.min_clearance_m,
        "retracted_length_m": c.retracted_length_m,
        "max_base_joint_angle_rad": c.max_base_joint_angle_rad,
        "max_platform_joint_angle_rad": c.max_platform_joint_angle_rad,
        "peak_displaced_flow_m3s": c.peak_displaced_flow_m3s,
        "peak_displaced_flow_lpm": c.peak_displaced_flow_m3s / M3S_PER_LPM,
        "peak_piston_force_n": c.peak_piston_force_n,
        "min_leg_distance_m": c.min_leg_distance_m,
    })
}

/// For each θs (ascending), the best feasible candidate by the search's
/// criterion; a θs without a feasible candidate is left out.
pub fn best_per_theta(s: &SearchResult) -> Vec<&Candidate> {
    let mut thetas: Vec<f64> = s.candidates.iter().map(|c| c.layout.theta_s).collect();
    thetas.sort_by(f64::total_cmp);
    thetas.dedup();
    thetas
        .iter()
        .filter_map(|t| {
            s.candidates.iter().filter(|c| c.feasible && c.layout.theta_s == *t).min_by(|a, b| {
                let (ka, kb) = (s.criterion.cost(a), s.criterion.cost(b));
                ka.0.total_cmp(&kb.0).then(ka.1.total_cmp(&kb.1))
            })
        })
        .collect()
}

/// The θs sweep of the report: the bose layout at `theta_s` [rad] with each
/// θs of [`SearchSpace::theta_sweep`], at the layout's height and stroke;
/// `cancel` is checked at every sample.
pub fn theta_sweep(
    plant: &Plant,
    theta_s: f64,
    legs: LegInertia,
    cancel: &Cancel,
) -> Result<Vec<Candidate>, Interrupted> {
    let layout = BoseLayout::bose(theta_s);
    let options = SearchOptions { legs, ..SearchOptions::bose(&layout) };
    SearchSpace::theta_sweep(&layout)
        .theta_s
        .iter()
        .map(|&t| evaluate_layout(plant, &BoseLayout { theta_s: t, ..layout }, &options, cancel))
        .collect()
}

/// A search as the `search` entry of the report: the criterion, how many
/// candidates and how many feasible, the best and the best per θs.
pub fn search_summary_json(s: &SearchResult) -> Value {
    json!({
        "criterion": s.criterion.name(),
        "candidates": s.candidates.len(),
        "feasible": s.candidates.iter().filter(|c| c.feasible).count(),
        "best": s.best.map(|k| candidate_json(&s.candidates[k])),
        "pareto_by_theta_s": best_per_theta(s).into_iter().map(candidate_json).collect::<Vec<_>>(),
    })
}

/// A whole search: every candidate in grid order, the index of the best
/// and, as in [`search_summary_json`], the best and the best per θs.
pub fn search_json(s: &SearchResult) -> Value {
    json!({
        "criterion": s.criterion.name(),
        "candidates": s.candidates.iter().map(candidate_json).collect::<Vec<_>>(),
        "feasible": s.candidates.iter().filter(|c| c.feasible).count(),
        "best_index": s.best,
        "best": s.best.map(|k| candidate_json(&s.candidates[k])),
        "pareto_by_theta_s": best_per_theta(s).into_iter().map(candidate_json).collect::<Vec<_>>(),
    })
}

/// The sizing report of `plant`, the preset `preset` (θs `theta_s` [rad]
/// for the bose preset, `None` otherwise), with the θs sweep and the search
/// when given, as `stewart design --json` prints it.
pub fn report_json(
    preset: &str,
    theta_s: Option<f64>,
    plant: &Plant,
    r: &SizingReport,
    sweep: Option<&[Candidate]>,
    search: Option<&SearchResult>,
) -> Result<Value, serde_json::Error> {
    let unit = r.command_unit;
    let mut motions = Map::new();
    for m in &r.motions {
        motions.insert(m.name.clone(), motion_json(m, unit)?);
    }
    motions.insert("overall".into(), motion_json(&r.overall, unit)?);
    let mut o = Map::new();
    o.insert("preset".into(), json!(preset));
    if let Some(t) = theta_s {
        o.insert("theta_s_deg".into(), json!(t.to_degrees()));
    }
    o.insert("command_unit".into(), json!(unit.symbol()));
    o.insert("supply_pressure_pa".into(), json!(r.supply_pressure_pa));
    o.insert("supply_pressure_bar".into(), json!(r.supply_pressure_pa * 1e-5));
    o.insert("tank_pressure_pa".into(), json!(r.tank_pressure_pa));
    o.insert("motions".into(), Value::Object(motions));
    o.insert("overall".into(), motion_json(&r.overall, unit)?);
    o.insert("checks".into(), serde_json::to_value(&r.checks)?);
    o.insert("adequate".into(), json!(r.adequate));
    let n = &r.natural_frequencies;
    o.insert(
        "natural_frequencies".into(),
        json!({
            "neutral_hz": n.neutral_hz,
            "neutral_dominant": n.neutral_dominant,
            "lowest_hz": n.lowest_hz,
            "lowest_dominant": n.lowest_dominant,
            "lowest_motion": n.lowest_motion,
            "lowest_time_s": n.lowest_time,
            "frequency_ratio": r.options.frequency_ratio,
            "control_bandwidth_hz": r.options.control_bandwidth,
            "max_control_bandwidth_hz": n.max_control_bandwidth_hz,
        }),
    );
    if theta_s.is_some()
        && let Some(h) = r.motion("heave")
    {
        o.insert(
            "bose_comparison".into(),
            json!({
                "reported_peak_pump_flow_lpm": BOSE_REPORTED_PEAK_FLOW_LPM,
                "heave_peak_displaced_flow_lpm": h.peak_displaced_flow_m3s / M3S_PER_LPM,
                "relative_difference": h.peak_displaced_flow_m3s / M3S_PER_LPM / BOSE_REPORTED_PEAK_FLOW_LPM - 1.0,
                "heave_peak_supply_flow_with_leakage_lpm": h.peak_supply_flow_m3s / M3S_PER_LPM,
            }),
        );
    }
    if let Some(cands) = sweep {
        o.insert("theta_sweep".into(), Value::Array(cands.iter().map(candidate_json).collect()));
    }
    if let Some(s) = search {
        o.insert("search".into(), search_summary_json(s));
    }
    o.insert("assumptions".into(), json!(all_assumptions(plant, &r.options, theta_s)));
    Ok(Value::Object(o))
}

/// `value` with `"file": file` added when a file is given.
fn with_file(mut value: Value, file: Option<&str>) -> Value {
    if let (Some(f), Value::Object(o)) = (file, &mut value) {
        o.insert("file".into(), json!(f));
    }
    value
}

/// A valve fit from `points` catalogue points (from `file` when given) as
/// `stewart identify valve --json` prints it; `tied`: `c_l` was tied to
/// `c_v` by a leakage fraction.
pub fn valve_fit_json(file: Option<&str>, points: usize, fit: &ValveFit, tied: bool) -> Value {
    let value = json!({
        "points": points,
        "leakage_model": if tied { "fraction" } else { "free" },
        "flow_coefficient_si": fit.flow_coefficient,
        "leakage_coefficient_si": fit.leakage_coefficient,
        "flow_coefficient_std_si": fit.flow_coefficient_std,
        "leakage_coefficient_std_si": fit.leakage_coefficient_std,
        "c_v_lpm_per_v_sqrt_bar": fit.flow_coefficient / LPM_PER_SQRT_BAR,
        "c_l_lpm_per_sqrt_bar": fit.leakage_coefficient / LPM_PER_SQRT_BAR,
        "c_v_std_lpm_per_v_sqrt_bar": fit.flow_coefficient_std / LPM_PER_SQRT_BAR,
        "c_l_std_lpm_per_sqrt_bar": fit.leakage_coefficient_std / LPM_PER_SQRT_BAR,
        "leakage_fraction": fit.leakage_fraction,
        "dead_band_v": fit.dead_band,
        "max_command_v": fit.max_command,
        "residual_rms_m3s": fit.residual_rms,
        "residual_rms_lpm": fit.residual_rms / M3S_PER_LPM,
        "residual_max_lpm": fit.residual_max / M3S_PER_LPM,
    });
    with_file(value, file)
}

/// A friction fit from `samples` samples (from `file` when given) as
/// `stewart identify friction --json` prints it.
pub fn friction_fit_json(file: Option<&str>, samples: usize, fit: &FrictionFit) -> Value {
    let side = |p: [f64; 3], e: [f64; 3], n: usize| {
        json!({
            "viscous_n_s_m": p[0], "coulomb_n": p[1], "static_n": p[2],
            "viscous_std": e[0], "coulomb_std": e[1], "static_std": e[2], "samples": n,
        })
    };
    let value = json!({
        "samples": samples,
        "extension": side(fit.extension, fit.extension_std, fit.extension_samples),
        "retraction": side(fit.retraction, fit.retraction_std, fit.retraction_samples),
        "stribeck_speed_m_s": fit.stribeck_speed,
        "regularisation_speed_m_s": fit.regularisation_speed,
        "residual_rms_n": fit.residual_rms,
        "residual_max_n": fit.residual_max,
    });
    with_file(value, file)
}

/// The assumptions behind a report, in words, with the values used.
pub fn assumptions(plant: &Plant, options: &DesignOptions) -> Vec<String> {
    let p = plant.params();
    let g = &p.geometry;
    let c = &p.cylinder;
    let l = &options.legs;
    let f = &p.friction;
    let e = &options.envelope;
    let mut a = vec![
        format!(
            "basic motions from neutral to the {} (surge/sway/heave {:.3}/{:.3}/{:.3} m, roll/pitch/yaw {:.1}/{:.1}/{:.1} deg), trapezoidal speed profiles at {:.2} m/s, {:.1} m/s^2, {:.1} deg/s, {:.0} deg/s^2",
            if options.both_directions { "+ and - envelope limits" } else { "+ envelope limit" },
            e.amplitude[0],
            e.amplitude[1],
            e.amplitude[2],
            e.amplitude[3].to_degrees(),
            e.amplitude[4].to_degrees(),
            e.amplitude[5].to_degrees(),
            e.max_speed,
            e.max_acceleration,
            e.max_angular_speed.to_degrees(),
            e.max_angular_acceleration.to_degrees()
        ),
        format!("samples every {:.1} ms plus the instants where the speed profile changes phase", options.dt * 1e3),
        format!(
            "legs: cylinder body {:.2} kg at {:.3} m from the base joint (I {:.4} kg m^2), piston body {:.2} kg at {:.3} m from the platform joint (I {:.4} kg m^2)",
            l.cylinder_mass, l.cylinder_centre, l.cylinder_inertia, l.piston_mass, l.piston_centre, l.piston_inertia
        ),
        "full joint reactions: the transverse force at the platform joint from the leg's moment balance about the base joint (not [Bose] eq. 13a's force sum); the axial force from the piston's balance ([Bose] eq. 11 plus the piston's weight)".to_string(),
        format!(
            "friction per leg (regularised Stribeck curve, docs/model.md §7): extension b {:.1} N s/m, Fc {:.1} N, Fs {:.1} N; retraction b {:.2} N s/m, Fc {:.1} N, Fs {:.1} N; v_s {:.1} mm/s, v_eps {:.1} mm/s",
            f.extension.viscous,
            f.extension.coulomb,
            f.extension.breakaway,
            f.retraction.viscous,
            f.retraction.coulomb,
            f.retraction.breakaway,
            f.stribeck_speed * 1e3,
            f.regularisation_speed * 1e3
        ),
        format!(
            "cylinder A1 {:.4e} m^2, A2 {:.4e} m^2, stroke {:.3} m (legs {:.4}-{:.4} m, mid-stroke at neutral), internal leakage {:.1e} m^3/(s Pa)",
            c.cap_area,
            c.rod_area,
            g.stroke(),
            g.min_length(),
            g.max_length(),
            c.internal_leakage
        ),
        "steady, incompressible chamber flows (the areas times the leg speed, plus internal leakage): compressibility and the dead volumes play no part in the inverse analysis".to_string(),
        format!(
            "supply at constant {:.1} bar, tank {:.1} bar (absolute); the pump flow counts every valve's leakage; the displaced flow (no leakage) is [Bose]'s pump flow",
            p.supply.pressure * 1e-5,
            p.supply.tank_pressure * 1e-5
        ),
        format!(
            "pump rated flow {:.1} L/min and cylinder rated pressure {:.0} bar for the adequacy checks",
            options.components.pump_max_flow / M3S_PER_LPM,
            options.components.cylinder_rated_pressure * 1e-5
        ),
        format!("gravity {GRAVITY} m/s^2 along -z"),
    ];
    match p.valve {
        Valve::Proportional(v) => a.push(format!(
            "proportional valve ([Bose] eq. 10, 17): c_v {:.4} L/min/V/sqrt(bar), c_l {:.4} L/min/sqrt(bar), e_max {:.1} V, dead band {:.2} V, laminar blend below {:.2} bar; commands solved beyond e_max up to {:.0}x (then flagged)",
            v.flow_coefficient / LPM_PER_SQRT_BAR,
            v.leakage_coefficient / LPM_PER_SQRT_BAR,
            v.max_command,
            v.dead_band,
            v.transition_pressure * 1e-5,
            COMMAND_SEARCH_FACTOR
        )),
        Valve::Servo(v) => a.push(format!(
            "servovalve bridge (docs/model.md §6.2): K1 {:.3e}, K01 {:.3e}, i_max {:.1} mA, laminar blend below {:.2} bar",
            v.k1,
            v.k01,
            v.rated_current * 1e3,
            v.transition_pressure * 1e-5
        )),
    }
    match g.joint_limits() {
        Some(lim) => a.push(format!(
            "joint limits {:.1} deg (base), {:.1} deg (platform), angles measured from the neutral leg axis ([Bose] eq. 6d-6e)",
            lim.base.to_degrees(),
            lim.platform.to_degrees()
        )),
        None => a.push("no joint-angle limits in this geometry".to_string()),
    }
    a
}

/// The assumptions specific to the [Bose] preset, with the `θs` used.
pub fn bose_assumptions(theta_s: f64) -> Vec<String> {
    vec![
        format!(
            "theta_s = {:.2} deg: [Bose] does not state it; {:.2} deg is the default, inferred from [Bose]'s 49.91 L/min (the displaced heave flow, no leakage, equals it there); any theta_s in (0, 30) deg gives 49.1-52.1 L/min",
            theta_s.to_degrees(),
            BOSE_DEFAULT_THETA_S.to_degrees()
        ),
        "[Bose]'s 49.91 L/min counts no valve leakage: with the 20 % leakage of its valve the pump delivers about 20 L/min more".to_string(),
        "moving mass 340 kg (payload 250 kg, plate 60 kg, joint frame 30 kg), inertia from the shapes (docs/model.md §2.2)".to_string(),
        "joint-angle limits 30 deg and the [D&P] friction values: [Bose] names both but gives no values".to_string(),
        "angular amplitudes 10 deg: [Bose] gives none".to_string(),
    ]
}

/// Every assumption of a report: the general ones and, for the bose preset
/// (θs `theta_s` [rad]), its own.
pub fn all_assumptions(plant: &Plant, options: &DesignOptions, theta_s: Option<f64>) -> Vec<String> {
    let mut a = assumptions(plant, options);
    a.extend(theta_s.map(bose_assumptions).unwrap_or_default());
    a
}
