//! FMI 2.0 co-simulation FMUs of the plant and of the closed loop: their
//! variables (one table each, from which `modelDescription.xml`, the
//! slave's value references and the README's list are all derived), the
//! options of `stewart export-fmu`, and the archive: `modelDescription.xml`,
//! the `stewart-ffi` shared library as `binaries/linux64/<id>.so` and the
//! options the slave reads at instantiation in `resources/`.
//!
//! One shared library serves both kinds: an instance is the closed loop
//! when its resources hold `closed_loop.toml` (run options), the plant
//! otherwise (`plant.toml`: preset and θs).

use crate::config::{RunConfig, SetupError};
use crate::mcap_out::{Existing, check_output, write_file};
use crate::options::Options;
use std::path::{Path, PathBuf};

/// Which system an FMU exports.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FmuKind {
    /// the plant: valve commands in, pose and hydraulic states out
    Plant,
    /// the plant with its controller: desired motion in, pose, errors and commands out
    ClosedLoop,
}

impl FmuKind {
    /// The model identifier: the name of the FMU's shared library.
    pub fn model_identifier(self) -> &'static str {
        match self {
            FmuKind::Plant => "stewart_plant",
            FmuKind::ClosedLoop => "stewart_closed_loop",
        }
    }

    /// The resource file holding the options the slave is built from.
    pub fn resource(self) -> &'static str {
        match self {
            FmuKind::Plant => "plant.toml",
            FmuKind::ClosedLoop => "closed_loop.toml",
        }
    }

    fn what(self) -> &'static str {
        match self {
            FmuKind::Plant => "plant",
            FmuKind::ClosedLoop => "closed loop with its controller",
        }
    }
}

/// An FMI causality.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Causality {
    Input,
    Parameter,
    Output,
}

impl Causality {
    pub fn name(self) -> &'static str {
        match self {
            Causality::Input => "input",
            Causality::Parameter => "parameter",
            Causality::Output => "output",
        }
    }
}

/// One Real variable; its value reference is its index in the table.
#[derive(Clone, Debug, PartialEq)]
pub struct Variable {
    pub name: String,
    pub causality: Causality,
    pub unit: &'static str,
    pub description: String,
}

/// The plant FMU's six inputs: valve commands.
pub const PLANT_INPUTS: usize = 6;
/// supply_pressure, tank_pressure, bulk_modulus, mass, dt
pub const PLANT_PARAMETERS: usize = 5;
/// pose 7, lengths 6, speeds 6, pressures 12, forces 6, supply flow 1
pub const PLANT_OUTPUTS: usize = 38;

/// The closed-loop FMU's inputs: the desired pose 7, twist 6, linear and
/// angular acceleration 3 + 3 (the C ABI's 19-double desired motion).
pub const LOOP_INPUTS: usize = 19;
/// dt, control_rate, natural_frequency, damping, force_loop_bandwidth
pub const LOOP_PARAMETERS: usize = 5;
/// the run options behind the closed-loop FMU's parameters, in order after `dt`
pub const LOOP_OPTION_PARAMETERS: [&str; 4] = ["control_rate", "natural_frequency", "damping", "force_loop_bandwidth"];
/// pose 7, position error 3, orientation error 3, valve commands 6, leg lengths 6
pub const LOOP_OUTPUTS: usize = 25;

/// The numbers of inputs, parameters and outputs of `kind`.
pub fn counts(kind: FmuKind) -> (usize, usize, usize) {
    match kind {
        FmuKind::Plant => (PLANT_INPUTS, PLANT_PARAMETERS, PLANT_OUTPUTS),
        FmuKind::ClosedLoop => (LOOP_INPUTS, LOOP_PARAMETERS, LOOP_OUTPUTS),
    }
}

const DT_DOC: &str = "internal RK4 step; communication steps must be whole multiples of it";

const POSE: [(&str, &str); 7] =
    [("x", "m"), ("y", "m"), ("z", "m"), ("qw", "1"), ("qx", "1"), ("qy", "1"), ("qz", "1")];

/// The run option's doc line and unit, so a parameter reads as its option does.
fn option_doc(name: &str) -> (&'static str, &'static str) {
    RunConfig::FIELDS.iter().find(|f| f.name == name).map_or(("", ""), |f| (f.doc, f.unit))
}

