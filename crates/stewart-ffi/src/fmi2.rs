//! The FMI 2.0 co-simulation slave of the plant and of the closed loop:
//! the 34 `fmi2*` functions (those this slave does not support return
//! `fmi2Error` with a logged message). The variables, their value
//! references and `modelDescription.xml` are `stewart_sim::fmu`'s.
//!
//! An instance is the closed loop when the FMU's resources hold
//! `closed_loop.toml` (run options), else the plant of `plant.toml`'s preset
//! (`davliakos2008` without resources). Parameters are set before
//! initialisation; a bad one is an error of `fmi2ExitInitializationMode`
//! naming it. A communication step must be a whole number of internal
//! steps. `fmi2Reset` is supported; `fmi2GetFMUstate`/`fmi2SetFMUstate`
//! for the plant only (the closed loop's controller cannot be copied).
//!
//! The closed loop holds the desired motion of its inputs over a
//! communication step: the controller, at each of its periods within the
//! step, sees the inputs given before the step. Its clock starts at 0 at
//! the experiment's start time.

use crate::control::{LoopState, read_desired};
use crate::write_pose;
use std::ffi::{CStr, CString, c_char, c_int, c_uint, c_void};
use std::panic::{AssertUnwindSafe, catch_unwind};
use stewart_core::kinematics::inverse_kinematics;
use stewart_core::math::{Mat3, Vec6};
use stewart_core::plant::{Input, Plant, PlantParameters, State, derivative};
use stewart_core::trajectory::DesiredMotion;
use stewart_sim::config::RunConfig;
use stewart_sim::fmu::{
    Causality, FmuKind, LOOP_INPUTS, PLANT_INPUTS, PLANT_OUTPUTS, Variable, counts, start_values, variables,
};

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

#[derive(Clone, Copy, PartialEq, Debug)]
enum Phase {
    Instantiated,
    Initializing,
    Stepping,
    Terminated,
}

/// The system an instance steps, once initialised.
// one per instance, made at initialisation: its size does not matter
#[allow(clippy::large_enum_variant)]
enum Model {
    Plant { plant: Plant, state: State },
    Loop(Box<LoopState>),
}

/// One instance: its inputs and parameters, and once initialised its model.
struct Instance {
    name: CString,
    logger: Option<Logger>,
    environment: *mut c_void,
    kind: FmuKind,
    /// the options of the resources: the preset (plant), every run option (closed loop)
    config: RunConfig,
    /// the plant of the preset, before the parameters
    base: PlantParameters,
    /// the variables of `kind`, for messages
    variables: Vec<Variable>,
    /// inputs then parameters, by value reference
    values: Vec<f64>,
    n_inputs: usize,
    n_parameters: usize,
    phase: Phase,
    model: Option<Model>,
    time: f64,
    start_time: f64,
}

/// A saved state (`fmi2FMUstate`) of a plant instance.
struct Saved {
    state: Option<State>,
    values: Vec<f64>,
    time: f64,
    phase: Phase,
}

impl Instance {
    /// An instance of the FMU whose resources hold `config` (`kind`'s file).
    fn new(name: CString, callbacks: Option<&Callbacks>, kind: FmuKind, config: RunConfig) -> Self {
        let (n_inputs, n_parameters, _) = counts(kind);
        Instance {
            name,
            logger: callbacks.and_then(|f| f.logger),
            environment: callbacks.map_or(std::ptr::null_mut(), |f| f.component_environment),
            kind,
            config,
            base: Plant::davliakos2008().params().clone(),
            variables: variables(kind),
            values: Vec::new(),
            n_inputs,
            n_parameters,
            phase: Phase::Instantiated,
            model: None,
            time: 0.0,
            start_time: 0.0,
        }
    }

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

    /// Back to the start values of the parameters (and, with `inputs`, of the inputs).
    fn reset(&mut self, inputs: bool) -> Result<(), String> {
        let starts = start_values(self.kind, &self.config)?;
        if inputs || self.values.len() != starts.len() {
            self.values = starts;
        } else {
            self.values[self.n_inputs..].copy_from_slice(&starts[self.n_inputs..]);
        }
        self.phase = Phase::Instantiated;
        self.model = None;
        self.time = 0.0;
        self.start_time = 0.0;
        Ok(())
    }

    fn parameters(&self) -> &[f64] {
        &self.values[self.n_inputs..self.n_inputs + self.n_parameters]
    }

