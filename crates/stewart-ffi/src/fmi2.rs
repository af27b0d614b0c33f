//! The plant as an FMI 2.0 co-simulation slave: the 34 `fmi2*` functions
//! (those this slave does not support return `fmi2Error` with a logged
//! message) and its `modelDescription.xml`.
//!
//! Inputs: six valve commands. Parameters (set before initialisation):
//! supply and tank pressure, bulk modulus, platform mass, the internal RK4
//! step. Outputs: pose, leg lengths and speeds, chamber pressures, leg
//! forces, supply flow. The plant is the `davliakos2008` preset unless the
//! FMU's resources hold a `plant.toml` naming another (`preset`,
//! `theta_s_deg`). A communication step must be a whole number of internal
//! steps; `fmi2Reset` and `fmi2GetFMUstate`/`fmi2SetFMUstate` are supported.

use std::ffi::{CStr, CString, c_char, c_int, c_uint, c_void};
use std::panic::{AssertUnwindSafe, catch_unwind};
use stewart_core::math::{Mat3, Vec6};
use stewart_core::plant::{Input, Plant, PlantParameters, State, derivative};
use stewart_sim::config::RunConfig;

pub type Fmi2Status = c_int;
pub const FMI2_OK: Fmi2Status = 0;
pub const FMI2_ERROR: Fmi2Status = 3;
const FMI2_COSIMULATION: c_int = 1;

type Logger = unsafe extern "C" fn(*mut c_void, *const c_char, Fmi2Status, *const c_char, *const c_char, ...);

/// `fmi2CallbackFunctions`.
#[repr(C)]
pub struct Callbacks {
    pub logger: Option<Logger>,
    pub allocate_memory: Option<unsafe extern "C" fn(usize, usize) -> *mut c_void>,
    pub free_memory: Option<unsafe extern "C" fn(*mut c_void)>,
    pub step_finished: Option<unsafe extern "C" fn(*mut c_void, Fmi2Status)>,
    pub component_environment: *mut c_void,
}

/// What a variable is, for the model description.
#[derive(Clone, Copy, PartialEq)]
enum Role {
    Input,
    Parameter,
    Output,
}

/// One scalar variable: name, role, unit, description.
struct Variable {
    name: String,
    role: Role,
    unit: &'static str,
    description: String,
}

const N_INPUTS: usize = 6;
/// supply_pressure, tank_pressure, bulk_modulus, mass, dt
const N_PARAMETERS: usize = 5;
const FIRST_OUTPUT: usize = N_INPUTS + N_PARAMETERS;
/// pose 7, lengths 6, speeds 6, pressures 12, forces 6, supply flow 1
const N_OUTPUTS: usize = 38;
const N_VARIABLES: usize = FIRST_OUTPUT + N_OUTPUTS;

/// The variables in value-reference order.
fn variables() -> Vec<Variable> {
    let mut v = Vec::with_capacity(N_VARIABLES);
    let mut add = |name: String, role, unit, description: String| v.push(Variable { name, role, unit, description });
    for i in 1..=6 {
        add(format!("valve_command_{i}"), Role::Input, "A", format!("valve command of leg L{i}"));
    }
    for (name, unit, description) in [
        ("supply_pressure", "Pa", "supply pressure"),
        ("tank_pressure", "Pa", "tank (return) pressure"),
        ("bulk_modulus", "Pa", "effective bulk modulus of the oil"),
        ("mass", "kg", "platform mass (the inertia scaled with it)"),
        ("dt", "s", "internal RK4 step; communication steps must be whole multiples of it"),
    ] {
        add(name.into(), Role::Parameter, unit, description.into());
    }
    for (name, unit) in [("x", "m"), ("y", "m"), ("z", "m"), ("qw", "1"), ("qx", "1"), ("qy", "1"), ("qz", "1")] {
        let what = if unit == "m" { "centre-of-mass position in the world frame" } else { "orientation quaternion" };
        add(name.into(), Role::Output, unit, what.into());
    }
    for i in 1..=6 {
        add(format!("leg_length_{i}"), Role::Output, "m", format!("length of leg L{i}"));
    }
    for i in 1..=6 {
        add(format!("leg_speed_{i}"), Role::Output, "m/s", format!("extension speed of leg L{i}"));
    }
    for i in 1..=6 {
        add(format!("pressure_cap_{i}"), Role::Output, "Pa", format!("cap-side chamber pressure of leg L{i}"));
        add(format!("pressure_rod_{i}"), Role::Output, "Pa", format!("rod-side chamber pressure of leg L{i}"));
    }
    for i in 1..=6 {
        add(format!("leg_force_{i}"), Role::Output, "N", format!("force of leg L{i} on the platform"));
    }
    add("supply_flow".into(), Role::Output, "m3/s", "flow drawn from the supply".into());
    assert_eq!(v.len(), N_VARIABLES);
    v
}

