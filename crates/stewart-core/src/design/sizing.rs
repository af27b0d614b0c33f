//! The sizing report ([Bose] §VI): the six basic motions run through the
//! inverse analysis, summarised per motion and overall, and the adequacy
//! checks of a chosen set of components, all in SI (the report's prose,
//! its assumptions in words and its edge units are stewart-sim's
//! `design_report`).

use super::inverse::{InverseAnalysis, InverseOptions, basic_motion_times, inverse_analysis};
use super::{DesignError, M3S_PER_LPM};
use crate::cancel::Cancel;
use crate::dynamics::LegInertia;
use crate::error::{ParameterError, positive};
use crate::hydraulics::{VAPOUR_PRESSURE, Valve};
use crate::kinematics::{Geometry, Pose};
use crate::plant::Plant;
use crate::trajectory::{Axis, BasicMotion, Envelope, Trajectory};
use serde::Serialize;

/// Peak values of one motion (or of all of them), SI units.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct MotionSizing {
    /// `surge`, …, `yaw`, or `overall`
    pub name: String,
    /// analysed time, summed over the runs [s]
    pub duration_s: f64,
    /// stroke the motion uses: the largest range of one leg's length [m]
    pub stroke_m: f64,
    /// shortest and longest leg length [m]
    pub min_length_m: f64,
    pub max_length_m: f64,
    /// smallest clearance to either end of the stroke [m] (negative: beyond it)
    pub min_clearance_m: f64,
    /// largest joint angle at either end [rad]
    pub max_joint_angle_rad: f64,
    pub max_base_joint_angle_rad: f64,
    pub max_platform_joint_angle_rad: f64,
    /// largest |axial leg force| over the legs [N]
    pub peak_leg_force_n: f64,
    /// largest |axial force| of each leg [N]
    pub peak_leg_forces_n: [f64; 6],
    /// signed extremes of the axial leg forces [N]
    pub min_leg_force_n: f64,
    pub max_leg_force_n: f64,
    /// largest |piston force| (with friction and piston inertia) [N]
    pub peak_piston_force_n: f64,
    /// largest transverse force through a platform joint [N]
    pub peak_transverse_force_n: f64,
    /// largest force through a platform / base joint [N]
    pub peak_platform_joint_force_n: f64,
    pub peak_base_joint_force_n: f64,
    /// largest |leg speed| [m/s] and |leg acceleration| [m/s²]
    pub peak_leg_speed_m_s: f64,
    pub peak_leg_acceleration_m_s2: f64,
    /// highest and lowest chamber pressure [Pa absolute]
    pub peak_pressure_pa: f64,
    pub min_pressure_pa: f64,
    /// largest |valve command| [V or A]
    pub peak_valve_command: f64,
    /// largest flow into / out of one cylinder chamber [m³/s]
    pub peak_cylinder_flow_m3s: f64,
    /// peak power pack flow, valve leakage included [m³/s]
    pub peak_supply_flow_m3s: f64,
    /// peak flow displaced by the motion, no leakage ([Bose]'s figure) [m³/s]
    pub peak_displaced_flow_m3s: f64,
    /// peak hydraulic power `(ps − pT) Q_s` [W]
    pub peak_hydraulic_power_w: f64,
    /// whether every leg force of every sample was reachable by its valve
    pub all_reachable: bool,
}