/// The variables of `kind` in value-reference order: inputs, parameters, outputs.
pub fn variables(kind: FmuKind) -> Vec<Variable> {
    let mut v = Vec::new();
    let mut add =
        |name: String, causality, unit, description: String| v.push(Variable { name, causality, unit, description });
    let legs = |add: &mut dyn FnMut(String, Causality, &'static str, String), stem: &str, unit, what: &str| {
        for i in 1..=6 {
            add(format!("{stem}_{i}"), Causality::Output, unit, what.replace('#', &i.to_string()));
        }
    };
    match kind {
        FmuKind::Plant => {
            for i in 1..=6 {
                add(format!("valve_command_{i}"), Causality::Input, "A", format!("valve command of leg L{i}"));
            }
            for (name, unit, description) in [
                ("supply_pressure", "Pa", "supply pressure"),
                ("tank_pressure", "Pa", "tank (return) pressure"),
                ("bulk_modulus", "Pa", "effective bulk modulus of the oil"),
                ("mass", "kg", "platform mass (the inertia scaled with it)"),
                ("dt", "s", DT_DOC),
            ] {
                add(name.into(), Causality::Parameter, unit, description.into());
            }
            for (name, unit) in POSE {
                let what =
                    if unit == "m" { "centre-of-mass position in the world frame" } else { "orientation quaternion" };
                add(name.into(), Causality::Output, unit, what.into());
            }
            legs(&mut add, "leg_length", "m", "length of leg L#");
            legs(&mut add, "leg_speed", "m/s", "extension speed of leg L#");
            for i in 1..=6 {
                add(
                    format!("pressure_cap_{i}"),
                    Causality::Output,
                    "Pa",
                    format!("cap-side chamber pressure of leg L{i}"),
                );
                add(
                    format!("pressure_rod_{i}"),
                    Causality::Output,
                    "Pa",
                    format!("rod-side chamber pressure of leg L{i}"),
                );
            }
            legs(&mut add, "leg_force", "N", "force of leg L# on the platform");
            add("supply_flow".into(), Causality::Output, "m3/s", "flow drawn from the supply".into());
        }
        FmuKind::ClosedLoop => {
            for (name, unit) in POSE {
                let what = if unit == "m" {
                    "desired centre-of-mass position in the world frame"
                } else {
                    "desired orientation quaternion (normalised; its norm must be 1 to 1e-6)"
                };
                add(format!("desired_{name}"), Causality::Input, unit, what.into());
            }
            for (stem, unit, what) in [
                ("desired_v", "m/s", "desired linear velocity"),
                ("desired_w", "rad/s", "desired angular velocity"),
                ("desired_a", "m/s2", "desired linear acceleration"),
                ("desired_alpha", "rad/s2", "desired angular acceleration"),
            ] {
                for axis in ["x", "y", "z"] {
                    add(format!("{stem}{axis}"), Causality::Input, unit, format!("{what}, {axis} (world frame)"));
                }
            }
            add("dt".into(), Causality::Parameter, "s", DT_DOC.into());
            for name in LOOP_OPTION_PARAMETERS {
                let (doc, unit) = option_doc(name);
                let unit = if unit == "-" { "1" } else { unit };
                // the FMU's rate is a number: no "continuous"
                let doc = if name == "control_rate" { "controller rate with zero-order hold" } else { doc };
                add(name.into(), Causality::Parameter, unit, doc.into());
            }
            for (name, unit) in POSE {
                let what =
                    if unit == "m" { "centre-of-mass position in the world frame" } else { "orientation quaternion" };
                add(name.into(), Causality::Output, unit, what.into());
            }
            for axis in ["x", "y", "z"] {
                add(
                    format!("position_error_{axis}"),
                    Causality::Output,
                    "m",
                    format!("desired minus actual position, {axis}"),
                );
            }
            for axis in ["x", "y", "z"] {
                add(
                    format!("orientation_error_{axis}"),
                    Causality::Output,
                    "rad",
                    format!("rotation vector of R_desired R^T, {axis}"),
                );
            }
            legs(&mut add, "valve_command", "A", "valve command of leg L# over the last internal step");
            legs(&mut add, "leg_length", "m", "length of leg L#");
        }
    }
    v
}