/// The plant's parameter values as the FMU's parameters (allocates: not on
/// the step path).
fn parameters_of(p: &PlantParameters) -> [f64; N_PARAMETERS] {
    // the internal step is the run options' default
    [p.supply.pressure, p.supply.tank_pressure, p.cylinder.bulk_modulus, p.body.mass(), RunConfig::default().dt]
}

/// `modelDescription.xml` of the plant FMU for `config`'s preset, with this
/// GUID; start values are the preset's parameters and holding commands.
pub fn model_description(config: &RunConfig, guid: &str, model_identifier: &str) -> Result<String, String> {
    let plant = config.base_plant().map_err(|e| e.to_string())?;
    let (_, holding) = plant.equilibrium(plant.geometry().neutral()).map_err(|e| e.to_string())?;
    let parameters = parameters_of(plant.params());
    let esc = |s: &str| s.replace('&', "&amp;").replace('<', "&lt;").replace('"', "&quot;");
    let mut units: Vec<&str> = variables().iter().map(|v| v.unit).collect();
    units.sort();
    units.dedup();
    let mut xml = String::new();
    xml.push_str("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n");
    xml.push_str(&format!(
        "<fmiModelDescription fmiVersion=\"2.0\" modelName=\"stewart_plant\" guid=\"{}\" \
         description=\"{} electrohydraulic Stewart-Gough platform (plant)\" generationTool=\"stewart\" \
         variableNamingConvention=\"flat\" numberOfEventIndicators=\"0\">\n",
        esc(guid),
        esc(&config.preset)
    ));
    xml.push_str(&format!(
        "  <CoSimulation modelIdentifier=\"{}\" canHandleVariableCommunicationStepSize=\"true\" \
         canGetAndSetFMUstate=\"true\" canNotUseMemoryManagementFunctions=\"true\"/>\n",
        esc(model_identifier)
    ));
    xml.push_str("  <UnitDefinitions>\n");
    for u in &units {
        xml.push_str(&format!("    <Unit name=\"{}\"/>\n", esc(u)));
    }
    xml.push_str("  </UnitDefinitions>\n");
    xml.push_str("  <DefaultExperiment startTime=\"0\" stopTime=\"1\" stepSize=\"0.001\"/>\n");
    xml.push_str("  <ModelVariables>\n");
    for (vr, v) in variables().iter().enumerate() {
        let (attributes, real) = match v.role {
            Role::Input => ("causality=\"input\" variability=\"continuous\"", format!(" start=\"{:?}\"", holding[vr])),
            Role::Parameter => (
                "causality=\"parameter\" variability=\"fixed\" initial=\"exact\"",
                format!(" start=\"{:?}\"", parameters[vr - N_INPUTS]),
            ),
            Role::Output => ("causality=\"output\" variability=\"continuous\" initial=\"calculated\"", String::new()),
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
    for k in FIRST_OUTPUT..N_VARIABLES {
        xml.push_str(&format!("      <Unknown index=\"{}\"/>\n", k + 1));
    }
    xml.push_str("    </Outputs>\n    <InitialUnknowns>\n");
    for k in FIRST_OUTPUT..N_VARIABLES {
        xml.push_str(&format!("      <Unknown index=\"{}\"/>\n", k + 1));
    }
    xml.push_str("    </InitialUnknowns>\n  </ModelStructure>\n</fmiModelDescription>\n");
    Ok(xml)
}

#[derive(Clone, Copy, PartialEq, Debug)]
enum Phase {
    Instantiated,
    Initializing,
    Stepping,
    Terminated,
}

/// One instance: its parameters, and once initialised the plant and state.
struct Instance {
    name: CString,
    logger: Option<Logger>,
    environment: *mut c_void,
    base: PlantParameters,
    parameters: [f64; N_PARAMETERS],
    inputs: [f64; N_INPUTS],
    phase: Phase,
    plant: Option<Plant>,
    state: Option<State>,
    time: f64,
    start_time: f64,
}

/// A saved state (`fmi2FMUstate`).
struct Saved {
    state: Option<State>,
    inputs: [f64; N_INPUTS],
    time: f64,
    phase: Phase,
}

impl Instance {
    fn log(&self, status: Fmi2Status, message: &str) {
        if let Some(logger) = self.logger {
            let text = CString::new(message.replace('\0', "\\0")).unwrap_or_default();
            let category = if status == FMI2_OK { c"logAll" } else { c"logStatusError" };
            // SAFETY: the importer's logger, called with a "%s" format and one C string
            unsafe {
                logger(self.environment, self.name.as_ptr(), status, category.as_ptr(), c"%s".as_ptr(), text.as_ptr())
            };
        }
    }

    fn reset(&mut self) {
        self.parameters = parameters_of(&self.base);
        self.phase = Phase::Instantiated;
        self.plant = None;
        self.state = None;
        self.time = 0.0;
        self.start_time = 0.0;
    }

    /// Build the plant of the parameters and start at rest in equilibrium
    /// at the neutral pose.
    fn initialise(&mut self) -> Result<(), String> {
        let [supply, tank, bulk, mass, dt] = self.parameters;
        let mut p = self.base.clone();
        p.supply.pressure = supply;
        p.supply.tank_pressure = tank;
        p.cylinder.bulk_modulus = bulk;
        if !(mass.is_finite() && mass > 0.0) {
            return Err(format!("mass = {mass} kg must be finite and > 0"));
        }
        let inertia: Mat3 = *self.base.body.inertia_p() * (mass / self.base.body.mass());
        p.body = stewart_core::dynamics::MassProperties::new(mass, inertia).map_err(|e| e.to_string())?;
        let plant = Plant::new(p).map_err(|e| e.to_string())?;
        let bound = plant.max_stable_dt();
        if !(dt.is_finite() && dt > 0.0 && dt <= bound) {
            return Err(format!(
                "dt = {dt} s must be finite, > 0 and at most this plant's RK4 stability bound {bound:.3e} s"
            ));
        }
        let (state, _) = plant.equilibrium(plant.geometry().neutral()).map_err(|e| e.to_string())?;
        self.plant = Some(plant);
        self.state = Some(state);
        self.time = self.start_time;
        Ok(())
    }

    fn outputs(&self) -> [f64; N_OUTPUTS] {
        let mut out = [f64::NAN; N_OUTPUTS];
        let (Some(plant), Some(s)) = (&self.plant, &self.state) else { return out };
        let rate = derivative(plant, s, &Input::new(Vec6::from_column_slice(&self.inputs)));
        let q = s.pose.orientation.quaternion();
        out[..7].copy_from_slice(&[s.pose.position.x, s.pose.position.y, s.pose.position.z, q.w, q.i, q.j, q.k]);
        out[7..13].copy_from_slice(rate.leg_lengths.as_slice());
        out[13..19].copy_from_slice(rate.leg_speeds.as_slice());
        for (o, p) in out[19..31].iter_mut().zip(s.pressures.iter().flatten()) {
            *o = *p;
        }
        out[31..37].copy_from_slice(rate.leg_forces.as_slice());
        out[37] = rate.supply_flow;
        out
    }

    fn do_step(&mut self, at: f64, h: f64) -> Result<(), String> {
        if self.phase != Phase::Stepping {
            return Err(format!("fmi2DoStep before initialisation ends (the instance is {:?})", self.phase));
        }
        let dt = self.parameters[4];
        let n = (h / dt).round();
        if !(h.is_finite() && h > 0.0 && n >= 1.0 && (n * dt - h).abs() <= 1e-9 * h) {
            return Err(format!("communication step {h} s is not a whole multiple of the internal step dt = {dt} s"));
        }
        if (at - self.time).abs() > 1e-9 * h.max(1.0) {
            return Err(format!("fmi2DoStep from t = {at} s, but the instance is at t = {} s", self.time));
        }
        let plant = self.plant.as_ref().expect("a stepping instance has its plant");
        let input = Input::new(Vec6::from_column_slice(&self.inputs));
        let mut s = self.state.expect("a stepping instance has its state");
        for k in 0..n as u64 {
            let next = stewart_sim::step(plant, &s, &input, dt);
            if !crate::state_is_finite(&next) {
                self.state = Some(s);
                self.time = at + k as f64 * dt;
                return Err(format!("the plant's state diverged at t = {} s", self.time + dt));
            }
            s = next;
        }
        self.state = Some(s);
        self.time = at + h;
        Ok(())
    }
}

/// The plant of the resources' `plant.toml` (the keys `preset` and
/// `theta_s_deg` of the run options), or the default preset.
fn base_parameters(resources: *const c_char) -> Result<PlantParameters, String> {
    let mut config = RunConfig::default();
    if !resources.is_null() {
        // SAFETY: the importer passes a C string
        let uri = unsafe { CStr::from_ptr(resources) }.to_string_lossy().into_owned();
        let path = uri.strip_prefix("file://").unwrap_or(&uri);
        let path = path.strip_prefix("localhost").unwrap_or(path);
        let file = std::path::Path::new(path).join("plant.toml");
        if file.is_file() {
            config = RunConfig::from_toml_file(&file).map_err(|e| e.to_string())?;
        }
    }
    Ok(config.base_plant().map_err(|e| e.to_string())?.params().clone())
}

/// Run `f` on the instance with panics caught; an error is logged and
/// returned as `fmi2Error`.
fn on(c: *mut c_void, f: impl FnOnce(&mut Instance) -> Result<(), String>) -> Fmi2Status {
    if c.is_null() {
        return FMI2_ERROR;
    }
    // SAFETY: the importer passes the component fmi2Instantiate returned
    let instance = unsafe { &mut *(c as *mut Instance) };
    match catch_unwind(AssertUnwindSafe(|| f(instance))) {
        Ok(Ok(())) => FMI2_OK,
        Ok(Err(message)) => {
            instance.log(FMI2_ERROR, &message);
            FMI2_ERROR
        }
        Err(_) => {
            instance.log(FMI2_ERROR, "internal error (a bug in stewart, please report it)");
            FMI2_ERROR
        }
    }
}

/// The `n` elements at `p` (an empty slice for `n == 0`).
///
/// # Safety
/// `p` points to `n` elements when `n > 0`.
unsafe fn slice<'a, T>(p: *const T, n: usize) -> Result<&'a [T], String> {
    if n == 0 {
        return Ok(&[]);
    }
    if p.is_null() {
        return Err("an array argument is NULL".into());
    }
    // SAFETY: the caller's promise
    Ok(unsafe { std::slice::from_raw_parts(p, n) })
}

/// # Safety
/// As [`slice`], writable.
unsafe fn slice_mut<'a, T>(p: *mut T, n: usize) -> Result<&'a mut [T], String> {
    if n == 0 {
        return Ok(&mut []);
    }
    if p.is_null() {
        return Err("an array argument is NULL".into());
    }
    // SAFETY: the caller's promise
    Ok(unsafe { std::slice::from_raw_parts_mut(p, n) })
}

#[unsafe(no_mangle)]
pub extern "C" fn fmi2GetTypesPlatform() -> *const c_char {
    c"default".as_ptr()
}

#[unsafe(no_mangle)]
pub extern "C" fn fmi2GetVersion() -> *const c_char {
    c"2.0".as_ptr()
}

/// # Safety
/// The importer's arguments as FMI 2.0 defines them.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2Instantiate(
    instance_name: *const c_char,
    fmu_type: c_int,
    _guid: *const c_char,
    resources: *const c_char,
    functions: *const Callbacks,
    _visible: c_int,
    _logging_on: c_int,
) -> *mut c_void {
    let made = catch_unwind(AssertUnwindSafe(|| {
        // SAFETY: NULL or the importer's callbacks
        let callbacks = unsafe { functions.as_ref() };
        let name = if instance_name.is_null() {
            CString::from(c"stewart_plant")
        } else {
            // SAFETY: the importer passes a C string
            CString::from(unsafe { CStr::from_ptr(instance_name) })
        };
        let mut instance = Instance {
            name,
            logger: callbacks.and_then(|f| f.logger),
            environment: callbacks.map_or(std::ptr::null_mut(), |f| f.component_environment),
            base: Plant::davliakos2008().params().clone(),
            parameters: [0.0; N_PARAMETERS],
            inputs: [0.0; N_INPUTS],
            phase: Phase::Instantiated,
            plant: None,
            state: None,
            time: 0.0,
            start_time: 0.0,
        };
        if fmu_type != FMI2_COSIMULATION {
            instance.log(FMI2_ERROR, "this FMU supports co-simulation only");
            return None;
        }
        match base_parameters(resources) {
            Ok(base) => instance.base = base,
            Err(message) => {
                instance.log(FMI2_ERROR, &message);
                return None;
            }
        }
        instance.reset();
        let plant = Plant::new(instance.base.clone()).ok()?;
        let (_, holding) = plant.equilibrium(plant.geometry().neutral()).ok()?;
        instance.inputs.copy_from_slice(holding.as_slice());
        Some(instance)
    }));
    match made {
        Ok(Some(instance)) => Box::into_raw(Box::new(instance)) as *mut c_void,
        _ => std::ptr::null_mut(),
    }
}

/// # Safety
/// `c` is NULL or a component of `fmi2Instantiate`, not used afterwards.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2FreeInstance(c: *mut c_void) {
    if !c.is_null() {
        // SAFETY: made by fmi2Instantiate
        let _ = catch_unwind(|| drop(unsafe { Box::from_raw(c as *mut Instance) }));
    }
}

