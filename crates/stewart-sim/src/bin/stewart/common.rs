//! Arguments, parsing and output shared by the subcommands.
//!
//! Conventions of every subcommand:
//! - numbers on the command line are SI (m, rad) unless the flag's name or
//!   help says otherwise (`--theta-s-deg`, `--deg`);
//! - legs are labelled L1..L6 at the edges (index 0..5 in the code);
//! - a subcommand writes its result to stdout (human text, or one JSON object
//!   with `--json`) and returns a [`Status`]; it never exits the process, so
//!   files it holds open are closed by their destructors when it returns.

use clap::{Args, ValueEnum};
use std::fmt;
use std::io;
use std::sync::atomic::AtomicBool;
use stewart_core::kinematics::physical_assembly;
use stewart_core::math::{Vec3, Vec6};
use stewart_core::{Geometry, JointEnd, Pose, check_stroke, joint_angles};

/// How a subcommand ended when it produced a result.
#[derive(Debug)]
pub enum Status {
    /// the result is valid and reachable
    Ok,
    /// the result was printed but breaks a mechanical limit: the one-line
    /// reason goes to stderr and the exit status is 1
    OutOfLimits(String),
}

/// Why a subcommand produced no result. The exit status follows one
/// convention in every subcommand (README, "Exit status"): 2 when the
/// command is refused before it starts (a bad flag, a bad value of an
/// option on the command line or in an options file, a malformed line of
/// an input file, a refused output path), 1 when it ran and gave no result
/// (a run that stopped, no pose for the lengths, data that cannot determine
/// a fit, a file that cannot be read or written, a signal).
#[derive(Debug)]
pub enum CliError {
    /// a bad value or combination of flags that clap cannot check by itself;
    /// reported in clap's format, exit status 2
    Usage(clap::error::ErrorKind, String),
    /// a refused value named in one line (an option of a table, a line of
    /// a data file), exit status 2
    Refused(String),
    /// valid input without an answer (FK failure), exit status 1
    Failed(String),
    /// writing the output failed
    Io(io::Error),
}

/// A refused value (exit status 2), in one line.
pub fn invalid(message: impl fmt::Display) -> CliError {
    CliError::Refused(message.to_string())
}

/// A run's options refused or not read: a bad value, a malformed options
/// or scenario file, a plant that cannot be held at rest are refused input
/// (exit status 2); a file that cannot be read is a failure (exit status 1).
pub fn setup_error(e: stewart_sim::config::SetupError) -> CliError {
    match e {
        e @ stewart_sim::config::SetupError::Read { .. } => CliError::Failed(e.to_string()),
        e => invalid(e),
    }
}

impl From<io::Error> for CliError {
    fn from(e: io::Error) -> Self {
        Self::Io(e)
    }
}

impl fmt::Display for CliError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Usage(_, msg) | Self::Refused(msg) | Self::Failed(msg) => f.write_str(msg),
            Self::Io(e) => write!(f, "cannot write the output: {e}"),
        }
    }
}

/// The process's stop request: set by Ctrl-C, SIGTERM and SIGHUP once
/// [`stop_flag`] has installed the handler. Long subcommands poll it.
static STOP: AtomicBool = AtomicBool::new(false);

/// The stop request, with its signal handler installed (once per process).
pub fn stop_flag() -> &'static AtomicBool {
    static HANDLER: std::sync::Once = std::sync::Once::new();
    HANDLER.call_once(|| {
        // without a handler the signals keep their default action (the process ends): nothing to report
        let _ = ctrlc::set_handler(|| STOP.store(true, std::sync::atomic::Ordering::Relaxed));
    });
    &STOP
}

/// Geometry presets of docs/model.md §2.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum Preset {
    /// Davliakos & Papadopoulos (2008), §5 and Fig. 7
    #[value(name = "davliakos2008")]
    Davliakos2008,
    /// Bose et al., 6-UPS on semi-regular hexagons, set by --theta-s-deg
    #[value(name = "bose")]
    Bose,
}