/// The start values of `kind`'s inputs and parameters for `config` (the
/// plant's holding commands, or the neutral pose at rest; the preset's
/// parameters, or the run options').
pub fn start_values(kind: FmuKind, config: &RunConfig) -> Result<Vec<f64>, String> {
    let plant = config.base_plant().map_err(|e| e.to_string())?;
    let neutral = plant.geometry().neutral();
    let mut v = Vec::new();
    match kind {
        FmuKind::Plant => {
            let (_, holding) = plant.equilibrium(neutral).map_err(|e| e.to_string())?;
            v.extend_from_slice(holding.as_slice());
            let p = plant.params();
            v.extend([p.supply.pressure, p.supply.tank_pressure, p.cylinder.bulk_modulus, p.body.mass(), config.dt]);
        }
        FmuKind::ClosedLoop => {
            let q = neutral.orientation.quaternion();
            v.extend_from_slice(neutral.position.as_slice());
            v.extend([q.w, q.i, q.j, q.k]);
            v.extend([0.0; 12]);
            let rate = match config.control_rate().map_err(|e| e.to_string())? {
                crate::ControlRate::Hz(hz) => hz,
                crate::ControlRate::Continuous => {
                    return Err("control_rate: the closed-loop FMU needs a rate in Hz, not continuous".into());
                }
            };
            v.extend([config.dt, rate, config.natural_frequency, config.damping, config.force_loop_bandwidth]);
        }
    }
    Ok(v)
}

/// `modelDescription.xml` of `kind` for `config`, with this GUID.
pub fn model_description(kind: FmuKind, config: &RunConfig, guid: &str) -> Result<String, String> {
    let mut variables = variables(kind);
    // the tables' valve commands are a servovalve's currents; a proportional valve takes volts
    if matches!(
        config.base_plant().map_err(|e| e.to_string())?.valve(),
        stewart_core::hydraulics::Valve::Proportional(_)
    ) {
        for v in variables.iter_mut().filter(|v| v.name.starts_with("valve_command_")) {
            v.unit = "V";
        }
    }
    let starts = start_values(kind, config)?;
    let (n_in, n_par, _) = counts(kind);
    let first_output = n_in + n_par;
    let esc = |s: &str| s.replace('&', "&amp;").replace('<', "&lt;").replace('"', "&quot;");
    let mut units: Vec<&str> = variables.iter().map(|v| v.unit).collect();
    units.sort();
    units.dedup();
    let mut xml = String::new();
    xml.push_str("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n");
    xml.push_str(&format!(
        "<fmiModelDescription fmiVersion=\"2.0\" modelName=\"{}\" guid=\"{}\" \
         description=\"{} electrohydraulic Stewart-Gough platform ({})\" generationTool=\"stewart\" \
         variableNamingConvention=\"flat\" numberOfEventIndicators=\"0\">\n",
        kind.model_identifier(),
        esc(guid),
        esc(&config.preset),
        kind.what()
    ));
    // the closed loop's controller cannot be copied, so its state cannot be saved
    let states = kind == FmuKind::Plant;
    xml.push_str(&format!(
        "  <CoSimulation modelIdentifier=\"{}\" canHandleVariableCommunicationStepSize=\"true\" \
         canGetAndSetFMUstate=\"{states}\" canNotUseMemoryManagementFunctions=\"true\"/>\n",
        kind.model_identifier()
    ));
    xml.push_str("  <UnitDefinitions>\n");
    for u in &units {
        xml.push_str(&format!("    <Unit name=\"{}\"/>\n", esc(u)));
    }
    xml.push_str("  </UnitDefinitions>\n");
    xml.push_str(&format!(
        "  <DefaultExperiment startTime=\"0\" stopTime=\"1\" stepSize=\"{:?}\"/>\n",
        if kind == FmuKind::Plant { 1e-3 } else { starts[n_in + 1].recip() }
    ));
    xml.push_str("  <ModelVariables>\n");
    for (vr, v) in variables.iter().enumerate() {
        let (attributes, real) = match v.causality {
            Causality::Input => {
                ("causality=\"input\" variability=\"continuous\"", format!(" start=\"{:?}\"", starts[vr]))
            }
            Causality::Parameter => (
                "causality=\"parameter\" variability=\"fixed\" initial=\"exact\"",
                format!(" start=\"{:?}\"", starts[vr]),
            ),
            Causality::Output => {
                ("causality=\"output\" variability=\"continuous\" initial=\"calculated\"", String::new())
            }
        };
        xml.push_str(&format!(
            "    <ScalarVariable name=\"{}\" valueReference=\"{vr}\" description=\"{}\" {attributes}>\n      \
             <Real unit=\"{}\"{real}/>\n    </ScalarVariable>\n",
            esc(&v.name),
            esc(&v.description),
            esc(v.unit)
        ));
    }
    xml.push_str("  </ModelVariables>\n  <ModelStructure>\n    <Outputs>\n");
    // indices are 1-based positions in ModelVariables
    for k in first_output..variables.len() {
        xml.push_str(&format!("      <Unknown index=\"{}\"/>\n", k + 1));
    }
    xml.push_str("    </Outputs>\n    <InitialUnknowns>\n");
    for k in first_output..variables.len() {
        xml.push_str(&format!("      <Unknown index=\"{}\"/>\n", k + 1));
    }
    xml.push_str("    </InitialUnknowns>\n  </ModelStructure>\n</fmiModelDescription>\n");
    Ok(xml)
}