#[unsafe(no_mangle)]
pub extern "C" fn fmi2SetDebugLogging(
    c: *mut c_void,
    _on: c_int,
    _n: usize,
    _categories: *const *const c_char,
) -> Fmi2Status {
    on(c, |_| Ok(()))
}

#[unsafe(no_mangle)]
pub extern "C" fn fmi2SetupExperiment(
    c: *mut c_void,
    _tolerance_defined: c_int,
    _tolerance: f64,
    start_time: f64,
    _stop_time_defined: c_int,
    _stop_time: f64,
) -> Fmi2Status {
    on(c, |i| {
        if i.phase != Phase::Instantiated {
            return Err("fmi2SetupExperiment after initialisation".into());
        }
        if !start_time.is_finite() {
            return Err(format!("start time {start_time} s must be finite"));
        }
        i.start_time = start_time;
        Ok(())
    })
}

#[unsafe(no_mangle)]
pub extern "C" fn fmi2EnterInitializationMode(c: *mut c_void) -> Fmi2Status {
    on(c, |i| {
        if i.phase != Phase::Instantiated {
            return Err(format!("fmi2EnterInitializationMode when the instance is {:?}", i.phase));
        }
        i.phase = Phase::Initializing;
        // outputs are readable in initialisation mode: those of the parameters so far
        // (a bad parameter is reported when initialisation ends)
        if i.initialise().is_err() {
            i.plant = None;
            i.state = None;
        }
        Ok(())
    })
}

