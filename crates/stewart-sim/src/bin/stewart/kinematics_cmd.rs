//! `stewart ik` and `stewart fk`: inverse and forward kinematics of a preset
//! platform from the command line.
//!
//! Exit status: 0 when the answer is reachable; 1 when it was computed and
//! printed but breaks the stroke (or, for presets that have them, the
//! joint-angle limits), or when `ik` is given a pose outside the physical
//! assembly mode (platform on the other side of the base joints' plane than
//! at the neutral pose, or tilted 90° or more from it: docs/model.md §4) —
//! the lengths or the pose are still on stdout, with `within_stroke: false`
//! or `physical_assembly: false` in JSON — and also 1 when FK finds no pose
//! (nothing on stdout); 2 for bad flags or values. Every failure is one line
//! on stderr.

use crate::common::{
    CliError, GeometryArgs, LimitReport, PoseReport, Status, parse_guess, parse_lengths, parse_list,
    parse_unit_quaternion, pose_from_wxyz, write_lengths,
};
use clap::Args;
use serde::Serialize;
use std::fmt::Write as _;
use std::io::Write;
use stewart_core::kinematics::{quat_from_euler_zyz, quat_from_rpy};
use stewart_core::math::{Vec3, Vec6};
use stewart_core::{FkOptions, Pose, forward_kinematics, inverse_kinematics};

/// Orientation flags, at most one of them; none means level (identity).
#[derive(Args, Clone, Debug)]
pub struct PoseArgs {
    /// Centre-of-mass position in the world frame [m]
    #[arg(long, value_name = "X,Y,Z", allow_hyphen_values = true, value_parser = parse_list::<3>)]
    pub position: [f64; 3],
    /// Orientation as Z-Y-Z Euler angles R = Rz(p)·Ry(q)·Rz(r) [rad, or deg with --deg]
    #[arg(long, value_name = "P,Q,R", allow_hyphen_values = true, value_parser = parse_list::<3>,
          group = "orientation", group = "angles")]
    pub euler_zyz: Option<[f64; 3]>,
    /// Orientation as roll, pitch, yaw, R = Rx(roll)·Ry(pitch)·Rz(yaw) [rad, or deg with --deg]
    #[arg(long, value_name = "R,P,Y", allow_hyphen_values = true, value_parser = parse_list::<3>,
          group = "orientation", group = "angles")]
    pub rpy: Option<[f64; 3]>,
    /// Orientation as a unit quaternion (w, x, y, z)
    #[arg(long, value_name = "W,X,Y,Z", allow_hyphen_values = true, value_parser = parse_unit_quaternion,
          group = "orientation")]
    pub quaternion: Option<[f64; 4]>,
    /// The angles of --euler-zyz or --rpy are in degrees
    #[arg(long, requires = "angles")]
    pub deg: bool,
}

impl PoseArgs {
    pub fn pose(&self) -> Result<Pose, CliError> {
        let position = Vec3::from(self.position);
        let to_rad = |a: [f64; 3]| if self.deg { a.map(f64::to_radians) } else { a };
        if let Some(a) = self.euler_zyz {
            Ok(Pose::new(position, quat_from_euler_zyz(to_rad(a))))
        } else if let Some(a) = self.rpy {
            Ok(Pose::new(position, quat_from_rpy(to_rad(a))))
        } else if let Some(q) = self.quaternion {
            pose_from_wxyz("--quaternion", self.position, q)
        } else {
            Ok(Pose::from_position(position))
        }
    }
}