/// The variables of `kind` as a Markdown table for the README: value
/// references, name, causality, unit, description, with the six legs'
/// variables of one name in one row (`leg_length_i`, `Li`).
pub fn markdown_table(kind: FmuKind) -> String {
    let per_leg = |name: &str| match name.rsplit_once('_') {
        Some((stem, digit)) if digit.len() == 1 && ("1"..="6").contains(&digit) => Some(stem.to_string()),
        _ => None,
    };
    // (name, causality, unit, description, value references)
    let mut rows: Vec<(String, Causality, &str, String, Vec<usize>)> = Vec::new();
    for (vr, v) in variables(kind).into_iter().enumerate() {
        let Some(stem) = per_leg(&v.name) else {
            rows.push((format!("`{}`", v.name), v.causality, v.unit, v.description, vec![vr]));
            continue;
        };
        let name = format!("`{stem}_i`");
        match rows.iter_mut().find(|r| r.0 == name) {
            Some(row) => row.4.push(vr),
            None => {
                let description = (1..=6).fold(v.description, |d, i| d.replace(&format!("L{i}"), "Li"));
                rows.push((name, v.causality, v.unit, description, vec![vr]));
            }
        }
    }
    let mut text = String::from("| value reference | name | causality | unit | description |\n|---|---|---|---|---|\n");
    for (name, causality, unit, description, refs) in rows {
        let refs = match refs.as_slice() {
            [one] => one.to_string(),
            // the six legs' references, listed when they are not consecutive
            many if many.windows(2).all(|w| w[1] == w[0] + 1) => format!("{}–{}", many[0], many[many.len() - 1]),
            many => many.iter().map(usize::to_string).collect::<Vec<_>>().join(", "),
        };
        text.push_str(&format!("| {refs} | {name} | {} | {unit} | {description} |\n", causality.name()));
    }
    text
}

/// FNV-1a over `bytes` from `seed`.
fn fnv1a(seed: u64, bytes: &[u8]) -> u64 {
    bytes.iter().fold(seed, |h, b| (h ^ u64::from(*b)).wrapping_mul(0x0000_0100_0000_01b3))
}

/// A GUID determined by the FMU's description and resources: another
/// parameter set gives another GUID, the same one the same.
pub fn guid(content: &str) -> String {
    let a = fnv1a(0xcbf2_9ce4_8422_2325, content.as_bytes());
    let b = fnv1a(0x8422_2325_cbf2_9ce4, content.as_bytes());
    format!(
        "{{{:08x}-{:04x}-{:04x}-{:04x}-{:012x}}}",
        a >> 32,
        (a >> 16) & 0xffff,
        a & 0xffff,
        b >> 48,
        b & 0xffff_ffff_ffff
    )
}