#[unsafe(no_mangle)]
pub extern "C" fn fmi2ExitInitializationMode(c: *mut c_void) -> Fmi2Status {
    on(c, |i| {
        if i.phase != Phase::Initializing {
            return Err(format!("fmi2ExitInitializationMode when the instance is {:?}", i.phase));
        }
        i.initialise()?;
        i.phase = Phase::Stepping;
        Ok(())
    })
}

#[unsafe(no_mangle)]
pub extern "C" fn fmi2Terminate(c: *mut c_void) -> Fmi2Status {
    on(c, |i| {
        i.phase = Phase::Terminated;
        Ok(())
    })
}

#[unsafe(no_mangle)]
pub extern "C" fn fmi2Reset(c: *mut c_void) -> Fmi2Status {
    on(c, |i| {
        let inputs = i.inputs;
        i.reset();
        i.inputs = inputs;
        Ok(())
    })
}

/// # Safety
/// `vr` and `value` point to `n` elements.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetReal(c: *mut c_void, vr: *const c_uint, n: usize, value: *mut f64) -> Fmi2Status {
    on(c, |i| {
        // SAFETY: the importer's arrays
        let (vr, value) = unsafe { (slice(vr, n)?, slice_mut(value, n)?) };
        let outputs = i.outputs();
        for (r, v) in vr.iter().zip(value.iter_mut()) {
            let r = *r as usize;
            *v = match r {
                _ if r < N_INPUTS => i.inputs[r],
                _ if r < FIRST_OUTPUT => i.parameters[r - N_INPUTS],
                _ if r < N_VARIABLES => outputs[r - FIRST_OUTPUT],
                _ => return Err(format!("no Real variable has value reference {r}")),
            };
        }
        Ok(())
    })
}