/// Summarise runs of a motion; `geometry` gives the stroke ends.
pub fn summarise(name: &str, runs: &[&InverseAnalysis], geometry: &Geometry) -> MotionSizing {
    let (lmin, lmax) = (geometry.min_length(), geometry.max_length());
    let mut lo = [f64::INFINITY; 6];
    let mut hi = [f64::NEG_INFINITY; 6];
    let mut m = MotionSizing {
        name: name.to_string(),
        duration_s: 0.0,
        stroke_m: 0.0,
        min_length_m: f64::INFINITY,
        max_length_m: f64::NEG_INFINITY,
        min_clearance_m: f64::INFINITY,
        max_joint_angle_rad: 0.0,
        max_base_joint_angle_rad: 0.0,
        max_platform_joint_angle_rad: 0.0,
        peak_leg_force_n: 0.0,
        peak_leg_forces_n: [0.0; 6],
        min_leg_force_n: f64::INFINITY,
        max_leg_force_n: f64::NEG_INFINITY,
        peak_piston_force_n: 0.0,
        peak_transverse_force_n: 0.0,
        peak_platform_joint_force_n: 0.0,
        peak_base_joint_force_n: 0.0,
        peak_leg_speed_m_s: 0.0,
        peak_leg_acceleration_m_s2: 0.0,
        peak_pressure_pa: f64::NEG_INFINITY,
        min_pressure_pa: f64::INFINITY,
        peak_valve_command: 0.0,
        peak_cylinder_flow_m3s: 0.0,
        peak_supply_flow_m3s: 0.0,
        peak_displaced_flow_m3s: 0.0,
        peak_hydraulic_power_w: 0.0,
        all_reachable: true,
    };
    let mut any_valve = false;
    for run in runs {
        if let (Some(a), Some(b)) = (run.samples.first(), run.samples.last()) {
            m.duration_s += b.time - a.time;
        }
        any_valve |= run.valve_solved;
        for s in &run.samples {
            for i in 0..6 {
                let l = s.lengths[i];
                lo[i] = lo[i].min(l);
                hi[i] = hi[i].max(l);
                m.min_clearance_m = m.min_clearance_m.min(l - lmin).min(lmax - l);
                m.max_base_joint_angle_rad = m.max_base_joint_angle_rad.max(s.base_joint_angles[i]);
                m.max_platform_joint_angle_rad = m.max_platform_joint_angle_rad.max(s.platform_joint_angles[i]);
                let f = s.leg_forces[i];
                m.peak_leg_forces_n[i] = m.peak_leg_forces_n[i].max(f.abs());
                m.min_leg_force_n = m.min_leg_force_n.min(f);
                m.max_leg_force_n = m.max_leg_force_n.max(f);
                m.peak_piston_force_n = m.peak_piston_force_n.max(s.piston_forces[i].abs());
                m.peak_transverse_force_n = m.peak_transverse_force_n.max(s.transverse_forces[i]);
                m.peak_platform_joint_force_n = m.peak_platform_joint_force_n.max(s.platform_joint_forces[i]);
                m.peak_base_joint_force_n = m.peak_base_joint_force_n.max(s.base_joint_forces[i]);
                m.peak_leg_speed_m_s = m.peak_leg_speed_m_s.max(s.leg_speeds[i].abs());
                m.peak_leg_acceleration_m_s2 = m.peak_leg_acceleration_m_s2.max(s.leg_accelerations[i].abs());
                m.peak_cylinder_flow_m3s = m.peak_cylinder_flow_m3s.max(s.cap_flows[i].abs()).max(s.rod_flows[i].abs());
                if run.valve_solved {
                    m.peak_pressure_pa = m.peak_pressure_pa.max(s.cap_pressures[i]).max(s.rod_pressures[i]);
                    m.min_pressure_pa = m.min_pressure_pa.min(s.cap_pressures[i]).min(s.rod_pressures[i]);
                    m.peak_valve_command = m.peak_valve_command.max(s.commands[i].abs());
                    m.all_reachable &= s.reachable[i];
                }
            }
            m.peak_supply_flow_m3s = m.peak_supply_flow_m3s.max(s.supply_flow);
            m.peak_displaced_flow_m3s = m.peak_displaced_flow_m3s.max(s.displaced_flow);
            m.peak_hydraulic_power_w = m.peak_hydraulic_power_w.max(s.hydraulic_power);
        }
    }
    for i in 0..6 {
        if lo[i] <= hi[i] {
            m.stroke_m = m.stroke_m.max(hi[i] - lo[i]);
            m.min_length_m = m.min_length_m.min(lo[i]);
            m.max_length_m = m.max_length_m.max(hi[i]);
        }
    }
    if !any_valve {
        m.peak_pressure_pa = 0.0;
        m.min_pressure_pa = 0.0;
        m.all_reachable = false;
    }
    for v in [
        &mut m.min_length_m,
        &mut m.max_length_m,
        &mut m.min_clearance_m,
        &mut m.min_leg_force_n,
        &mut m.max_leg_force_n,
    ] {
        if !v.is_finite() {
            *v = 0.0;
        }
    }
    m.max_joint_angle_rad = m.max_base_joint_angle_rad.max(m.max_platform_joint_angle_rad);
    m.peak_leg_force_n = m.peak_leg_forces_n.iter().fold(0.0, |a, b| a.max(*b));
    m
}