    /// Build the model of the parameters, at rest in equilibrium at the
    /// neutral pose.
    fn initialise(&mut self) -> Result<(), String> {
        self.model = None;
        let model = match self.kind {
            FmuKind::Plant => {
                let &[supply, tank, bulk, mass, dt] = self.parameters() else { unreachable!("five parameters") };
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
                Model::Plant { plant, state }
            }
            FmuKind::ClosedLoop => {
                let &[dt, rate, natural_frequency, damping, force_loop_bandwidth] = self.parameters() else {
                    unreachable!("five parameters")
                };
                if !(rate.is_finite() && rate > 0.0) {
                    return Err(format!("control_rate = {rate} Hz must be finite and > 0"));
                }
                let config = RunConfig {
                    dt,
                    control_rate: format!("{rate:?}").as_str().into(),
                    natural_frequency,
                    damping,
                    force_loop_bandwidth,
                    ..self.config.clone()
                };
                Model::Loop(Box::new(LoopState::new(config).map_err(|f| f.message)?))
            }
        };
        self.model = Some(model);
        self.time = self.start_time;
        Ok(())
    }

    /// The desired motion of the closed loop's inputs.
    fn desired(&self) -> Result<DesiredMotion, String> {
        read_desired(&self.values[..LOOP_INPUTS]).map_err(|f| f.message)
    }

    fn outputs(&self, out: &mut [f64]) {
        out.fill(f64::NAN);
        match &self.model {
            None => {}
            Some(Model::Plant { plant, state: s }) => {
                let rate = derivative(plant, s, &Input::new(Vec6::from_column_slice(&self.values[..PLANT_INPUTS])));
                write_pose(&s.pose, &mut out[..7]);
                out[7..13].copy_from_slice(rate.leg_lengths.as_slice());
                out[13..19].copy_from_slice(rate.leg_speeds.as_slice());
                for (o, p) in out[19..31].iter_mut().zip(s.pressures.iter().flatten()) {
                    *o = *p;
                }
                out[31..37].copy_from_slice(rate.leg_forces.as_slice());
                out[37] = rate.supply_flow;
            }
            Some(Model::Loop(l)) => {
                let pose = &l.state.pose;
                write_pose(pose, &mut out[..7]);
                // the errors of the desired pose given now (NaN while it is not a pose)
                if let Ok(d) = self.desired() {
                    let position = d.pose.position - pose.position;
                    let orientation = (d.pose.orientation * pose.orientation.inverse()).scaled_axis();
                    out[7..10].copy_from_slice(position.as_slice());
                    out[10..13].copy_from_slice(orientation.as_slice());
                }
                out[13..19].copy_from_slice(l.command.currents.as_slice());
                out[19..25].copy_from_slice(inverse_kinematics(l.plant.geometry(), pose).lengths.as_slice());
            }
        }
    }

    fn do_step(&mut self, at: f64, h: f64) -> Result<(), String> {
        if self.phase != Phase::Stepping {
            return Err(format!("fmi2DoStep before initialisation ends (the instance is {:?})", self.phase));
        }
        let dt = match self.kind {
            FmuKind::Plant => self.parameters()[4],
            FmuKind::ClosedLoop => self.parameters()[0],
        };
        let n = (h / dt).round();
        if !(h.is_finite() && h > 0.0 && n >= 1.0 && (n * dt - h).abs() <= 1e-9 * h) {
            return Err(format!("communication step {h} s is not a whole multiple of the internal step dt = {dt} s"));
        }
        if (at - self.time).abs() > 1e-9 * h.max(1.0) {
            return Err(format!("fmi2DoStep from t = {at} s, but the instance is at t = {} s", self.time));
        }
        let desired = if self.kind == FmuKind::ClosedLoop { Some(self.desired()?) } else { None };
        let input = Input::new(Vec6::from_column_slice(&self.values[..self.n_inputs.min(PLANT_INPUTS)]));
        match self.model.as_mut().expect("a stepping instance has its model") {
            Model::Plant { plant, state } => {
                let mut s = *state;
                for k in 0..n as u64 {
                    let next = stewart_sim::step(plant, &s, &input, dt);
                    if !crate::state_is_finite(&next) {
                        *state = s;
                        self.time = at + k as f64 * dt;
                        return Err(format!("the plant's state diverged at t = {} s", self.time + dt));
                    }
                    s = next;
                }
                *state = s;
            }
            Model::Loop(l) => {
                for k in 0..n as u64 {
                    if let Err(f) = l.step(desired.as_ref()) {
                        self.time = at + k as f64 * dt;
                        return Err(f.message);
                    }
                }
            }
        }
        self.time = at + h;
        Ok(())
    }
}

