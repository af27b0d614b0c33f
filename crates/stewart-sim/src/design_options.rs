//! The options of the design tools, one table each (see [`crate::options`]):
//! the sizing report (`stewart design`, `stewart.design`), the layout search
//! (`stewart design --search`, `stewart.design_search`) and the valve and
//! friction identifications (`stewart identify valve|friction`,
//! `stewart.identify_valve`, `identify_friction` and their `_csv` forms),
//! with the core's options they build.

use stewart_core::ParameterError;
use stewart_core::design::identify::{FrictionFitOptions, LeakageModel, MAX_FLOW_COEFFICIENT_MIN, ValveFitOptions};
use stewart_core::design::{Components, Criterion, DesignOptions, M3S_PER_LPM, SearchOptions};
use stewart_core::dynamics::LegInertia;
use stewart_core::kinematics::{BOSE_DEFAULT_THETA_S, BoseLayout};
use stewart_core::plant::Plant;

/// Pascal per bar.
const PA_PER_BAR: f64 = 1e5;

crate::names! {
    /// The platforms the design tools know.
    pub enum PresetName { Bose = "bose", Davliakos2008 = "davliakos2008" }
}

crate::options! {
    /// The options of the sizing report after [Bose].
    pub struct DesignConfig {
        /// platform preset
        preset: PresetName = PresetName::Bose, unit "";
        /// [Bose] design angle θs of the bose preset; 5° when not given
        theta_s_deg: Option<f64> = None, unit "deg";
        /// sample step of the basic motions, at most 0.1 s
        dt: f64 = DesignOptions::bose().dt, unit "s";
        /// rated flow of the pump for the adequacy check
        pump_flow_lpm: f64 = Components::bose().pump_max_flow / M3S_PER_LPM, unit "L/min";
        /// rated pressure of the cylinders for the adequacy check
        cylinder_rated_pressure_bar: f64 = Components::bose().cylinder_rated_pressure / PA_PER_BAR, unit "bar";
        /// treat the legs as massless (davliakos2008 legs always are)
        massless_legs: bool = false, unit "";
        /// analyse each basic motion towards +limit only, as [Bose] §VI describes
        one_direction: bool = false, unit "";
        /// closed-loop bandwidth the platform is to allow: checks the lowest hydraulic natural frequency against frequency_ratio times it; no check when not given
        control_bandwidth_hz: Option<f64> = None, unit "Hz";
        /// least ratio of the lowest hydraulic natural frequency to the control bandwidth
        frequency_ratio: f64 = DesignOptions::bose().frequency_ratio, unit "-";
    }
}

/// A platform and the options of its report.
pub struct DesignSetup {
    pub plant: Plant,
    pub options: DesignOptions,
    /// θs of the bose preset [rad]; None for davliakos2008
    pub theta_s: Option<f64>,
}

/// The bose preset at `theta_s_deg` (its default when not given), and its θs [rad].
pub fn bose_plant(theta_s_deg: Option<f64>) -> Result<(Plant, f64), ParameterError> {
    let theta_s = theta_s_deg.map_or(BOSE_DEFAULT_THETA_S, f64::to_radians);
    let plant = Plant::preset("bose", Some(theta_s)).map_err(|e| match e.field.as_str() {
        "theta_s" => {
            ParameterError::new("theta_s_deg", theta_s_deg.unwrap_or(theta_s.to_degrees()), "must be in (0, 60)")
        }
        _ => e,
    })?;
    Ok((plant, theta_s))
}

