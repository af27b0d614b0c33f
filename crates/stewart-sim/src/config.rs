//! Run configuration: the options of `stewart simulate`, from flags, a TOML
//! file or Python keyword arguments, and the setup built from them.

use crate::options::RateText;
use crate::simulate::{ControlRate, Sensors, SimOptions};
use std::path::{Path, PathBuf};
use stewart_core::ParameterError;
use stewart_core::control::{
    Controller, ControllerModel, CurrentLaw, Gains, Mismatch, ModelBasedController, ModelBasedOptions, PidController,
    Saturation, Scheme,
};
use stewart_core::error::DataError;
use stewart_core::kinematics::Pose;
use stewart_core::math::Quat;
use stewart_core::plant::{EquilibriumError, Plant, State};
use stewart_core::trajectory::{Axis, Envelope, PaperTrajectory, Sine, Step, TimedPoses, Trajectory};

crate::names! {
    /// Feedback scheme names.
    pub enum SchemeName { Oejf = "oejf", Js = "js", Os = "os" }
}

crate::names! {
    /// Controller names.
    pub enum ControllerName { ModelBased = "model-based", Pid = "pid" }
}

crate::names! {
    /// Current-law names.
    pub enum LawName { Compressible = "compressible", Paper = "paper", ForceLoop = "force-loop" }
}

crate::names! {
    /// Plant names.
    pub enum PlantName { Hydraulic = "hydraulic", Ideal = "ideal" }
}

crate::names! {
    /// Saturation names.
    pub enum SaturationName { Qp = "qp", Clip = "clip" }
}

crate::options! {
    /// Every option of a run, with the defaults of the paper's reference
    /// experiment. Field names are the TOML keys and the Python keywords; the
    /// CLI flags are the same names with dashes.
    pub struct RunConfig {
        /// platform preset: davliakos2008 or bose
        preset: String = "davliakos2008".into(), unit "";
        /// [Bose] design angle θs of the bose preset; 5° when not given
        theta_s_deg: Option<f64> = None, unit "deg";
        /// simulated time
        duration: f64 = 10.0, unit "s";
        /// RK4 step, at most the plant's stability bound
        dt: f64 = 1e-4, unit "s";
        /// controller rate with zero-order hold, or "continuous" (the law at every RK4 stage)
        control_rate: RateText = "1000".into(), unit "Hz";
        /// state and transform samples per second
        record_rate: f64 = 500.0, unit "Hz";
        /// 3D scene messages per second in the MCAP file
        scene_rate: f64 = 50.0, unit "Hz";
        /// desired motion: paper, surge, sway, heave, roll, pitch, yaw, step, sine or csv:PATH
        scenario: String = "paper".into(), unit "";
        /// axis of the step and sine scenarios: surge, sway, heave, roll, pitch or yaw
        axis: String = "heave".into(), unit "";
        /// step size (m for surge, sway, heave; rad for roll, pitch, yaw)
        step_size: f64 = 0.05, unit "m or rad";
        /// time of the step
        step_time: f64 = 0.5, unit "s";
        /// sine amplitude (m for surge, sway, heave; rad for roll, pitch, yaw)
        sine_amplitude: f64 = 0.05, unit "m or rad";
        /// sine frequency
        sine_frequency: f64 = 0.5, unit "Hz";
        /// feedback scheme of the model-based controller
        scheme: SchemeName = SchemeName::Oejf, unit "";
        /// controller
        controller: ControllerName = ControllerName::ModelBased, unit "";
        /// current law of the model-based controller
        law: LawName = LawName::Compressible, unit "";
        /// plant: the hydraulic model or the controller's ideal actuator
        plant: PlantName = PlantName::Hydraulic, unit "";
        /// saturation handling: allocation QP or per-leg clipping
        saturation: SaturationName = SaturationName::Qp, unit "";
        /// model mismatch fraction f of the controller's copy (docs/model.md §8)
        mismatch: f64 = 0.0, unit "-";
        /// draw the mismatch at random within ±f with this seed; f for every parameter when not given
        mismatch_seed: Option<u64> = None, unit "-";
        /// natural frequency ω_n of the error dynamics
        natural_frequency: f64 = Gains::default().natural_frequency, unit "rad/s";
        /// damping ratio ζ of the error dynamics
        damping: f64 = Gains::default().damping, unit "-";
        /// force-loop bandwidth λ_F of the force-loop law
        force_loop_bandwidth: f64 = ModelBasedOptions::default().force_loop_bandwidth, unit "1/s";
        /// start of the after-transient window of the metrics
        transient: f64 = 1.0, unit "s";
        /// PID proportional gain; the plant's default when not given
        pid_kp: Option<f64> = None, unit "A/m";
        /// PID integral gain; the plant's default when not given
        pid_ki: Option<f64> = None, unit "A/(m s)";
        /// PID derivative gain; the plant's default when not given
        pid_kd: Option<f64> = None, unit "A s/m";
        /// leg-length sensor resolution (0: exact)
        length_resolution: f64 = 0.0, unit "m";
        /// leg-length sensor noise σ
        length_noise: f64 = 0.0, unit "m";
        /// leg-speed sensor resolution (0: exact)
        speed_resolution: f64 = 0.0, unit "m/s";
        /// leg-speed sensor noise σ
        speed_noise: f64 = 0.0, unit "m/s";
        /// seed of the sensor noise
        sensor_seed: u64 = 0, unit "-";
    }
}