/// # Safety
/// `vr` and `value` point to `n` elements.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SetReal(c: *mut c_void, vr: *const c_uint, n: usize, value: *const f64) -> Fmi2Status {
    on(c, |i| {
        // SAFETY: the importer's arrays
        let (vr, value) = unsafe { (slice(vr, n)?, slice(value, n)?) };
        let names = variables();
        for (r, v) in vr.iter().zip(value) {
            let r = *r as usize;
            if r < N_INPUTS {
                if !v.is_finite() {
                    return Err(format!("{} = {v} must be finite", names[r].name));
                }
                i.inputs[r] = *v;
            } else if r < FIRST_OUTPUT {
                if !matches!(i.phase, Phase::Instantiated | Phase::Initializing) {
                    return Err(format!("{} is a fixed parameter: set it before initialisation", names[r].name));
                }
                i.parameters[r - N_INPUTS] = *v;
                if i.phase == Phase::Initializing && i.initialise().is_err() {
                    i.plant = None;
                    i.state = None;
                }
            } else if r < N_VARIABLES {
                return Err(format!("{} is an output and cannot be set", names[r].name));
            } else {
                return Err(format!("no Real variable has value reference {r}"));
            }
        }
        Ok(())
    })
}

macro_rules! unsupported {
    ($($name:ident($($arg:ident: $ty:ty),*)),* $(,)?) => {
        $(
            #[unsafe(no_mangle)]
            pub extern "C" fn $name(c: *mut c_void, $($arg: $ty),*) -> Fmi2Status {
                $(let _ = $arg;)*
                on(c, |_| Err(concat!(stringify!($name), " is not supported by this FMU").into()))
            }
        )*
    };
}

