//! Run configuration: the options of `stewart simulate`, from flags, a TOML
//! file or Python keyword arguments, and the setup built from them.

use crate::adaptive::{DEFAULT_TOLERANCES, Pair, Tolerances};
use crate::options::{Given, Options, RateText};
use crate::simulate::{ControlRate, Integrator, Sensors, SimOptions};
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
    pub enum LawName {
        Compressible = "compressible",
        Paper = "paper",
        ForceLoop = "force-loop",
        ObserverForceLoop = "observer-force-loop",
    }
}

impl LawName {
    /// The core's current law of this name.
    pub fn law(self) -> CurrentLaw {
        match self {
            LawName::Compressible => CurrentLaw::Compressible,
            LawName::Paper => CurrentLaw::Paper,
            LawName::ForceLoop => CurrentLaw::ForceLoop,
            LawName::ObserverForceLoop => CurrentLaw::ObserverForceLoop,
        }
    }

    /// The name of a current law.
    pub fn of(law: CurrentLaw) -> Self {
        match law {
            CurrentLaw::Compressible => LawName::Compressible,
            CurrentLaw::Paper => LawName::Paper,
            CurrentLaw::ForceLoop => LawName::ForceLoop,
            CurrentLaw::ObserverForceLoop => LawName::ObserverForceLoop,
        }
    }
}