/// The resource the slave reads at instantiation: the preset of the plant,
/// or every run option of the closed loop.
pub fn resource_text(kind: FmuKind, config: &RunConfig) -> String {
    match kind {
        FmuKind::Plant => {
            let mut text = format!("preset = {:?}\n", config.preset);
            if let Some(deg) = config.theta_s_deg {
                text.push_str(&format!("theta_s_deg = {deg:?}\n"));
            }
            text
        }
        FmuKind::ClosedLoop => config.to_toml(),
    }
}

/// The archive of the FMU of `kind` for `config`, with `binary` (the
/// `stewart-ffi` shared library's bytes).
pub fn fmu_bytes(kind: FmuKind, config: &RunConfig, binary: &[u8]) -> Result<Vec<u8>, String> {
    let resource = resource_text(kind, config);
    // what the slave will read must build: its errors are the options' own
    let read = RunConfig::from_toml(&resource).map_err(|e| e.to_string())?;
    match kind {
        FmuKind::Plant => read.base_plant().map(|_| ()).map_err(|e| e.to_string())?,
        FmuKind::ClosedLoop => read.build().map(|_| ()).map_err(|e| e.to_string())?,
    }
    let unsigned = model_description(kind, config, "")?;
    let xml = model_description(kind, config, &guid(&(unsigned + &resource)))?;
    let entries: [(String, &[u8]); 3] = [
        ("modelDescription.xml".into(), xml.as_bytes()),
        (format!("binaries/linux64/{}.so", kind.model_identifier()), binary),
        (format!("resources/{}", kind.resource()), resource.as_bytes()),
    ];
    stored_zip(&entries)
}

crate::options! {
    /// The options of `stewart export-fmu`.
    pub struct ExportConfig {
        /// platform preset: davliakos2008 or bose
        preset: String = "davliakos2008".into(), unit "";
        /// [Bose] design angle θs of the bose preset; 5° when not given
        theta_s_deg: Option<f64> = None, unit "deg";
        /// export the closed loop (desired motion in; pose, errors, valve commands out) instead of the plant
        closed_loop: bool = false, unit "";
        /// run options of the closed loop, a TOML file with the keys of `stewart simulate --config` (its preset is --preset's)
        run_config: Option<String> = None, unit "";
        /// FMU file to write
        out: String = "platform.fmu".into(), unit "";
        /// the FMU's binary, the stewart-ffi shared library; the one beside the stewart executable when not given
        library: Option<String> = None, unit "";
        /// replace the output file when it exists
        overwrite: bool = false, unit "";
    }
}

/// The file name of the `stewart-ffi` shared library on this platform.
pub const LIBRARY_NAME: &str = "libstewart_ffi.so";

/// Why an FMU was not written.
#[derive(Debug, thiserror::Error)]
pub enum ExportError {
    /// an option or the output path was refused before anything was written
    #[error("{0}")]
    Refused(String),
    /// the library, the run options or the file could not be read or written
    #[error("{0}")]
    Failed(String),
}

impl ExportConfig {
    /// The kind of FMU these options export.
    pub fn kind(&self) -> FmuKind {
        if self.closed_loop { FmuKind::ClosedLoop } else { FmuKind::Plant }
    }

    /// The run options of the FMU: the `run_config` file's (closed loop
    /// only) with this preset.
    pub fn run_config(&self) -> Result<RunConfig, ExportError> {
        let mut config = match (&self.run_config, self.closed_loop) {
            (Some(_), false) => {
                return Err(ExportError::Refused("--run-config applies only with --closed-loop".into()));
            }
            (Some(path), true) => {
                let text = crate::input::read_text(Path::new(path))
                    .map_err(|e| ExportError::Failed(format!("cannot read the run options {path:?}: {e}")))?;
                let c = RunConfig::from_toml(&text)
                    .map_err(|e| ExportError::Refused(e.in_file(path.clone()).to_string()))?;
                let default = RunConfig::default();
                if c.preset != default.preset || c.theta_s_deg != default.theta_s_deg {
                    return Err(ExportError::Refused(format!(
                        "{path}: preset and theta_s_deg are set by --preset and --theta-s-deg, not by the run options"
                    )));
                }
                c
            }
            (None, _) => RunConfig::default(),
        };
        config.preset = self.preset.clone();
        config.theta_s_deg = self.theta_s_deg;
        Ok(config)
    }