/// The components whose adequacy is checked, beyond those in the plant
/// (cylinder stroke and areas, valve rating, supply pressure).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Components {
    /// the pump's rated flow [m³/s]
    pub pump_max_flow: f64,
    /// the cylinders' rated pressure [Pa absolute]
    pub cylinder_rated_pressure: f64,
}

impl Components {
    /// The project's choice for the [Bose] set (the paper names no pump
    /// size and no cylinder rating): a 100 L/min pump, which covers the
    /// valve leakage of 20 % of rated flow on top of [Bose]'s 49.91 L/min,
    /// and cylinders of a 160 bar series.
    pub fn bose() -> Self {
        Self { pump_max_flow: 100.0 * M3S_PER_LPM, cylinder_rated_pressure: 160e5 }
    }

    pub fn validate(&self) -> Result<(), ParameterError> {
        positive("components.pump_max_flow", self.pump_max_flow)?;
        positive("components.cylinder_rated_pressure", self.cylinder_rated_pressure)?;
        Ok(())
    }
}

/// How the sizing report is produced.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct DesignOptions {
    pub envelope: Envelope,
    pub legs: LegInertia,
    /// sample step [s]
    pub dt: f64,
    /// analyse each basic motion towards both envelope limits (`+` and `−`);
    /// off, only towards `+limit` as [Bose] §VI describes
    pub both_directions: bool,
    pub components: Components,
    /// the closed loop's bandwidth the platform is to allow [Hz]; when given,
    /// a check that the lowest hydraulic natural frequency over the motions
    /// is at least `frequency_ratio` times it
    pub control_bandwidth: Option<f64>,
    /// the least ratio of the lowest hydraulic natural frequency to the
    /// control bandwidth (3, the usual rule for hydraulic motion bases)
    pub frequency_ratio: f64,
}

impl DesignOptions {
    /// [Bose] envelope, the [Bose] leg estimate, 1 ms samples, both
    /// directions, [`Components::bose`], no control bandwidth required and
    /// the frequency ratio 3.
    pub fn bose() -> Self {
        Self {
            envelope: Envelope::default(),
            legs: LegInertia::bose(),
            dt: 1e-3,
            both_directions: true,
            components: Components::bose(),
            control_bandwidth: None,
            frequency_ratio: 3.0,
        }
    }

    pub fn validate(&self) -> Result<(), ParameterError> {
        self.envelope.validate()?;
        self.legs.validate()?;
        positive("dt", self.dt)?;
        if self.dt > 0.1 {
            return Err(ParameterError::new("dt", self.dt, "must be at most 0.1 s to resolve the speed ramps"));
        }
        if let Some(b) = self.control_bandwidth {
            positive("control_bandwidth", b)?;
        }
        positive("frequency_ratio", self.frequency_ratio)?;
        self.components.validate()
    }
}

/// The SI unit of a checked quantity (serialised as its symbol).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
pub enum Unit {
    #[serde(rename = "m")]
    Metre,
    #[serde(rename = "rad")]
    Radian,
    #[serde(rename = "N")]
    Newton,
    #[serde(rename = "Pa")]
    Pascal,
    #[serde(rename = "m3/s")]
    CubicMetrePerSecond,
    #[serde(rename = "V")]
    Volt,
    #[serde(rename = "A")]
    Ampere,
    #[serde(rename = "Hz")]
    Hertz,
    /// a yes/no check
    #[serde(rename = "-")]
    Dimensionless,
}

impl Unit {
    /// The SI symbol.
    pub fn symbol(self) -> &'static str {
        match self {
            Unit::Metre => "m",
            Unit::Radian => "rad",
            Unit::Newton => "N",
            Unit::Pascal => "Pa",
            Unit::CubicMetrePerSecond => "m3/s",
            Unit::Volt => "V",
            Unit::Ampere => "A",
            Unit::Hertz => "Hz",
            Unit::Dimensionless => "-",
        }
    }
}