impl DesignConfig {
    /// The plant and the core's options, validated.
    pub fn build(&self) -> Result<DesignSetup, ParameterError> {
        let bose = self.preset == PresetName::Bose;
        let (plant, theta_s) = match (bose, self.theta_s_deg) {
            (false, Some(t)) => return Err(ParameterError::new("theta_s_deg", t, "applies only to the bose preset")),
            (false, None) => (Plant::preset(self.preset.name(), None)?, None),
            (true, t) => bose_plant(t).map(|(p, t)| (p, Some(t)))?,
        };
        // a rating in the option's unit, then in SI: either is checked under the option's name and value
        let in_si = |field: &str, v: f64, si_per_unit: f64| {
            if !(v.is_finite() && v > 0.0) {
                return Err(ParameterError::new(field, v, "must be finite and > 0"));
            }
            let si = v * si_per_unit;
            if si.is_finite() && si > 0.0 {
                Ok(si)
            } else {
                Err(ParameterError::new(field, v, format!("is out of range: {si:e} in SI units")))
            }
        };
        let rating = |field: &str, v: f64| in_si(field, v, 1.0);
        let options = DesignOptions {
            legs: if self.massless_legs || !bose { LegInertia::massless() } else { LegInertia::bose() },
            dt: self.dt,
            both_directions: !self.one_direction,
            components: Components {
                pump_max_flow: in_si("pump_flow_lpm", self.pump_flow_lpm, M3S_PER_LPM)?,
                cylinder_rated_pressure: in_si(
                    "cylinder_rated_pressure_bar",
                    self.cylinder_rated_pressure_bar,
                    PA_PER_BAR,
                )?,
            },
            control_bandwidth: self.control_bandwidth_hz.map(|b| rating("control_bandwidth_hz", b)).transpose()?,
            frequency_ratio: rating("frequency_ratio", self.frequency_ratio)?,
            ..DesignOptions::bose()
        };
        options.validate()?;
        Ok(DesignSetup { plant, options, theta_s })
    }
}

crate::options! {
    /// The options of the hydraulic natural frequencies (`stewart modes`,
    /// `Plant.natural_frequencies`).
    pub struct ModesConfig {
        /// platform preset
        preset: PresetName = PresetName::Davliakos2008, unit "";
        /// [Bose] design angle θs of the bose preset; 5° when not given
        theta_s_deg: Option<f64> = None, unit "deg";
        /// treat the legs of the bose preset as massless (davliakos2008 legs always are)
        massless_legs: bool = false, unit "";
        /// the pose: x,y,z of the centre of mass [m], optionally followed by roll,pitch,yaw [deg]; the neutral pose when not given
        pose: Option<String> = None, unit "m, deg";
    }
}

impl ModesConfig {
    /// The plant (with the legs of `massless_legs`) and the pose, checked
    /// under the option names.
    pub fn build(&self) -> Result<(Plant, stewart_core::Pose), ParameterError> {
        let mut plant = match (self.preset, self.theta_s_deg) {
            (PresetName::Davliakos2008, Some(t)) => {
                return Err(ParameterError::new("theta_s_deg", t, "applies only to the bose preset"));
            }
            (PresetName::Davliakos2008, None) => Plant::davliakos2008(),
            (PresetName::Bose, t) => bose_plant(t)?.0,
        };
        if self.massless_legs {
            let mut p = plant.params().clone();
            p.legs = LegInertia::massless();
            plant = Plant::new(p)?;
        }
        let pose = match &self.pose {
            None => *plant.geometry().neutral(),
            Some(text) => parse_pose(text)?,
        };
        Ok((plant, pose))
    }
}

/// `x,y,z` [m] or `x,y,z,roll,pitch,yaw` [m, deg] (roll-pitch-yaw as `stewart ik --rpy`).
fn parse_pose(text: &str) -> Result<stewart_core::Pose, ParameterError> {
    let bad = |why: &str| ParameterError::new("pose", text, why);
    let values: Vec<f64> = text
        .split(',')
        .map(|v| v.trim().parse::<f64>().ok().filter(|v| v.is_finite()))
        .collect::<Option<_>>()
        .ok_or_else(|| bad("expected 3 or 6 finite numbers separated by commas"))?;
    match values.as_slice() {
        [x, y, z] => Ok(stewart_core::Pose::from_position(stewart_core::math::Vec3::new(*x, *y, *z))),
        [x, y, z, r, p, w] => Ok(stewart_core::Pose::new(
            stewart_core::math::Vec3::new(*x, *y, *z),
            stewart_core::kinematics::quat_from_rpy([r.to_radians(), p.to_radians(), w.to_radians()]),
        )),
        _ => Err(bad("expected 3 (x,y,z [m]) or 6 (x,y,z [m], roll,pitch,yaw [deg]) numbers")),
    }
}

crate::names! {
    /// The selection criteria of the layout search, named as the core names
    /// them (a test checks them against `Criterion::ALL`).
    pub enum CriterionName {
        LeastPumpFlow = "least-pump-flow",
        LeastStroke = "least-stroke",
        LeastForce = "least-force",
        LargestJointMargin = "largest-joint-margin",
    }
}