crate::names! {
    /// Integrator names.
    pub enum IntegratorName { Rk4 = "rk4", Bs3 = "bs3" }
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
        /// RK4 step, at most the plant's stability bound (for bs3 only the grid of control ticks and records)
        dt: f64 = 1e-4, unit "s";
        /// integrator: fixed-step RK4, or the error-controlled Bogacki–Shampine 3(2) pair
        integrator: IntegratorName = IntegratorName::Rk4, unit "";
        /// relative tolerance of bs3
        rtol: f64 = DEFAULT_TOLERANCES.rtol, unit "-";
        /// absolute tolerance of bs3, per nominal magnitude (1 m, 1 m/s, 1 rad/s, the supply pressure)
        atol: f64 = DEFAULT_TOLERANCES.atol, unit "-";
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
        law: LawName = LawName::ObserverForceLoop, unit "";
        /// plant: the hydraulic model or the controller's ideal actuator
        plant: PlantName = PlantName::Hydraulic, unit "";
        /// saturation handling: allocation QP or per-leg clipping
        saturation: SaturationName = SaturationName::Qp, unit "";
        /// model mismatch fraction f of the controller's copy, dynamic and kinematic together (docs/model.md §8)
        mismatch: f64 = 0.0, unit "-";
        /// mass and inertia mismatch fraction of the controller's copy; not together with a nonzero mismatch
        dynamic_mismatch: Option<f64> = None, unit "-";
        /// joint-vector mismatch fraction of the controller's copy; not together with a nonzero mismatch
        kinematic_mismatch: Option<f64> = None, unit "-";
        /// draw the dynamic and kinematic mismatch at random within ±f with this seed; f for every parameter when not given
        mismatch_seed: Option<u64> = None, unit "-";
        /// bulk modulus mismatch fraction of the controller's copy (its β × (1 + f))
        bulk_modulus_mismatch: f64 = 0.0, unit "-";
        /// dead volume mismatch fraction of the controller's copy (both chambers × (1 + f))
        dead_volume_mismatch: f64 = 0.0, unit "-";
        /// natural frequency ω_n of the error dynamics
        natural_frequency: f64 = Gains::default().natural_frequency, unit "rad/s";
        /// damping ratio ζ of the error dynamics
        damping: f64 = Gains::default().damping, unit "-";
        /// force-loop bandwidth λ_F of the force-loop law
        force_loop_bandwidth: f64 = ModelBasedOptions::default().force_loop_bandwidth, unit "1/s";
        /// bandwidth λ_o of the pressure observer's force injection (observer-force-loop law; 0: none)
        observer_bandwidth: f64 = ModelBasedOptions::default().observer_bandwidth, unit "1/s";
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
    #[error("cannot read {}: {source}", stewart_core::error::quoted(&path.display().to_string()))]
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

/// The options of the step and sine scenarios by their core field names.
const STEP_OPTIONS: &[(&str, &str)] = &[("size", "step_size"), ("at", "step_time")];
const SINE_OPTIONS: &[(&str, &str)] = &[("amplitude", "sine_amplitude"), ("frequency", "sine_frequency")];

/// Every number option must be finite, with the sign its meaning needs
/// (the one rule of [`RunConfig::validate`] and [`RunConfig::controller_model`]).
fn check_number(name: &str, v: f64) -> Result<(), ParameterError> {
    let (ok, rule) = match name {
        "duration"
        | "dt"
        | "record_rate"
        | "scene_rate"
        | "natural_frequency"
        | "damping"
        | "force_loop_bandwidth"
        | "theta_s_deg"
        | "rtol"
        | "atol" => (v > 0.0, "must be finite and > 0"),
        "transient" | "observer_bandwidth" | "pid_kp" | "pid_ki" | "pid_kd" | "length_resolution" | "length_noise"
        | "speed_resolution" | "speed_noise" => (v >= 0.0, "must be finite and >= 0"),
        "mismatch" | "dynamic_mismatch" | "kinematic_mismatch" | "bulk_modulus_mismatch" | "dead_volume_mismatch" => {
            (v > -1.0, "must be finite and > -1")
        }
        _ => (true, "must be finite"),
    };
    if v.is_finite() && ok { Ok(()) } else { Err(ParameterError::new(name, v, rule)) }
}

const SCENARIOS: &str = "expected paper, surge, sway, heave, roll, pitch, yaw, step, sine or csv:PATH";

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

/// The bare key of the `key = value` whose value starts at byte `offset`.
fn key_before(text: &str, offset: usize) -> Option<&str> {
    let bare = |key: &str| !key.is_empty() && key.chars().all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-');
    let before = text.get(..offset)?;
    let line = &before[before.rfind('\n').map_or(0, |i| i + 1)..];
    let assigned = line.strip_suffix(|c: char| c.is_whitespace()).unwrap_or(line).trim_end().strip_suffix('=');
    if let Some(key) = assigned.map(str::trim) {
        return bare(key).then_some(key);
    }
    // a table header in a value's place (`[duration]` or `[[duration]]`): the error is at its bracket
    let header = text.get(offset..)?.lines().next()?.trim();
    let name = header.strip_prefix('[')?.trim_start_matches('[').split(']').next()?.trim();
    bare(name).then_some(name)
}

impl RunConfig {
    /// The options that configure the run's own controller (the model-based
    /// one's and the PID's); a controller given as an object in its place
    /// carries its own.
    pub const CONTROLLER_OPTIONS: &[&str] = &[
        "scheme",
        "law",
        "natural_frequency",
        "damping",
        "saturation",
        "force_loop_bandwidth",
        "observer_bandwidth",
        "mismatch",
        "mismatch_seed",
        "dynamic_mismatch",
        "kinematic_mismatch",
        "bulk_modulus_mismatch",
        "dead_volume_mismatch",
        "pid_kp",
        "pid_ki",
        "pid_kd",
    ];

    /// Refuse the first of [`RunConfig::CONTROLLER_OPTIONS`] set away from
    /// its default, for a run whose controller is `replacement` (an object
    /// that replaces the configured one): the option would be recorded
    /// with the run but not used.
    pub fn check_replaced_controller(&self, replacement: &str) -> Result<(), ParameterError> {
        match self.first_set_among(Self::CONTROLLER_OPTIONS) {
            Some((name, given)) => Err(ParameterError::new(
                name,
                given,
                format!(
                    "configures the run's own controller, which the {replacement} replaces; \
                     give it to the controller instead, or leave it out"
                ),
            )),
            None => Ok(()),
        }
    }

    /// The first of the options `names` (in table order) whose value is
    /// not its default, with that value.
    pub fn first_set_among(&self, names: &[&str]) -> Option<(&'static str, Given)> {
        let default = Self::default().values();
        Self::FIELDS
            .iter()
            .zip(self.values())
            .zip(default)
            .find(|((field, given), default)| names.contains(&field.name) && given != default)
            .map(|((field, given), _)| (field.name, given))
    }

    /// Read a TOML file; unknown keys and wrong types are errors with line and column.
    pub fn from_toml_file(path: &Path) -> Result<Self, SetupError> {
        let text = crate::input::read_text(path).map_err(|e| SetupError::read(path, e))?;
        Self::from_toml(&text).map_err(|e| SetupError::Data(e.in_file(path.display().to_string())))
    }

    /// Parse TOML text; an error names its line and column, and a value of
    /// the wrong type (`dt = true`, `dt = "1"`) also its key.
    pub fn from_toml(text: &str) -> Result<Self, DataError> {
        toml::from_str(text).map_err(|e: toml::de::Error| {
            let (line, column) = e.span().map_or((1, 1), |s| line_column(text, s.start));
            let reason = e.message().trim_end().replace("expected f64", "expected a number");
            let reason = reason.replace("expected u64", "expected an integer >= 0");
            let key = e.span().and_then(|s| key_before(text, s.start));
            let reason = match key {
                Some(key) if reason.starts_with("invalid ") => format!("{key}: {reason}"),
                _ => reason,
            };
            DataError::new(line, Some(column), reason)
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
            integrator: self.integrator(),
        })
    }

    /// The integrator of this configuration.
    pub fn integrator(&self) -> Integrator {
        let tolerances = Tolerances { rtol: self.rtol, atol: self.atol };
        let pair = match self.integrator {
            IntegratorName::Rk4 => return Integrator::Rk4,
            IntegratorName::Bs3 => Pair::BogackiShampine32,
        };
        Integrator::Adaptive { pair, tolerances }
    }

    fn axis(&self) -> Result<Axis, ParameterError> {
        Axis::from_name(&self.axis)
            .ok_or_else(|| ParameterError::new("axis", &self.axis, "expected surge, sway, heave, roll, pitch or yaw"))
    }

    /// The plant of this configuration (before the `ideal` choice).
    pub fn base_plant(&self) -> Result<Plant, ParameterError> {
        let theta = self.theta_s_deg.map(f64::to_radians);
        Plant::preset(&self.preset, theta).map_err(|e| match (e.field.as_str(), self.theta_s_deg) {
            // the core speaks radians; the option is in degrees
            ("theta_s", Some(deg)) => {
                ParameterError::new("theta_s_deg", deg, e.reason.replace("(0, π/3) rad", "(0, 60) deg"))
            }
            _ => e,
        })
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
                    .map_err(|e| as_option(e, STEP_OPTIONS))?,
            ),
            "sine" => Trajectory::Sine(
                Sine::new(home, self.axis()?, self.sine_amplitude, self.sine_frequency)
                    .map_err(|e| as_option(e, SINE_OPTIONS))?,
            ),
            other => match Axis::from_name(other) {
                Some(axis) => Trajectory::Basic(Envelope::default().basic_motion(home, axis, 0.0)),
                None => return Err(ParameterError::new("scenario", other, SCENARIOS).into()),
            },
        })
    }

    /// The controller's model error: `mismatch` sets the dynamic and the
    /// kinematic fraction alike; either of those given apart with a nonzero
    /// `mismatch` is refused, so that no option silently overrides another.
    pub fn mismatch(&self) -> Result<Mismatch, ParameterError> {
        let apart = [("dynamic_mismatch", self.dynamic_mismatch), ("kinematic_mismatch", self.kinematic_mismatch)];
        if self.mismatch != 0.0
            && let Some((name, _)) = apart.iter().find(|(_, f)| f.is_some())
        {
            return Err(ParameterError::new(
                "mismatch",
                self.mismatch,
                format!("sets the dynamic and the kinematic mismatch both; give it or {name}, not both"),
            ));
        }
        Ok(Mismatch {
            dynamic: self.dynamic_mismatch.unwrap_or(self.mismatch),
            kinematic: self.kinematic_mismatch.unwrap_or(self.mismatch),
            bulk_modulus: self.bulk_modulus_mismatch,
            dead_volume: self.dead_volume_mismatch,
            seed: self.mismatch_seed,
        })
    }

    /// A core mismatch error named by the option the user gave.
    fn mismatch_option(&self, name: &str) -> &'static str {
        match name {
            "dynamic_mismatch" if self.dynamic_mismatch.is_some() => "dynamic_mismatch",
            "kinematic_mismatch" if self.kinematic_mismatch.is_some() => "kinematic_mismatch",
            "bulk_modulus_mismatch" => "bulk_modulus_mismatch",
            "dead_volume_mismatch" => "dead_volume_mismatch",
            _ => "mismatch",
        }
    }

    /// Check every option, whether the chosen scenario, controller and
    /// plant use it or not: every number finite (so no NaN or infinity
    /// reaches a run or its recorded parameters), with the sign its meaning
    /// needs; the scenario's and the PID's values by the core's own checks;
    /// the axis, scenario and rate names. The checks of the options in use
    /// that need the plant follow in [`RunConfig::build`].
    pub fn validate(&self) -> Result<(), ParameterError> {
        for (field, given) in Self::FIELDS.iter().zip(self.values()) {
            let Given::Float(v) = given else { continue };
            check_number(field.name, v)?;
        }
        let home = Pose::default();
        let axis = self.axis()?;
        Step::new(home, axis, self.step_size, self.step_time).map_err(|e| as_option(e, STEP_OPTIONS))?;
        Sine::new(home, axis, self.sine_amplitude, self.sine_frequency).map_err(|e| as_option(e, SINE_OPTIONS))?;
        let named =
            matches!(self.scenario.as_str(), "paper" | "step" | "sine") || Axis::from_name(&self.scenario).is_some();
        if !named && self.scenario.strip_prefix("csv:").is_none_or(str::is_empty) {
            return Err(ParameterError::new("scenario", &self.scenario, SCENARIOS));
        }
        self.control_rate()?;
        self.mismatch()?;
        Ok(())
    }

    /// The sensors the controller reads: leg lengths (with their speeds)
    /// for OEJF, JS and the PID, the platform's pose and twist for OS, and
    /// the chamber pressures besides for the force-loop law.
    pub fn sensors(&self) -> &'static str {
        match (self.controller, self.scheme, self.law) {
            (ControllerName::Pid, _, _) => "leg lengths",
            (_, SchemeName::Os, LawName::ForceLoop) => "platform pose and twist + chamber pressures",
            (_, SchemeName::Os, _) => "platform pose and twist",
            (_, _, LawName::ForceLoop) => "leg lengths + chamber pressures",
            _ => "leg lengths",
        }
    }

    /// The controller's copy of `base` (the hydraulic plant) with these
    /// options' model errors (`mismatch`, `dynamic_mismatch`,
    /// `kinematic_mismatch`, `mismatch_seed`, `bulk_modulus_mismatch`,
    /// `dead_volume_mismatch`), each checked as [`RunConfig::validate`]
    /// checks it and an error named by the option given.
    pub fn controller_model(&self, base: &Plant) -> Result<ControllerModel, ParameterError> {
        let given = [
            ("mismatch", Some(self.mismatch)),
            ("dynamic_mismatch", self.dynamic_mismatch),
            ("kinematic_mismatch", self.kinematic_mismatch),
            ("bulk_modulus_mismatch", Some(self.bulk_modulus_mismatch)),
            ("dead_volume_mismatch", Some(self.dead_volume_mismatch)),
        ];
        for (name, v) in given {
            if let Some(v) = v {
                check_number(name, v)?;
            }
        }
        // the core names the model error at fault; here by the option that set it
        ControllerModel::from_plant(base, self.mismatch()?).map_err(|mut e| {
            if e.field.ends_with("mismatch") {
                // renamed only: the value is quoted already
                e.field = self.mismatch_option(&e.field).into();
            }
            e
        })
    }

    /// The model-based controller these options describe, its model taken
    /// from `base` (the hydraulic plant, with the options' model errors),
    /// reset at the neutral pose of the simulated `plant`.
    pub fn model_based_controller(&self, base: &Plant, plant: &Plant) -> Result<ModelBasedController, SetupError> {
        let model = self.controller_model(base)?;
        let opts = ModelBasedOptions {
            scheme: match self.scheme {
                SchemeName::Oejf => Scheme::Oejf,
                SchemeName::Js => Scheme::Js,
                SchemeName::Os => Scheme::Os,
            },
            law: self.law.law(),
            gains: Gains { natural_frequency: self.natural_frequency, damping: self.damping },
            saturation: match self.saturation {
                SaturationName::Qp => Saturation::Qp,
                SaturationName::Clip => Saturation::Clip,
            },
            force_loop_bandwidth: self.force_loop_bandwidth,
            observer_bandwidth: self.observer_bandwidth,
            ..ModelBasedOptions::default()
        };
        let mut c = ModelBasedController::new(model, opts)?;
        c.reset(*plant.geometry().neutral());
        Ok(c)
    }

    /// Everything a run needs.
    pub fn build(&self) -> Result<Setup, SetupError> {
        self.validate()?;
        self.build_around(self.base_plant()?)
    }

    /// [`RunConfig::build`] around the hydraulic plant `base` in place of
    /// the preset's: the plant kind, the controller's model (with the
    /// options' model errors), the desired motion and the equilibrium are
    /// all made from it (the preset options are not read).
    pub fn build_around(&self, base: Plant) -> Result<Setup, SetupError> {
        self.validate()?;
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
            ControllerName::ModelBased => Box::new(self.model_based_controller(&base, &plant)?),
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
    let text = crate::input::read_text(path).map_err(|e| SetupError::read(path, e))?;
    parse_pose_csv(&text).map_err(|e| SetupError::Data(e.in_file(path.display().to_string())))
}