/// One adequacy check: a required value against what the chosen component offers.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Check {
    /// what is checked
    pub name: String,
    /// the quantity's SI unit
    pub unit: Unit,
    /// the required value
    pub required: f64,
    /// the limit the component offers
    pub available: f64,
    /// `true`: required must not exceed available; `false`: must not fall below it
    pub upper_limit: bool,
    /// distance to the limit in `unit`, positive when inside
    pub margin: f64,
    /// margin as a fraction of the limit's scale
    pub relative_margin: f64,
    pub ok: bool,
}

impl Check {
    fn upper(name: &str, unit: Unit, required: f64, available: f64) -> Self {
        let margin = available - required;
        let scale = available.abs().max(1e-300);
        Self {
            name: name.to_string(),
            unit,
            required,
            available,
            upper_limit: true,
            margin,
            relative_margin: margin / scale,
            ok: margin >= 0.0,
        }
    }
    fn lower(name: &str, unit: Unit, required: f64, available: f64, scale: f64) -> Self {
        let margin = required - available;
        Self {
            name: name.to_string(),
            unit,
            required,
            available,
            upper_limit: false,
            margin,
            relative_margin: margin / scale.abs().max(1e-300),
            ok: margin >= 0.0,
        }
    }
}

/// One analysed run of a basic motion.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct MotionRun {
    pub axis: String,
    /// +1 towards `+limit`, −1 towards `−limit`
    pub direction: f64,
    pub analysis: InverseAnalysis,
}

/// The hydraulic natural frequencies over the motions of a sizing report
/// ([`Plant::natural_frequencies`] with the report's legs).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct EnvelopeModes {
    /// the six at the neutral pose [Hz], ascending
    pub neutral_hz: [f64; 6],
    /// their dominant degrees of freedom
    pub neutral_dominant: [&'static str; 6],
    /// the lowest over the sampled poses of every run [Hz]
    pub lowest_hz: f64,
    /// its dominant degree of freedom
    pub lowest_dominant: &'static str,
    /// the run (e.g. `roll+`) and the time in it [s] where it occurs
    pub lowest_motion: String,
    pub lowest_time: f64,
    /// `lowest_hz / frequency_ratio`: the highest control bandwidth the
    /// platform allows at the required ratio [Hz]
    pub max_control_bandwidth_hz: f64,
}

/// The most poses of a run at which [`EnvelopeModes`] evaluates the modes
/// (evenly spaced samples, the run's last included).
pub const MODE_POSES_PER_RUN: usize = 100;

/// The modes at neutral and over the runs' sampled poses.
fn envelope_modes(plant: &Plant, options: &DesignOptions, runs: &[MotionRun]) -> Result<EnvelopeModes, DesignError> {
    let mut params = plant.params().clone();
    params.legs = options.legs;
    let plant = Plant::new(params)?;
    let neutral = plant.natural_frequencies(plant.geometry().neutral())?;
    let mut out = EnvelopeModes {
        neutral_hz: neutral.frequencies,
        neutral_dominant: neutral.dominant,
        lowest_hz: neutral.frequencies[0],
        lowest_dominant: neutral.dominant[0],
        lowest_motion: "neutral".into(),
        lowest_time: 0.0,
        max_control_bandwidth_hz: 0.0,
    };
    for run in runs {
        let samples = &run.analysis.samples;
        let stride = samples.len().div_ceil(MODE_POSES_PER_RUN).max(1);
        let picked = samples.iter().step_by(stride).chain(samples.last());
        for sample in picked {
            let pose = Pose::from_wxyz(sample.position, sample.orientation_wxyz)?;
            let modes = plant.natural_frequencies(&pose)?;
            if modes.frequencies[0] < out.lowest_hz {
                out.lowest_hz = modes.frequencies[0];
                out.lowest_dominant = modes.dominant[0];
                out.lowest_motion.clone_from(&run.analysis.name);
                out.lowest_time = sample.time;
            }
        }
    }
    out.max_control_bandwidth_hz = out.lowest_hz / options.frequency_ratio;
    Ok(out)
}