/// Integer, Boolean and String getters and setters: this FMU has no such
/// variables, so only an empty request succeeds.
macro_rules! no_variables {
    ($($name:ident($ty:ty)),* $(,)?) => {
        $(
            #[unsafe(no_mangle)]
            pub extern "C" fn $name(c: *mut c_void, _vr: *const c_uint, n: usize, _value: $ty) -> Fmi2Status {
                on(c, |_| if n == 0 { Ok(()) } else {
                    Err(concat!(stringify!($name), ": this FMU has Real variables only").into())
                })
            }
        )*
    };
}

no_variables!(
    fmi2GetInteger(*mut c_int),
    fmi2GetBoolean(*mut c_int),
    fmi2GetString(*mut *const c_char),
    fmi2SetInteger(*const c_int),
    fmi2SetBoolean(*const c_int),
    fmi2SetString(*const *const c_char),
);

unsupported!(
    fmi2SerializedFMUstateSize(_state: *mut c_void, _size: *mut usize),
    fmi2SerializeFMUstate(_state: *mut c_void, _bytes: *mut c_char, _size: usize),
    fmi2DeSerializeFMUstate(_bytes: *const c_char, _size: usize, _state: *mut *mut c_void),
    fmi2GetDirectionalDerivative(
        _unknown: *const c_uint,
        _n_unknown: usize,
        _known: *const c_uint,
        _n_known: usize,
        _dv_known: *const f64,
        _dv_unknown: *mut f64
    ),
    fmi2SetRealInputDerivatives(_vr: *const c_uint, _n: usize, _order: *const c_int, _value: *const f64),
    fmi2GetRealOutputDerivatives(_vr: *const c_uint, _n: usize, _order: *const c_int, _value: *mut f64),
    fmi2CancelStep(),
    fmi2GetStatus(_kind: c_int, _value: *mut c_int),
    fmi2GetRealStatus(_kind: c_int, _value: *mut f64),
    fmi2GetIntegerStatus(_kind: c_int, _value: *mut c_int),
    fmi2GetBooleanStatus(_kind: c_int, _value: *mut c_int),
    fmi2GetStringStatus(_kind: c_int, _value: *mut *const c_char),
);