impl Preset {
    pub fn name(self) -> &'static str {
        match self {
            Self::Davliakos2008 => "davliakos2008",
            Self::Bose => "bose",
        }
    }
}

/// Which platform.
#[derive(Args, Clone, Debug)]
pub struct GeometryArgs {
    /// Geometry preset
    #[arg(long, value_enum, default_value_t = Preset::Davliakos2008)]
    pub preset: Preset,
    #[arg(long, value_name = "DEG", allow_hyphen_values = true, value_parser = parse_theta_s_deg,
          help = format!("Design angle θs of the bose preset [deg]; default {}", bose_theta_s_deg()))]
    pub theta_s_deg: Option<f64>,
}

impl GeometryArgs {
    /// The validated geometry.
    pub fn build(&self) -> Result<Geometry, CliError> {
        let usage = |msg: String| CliError::Usage(clap::error::ErrorKind::ArgumentConflict, msg);
        match (self.preset, self.theta_s_deg) {
            (Preset::Davliakos2008, Some(_)) => Err(usage("--theta-s-deg applies only to --preset bose".into())),
            (Preset::Davliakos2008, None) => Ok(Geometry::davliakos2008()),
            (Preset::Bose, t) => {
                Geometry::bose(t.map_or(stewart_core::BOSE_DEFAULT_THETA_S, f64::to_radians)).map_err(|e| {
                    CliError::Usage(clap::error::ErrorKind::ValueValidation, format!("invalid --theta-s-deg: {e}"))
                })
            }
        }
    }
}

/// A finite number.
pub fn parse_finite(s: &str) -> Result<f64, String> {
    let v: f64 = s.trim().parse().map_err(|_| format!("'{s}' is not a number"))?;
    if v.is_finite() { Ok(v) } else { Err(format!("'{s}' is not finite")) }
}

/// Exactly `N` comma-separated finite numbers.
pub fn parse_list<const N: usize>(s: &str) -> Result<[f64; N], String> {
    let parts: Vec<&str> = s.split(',').collect();
    if parts.len() != N {
        return Err(format!("expected {N} comma-separated numbers, got {}", parts.len()));
    }
    let mut out = [0.0; N];
    for (o, p) in out.iter_mut().zip(parts) {
        *o = parse_finite(p)?;
    }
    Ok(out)
}

/// Six leg lengths, each finite and > 0 [m].
pub fn parse_lengths(s: &str) -> Result<[f64; 6], String> {
    let l = parse_list::<6>(s)?;
    for (i, v) in l.iter().enumerate() {
        if *v <= 0.0 {
            return Err(format!("L{} = {v}: leg lengths must be > 0 m", i + 1));
        }
    }
    Ok(l)
}

/// Largest accepted deviation of a quaternion's norm from 1 (catches a wrong
/// component order or a typo; the quaternion is then normalised).
const UNIT_NORM_TOLERANCE: f64 = 1e-6;

fn check_unit(q: [f64; 4]) -> Result<[f64; 4], String> {
    let n = q.iter().map(|v| v * v).sum::<f64>().sqrt();
    if (n - 1.0).abs() <= UNIT_NORM_TOLERANCE {
        Ok(q)
    } else {
        Err(format!("the quaternion (w, x, y, z) has norm {n}, expected 1"))
    }
}

/// A unit quaternion w,x,y,z (norm within 1e-6 of 1).
pub fn parse_unit_quaternion(s: &str) -> Result<[f64; 4], String> {
    check_unit(parse_list::<4>(s)?)
}