/// The sizing report ([Bose] §VI): per motion, overall, and the adequacy
/// of the chosen set.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SizingReport {
    /// per basic motion, in the order surge, sway, heave, roll, pitch, yaw
    pub motions: Vec<MotionSizing>,
    /// over all motions
    pub overall: MotionSizing,
    /// the adequacy checks of the chosen set, with margins
    pub checks: Vec<Check>,
    /// all checks passed
    pub adequate: bool,
    /// unit of the valve command: volts (proportional valve) or amperes (servovalve)
    pub command_unit: Unit,
    /// power pack pressure and tank pressure [Pa absolute]
    pub supply_pressure_pa: f64,
    pub tank_pressure_pa: f64,
    /// the lowest hydraulic natural frequency over the motions
    pub natural_frequencies: EnvelopeModes,
    /// the options the report was made with
    pub options: DesignOptions,
    /// the time series of every run (two per motion with `both_directions`)
    pub runs: Vec<MotionRun>,
}

impl SizingReport {
    /// The summary of a motion by name (`surge`, …, `yaw`, `overall`).
    pub fn motion(&self, name: &str) -> Option<&MotionSizing> {
        if name == "overall" { Some(&self.overall) } else { self.motions.iter().find(|m| m.name == name) }
    }
}

/// The most samples a sizing report keeps, over all its runs: each sample
/// is about 1 kB ([`InverseSample`](super::InverseSample)), so a report
/// holds at most about 250 MB; a finer `dt` is refused before any work.
pub const MAX_REPORT_SAMPLES: usize = 250_000;

/// Refuse a sample step `dt` [s] (the option `field`) that would give the
/// basic motions `motions` more than [`MAX_REPORT_SAMPLES`] samples in all,
/// counted before any is made: the uniform samples of each run plus its
/// phase-change instants.
pub(super) fn check_sample_count<'m>(
    field: &str,
    dt: f64,
    motions: impl Iterator<Item = &'m BasicMotion>,
) -> Result<(), ParameterError> {
    let (mut duration, mut runs) = (0.0, 0.0);
    for m in motions {
        duration += m.profile.duration();
        runs += 1.0;
    }
    let samples = duration / dt + 5.0 * runs;
    if samples > MAX_REPORT_SAMPLES as f64 {
        let finest = duration / (MAX_REPORT_SAMPLES as f64 - 5.0 * runs);
        return Err(ParameterError::new(
            field,
            dt,
            format!(
                "gives {samples:.3e} samples over the {runs} runs ({duration:.3} s of motion), more than the {MAX_REPORT_SAMPLES} a report keeps (about 1 kB each); use at least {finest:.3e} s"
            ),
        ));
    }
    Ok(())
}

/// The sizing report for `plant` (module docs): the six basic motions of the
/// envelope, summarised, and the adequacy checks. A `dt` that would give
/// more than [`MAX_REPORT_SAMPLES`] samples is refused; `cancel` is checked
/// at every sample.
pub fn size_design(plant: &Plant, options: &DesignOptions, cancel: &Cancel) -> Result<SizingReport, DesignError> {
    options.validate()?;
    let p = plant.params();
    let g = &p.geometry;
    let home = *g.neutral();
    let directions: &[f64] = if options.both_directions { &[1.0, -1.0] } else { &[1.0] };
    let motions: Vec<_> = Axis::ALL
        .into_iter()
        .flat_map(|axis| {
            directions.iter().map(move |&dir| {
                let mut env = options.envelope;
                for a in env.amplitude.iter_mut() {
                    *a *= dir;
                }
                (axis, dir, env.basic_motion(home, axis, 0.0))
            })
        })
        .collect();
    check_sample_count("dt", options.dt, motions.iter().map(|m| &m.2))?;
    let mut runs = Vec::new();
    for (axis, dir, motion) in motions {
        let times = basic_motion_times(&motion, options.dt)?;
        let name = format!("{}{}", axis.name(), if dir > 0.0 { "+" } else { "-" });
        let analysis = inverse_analysis(
            plant,
            &options.legs,
            &name,
            &Trajectory::Basic(motion),
            &times,
            &InverseOptions::default(),
            cancel,
        )?;
        runs.push(MotionRun { axis: axis.name().to_string(), direction: dir, analysis });
    }
    let motions: Vec<MotionSizing> = Axis::ALL
        .iter()
        .map(|axis| {
            let of_axis: Vec<&InverseAnalysis> =
                runs.iter().filter(|r| r.axis == axis.name()).map(|r| &r.analysis).collect();
            summarise(axis.name(), &of_axis, g)
        })
        .collect();
    let all: Vec<&InverseAnalysis> = runs.iter().map(|r| &r.analysis).collect();
    let overall = summarise("overall", &all, g);
    let mut checks = adequacy_checks(plant, &overall, &options.components);
    let natural_frequencies = envelope_modes(plant, options, &runs)?;
    if let Some(bandwidth) = options.control_bandwidth {
        let least = options.frequency_ratio * bandwidth;
        checks.push(Check::lower(
            &format!("lowest natural frequency ({} x bandwidth)", options.frequency_ratio),
            Unit::Hertz,
            natural_frequencies.lowest_hz,
            least,
            least,
        ));
    }
    let adequate = checks.iter().all(|c| c.ok);
    let command_unit = command_unit(&p.valve);
    Ok(SizingReport {
        motions,
        overall,
        adequate,
        checks,
        command_unit,
        supply_pressure_pa: p.supply.pressure,
        tank_pressure_pa: p.supply.tank_pressure,
        natural_frequencies,
        options: *options,
        runs,
    })
}