    /// The shared library to pack: `library`, or the one beside `exe`.
    pub fn library_path(&self, exe: Option<&Path>) -> Result<PathBuf, ExportError> {
        let build = "build it with `cargo build --release -p stewart-ffi`, or name it with --library";
        let path = match (&self.library, exe.and_then(Path::parent)) {
            (Some(p), _) => PathBuf::from(p),
            (None, Some(dir)) => dir.join(LIBRARY_NAME),
            (None, None) => {
                return Err(ExportError::Failed(format!(
                    "cannot locate the stewart executable to find {LIBRARY_NAME}; {build}"
                )));
            }
        };
        if !path.is_file() {
            return Err(ExportError::Failed(format!(
                "the FMU's shared library {} is missing; {build}",
                path.display()
            )));
        }
        Ok(path)
    }

    /// Write the FMU to `out` (through `<out>.partial` and a rename) with
    /// the library of [`Self::library_path`]; an existing `out` is replaced
    /// only with `overwrite`. Returns the path written.
    pub fn export(&self, exe: Option<&Path>) -> Result<PathBuf, ExportError> {
        let out = PathBuf::from(&self.out);
        let kind = self.kind();
        let config = self.run_config()?;
        // the options first: a bad value is refused (exit 2) before any file is looked at
        match kind {
            FmuKind::Plant => config.base_plant().map(|_| ()).map_err(SetupError::from),
            FmuKind::ClosedLoop => config.build().map(|_| ()),
        }
        .map_err(|e| match e {
            e @ SetupError::Read { .. } => ExportError::Failed(e.to_string()),
            e => ExportError::Refused(e.to_string()),
        })?;
        // and what the model description needs of them (a control rate in Hz)
        start_values(kind, &config).map_err(ExportError::Refused)?;
        let mut inputs: Vec<(&str, PathBuf)> = Vec::new();
        if let Some(p) = &self.run_config {
            inputs.push(("the --run-config file", PathBuf::from(p)));
        }
        // the library is an input whether it was named or found beside the executable
        let library = self.library_path(exe)?;
        let what =
            if self.library.is_some() { "the --library file" } else { "the stewart-ffi library the FMU is built from" };
        inputs.push((what, library.clone()));
        let existing = Existing::overwrite(self.overwrite);
        check_output(&out, &inputs, existing).map_err(|e| ExportError::Refused(e.of_option("--out", "--overwrite")))?;
        let binary = crate::input::read_within(&library, crate::input::MAX_INPUT_BYTES)
            .map_err(|e| ExportError::Failed(format!("cannot read {}: {e}", library.display())))?;
        if !is_shared_library(&binary) {
            return Err(ExportError::Refused(format!(
                "--library: {} is not a shared library (no ELF, Mach-O or PE header); give the stewart-ffi library",
                library.display()
            )));
        }
        let zip = fmu_bytes(kind, &config, &binary).map_err(ExportError::Failed)?;
        write_file(&out, &zip, existing).map_err(|e| {
            if e.already_exists() {
                ExportError::Refused(e.of_option("--out", "--overwrite"))
            } else {
                ExportError::Failed(e.to_string())
            }
        })?;
        Ok(out)
    }
}

fn crc32(bytes: &[u8]) -> u32 {
    let table: [u32; 256] =
        std::array::from_fn(|n| (0..8).fold(n as u32, |c, _| if c & 1 != 0 { 0xedb8_8320 ^ (c >> 1) } else { c >> 1 }));
    !bytes.iter().fold(!0u32, |c, b| table[((c ^ u32::from(*b)) & 0xff) as usize] ^ (c >> 8))
}