/// 3 numbers (position, level orientation) or 7 (position, then a unit quaternion w, x, y, z).
pub fn parse_guess(s: &str) -> Result<[f64; 7], String> {
    let n = s.split(',').count();
    match n {
        3 => {
            let p = parse_list::<3>(s)?;
            Ok([p[0], p[1], p[2], 1.0, 0.0, 0.0, 0.0])
        }
        7 => {
            let g = parse_list::<7>(s)?;
            check_unit([g[3], g[4], g[5], g[6]])?;
            Ok(g)
        }
        _ => Err(format!("expected X,Y,Z or X,Y,Z,W,QX,QY,QZ (3 or 7 numbers), got {n}")),
    }
}

/// The bose preset's default θs [deg], as the help texts print it.
pub fn bose_theta_s_deg() -> f64 {
    (stewart_core::BOSE_DEFAULT_THETA_S.to_degrees() * 1e9).round() / 1e9
}

/// The [Bose] design angle θs in degrees, in (0, 60).
pub fn parse_theta_s_deg(s: &str) -> Result<f64, String> {
    let v = parse_finite(s)?;
    if v > 0.0 && v < 60.0 { Ok(v) } else { Err(format!("{v} deg is outside (0, 60) deg")) }
}

/// `v` rounded to `decimals`, without a minus sign on a value that prints as zero.
pub fn tidy(v: f64, decimals: i32) -> f64 {
    if v.abs() < 0.5 * 10f64.powi(-decimals) { 0.0 } else { v }
}

/// Pose from a position and quaternion components (w, x, y, z), checked to be
/// a unit quaternion.
pub fn pose_from_wxyz(flag: &str, position: [f64; 3], q: [f64; 4]) -> Result<Pose, CliError> {
    Pose::from_wxyz(position, q)
        .map_err(|e| CliError::Usage(clap::error::ErrorKind::ValueValidation, format!("invalid {flag}: {e}")))
}

/// The pose in every form the subcommands print.
#[derive(Clone, Copy, Debug)]
pub struct PoseReport {
    pub position_m: [f64; 3],
    pub quaternion_wxyz: [f64; 4],
    /// principal branch, q ∈ [0, π]
    pub euler_zyz_rad: [f64; 3],
    /// pitch ∈ [−π/2, π/2]
    pub rpy_rad: [f64; 3],
}

impl PoseReport {
    pub fn new(pose: &Pose) -> Self {
        let p: Vec3 = pose.position;
        Self {
            position_m: [p.x, p.y, p.z],
            quaternion_wxyz: pose.quaternion_wxyz(),
            euler_zyz_rad: pose.to_euler_zyz(None),
            rpy_rad: pose.to_rpy(),
        }
    }

    pub fn write_text(&self, out: &mut String) {
        use fmt::Write;
        let [x, y, z] = self.position_m.map(|v| tidy(v, 9));
        let [w, qx, qy, qz] = self.quaternion_wxyz.map(|v| tidy(v, 12));
        let deg = |a: [f64; 3]| a.map(|v| tidy(v.to_degrees(), 6));
        let rad = |a: [f64; 3]| a.map(|v| tidy(v, 9));
        let (ed, rd) = (deg(self.euler_zyz_rad), deg(self.rpy_rad));
        let (e, r) = (rad(self.euler_zyz_rad), rad(self.rpy_rad));
        let _ = writeln!(out, "position [m]:               x = {x:.9}  y = {y:.9}  z = {z:.9}");
        let _ = writeln!(out, "quaternion (w, x, y, z):    {w:.12}  {qx:.12}  {qy:.12}  {qz:.12}");
        let _ = writeln!(out, "Euler Z-Y-Z (p, q, r) [deg]: {:.6}  {:.6}  {:.6}", ed[0], ed[1], ed[2]);
        let _ = writeln!(out, "Euler Z-Y-Z (p, q, r) [rad]: {:.9}  {:.9}  {:.9}", e[0], e[1], e[2]);
        let _ = writeln!(out, "roll, pitch, yaw [deg]:     {:.6}  {:.6}  {:.6}", rd[0], rd[1], rd[2]);
        let _ = writeln!(out, "roll, pitch, yaw [rad]:     {:.9}  {:.9}  {:.9}", r[0], r[1], r[2]);
    }
}