/// Why a run could not be set up from its options.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum SetupError {
    /// an option or a model parameter failed validation
    #[error(transparent)]
    Parameter(#[from] ParameterError),
    /// a file named by the options could not be read (the OS error is kept)
    #[error("cannot read {}: {source}", path.display())]
    Read { path: PathBuf, source: std::io::Error },
    /// a file was read but its content is malformed (TOML syntax, a CSV line)
    #[error(transparent)]
    Data(#[from] DataError),
    /// the plant cannot be held at rest at its neutral pose
    #[error(transparent)]
    Equilibrium(#[from] EquilibriumError),
}

impl SetupError {
    fn read(path: &Path, source: std::io::Error) -> Self {
        Self::Read { path: path.to_path_buf(), source }
    }
}

/// A core error renamed to the option that set its field (`(field, option)` pairs).
fn as_option(e: ParameterError, names: &[(&str, &str)]) -> ParameterError {
    let option = names.iter().find(|(field, _)| *field == e.field).map_or(e.field.as_str(), |(_, o)| *o);
    ParameterError::new(option, &e.value, &e.reason)
}

/// 1-based line and column (in characters) of byte `offset` in `text`.
fn line_column(text: &str, offset: usize) -> (usize, usize) {
    // the parser reports offsets at token boundaries; anything else counts as the end
    let before = text.get(..offset).unwrap_or(text);
    let line_start = before.rfind('\n').map_or(0, |i| i + 1);
    (before.matches('\n').count() + 1, before[line_start..].chars().count() + 1)
}

impl RunConfig {
    /// Read a TOML file; unknown keys and wrong types are errors with line and column.
    pub fn from_toml_file(path: &Path) -> Result<Self, SetupError> {
        let text = std::fs::read_to_string(path).map_err(|e| SetupError::read(path, e))?;
        Self::from_toml(&text).map_err(|e| SetupError::Data(e.in_file(path.display().to_string())))
    }

    /// Parse TOML text; an error names its line and column.
    pub fn from_toml(text: &str) -> Result<Self, DataError> {
        toml::from_str(text).map_err(|e: toml::de::Error| {
            let (line, column) = e.span().map_or((1, 1), |s| line_column(text, s.start));
            DataError::new(line, Some(column), e.message().trim_end().to_string())
        })
    }

    pub fn to_toml(&self) -> String {
        toml::to_string(self).expect("a config serialises")
    }

    /// The controller rate as parsed.
    pub fn control_rate(&self) -> Result<ControlRate, ParameterError> {
        let text = self.control_rate.0.as_str();
        if text == "continuous" {
            return Ok(ControlRate::Continuous);
        }
        text.parse::<f64>()
            .map(ControlRate::Hz)
            .map_err(|_| ParameterError::new("control_rate", text, "expected a rate in Hz or \"continuous\""))
    }

    /// Simulation options of this configuration.
    pub fn sim_options(&self) -> Result<SimOptions, ParameterError> {
        Ok(SimOptions {
            duration: self.duration,
            dt: self.dt,
            control_rate: self.control_rate()?,
            record_rate: self.record_rate,
            transient: self.transient,
            sensors: Sensors {
                length_resolution: self.length_resolution,
                length_noise: self.length_noise,
                speed_resolution: self.speed_resolution,
                speed_noise: self.speed_noise,
                seed: self.sensor_seed,
            },
            keep_records: true,
        })
    }

    fn axis(&self) -> Result<Axis, ParameterError> {
        Axis::from_name(&self.axis)
            .ok_or_else(|| ParameterError::new("axis", &self.axis, "expected surge, sway, heave, roll, pitch or yaw"))
    }

    /// The plant of this configuration (before the `ideal` choice).
    pub fn base_plant(&self) -> Result<Plant, ParameterError> {
        let theta = self.theta_s_deg.map(f64::to_radians);
        Plant::preset(&self.preset, theta)
    }

    /// The desired motion of this configuration about the plant's neutral pose.
    pub fn trajectory(&self, plant: &Plant) -> Result<Trajectory, SetupError> {
        let home = *plant.geometry().neutral();
        let s = self.scenario.as_str();
        if let Some(path) = s.strip_prefix("csv:") {
            return read_pose_csv(Path::new(path)).map(Trajectory::Samples);
        }
        Ok(match s {
            "paper" => Trajectory::Paper(PaperTrajectory::new(home)),
            "step" => Trajectory::Step(
                Step::new(home, self.axis()?, self.step_size, self.step_time)
                    .map_err(|e| as_option(e, &[("size", "step_size"), ("at", "step_time")]))?,
            ),
            "sine" => Trajectory::Sine(
                Sine::new(home, self.axis()?, self.sine_amplitude, self.sine_frequency)
                    .map_err(|e| as_option(e, &[("amplitude", "sine_amplitude"), ("frequency", "sine_frequency")]))?,
            ),
            other => match Axis::from_name(other) {
                Some(axis) => Trajectory::Basic(Envelope::default().basic_motion(home, axis, 0.0)),
                None => {
                    return Err(ParameterError::new(
                        "scenario",
                        other,
                        "expected paper, surge, sway, heave, roll, pitch, yaw, step, sine or csv:PATH",
                    )
                    .into());
                }
            },
        })
    }

    fn mismatch(&self) -> Mismatch {
        match (self.mismatch, self.mismatch_seed) {
            (f, Some(seed)) => Mismatch::Random { fraction: f, seed },
            (f, None) if f != 0.0 => Mismatch::Uniform(f),
            _ => Mismatch::None,
        }
    }

    /// Everything a run needs.
    pub fn build(&self) -> Result<Setup, SetupError> {
        let base = self.base_plant()?;
        let plant = match self.plant {
            PlantName::Hydraulic => base.clone(),
            PlantName::Ideal => base.ideal(),
        };
        let trajectory = self.trajectory(&plant)?;
        let options = self.sim_options()?;
        options.validate(&plant)?;
        if !(self.scene_rate.is_finite() && self.scene_rate > 0.0) {
            return Err(ParameterError::new("scene_rate", self.scene_rate, "must be finite and > 0").into());
        }
        let controller: Box<dyn Controller + Send> = match self.controller {
            ControllerName::ModelBased => {
                let model = ControllerModel::from_plant(&base, self.mismatch())?;
                let opts = ModelBasedOptions {
                    scheme: match self.scheme {
                        SchemeName::Oejf => Scheme::Oejf,
                        SchemeName::Js => Scheme::Js,
                        SchemeName::Os => Scheme::Os,
                    },
                    law: match self.law {
                        LawName::Compressible => CurrentLaw::Compressible,
                        LawName::Paper => CurrentLaw::Paper,
                        LawName::ForceLoop => CurrentLaw::ForceLoop,
                    },
                    gains: Gains { natural_frequency: self.natural_frequency, damping: self.damping },
                    saturation: match self.saturation {
                        SaturationName::Qp => Saturation::Qp,
                        SaturationName::Clip => Saturation::Clip,
                    },
                    force_loop_bandwidth: self.force_loop_bandwidth,
                    ..ModelBasedOptions::default()
                };
                let mut c = ModelBasedController::new(model, opts)?;
                c.reset(*plant.geometry().neutral());
                Box::new(c)
            }
            ControllerName::Pid => {
                let d = PidController::for_plant(&plant);
                Box::new(PidController::new(
                    plant.geometry().clone(),
                    self.pid_kp.unwrap_or(d.kp),
                    self.pid_ki.unwrap_or(d.ki),
                    self.pid_kd.unwrap_or(d.kd),
                    d.limit,
                )?)
            }
        };
        let (initial, holding) = plant.equilibrium(plant.geometry().neutral())?;
        Ok(Setup { plant, controller, trajectory, initial, holding, options })
    }
}

/// A built run: plant, controller, desired motion, initial state, options.
pub struct Setup {
    pub plant: Plant,
    pub controller: Box<dyn Controller + Send>,
    pub trajectory: Trajectory,
    /// at rest at the neutral pose in hydraulic equilibrium (docs/model.md §6.6)
    pub initial: State,
    /// the holding commands of that equilibrium
    pub holding: stewart_core::math::Vec6,
    pub options: SimOptions,
}

/// Read timed poses from a CSV file with the header
/// `t,x,y,z,qw,qx,qy,qz` (seconds, metres, unit quaternion w, x, y, z).
/// Blank lines and lines starting with `#` are skipped; a malformed line is a
/// [`DataError`] with its line (and field) number.
pub fn read_pose_csv(path: &Path) -> Result<TimedPoses, SetupError> {
    let text = std::fs::read_to_string(path).map_err(|e| SetupError::read(path, e))?;
    parse_pose_csv(&text).map_err(|e| SetupError::Data(e.in_file(path.display().to_string())))
}

/// [`read_pose_csv`] of text.
pub fn parse_pose_csv(text: &str) -> Result<TimedPoses, DataError> {
    const HEADER: [&str; 8] = ["t", "x", "y", "z", "qw", "qx", "qy", "qz"];
    let mut times = Vec::new();
    let mut poses = Vec::new();
    let mut lines = text
        .lines()
        .enumerate()
        .map(|(n, l)| (n + 1, l))
        .filter(|(_, l)| !l.trim().is_empty() && !l.trim_start().starts_with('#'));
    match lines.next() {
        Some((_, h)) if h.split(',').map(str::trim).eq(HEADER) => {}
        Some((n, h)) => {
            return Err(DataError::new(n, None, format!("expected the header {}, found {h:?}", HEADER.join(","))));
        }
        None => return Err(DataError::new(1, None, "no samples: the file is empty")),
    }
    // the file's line of each sample, to place the errors of the samples as a whole
    let mut rows = Vec::new();
    for (n, line) in lines {
        rows.push(n);
        let fields: Vec<&str> = line.split(',').map(str::trim).collect();
        if fields.len() != HEADER.len() {
            return Err(DataError::new(n, None, format!("expected 8 fields, found {}", fields.len())));
        }
        let mut v = [0.0; 8];
        for (k, f) in fields.iter().enumerate() {
            v[k] = f
                .parse()
                .map_err(|_| DataError::new(n, Some(k + 1), format!("{} = {f:?} is not a number", HEADER[k])))?;
        }
        let pose = Pose::from_wxyz([v[1], v[2], v[3]], [v[4], v[5], v[6], v[7]])
            .map_err(|e| DataError::new(n, None, format!("{} = {}: {}", e.field, e.value, e.reason)))?;
        times.push(v[0]);
        poses.push(Pose::new(pose.position, Quat::new_normalize(*pose.orientation.quaternion())));
    }
    TimedPoses::new(times, poses).map_err(|e| {
        // the field names its sample (`times[3]`); without one, the error is the file's last sample
        let sample = e.field.split(['[', ']']).nth(1).and_then(|k| k.parse::<usize>().ok());
        let line = sample.and_then(|k| rows.get(k)).or(rows.last()).copied().unwrap_or(1);
        DataError::new(line, None, format!("{} = {}: {}", e.field, e.value, e.reason))
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn toml_errors_name_line_and_column() {
        let e = RunConfig::from_toml("duration = 0.2\n  duraton = 3\n").unwrap_err();
        assert_eq!((e.line, e.column), (2, Some(3)));
        assert!(e.reason.starts_with("unknown field `duraton`"), "{e}");
        // columns count characters, not bytes: `x` is the 16th character and the 17th byte
        let e = RunConfig::from_toml("scenario = \"é\" x = 1\n").unwrap_err();
        assert_eq!((e.line, e.column), (1, Some(16)), "{e}");
        assert_eq!(line_column("aß\nbc", 4), (2, 1));
        assert_eq!(line_column("aß\nbc", 3), (1, 3));
    }

    #[test]
    fn pose_csv_errors_name_line_and_field() {
        let header = "t,x,y,z,qw,qx,qy,qz\n";
        let ok = format!("{header}0,0,0,1.26,1,0,0,0\n# comment\n\n1,0,0,1.3,1,0,0,0\n");
        assert_eq!(parse_pose_csv(&ok).unwrap().end_time(), 1.0);
        let cases = [
            ("t,x,y\n", 1, None, "expected the header t,x,y,z,qw,qx,qy,qz, found \"t,x,y\""),
            ("", 1, None, "no samples: the file is empty"),
            (&format!("{header}0,0,0,1.26,1,0,0\n") as &str, 2, None, "expected 8 fields, found 7"),
            (
                &format!("{header}0,0,0,1.26,1,0,0,0\n# c\n1,0,0,1.3,one,0,0,0\n"),
                4,
                Some(5),
                "qw = \"one\" is not a number",
            ),
            (&format!("{header}0,0,0,1.26,1,0,0,0\n1,0,0,1.3,2,0,0,0\n"), 3, None, "quaternion"),
            (
                &format!("{header}0,0,0,1.26,1,0,0,0\n\n0,0,0,1.3,1,0,0,0\n"),
                4,
                None,
                "times[1] = 0: times must increase strictly",
            ),
            (&format!("{header}0,0,0,1.26,1,0,0,0\n"), 2, None, "need at least two samples"),
        ];
        for (text, line, column, reason) in cases {
            let e = parse_pose_csv(text).unwrap_err();
            assert_eq!((e.line, e.column), (line, column), "{text:?}: {e}");
            assert!(e.reason.contains(reason), "{text:?}: {e}");
        }
    }

    #[test]
    fn scenario_parameters_are_checked_under_their_option_names() {
        let plant = Plant::davliakos2008();
        let step = RunConfig { scenario: "step".into(), ..RunConfig::default() };
        let sine = RunConfig { scenario: "sine".into(), ..RunConfig::default() };
        for (option, config) in [
            ("step_size", RunConfig { step_size: f64::NAN, ..step.clone() }),
            ("step_time", RunConfig { step_time: f64::INFINITY, ..step.clone() }),
            ("sine_amplitude", RunConfig { sine_amplitude: f64::NAN, ..sine.clone() }),
            ("sine_frequency", RunConfig { sine_frequency: -1.0, ..sine.clone() }),
        ] {
            let Err(SetupError::Parameter(e)) = config.trajectory(&plant) else { panic!("{option} accepted") };
            assert_eq!(e.field, option, "{e}");
        }
        assert!(step.trajectory(&plant).is_ok() && sine.trajectory(&plant).is_ok());
    }

    #[test]
    fn a_missing_file_keeps_the_os_error() {
        let Err(SetupError::Read { path, source }) = read_pose_csv(Path::new("/nonexistent/poses.csv")) else {
            panic!("read a missing file")
        };
        assert_eq!(
            (path.as_path(), source.kind()),
            (Path::new("/nonexistent/poses.csv"), std::io::ErrorKind::NotFound)
        );
    }
}