/// A zip archive (PKWARE APPNOTE 4.3: local headers, central directory, end
/// record) of uncompressed entries, without the 4 GiB extensions.
fn stored_zip(entries: &[(String, &[u8])]) -> Result<Vec<u8>, String> {
    let mut zip = Vec::new();
    let mut central = Vec::new();
    let u16le = |v: &mut Vec<u8>, x: u16| v.extend_from_slice(&x.to_le_bytes());
    let u32le = |v: &mut Vec<u8>, x: u32| v.extend_from_slice(&x.to_le_bytes());
    let too_big = |what: &str| format!("{what} is too large for a zip archive without the 4 GiB extensions");
    for (name, data) in entries {
        let size = u32::try_from(data.len()).map_err(|_| too_big(name))?;
        let offset = u32::try_from(zip.len()).map_err(|_| too_big("the FMU"))?;
        let crc = crc32(data);
        // 1980-01-01 00:00: the same bytes for the same content
        let (time, date) = (0u16, (1 << 5) | 1);
        u32le(&mut zip, 0x0403_4b50);
        for x in [20u16, 0, 0, time, date] {
            u16le(&mut zip, x);
        }
        for x in [crc, size, size] {
            u32le(&mut zip, x);
        }
        u16le(&mut zip, name.len() as u16);
        u16le(&mut zip, 0);
        zip.extend_from_slice(name.as_bytes());
        zip.extend_from_slice(data);

        u32le(&mut central, 0x0201_4b50);
        for x in [20u16, 20, 0, 0, time, date] {
            u16le(&mut central, x);
        }
        for x in [crc, size, size] {
            u32le(&mut central, x);
        }
        for x in [name.len() as u16, 0, 0, 0, 0] {
            u16le(&mut central, x);
        }
        u32le(&mut central, 0);
        u32le(&mut central, offset);
        central.extend_from_slice(name.as_bytes());
    }
    let central_offset = u32::try_from(zip.len()).map_err(|_| too_big("the FMU"))?;
    let central_size = central.len() as u32;
    zip.extend_from_slice(&central);
    u32le(&mut zip, 0x0605_4b50);
    for x in [0u16, 0, entries.len() as u16, entries.len() as u16] {
        u16le(&mut zip, x);
    }
    u32le(&mut zip, central_size);
    u32le(&mut zip, central_offset);
    u16le(&mut zip, 0);
    Ok(zip)
}

/// Whether `bytes` open as an ELF, Mach-O or PE (Windows DLL) file does.
fn is_shared_library(bytes: &[u8]) -> bool {
    // thin 32- and 64-bit of either byte order, and universal
    const MACH_O: [[u8; 4]; 5] = [
        [0xfe, 0xed, 0xfa, 0xce],
        [0xfe, 0xed, 0xfa, 0xcf],
        [0xce, 0xfa, 0xed, 0xfe],
        [0xcf, 0xfa, 0xed, 0xfe],
        [0xca, 0xfe, 0xba, 0xbe],
    ];
    bytes.starts_with(b"\x7fELF") || bytes.starts_with(b"MZ") || MACH_O.iter().any(|m| bytes.starts_with(m))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn crc32_is_the_standard_one() {
        // the check value of CRC-32/ISO-HDLC
        assert_eq!(crc32(b"123456789"), 0xcbf4_3926);
    }

    #[test]
    fn the_guid_follows_the_content() {
        let g = guid("a");
        assert_eq!(g.len(), 38);
        assert_eq!(g, guid("a"));
        assert_ne!(g, guid("b"));
    }

    #[test]
    fn the_counts_are_those_of_the_tables() {
        for kind in [FmuKind::Plant, FmuKind::ClosedLoop] {
            let v = variables(kind);
            let (i, p, o) = counts(kind);
            let n = |c| v.iter().filter(|x| x.causality == c).count();
            assert_eq!((n(Causality::Input), n(Causality::Parameter), n(Causality::Output)), (i, p, o));
            // inputs, then parameters, then outputs
            assert!(v[..i].iter().all(|x| x.causality == Causality::Input));
            assert!(v[i..i + p].iter().all(|x| x.causality == Causality::Parameter));
            assert_eq!(start_values(kind, &RunConfig::default()).unwrap().len(), i + p);
            let mut names: Vec<&str> = v.iter().map(|x| x.name.as_str()).collect();
            names.sort();
            names.dedup();
            assert_eq!(names.len(), v.len(), "{kind:?}: a name twice");
        }
        // every closed-loop parameter is a run option of the same name and unit
        for name in LOOP_OPTION_PARAMETERS {
            assert!(RunConfig::FIELDS.iter().any(|f| f.name == name && f.kind != crate::options::Kind::Text));
        }
    }
}