/// The unit of a valve's command.
fn command_unit(valve: &Valve) -> Unit {
    match valve {
        Valve::Proportional(_) => Unit::Volt,
        Valve::Servo(_) => Unit::Ampere,
    }
}

/// The adequacy checks of the chosen set against the overall peaks.
pub fn adequacy_checks(plant: &Plant, overall: &MotionSizing, components: &Components) -> Vec<Check> {
    let p = plant.params();
    let g = &p.geometry;
    let cyl = &p.cylinder;
    let (ps, pt) = (p.supply.pressure, p.supply.tank_pressure);
    let mut checks = vec![
        Check::upper("stroke used", Unit::Metre, overall.stroke_m, g.stroke()),
        Check::upper("longest leg", Unit::Metre, overall.max_length_m, g.max_length()),
        Check::lower("shortest leg", Unit::Metre, overall.min_length_m, g.min_length(), g.stroke()),
    ];
    if let Some(lim) = g.joint_limits() {
        checks.push(Check::upper("base joint angle", Unit::Radian, overall.max_base_joint_angle_rad, lim.base));
        checks.push(Check::upper(
            "platform joint angle",
            Unit::Radian,
            overall.max_platform_joint_angle_rad,
            lim.platform,
        ));
    }
    checks.push(Check::upper(
        "valve command",
        command_unit(&p.valve),
        overall.peak_valve_command,
        p.valve.rated_command(),
    ));
    checks.push(Check::upper(
        "extending force (stall A1 ps - A2 pT)",
        Unit::Newton,
        overall.max_leg_force_n.max(0.0),
        cyl.cap_area * ps - cyl.rod_area * pt,
    ));
    checks.push(Check::upper(
        "retracting force (stall A2 ps - A1 pT)",
        Unit::Newton,
        (-overall.min_leg_force_n).max(0.0),
        cyl.rod_area * ps - cyl.cap_area * pt,
    ));
    checks.push(Check::upper(
        "chamber pressure",
        Unit::Pascal,
        overall.peak_pressure_pa,
        components.cylinder_rated_pressure,
    ));
    checks.push(Check::lower(
        "no cavitation (lowest pressure)",
        Unit::Pascal,
        overall.min_pressure_pa,
        VAPOUR_PRESSURE,
        ps,
    ));
    checks.push(Check::upper(
        "pump flow",
        Unit::CubicMetrePerSecond,
        overall.peak_supply_flow_m3s,
        components.pump_max_flow,
    ));
    let mut reach = Check::upper("all forces reachable by the valves", Unit::Dimensionless, 0.0, 1.0);
    reach.ok = overall.all_reachable;
    reach.required = if overall.all_reachable { 0.0 } else { 1.0 };
    reach.margin = if overall.all_reachable { 1.0 } else { -1.0 };
    reach.relative_margin = reach.margin;
    checks.push(reach);
    checks
}