impl CriterionName {
    /// The core's criterion of this name.
    pub fn criterion(self) -> Criterion {
        Criterion::from_name(self.name()).unwrap_or_default()
    }

    /// The name of the core's default criterion.
    pub fn core_default() -> Self {
        Self::from_name(Criterion::default().name()).unwrap_or(Self::LeastPumpFlow)
    }
}

/// The base joint circles [m] of the 3×3 joint-circle grid.
pub const JOINT_RADII_BASE: [f64; 3] = [0.4, 0.5, 0.6];
/// The platform joint circles [m] of the 3×3 joint-circle grid.
pub const JOINT_RADII_PLATFORM: [f64; 3] = [0.25, 0.30, 0.35];

crate::options! {
    /// The scalar options of the layout search of the bose preset; its
    /// grid axes (arrays) and the layout it starts from are not in the table.
    pub struct SearchConfig {
        /// how the design is picked among the feasible candidates
        criterion: CriterionName = CriterionName::core_default(), unit "";
        /// also vary the joint circles: base 0.40/0.50/0.60 m, disc 0.25/0.30/0.35 m (9x the candidates)
        search_joint_radii: bool = false, unit "";
        /// sample step of the basic motions in the search; the core's default when not given
        search_dt: Option<f64> = None, unit "s";
        /// retracted length a cylinder needs beyond its stroke; the core's default when not given
        dead_length: Option<f64> = None, unit "m";
        /// legs whose axes come closer than this collide; the core's default when not given
        leg_diameter: Option<f64> = None, unit "m";
    }
}

impl SearchConfig {
    /// The core's options around `layout` with `legs`, checked under the
    /// option names (the grid is the core's, with the joint circles of
    /// `search_joint_radii`).
    pub fn search_options(&self, layout: &BoseLayout, legs: LegInertia) -> Result<SearchOptions, ParameterError> {
        let d = SearchOptions::bose(layout);
        let mut options = SearchOptions {
            criterion: self.criterion.criterion(),
            legs,
            dt: self.search_dt.unwrap_or(d.dt),
            dead_length: self.dead_length.unwrap_or(d.dead_length),
            leg_diameter: self.leg_diameter.unwrap_or(d.leg_diameter),
            ..d
        };
        if self.search_joint_radii {
            options.space.base_radius = JOINT_RADII_BASE.to_vec();
            options.space.platform_radius = JOINT_RADII_PLATFORM.to_vec();
        }
        options.validate().map_err(|e| match e.field.as_str() {
            "dt" => ParameterError::new("search_dt", e.value, e.reason),
            _ => e,
        })?;
        Ok(options)
    }
}

crate::options! {
    /// The options of the valve identification ([Bose] eq. 17).
    pub struct ValveFitConfig {
        /// dead band e0 of the valve
        dead_band: f64 = ValveFitOptions::default().dead_band, unit "V";
        /// rated command e_max of the valve
        max_command: f64 = ValveFitOptions::default().max_command, unit "V";
        /// tie c_l to c_v by this leakage fraction of rated flow, in [0, 1), as [Bose] does; c_l is fitted when not given
        leakage_fraction: Option<f64> = None, unit "-";
        /// lower bound on the flow coefficient c_v, at most 1e-2 (a thousand times the largest valves)
        flow_coefficient_min: f64 = ValveFitOptions::default().flow_coefficient_bounds[0], unit "m³/(s V √Pa)";
        /// upper bound on the flow coefficient c_v
        flow_coefficient_max: f64 = ValveFitOptions::default().flow_coefficient_bounds[1], unit "m³/(s V √Pa)";
    }
}

impl ValveFitConfig {
    /// The core's options; the bounds are checked here, under their option
    /// names, the rest by the fit itself.
    pub fn fit_options(&self) -> Result<ValveFitOptions, ParameterError> {
        let (lo, hi) = (self.flow_coefficient_min, self.flow_coefficient_max);
        if lo.is_nan() || lo < 0.0 {
            return Err(ParameterError::new("flow_coefficient_min", lo, "must be >= 0"));
        }
        if lo > MAX_FLOW_COEFFICIENT_MIN {
            return Err(ParameterError::new(
                "flow_coefficient_min",
                lo,
                format!(
                    "must be at most {MAX_FLOW_COEFFICIENT_MIN:e} m³/(s V √Pa), about a thousand times the largest \
                     valves made"
                ),
            ));
        }
        if hi.is_nan() || hi < lo {
            return Err(ParameterError::new(
                "flow_coefficient_max",
                hi,
                format!("must be >= flow_coefficient_min = {lo}"),
            ));
        }
        Ok(ValveFitOptions {
            dead_band: self.dead_band,
            max_command: self.max_command,
            leakage: self.leakage_fraction.map_or(LeakageModel::Free, LeakageModel::Fraction),
            flow_coefficient_bounds: [lo, hi],
        })
    }
}