/// [`read_pose_csv`] of text.
pub fn parse_pose_csv(text: &str) -> Result<TimedPoses, DataError> {
    const HEADER: [&str; 8] = ["t", "x", "y", "z", "qw", "qx", "qy", "qz"];
    let mut times = Vec::new();
    let mut poses = Vec::new();
    // a spreadsheet may start the file with a byte-order mark
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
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
        // a value of the wrong type names its key
        for (text, reason) in [
            ("duration = 0.2\ndt = true\n", "dt: invalid type: boolean `true`, expected a number"),
            ("dt = \"1\"", "dt: invalid type: string \"1\", expected a number"),
            ("sensor_seed = -3", "sensor_seed: invalid value: integer `-3`, expected an integer >= 0"),
            // a table in a number's place, as a header or inline
            ("dt = 1e-4\n[duration]\na = 1\n", "duration: invalid type: map, expected a number"),
            ("[[duration]]\n", "duration: invalid type: sequence, expected a number"),
            ("duration = { a = 1 }", "duration: invalid type: map, expected a number"),
        ] {
            assert_eq!(RunConfig::from_toml(text).unwrap_err().reason, reason, "{text}");
        }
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
            (
                &format!("{header}0,0,0,1.26,1,0,0,0\n1,0,0,1e308,1,0,0,0\n"),
                3,
                None,
                "poses[1].z = 1e308: must be within ±1e9: no platform moves that far",
            ),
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

    /// Every number is checked whether the run uses it or not: NaN and ±inf
    /// in any float option (the default run is the paper scenario with the
    /// model-based controller, which uses neither the step, the sine nor
    /// the PID gains) fail naming that option, so none reaches the MCAP
    /// parameters as `null`.
    #[test]
    fn every_option_is_validated_whether_used_or_not() {
        let floats: Vec<&str> = RunConfig::FIELDS
            .iter()
            .filter(|f| f.kind == crate::options::Kind::Float && f.name != "theta_s_deg")
            .map(|f| f.name)
            .collect();
        assert!(floats.len() >= 20, "{floats:?}");
        for name in floats {
            for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
                let mut c = RunConfig::default();
                c.set(name, Given::Float(bad)).unwrap();
                let Err(SetupError::Parameter(e)) = c.build() else { panic!("{name} = {bad} accepted") };
                assert_eq!(e.field, name, "{e}");
            }
        }
        // theta_s_deg belongs to the bose preset, which then uses it
        let bose = RunConfig { preset: "bose".into(), controller: ControllerName::Pid, ..RunConfig::default() };
        let Err(SetupError::Parameter(e)) = RunConfig { theta_s_deg: Some(f64::NAN), ..bose }.build() else {
            panic!("theta_s_deg = NaN accepted")
        };
        assert_eq!(e.field, "theta_s_deg", "{e}");
        for (config, field) in [
            (RunConfig { axis: "zzz".into(), ..RunConfig::default() }, "axis"),
            (RunConfig { pid_kd: Some(-1.0), ..RunConfig::default() }, "pid_kd"),
            (RunConfig { sine_frequency: -1.0, ..RunConfig::default() }, "sine_frequency"),
            (RunConfig { damping: 0.0, controller: ControllerName::Pid, ..RunConfig::default() }, "damping"),
            (RunConfig { mismatch: -2.0, controller: ControllerName::Pid, ..RunConfig::default() }, "mismatch"),
            (RunConfig { scenario: "csv:".into(), ..RunConfig::default() }, "scenario"),
        ] {
            let Err(SetupError::Parameter(e)) = config.build() else { panic!("{field} accepted") };
            assert_eq!(e.field, field, "{e}");
        }
    }

    /// `mismatch` is the dynamic and the kinematic fraction together; one
    /// of those apart replaces only its own, and both with a nonzero
    /// `mismatch` are refused naming the two.
    #[test]
    fn mismatch_and_its_two_kinds() {
        let m = |c: RunConfig| c.mismatch();
        let both = m(RunConfig { mismatch: 0.05, mismatch_seed: Some(2), ..RunConfig::default() }).unwrap();
        assert_eq!(both, Mismatch::random(0.05, 2));
        let apart = RunConfig {
            dynamic_mismatch: Some(0.1),
            bulk_modulus_mismatch: 0.2,
            dead_volume_mismatch: -0.2,
            ..RunConfig::default()
        };
        assert_eq!(
            m(apart.clone()).unwrap(),
            Mismatch { dynamic: 0.1, kinematic: 0.0, bulk_modulus: 0.2, dead_volume: -0.2, seed: None }
        );
        let conflict = RunConfig { mismatch: 0.05, kinematic_mismatch: Some(0.0), ..RunConfig::default() };
        let Err(SetupError::Parameter(e)) = conflict.build() else {
            panic!("mismatch with kinematic_mismatch accepted")
        };
        assert_eq!(e.field, "mismatch");
        assert!(e.reason.contains("kinematic_mismatch"), "{e}");
        // a seeded bound out of range is named by the option that set it
        let seeded = RunConfig { dynamic_mismatch: Some(1.5), mismatch_seed: Some(1), ..RunConfig::default() };
        let Err(SetupError::Parameter(e)) = seeded.build() else { panic!("dynamic_mismatch 1.5 accepted") };
        assert_eq!(e.field, "dynamic_mismatch", "{e}");
        let seeded = RunConfig { mismatch: 1.5, mismatch_seed: Some(1), ..RunConfig::default() };
        let Err(SetupError::Parameter(e)) = seeded.build() else { panic!("mismatch 1.5 accepted") };
        assert_eq!(e.field, "mismatch", "{e}");
    }

    /// A rate in TOML is text or a number, as on the command line.
    #[test]
    fn a_rate_in_toml_is_text_or_a_number() {
        for (text, rate) in [("\"500\"", "500"), ("500", "500"), ("250.5", "250.5"), ("\"continuous\"", "continuous")] {
            let c = RunConfig::from_toml(&format!("control_rate = {text}\n")).unwrap();
            assert_eq!(c.control_rate.0, rate, "{text}");
        }
        let c = RunConfig::from_toml("control_rate = -5\n").unwrap();
        let Err(e) = c.build() else { panic!("a rate of -5 Hz built") };
        assert!(e.to_string().contains("invalid control_rate = -5: must be finite and > 0"), "{e}");
        let e = RunConfig::from_toml("control_rate = true\n").unwrap_err().to_string();
        assert!(e.contains("expected a rate in Hz or \"continuous\""), "{e}");
    }

    #[test]
    fn the_controller_options_are_options_and_refused_beside_a_controller_object() {
        for name in RunConfig::CONTROLLER_OPTIONS {
            assert!(RunConfig::FIELDS.iter().any(|f| f.name == *name), "{name}");
        }
        assert!(RunConfig::default().check_replaced_controller("object").is_ok());
        // the run's other options are the object's to use
        let loop_options = RunConfig { duration: 2.0, record_rate: 100.0, length_noise: 1e-6, ..RunConfig::default() };
        assert!(loop_options.check_replaced_controller("object").is_ok());
        for (config, name) in [
            (RunConfig { kinematic_mismatch: Some(0.2), ..RunConfig::default() }, "kinematic_mismatch"),
            (RunConfig { mismatch_seed: Some(3), ..RunConfig::default() }, "mismatch_seed"),
            (RunConfig { pid_kp: Some(1.0), ..RunConfig::default() }, "pid_kp"),
            (RunConfig { law: LawName::Paper, ..RunConfig::default() }, "law"),
        ] {
            let e = config.check_replaced_controller("PidController object").unwrap_err();
            assert_eq!(e.field, name, "{e}");
            assert!(e.to_string().contains("which the PidController object replaces"), "{e}");
        }
    }

    /// The controller's model alone (as Python's controller builds it)
    /// checks the model errors as a whole run does, by the same names.
    #[test]
    fn the_controller_model_checks_its_options_as_validate_does() {
        let base = Plant::davliakos2008();
        let nan = f64::NAN;
        for (config, name) in [
            (RunConfig { mismatch: nan, ..RunConfig::default() }, "mismatch"),
            (RunConfig { kinematic_mismatch: Some(nan), ..RunConfig::default() }, "kinematic_mismatch"),
            (RunConfig { dynamic_mismatch: Some(-1.0), ..RunConfig::default() }, "dynamic_mismatch"),
            (RunConfig { bulk_modulus_mismatch: f64::INFINITY, ..RunConfig::default() }, "bulk_modulus_mismatch"),
            (RunConfig { dead_volume_mismatch: -1.5, ..RunConfig::default() }, "dead_volume_mismatch"),
            (RunConfig { mismatch: 0.1, dynamic_mismatch: Some(0.1), ..RunConfig::default() }, "mismatch"),
            // errors so large that the model they scale leaves its range
            (RunConfig { kinematic_mismatch: Some(1e6), ..RunConfig::default() }, "kinematic_mismatch"),
            (RunConfig { mismatch: 1e306, ..RunConfig::default() }, "mismatch"),
            (RunConfig { bulk_modulus_mismatch: 1e300, ..RunConfig::default() }, "bulk_modulus_mismatch"),
        ] {
            let Err(alone) = config.controller_model(&base) else { panic!("{name} accepted") };
            let Err(SetupError::Parameter(run)) = config.build() else { panic!("{name} accepted by a run") };
            assert_eq!(alone.field, name, "{alone}");
            assert_eq!(alone.to_string(), run.to_string());
        }
        // the kinds apart make the model they name, the others as the plant's
        let kinematic = RunConfig { kinematic_mismatch: Some(0.05), ..RunConfig::default() };
        let model = kinematic.controller_model(&base).unwrap();
        assert_eq!(model.body, *base.body());
        assert_eq!(model.geometry.base_joints()[0], 1.05 * base.geometry().base_joints()[0]);
        let both = RunConfig { mismatch: 0.05, ..RunConfig::default() }.controller_model(&base).unwrap();
        let apart = RunConfig { dynamic_mismatch: Some(0.05), kinematic_mismatch: Some(0.05), ..RunConfig::default() };
        assert_eq!(both, apart.controller_model(&base).unwrap());
    }

    /// Seeded hostile values of every kind for random options: building
    /// never panics; it succeeds only with every number finite, and a
    /// refused option is named by its own name, not the core's.
    #[test]
    fn hostile_options_never_panic_and_are_named_by_their_option() {
        use crate::options::Kind;
        let numbers = [
            f64::NAN,
            f64::INFINITY,
            f64::NEG_INFINITY,
            0.0,
            -0.0,
            -1.0,
            1e-300,
            1e300,
            f64::MAX,
            f64::MIN_POSITIVE,
            0.5,
            1e-4,
            2.0,
            59.0,
        ];
        let long = "x".repeat(1000);
        let texts = ["", "zzz", "paper", "step", "sine", "yaw", "csv:", "continuous", "1e9", "-5", "0", &long];
        let mut rng = stewart_core::control::SplitMix64(20_261_217);
        let mut pick = |n: usize| (rng.next_u64() % n as u64) as usize;
        for case in 0..2000 {
            let mut c = RunConfig::default();
            for _ in 0..1 + pick(3) {
                let field = RunConfig::FIELDS[pick(RunConfig::FIELDS.len())];
                let given = match field.kind {
                    Kind::Float => Given::Float(numbers[pick(numbers.len())]),
                    Kind::Int => Given::Int([0, 1, u64::MAX][pick(3)]),
                    Kind::Flag => Given::Flag(pick(2) == 1),
                    Kind::Choice(names) => Given::Text(names[pick(names.len())].to_string()),
                    Kind::Text | Kind::Rate => Given::Text(texts[pick(texts.len())].to_string()),
                };
                let given = if field.optional && pick(4) == 0 { Given::Nothing } else { given };
                c.set(field.name, given).unwrap();
            }
            match c.build() {
                Ok(_) => {
                    let finite = c.values().iter().all(|g| !matches!(g, Given::Float(v) if !v.is_finite()));
                    assert!(finite, "case {case}: built with a non-finite option: {c:?}");
                }
                Err(SetupError::Parameter(e)) => {
                    let option = RunConfig::FIELDS.iter().any(|f| f.name == e.field);
                    let model = ["valve"].contains(&e.field.as_str());
                    assert!(option || model, "case {case}: {e} names no option");
                }
                Err(_) => {}
            }
        }
    }

    #[test]
    fn a_byte_order_mark_before_the_header_is_skipped() {
        let text = "\u{feff}t,x,y,z,qw,qx,qy,qz\n0,0,0,1.26,1,0,0,0\n1,0,0,1.3,1,0,0,0\n";
        assert_eq!(parse_pose_csv(text).unwrap().end_time(), 1.0);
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