/// The FMU's kind and options from its resources: `closed_loop.toml` (run
/// options) makes the closed loop, `plant.toml` (`preset`, `theta_s_deg`)
/// or none the plant.
fn resources_config(resources: *const c_char) -> Result<(FmuKind, RunConfig), String> {
    if !resources.is_null() {
        // SAFETY: the importer passes a C string
        let uri = unsafe { CStr::from_ptr(resources) }.to_string_lossy().into_owned();
        let path = uri.strip_prefix("file://").unwrap_or(&uri);
        let path = path.strip_prefix("localhost").unwrap_or(path);
        for kind in [FmuKind::ClosedLoop, FmuKind::Plant] {
            let file = std::path::Path::new(path).join(kind.resource());
            if file.is_file() {
                return Ok((kind, RunConfig::from_toml_file(&file).map_err(|e| e.to_string())?));
            }
        }
    }
    Ok((FmuKind::Plant, RunConfig::default()))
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
        let mut instance = Instance::new(name, callbacks, FmuKind::Plant, RunConfig::default());
        let fail = |instance: &Instance, message: &str| {
            instance.log(FMI2_ERROR, message);
            None
        };
        if fmu_type != FMI2_COSIMULATION {
            return fail(&instance, "this FMU supports co-simulation only");
        }
        let (kind, config) = match resources_config(resources) {
            Ok(found) => found,
            Err(message) => return fail(&instance, &message),
        };
        let base = match config.base_plant() {
            Ok(plant) => plant.params().clone(),
            Err(e) => return fail(&instance, &e.to_string()),
        };
        instance = Instance { base, ..Instance::new(instance.name.clone(), callbacks, kind, config) };
        if let Err(message) = instance.reset(true) {
            return fail(&instance, &message);
        }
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
        let _ = i.initialise();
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
    on(c, |i| i.reset(false))
}

/// # Safety
/// `vr` and `value` point to `n` elements.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetReal(c: *mut c_void, vr: *const c_uint, n: usize, value: *mut f64) -> Fmi2Status {
    on(c, |i| {
        // SAFETY: the importer's arrays
        let (vr, value) = unsafe { (slice(vr, n)?, slice_mut(value, n)?) };
        let first_output = i.n_inputs + i.n_parameters;
        let mut outputs = [f64::NAN; PLANT_OUTPUTS];
        i.outputs(&mut outputs[..i.variables.len() - first_output]);
        for (r, v) in vr.iter().zip(value.iter_mut()) {
            let r = *r as usize;
            *v = match r {
                _ if r < first_output => i.values[r],
                _ if r < i.variables.len() => outputs[r - first_output],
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
        let mut parameters_changed = false;
        for (r, v) in vr.iter().zip(value) {
            let r = *r as usize;
            let Some(variable) = i.variables.get(r) else {
                return Err(format!("no Real variable has value reference {r}"));
            };
            match variable.causality {
                Causality::Input if !v.is_finite() => return Err(format!("{} = {v} must be finite", variable.name)),
                Causality::Input => i.values[r] = *v,
                Causality::Parameter if !matches!(i.phase, Phase::Instantiated | Phase::Initializing) => {
                    return Err(format!("{} is a fixed parameter: set it before initialisation", variable.name));
                }
                Causality::Parameter => {
                    i.values[r] = *v;
                    parameters_changed = true;
                }
                Causality::Output => return Err(format!("{} is an output and cannot be set", variable.name)),
            }
        }
        // outputs in initialisation mode are those of the parameters so far
        // (a bad parameter is reported when initialisation ends)
        if parameters_changed && i.phase == Phase::Initializing {
            let _ = i.initialise();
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
        let state_now = match &i.model {
            Some(Model::Loop(_)) => None,
            Some(Model::Plant { state, .. }) => Some(*state),
            None => None,
        };
        if i.kind == FmuKind::ClosedLoop {
            return Err("fmi2GetFMUstate: the closed-loop FMU cannot save its state (its controller cannot be \
                        copied; canGetAndSetFMUstate is false)"
                .into());
        }
        let saved = Saved { state: state_now, values: i.values.clone(), time: i.time, phase: i.phase };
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
        if i.kind != FmuKind::Plant {
            return Err("fmi2SetFMUstate: the closed-loop FMU cannot restore a state".into());
        }
        match (&mut i.model, saved.state) {
            (Some(Model::Plant { state, .. }), Some(s)) => *state = s,
            (_, Some(_)) => {
                return Err("fmi2SetFMUstate: the state was saved after initialisation, the instance is not".into());
            }
            (_, None) => i.model = None,
        }
        i.values.clone_from(&saved.values);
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