crate::options! {
    /// The options of the friction identification (docs/model.md §7).
    pub struct FrictionFitConfig {
        /// regularisation speed v_ε of the tanh (given, not fitted)
        regularisation_speed: f64 = FrictionFitOptions::default().regularisation_speed, unit "m/s";
        /// the Stribeck speed v_s; searched between the two bounds below when not given
        stribeck_speed: Option<f64> = FrictionFitOptions::default().stribeck_speed, unit "m/s";
        /// lower end of the Stribeck speed search
        stribeck_speed_min: f64 = FrictionFitOptions::default().stribeck_speed_range[0], unit "m/s";
        /// upper end of the Stribeck speed search
        stribeck_speed_max: f64 = FrictionFitOptions::default().stribeck_speed_range[1], unit "m/s";
    }
}

impl FrictionFitConfig {
    /// The core's options; the search range is checked here, under its
    /// option names, the rest by the fit itself.
    pub fn fit_options(&self) -> Result<FrictionFitOptions, ParameterError> {
        let (lo, hi) = (self.stribeck_speed_min, self.stribeck_speed_max);
        if !(lo.is_finite() && lo > 0.0) {
            return Err(ParameterError::new("stribeck_speed_min", lo, "must be finite and > 0"));
        }
        if !(hi.is_finite() && hi > lo) {
            return Err(ParameterError::new(
                "stribeck_speed_max",
                hi,
                format!("must be finite and > stribeck_speed_min = {lo}"),
            ));
        }
        Ok(FrictionFitOptions {
            regularisation_speed: self.regularisation_speed,
            stribeck_speed: self.stribeck_speed,
            stribeck_speed_range: [lo, hi],
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::options::{Given, Options, specs};

    #[test]
    fn defaults_are_the_cores() {
        let d = DesignConfig::default().build().unwrap();
        let bose = DesignOptions::bose();
        assert_eq!(d.options.dt, bose.dt);
        assert_eq!(d.options.components.pump_max_flow, bose.components.pump_max_flow);
        assert_eq!(d.options.components.cylinder_rated_pressure, bose.components.cylinder_rated_pressure);
        assert_eq!(d.theta_s, Some(BOSE_DEFAULT_THETA_S));
        let texts: Vec<String> = specs::<DesignConfig>().into_iter().map(|s| s.default).collect();
        assert_eq!(texts, ["bose", "none", "0.001", "100.0", "160.0", "false", "false", "none", "3.0"]);
        assert_eq!((d.options.control_bandwidth, d.options.frequency_ratio), (None, bose.frequency_ratio));
        assert_eq!(ValveFitConfig::default().fit_options().unwrap().flow_coefficient_bounds, [0.0, f64::INFINITY]);
        assert_eq!(specs::<ValveFitConfig>()[4].default, "inf");
        assert_eq!(FrictionFitConfig::default().fit_options().unwrap().stribeck_speed_range, [1e-4, 1.0]);
        let swapped = ValveFitConfig { flow_coefficient_min: 1e-3, flow_coefficient_max: 0.5e-3, ..Default::default() };
        assert_eq!(swapped.fit_options().unwrap_err().field, "flow_coefficient_max");
        let zero = FrictionFitConfig { stribeck_speed_min: 0.0, ..Default::default() };
        assert_eq!(zero.fit_options().unwrap_err().field, "stribeck_speed_min");
    }

    #[test]
    fn modes_poses_parse_or_name_the_option() {
        let (plant, pose) = ModesConfig::default().build().unwrap();
        assert_eq!(pose, *plant.geometry().neutral());
        assert!(plant.legs().is_massless());
        let tilted = ModesConfig { pose: Some("0.01, 0, 1.3, 0, 5, 0".into()), ..Default::default() };
        let (_, pose) = tilted.build().unwrap();
        assert_eq!(pose.position, stewart_core::math::Vec3::new(0.01, 0.0, 1.3));
        assert!((pose.to_rpy()[1] - 5f64.to_radians()).abs() < 1e-12);
        for bad in ["1,2", "0,0,1.3,0,0", "0,0,nan", "a,b,c", ""] {
            let c = ModesConfig { pose: Some(bad.into()), ..Default::default() };
            assert_eq!(c.build().unwrap_err().field, "pose", "{bad}");
        }
        let bose = ModesConfig { preset: PresetName::Bose, massless_legs: true, ..Default::default() };
        assert!(bose.build().unwrap().0.legs().is_massless());
        let wrong = ModesConfig { theta_s_deg: Some(5.0), ..Default::default() };
        assert_eq!(wrong.build().unwrap_err().field, "theta_s_deg");
    }

    /// The criterion names are the core's, in its order, and the default is its default.
    #[test]
    fn criterion_names_are_the_cores() {
        let core: Vec<&str> = Criterion::ALL.iter().map(|c| c.name()).collect();
        assert_eq!(CriterionName::NAMES, core.as_slice());
        for name in CriterionName::NAMES {
            assert_eq!(CriterionName::from_name(name).unwrap().criterion().name(), *name);
        }
        assert_eq!(SearchConfig::default().criterion.criterion(), Criterion::default());
        assert_eq!(specs::<SearchConfig>()[0].default, Criterion::default().name());
    }

    #[test]
    fn search_defaults_are_the_cores_and_bad_values_name_their_option() {
        let layout = BoseLayout::bose(BOSE_DEFAULT_THETA_S);
        let legs = LegInertia::bose();
        let core = SearchOptions { legs, ..SearchOptions::bose(&layout) };
        assert_eq!(SearchConfig::default().search_options(&layout, legs).unwrap(), core);
        let wide = SearchConfig { search_joint_radii: true, ..Default::default() };
        assert_eq!(wide.search_options(&layout, legs).unwrap().space.len(), 9 * core.space.len());
        for (name, v) in [("search_dt", 0.0), ("dead_length", -1.0), ("leg_diameter", f64::NAN)] {
            let mut c = SearchConfig::default();
            c.set(name, Given::Float(v)).unwrap();
            assert_eq!(c.search_options(&layout, legs).unwrap_err().field, name);
        }
    }

    /// The doc of `search_joint_radii` states the circles of its grid.
    #[test]
    fn joint_radii_docs_state_the_grid() {
        let list = |r: [f64; 3]| r.map(|x| format!("{x:.2}")).join("/");
        let doc = SearchConfig::FIELDS.iter().find(|f| f.name == "search_joint_radii").unwrap().doc;
        let want = format!("base {} m, disc {} m", list(JOINT_RADII_BASE), list(JOINT_RADII_PLATFORM));
        assert!(doc.contains(&want), "{doc} vs {want}");
    }

    /// The docs of θs state the preset's default: the number is checked here.
    #[test]
    fn theta_s_docs_state_the_default() {
        let deg = format!("{}°", (BOSE_DEFAULT_THETA_S.to_degrees() * 1e9).round() / 1e9);
        for doc in [
            DesignConfig::FIELDS.iter().find(|f| f.name == "theta_s_deg").unwrap().doc,
            crate::config::RunConfig::FIELDS.iter().find(|f| f.name == "theta_s_deg").unwrap().doc,
        ] {
            assert!(doc.ends_with(&format!("; {deg} when not given")), "{doc}");
        }
    }

    #[test]
    fn bad_values_name_their_option() {
        let bad = |name: &str, g: Given| {
            let mut c = DesignConfig::default();
            c.set(name, g).unwrap();
            c.build().err().unwrap()
        };
        assert_eq!(bad("theta_s_deg", Given::Float(0.0)).field, "theta_s_deg");
        assert_eq!(bad("pump_flow_lpm", Given::Float(0.0)).field, "pump_flow_lpm");
        assert_eq!(bad("dt", Given::Float(0.2)).field, "dt");
        let mut c = DesignConfig { preset: PresetName::Davliakos2008, ..DesignConfig::default() };
        c.set("theta_s_deg", Given::Float(10.0)).unwrap();
        assert_eq!(c.build().err().unwrap().reason, "applies only to the bose preset");
    }
}