/// # Safety
/// `state` is writable; `*state` NULL or a state of this instance.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetFMUstate(c: *mut c_void, state: *mut *mut c_void) -> Fmi2Status {
    on(c, |i| {
        if state.is_null() {
            return Err("fmi2GetFMUstate: the state pointer is NULL".into());
        }
        let saved = Saved { state: i.state, inputs: i.inputs, time: i.time, phase: i.phase };
        // SAFETY: checked non-NULL; an existing state is overwritten in place
        unsafe {
            if (*state).is_null() {
                *state = Box::into_raw(Box::new(saved)) as *mut c_void;
            } else {
                *((*state) as *mut Saved) = saved;
            }
        }
        Ok(())
    })
}

/// # Safety
/// `state` is a state of `fmi2GetFMUstate` of this instance.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SetFMUstate(c: *mut c_void, state: *mut c_void) -> Fmi2Status {
    on(c, |i| {
        if state.is_null() {
            return Err("fmi2SetFMUstate: the state is NULL".into());
        }
        // SAFETY: made by fmi2GetFMUstate
        let saved = unsafe { &*(state as *const Saved) };
        if saved.state.is_some() && i.plant.is_none() {
            return Err("fmi2SetFMUstate: the state was saved after initialisation, the instance is not".into());
        }
        i.state = saved.state;
        i.inputs = saved.inputs;
        i.time = saved.time;
        i.phase = saved.phase;
        Ok(())
    })
}

/// # Safety
/// `state` is writable; `*state` NULL or a state of `fmi2GetFMUstate`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2FreeFMUstate(c: *mut c_void, state: *mut *mut c_void) -> Fmi2Status {
    on(c, |_| {
        // SAFETY: the importer's pointer to a state of fmi2GetFMUstate
        unsafe {
            if !state.is_null() && !(*state).is_null() {
                drop(Box::from_raw((*state) as *mut Saved));
                *state = std::ptr::null_mut();
            }
        }
        Ok(())
    })
}

#[unsafe(no_mangle)]
pub extern "C" fn fmi2DoStep(c: *mut c_void, at: f64, h: f64, _no_set_prior: c_int) -> Fmi2Status {
    on(c, |i| i.do_step(at, h))
}

/// Every function FMI 2.0 requires of a co-simulation FMU, for the tests.
pub const FMI2_FUNCTIONS: [&str; 34] = [
    "fmi2GetTypesPlatform",
    "fmi2GetVersion",
    "fmi2SetDebugLogging",
    "fmi2Instantiate",
    "fmi2FreeInstance",
    "fmi2SetupExperiment",
    "fmi2EnterInitializationMode",
    "fmi2ExitInitializationMode",
    "fmi2Terminate",
    "fmi2Reset",
    "fmi2GetReal",
    "fmi2GetInteger",
    "fmi2GetBoolean",
    "fmi2GetString",
    "fmi2SetReal",
    "fmi2SetInteger",
    "fmi2SetBoolean",
    "fmi2SetString",
    "fmi2GetFMUstate",
    "fmi2SetFMUstate",
    "fmi2FreeFMUstate",
    "fmi2SerializedFMUstateSize",
    "fmi2SerializeFMUstate",
    "fmi2DeSerializeFMUstate",
    "fmi2GetDirectionalDerivative",
    "fmi2SetRealInputDerivatives",
    "fmi2GetRealOutputDerivatives",
    "fmi2DoStep",
    "fmi2CancelStep",
    "fmi2GetStatus",
    "fmi2GetRealStatus",
    "fmi2GetIntegerStatus",
    "fmi2GetBooleanStatus",
    "fmi2GetStringStatus",
];