/// Mechanical limits at a pose with the given leg lengths.
#[derive(Clone, Debug)]
pub struct LimitReport {
    pub within_stroke: bool,
    /// `None` when the geometry has no joint-angle limits
    pub within_joint_limits: Option<bool>,
    /// the pose is in the assembly mode forward kinematics returns
    /// (platform on the neutral pose's side of the base joints' plane,
    /// tilted less than 90° from it; docs/model.md §4)
    pub physical_assembly: bool,
    /// one-line reason when a limit is broken
    pub reason: Option<String>,
}

impl LimitReport {
    pub fn new(geometry: &Geometry, pose: &Pose, lengths: &[f64; 6]) -> Self {
        let (min, max) = (geometry.min_length(), geometry.max_length());
        let mut reasons = Vec::new();
        let within_stroke = check_stroke(geometry, &Vec6::from(*lengths)).is_ok();
        if !within_stroke {
            let out: Vec<String> = (0..6)
                .filter(|&i| !(lengths[i] >= min && lengths[i] <= max))
                .map(|i| format!("L{} = {:.6} m", i + 1, lengths[i]))
                .collect();
            reasons.push(format!("{} outside the stroke [{min:.6}, {max:.6}] m", out.join(", ")));
        }
        let within_joint_limits = geometry.joint_limits().map(|lim| {
            let ja = joint_angles(geometry, pose);
            let mut ok = true;
            for (end, angles, limit) in
                [(JointEnd::Base, ja.base, lim.base), (JointEnd::Platform, ja.platform, lim.platform)]
            {
                for (i, a) in angles.iter().enumerate() {
                    if a.is_nan() || *a > limit {
                        ok = false;
                        let end = if end == JointEnd::Base { "base" } else { "platform" };
                        reasons.push(format!(
                            "L{} {end} joint at {:.3} deg exceeds its {:.3} deg limit",
                            i + 1,
                            a.to_degrees(),
                            limit.to_degrees()
                        ));
                    }
                }
            }
            ok
        });
        let physical_assembly = match physical_assembly(geometry, pose) {
            Ok(_) => true,
            Err(height) => {
                reasons.push(format!(
                    "not the physical assembly: the platform joints' centre is {height:.6} m above the base \
                     joints' plane, on the other side than at the neutral pose, or the platform is tilted 90° or \
                     more from it (forward kinematics of these lengths gives the physical one)"
                ));
                false
            }
        };
        let reason = (!reasons.is_empty()).then(|| reasons.join("; "));
        Self { within_stroke, within_joint_limits, physical_assembly, reason }
    }

    pub fn status(&self) -> Status {
        match &self.reason {
            None => Status::Ok,
            Some(r) => Status::OutOfLimits(format!("out of reach: {r}")),
        }
    }

    pub fn write_text(&self, geometry: &Geometry, out: &mut String) {
        use fmt::Write;
        let yes_no = |b: bool| if b { "yes" } else { "NO" };
        let _ = writeln!(
            out,
            "within stroke [{:.6}, {:.6}] m: {}",
            geometry.min_length(),
            geometry.max_length(),
            yes_no(self.within_stroke)
        );
        if let Some(ok) = self.within_joint_limits {
            let _ = writeln!(out, "within joint-angle limits:  {}", yes_no(ok));
        }
        let _ = writeln!(out, "physical assembly:          {}", yes_no(self.physical_assembly));
    }
}

/// Leg lengths, one per line, labelled L1..L6.
pub fn write_lengths(out: &mut String, lengths: &[f64; 6]) {
    use fmt::Write;
    let _ = writeln!(out, "leg lengths [m]:");
    for (i, l) in lengths.iter().enumerate() {
        let _ = writeln!(out, "  L{} = {l:.9}", i + 1);
    }
}