/// Leg lengths of a pose (inverse kinematics).
#[derive(Args, Clone, Debug)]
#[command(after_help = "Exit status: 0 when every leg is within the stroke; 1 when some leg (or joint \
angle) is out of its limits, or the pose is not the physical assembly (platform below the base joints' plane, \
or tilted 90° or more): the lengths are still printed and the reason goes to stderr; 2 for bad flags.")]
pub struct IkArgs {
    #[command(flatten)]
    pub geometry: GeometryArgs,
    #[command(flatten)]
    pub pose: PoseArgs,
    /// Print one JSON object instead of text
    #[arg(long)]
    pub json: bool,
}

/// The pose that realises six leg lengths (forward kinematics).
#[derive(Args, Clone, Debug)]
#[command(after_help = "Exit status: 0 when a pose is found and reachable; 1 when no pose is found (reason \
on stderr, nothing on stdout) or the lengths or pose break a limit (pose printed, reason on stderr); 2 for bad \
flags.")]
pub struct FkArgs {
    #[command(flatten)]
    pub geometry: GeometryArgs,
    /// Measured leg lengths L1..L6 [m]
    #[arg(long, value_name = "L1,...,L6", allow_hyphen_values = true, value_parser = parse_lengths)]
    pub lengths: [f64; 6],
    /// Initial guess: position [m], optionally followed by a unit quaternion w,x,y,z; default: the neutral pose
    #[arg(long, value_name = "X,Y,Z[,W,QX,QY,QZ]", allow_hyphen_values = true, value_parser = parse_guess)]
    pub guess: Option<[f64; 7]>,
    /// Convergence tolerance on the largest length residual [m]
    #[arg(long, value_name = "M", default_value = "1e-12", allow_negative_numbers = true, value_parser = parse_positive)]
    pub tolerance: f64,
    /// Iteration cap
    #[arg(long, value_name = "N", default_value_t = FkOptions::default().max_iterations, allow_negative_numbers = true)]
    pub max_iterations: u32,
    /// Print one JSON object instead of text
    #[arg(long)]
    pub json: bool,
}

fn parse_positive(s: &str) -> Result<f64, String> {
    let v = crate::common::parse_finite(s)?;
    if v > 0.0 { Ok(v) } else { Err(format!("{v} must be > 0")) }
}

/// The pose fields of both JSON outputs.
#[derive(Serialize)]
struct PoseJson {
    position_m: [f64; 3],
    quaternion_wxyz: [f64; 4],
    euler_zyz_rad: [f64; 3],
    euler_zyz_deg: [f64; 3],
    rpy_rad: [f64; 3],
    rpy_deg: [f64; 3],
}

impl From<&PoseReport> for PoseJson {
    fn from(r: &PoseReport) -> Self {
        let deg = |a: [f64; 3]| a.map(f64::to_degrees);
        Self {
            position_m: r.position_m,
            quaternion_wxyz: r.quaternion_wxyz,
            euler_zyz_rad: r.euler_zyz_rad,
            euler_zyz_deg: deg(r.euler_zyz_rad),
            rpy_rad: r.rpy_rad,
            rpy_deg: deg(r.rpy_rad),
        }
    }
}

/// The JSON output of `ik` and `fk`: the platform and pose, the
/// subcommand's own fields (`extra`), then the lengths and the limits.
#[derive(Serialize)]
struct ResultJson<'a, T: Serialize> {
    preset: &'a str,
    #[serde(skip_serializing_if = "Option::is_none")]
    theta_s_deg: Option<f64>,
    #[serde(flatten)]
    pose: PoseJson,
    #[serde(flatten)]
    extra: T,
    leg_lengths_m: [f64; 6],
    stroke_m: [f64; 2],
    within_stroke: bool,
    within_joint_limits: Option<bool>,
    physical_assembly: bool,
}

/// `fk`'s own JSON fields.
#[derive(Serialize)]
struct FkJson {
    iterations: u32,
    residual_m: f64,
    pivot_ratio: f64,
}

/// Print the result of `ik` or `fk` at `pose` with `lengths`, as JSON with
/// `extra`, or as text with `lines` between the pose and the limits.
#[allow(clippy::too_many_arguments)]
fn write_result(
    args: &GeometryArgs,
    geometry: &stewart_core::Geometry,
    json: bool,
    pose: &stewart_core::Pose,
    lengths: &[f64; 6],
    extra: impl Serialize,
    lines: impl FnOnce(&mut String),
    out: &mut impl Write,
) -> Result<Status, CliError> {
    let report = PoseReport::new(pose);
    let limits = LimitReport::new(geometry, pose, lengths);
    if json {
        let j = ResultJson {
            preset: args.preset.name(),
            theta_s_deg: theta_s_deg(args),
            pose: PoseJson::from(&report),
            extra,
            leg_lengths_m: *lengths,
            stroke_m: [geometry.min_length(), geometry.max_length()],
            within_stroke: limits.within_stroke,
            within_joint_limits: limits.within_joint_limits,
            physical_assembly: limits.physical_assembly,
        };
        serde_json::to_writer(&mut *out, &j).map_err(std::io::Error::from)?;
        writeln!(out)?;
    } else {
        let mut s = String::new();
        let _ = writeln!(s, "preset: {}", preset_label(args));
        report.write_text(&mut s);
        lines(&mut s);
        limits.write_text(geometry, &mut s);
        out.write_all(s.as_bytes())?;
    }
    Ok(limits.status())
}

fn theta_s_deg(g: &GeometryArgs) -> Option<f64> {
    (g.preset == crate::common::Preset::Bose)
        .then(|| g.theta_s_deg.unwrap_or(stewart_core::BOSE_DEFAULT_THETA_S.to_degrees()))
}

/// `stewart ik`
pub fn ik(args: &IkArgs, out: &mut impl Write) -> Result<Status, CliError> {
    let geometry = args.geometry.build()?;
    let pose = args.pose.pose()?;
    let lengths: [f64; 6] = inverse_kinematics(&geometry, &pose).lengths.into();
    // a finite position far enough away overflows the lengths: no answer to print
    if let Some(i) = lengths.iter().position(|l| !l.is_finite()) {
        // as given: 1e300, not its 301 digits
        let [x, y, z] = args
            .pose
            .position
            .map(|v| if v != 0.0 && !(1e-4..1e6).contains(&v.abs()) { format!("{v:e}") } else { v.to_string() });
        return Err(crate::common::invalid(format!(
            "--position: {x},{y},{z} m gives the leg length L{} = {} m, which overflows; give a position within \
             reach of the platform",
            i + 1,
            lengths[i]
        )));
    }
    // ik has no fields of its own: the empty map flattens to nothing
    let none = serde_json::Map::new();
    write_result(&args.geometry, &geometry, args.json, &pose, &lengths, none, |s| write_lengths(s, &lengths), out)
}

/// `stewart fk`
pub fn fk(args: &FkArgs, out: &mut impl Write) -> Result<Status, CliError> {
    let geometry = args.geometry.build()?;
    let guess = match args.guess {
        Some(g) => Some(pose_from_wxyz("--guess", [g[0], g[1], g[2]], [g[3], g[4], g[5], g[6]])?),
        None => None,
    };
    let options = FkOptions { tolerance: args.tolerance, max_iterations: args.max_iterations, ..FkOptions::default() };
    options.validate().map_err(|e| {
        CliError::Usage(clap::error::ErrorKind::ValueValidation, format!("--{}: {e}", e.field.replace('_', "-")))
    })?;
    let lengths = Vec6::from(args.lengths);
    let sol = forward_kinematics(&geometry, &lengths, guess.as_ref(), &options)
        .map_err(|e| CliError::Failed(format!("no pose for these lengths: {e}")))?;
    let extra = FkJson { iterations: sol.iterations, residual_m: sol.residual, pivot_ratio: sol.pivot_ratio };
    let converged = |s: &mut String| {
        let _ = writeln!(
            s,
            "converged in {} iterations, largest length residual {:.3e} m (tolerance {:.1e} m)",
            sol.iterations, sol.residual, options.tolerance
        );
    };
    write_result(&args.geometry, &geometry, args.json, &sol.pose, &args.lengths, extra, converged, out)
}

fn preset_label(g: &GeometryArgs) -> String {
    match theta_s_deg(g) {
        Some(t) => format!("{} (theta_s = {t} deg)", g.preset.name()),
        None => g.preset.name().to_string(),
    }
}
