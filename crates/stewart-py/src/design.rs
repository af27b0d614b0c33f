//! `stewart.design`, `stewart.design_search`, `stewart.identify_valve`,
//! `stewart.identify_friction` and the `_csv` forms of the last two: thin
//! layers over `stewart_core::design` (with its `identify`).
//!
//! The results are `stewart.Report`s of typed kinds (dicts whose keys
//! are also attributes; `stewart.reports`) with the keys of the `--json` objects of `stewart
//! design` and `stewart identify valve|friction` (SI unless a key names its
//! unit), laid out by `stewart_sim::design_report` as the CLI's are;
//! the report's time series and the fits' per-point values are added as
//! numpy arrays. The computations run with the GIL released, and Ctrl-C
//! stops them (KeyboardInterrupt, checked every 20 ms).

use crate::convert::{self, Real};
use crate::errors::Error;
use crate::interrupt::detach_interruptible;
use crate::options::set_all;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use std::path::{Path, PathBuf};
use stewart_core::DataError;
use stewart_core::design::identify::{
    FrictionFit, FrictionSample, ValveFit, ValvePoint, friction_samples_from_csv, identify_friction as fit_friction,
    identify_valve as fit_valve, valve_points_from_csv,
};
use stewart_core::design::{
    DesignError, InverseSample, MotionRun, SearchOptions, SearchResult, SearchSpace, pick_best, search_geometry,
    size_design,
};
use stewart_core::dynamics::LegInertia;
use stewart_core::kinematics::BoseLayout;
use stewart_core::plant::Plant;
use stewart_sim::design_options::{DesignConfig, FrictionFitConfig, SearchConfig, ValveFitConfig, bose_plant};
use stewart_sim::design_report;
use stewart_sim::options::Options;

/// The options of a table from keyword arguments.
fn table_options<T: Options>(kwargs: Option<&Bound<'_, PyDict>>) -> Result<T, Error> {
    let mut c = T::default();
    set_all(&mut c, kwargs, |_, _| Ok(false))?;
    Ok(c)
}

// ---------------------------------------------------------------------------
// design

/// A result dict as a `stewart.Report` of the kind named (`DesignReport`,
/// `SearchReport`, …): the same dict, with its keys as attributes at every
/// level.
fn as_report<'py>(py: Python<'py>, kind: &str, d: Bound<'py, PyAny>) -> PyResult<Bound<'py, PyAny>> {
    py.import("stewart.reports")?.getattr(kind)?.call1((d,))
}

fn internal(e: serde_json::Error) -> Error {
    Error::Internal(e.to_string())
}

/// One run's samples as numpy arrays, keyed by the fields of `InverseSample`.
fn run_dict<'py>(py: Python<'py>, run: &MotionRun) -> PyResult<Bound<'py, PyDict>> {
    type Of<T> = fn(&InverseSample) -> T;
    let s = &run.analysis.samples;
    let n = s.len();
    let d = PyDict::new(py);
    d.set_item("axis", &run.axis)?;
    d.set_item("direction", run.direction)?;
    let scalar = |f: Of<f64>| convert::array1(py, &s.iter().map(f).collect::<Vec<_>>());
    d.set_item("time", scalar(|x| x.time))?;
    d.set_item("position", convert::array2(py, n, 3, s.iter().flat_map(|x| x.position).collect()))?;
    d.set_item("orientation_wxyz", convert::array2(py, n, 4, s.iter().flat_map(|x| x.orientation_wxyz).collect()))?;
    let per_leg: [(&str, Of<[f64; 6]>); 19] = [
        ("lengths", |x| x.lengths),
        ("piston_positions", |x| x.piston_positions),
        ("base_joint_angles", |x| x.base_joint_angles),
        ("platform_joint_angles", |x| x.platform_joint_angles),
        ("leg_speeds", |x| x.leg_speeds),
        ("leg_accelerations", |x| x.leg_accelerations),
        ("leg_forces", |x| x.leg_forces),
        ("friction_forces", |x| x.friction_forces),
        ("piston_forces", |x| x.piston_forces),
        ("transverse_forces", |x| x.transverse_forces),
        ("platform_joint_forces", |x| x.platform_joint_forces),
        ("base_joint_forces", |x| x.base_joint_forces),
        ("cap_pressures", |x| x.cap_pressures),
        ("rod_pressures", |x| x.rod_pressures),
        ("commands", |x| x.commands),
        ("cap_flows", |x| x.cap_flows),
        ("rod_flows", |x| x.rod_flows),
        ("valve_supply_flows", |x| x.valve_supply_flows),
        ("valve_tank_flows", |x| x.valve_tank_flows),
    ];
    for (key, f) in per_leg {
        d.set_item(key, convert::array2(py, n, 6, s.iter().flat_map(f).collect()))?;
    }
    d.set_item("reachable", convert::bools2(py, n, 6, s.iter().flat_map(|x| x.reachable).collect()))?;
    let totals: [(&str, Of<f64>); 4] = [
        ("supply_flow", |x| x.supply_flow),
        ("displaced_flow", |x| x.displaced_flow),
        ("supply_pressure", |x| x.supply_pressure),
        ("hydraulic_power", |x| x.hydraulic_power),
    ];
    for (key, f) in totals {
        d.set_item(key, scalar(f))?;
    }
    Ok(d)
}

/// The sizing report of a platform after [Bose], as `stewart design --json`
/// gives it, with the time series of every analysed motion as numpy arrays.
///
/// The keywords are the flags of `stewart design` with underscores, one
/// table for both (`option_table("design")`):
///
/// - `preset` (str, default 'bose'): platform preset: bose, davliakos2008;
/// - `theta_s_deg` (float or None [deg], default None): [Bose] design angle
///   θs of the bose preset; 5° when not given;
/// - `dt` (float [s], default 0.001): sample step of the basic motions, at
///   most 0.1 s;
/// - `pump_flow_lpm` (float [L/min], default 100.0): rated flow of the pump
///   for the adequacy check;
/// - `cylinder_rated_pressure_bar` (float [bar], default 160.0): rated
///   pressure of the cylinders for the adequacy check;
/// - `massless_legs` (bool, default False): treat the legs as massless
///   (davliakos2008 legs always are);
/// - `one_direction` (bool, default False): analyse each basic motion
///   towards +limit only, as [Bose] §VI describes;
/// - `control_bandwidth_hz` (float or None [Hz], default None): closed-loop
///   bandwidth the platform is to allow: checks the lowest hydraulic natural
///   frequency against frequency_ratio times it; no check when not given;
/// - `frequency_ratio` (float, default 3.0): least ratio of the lowest
///   hydraulic natural frequency to the control bandwidth;
///
/// The six basic motions run from neutral with trapezoidal speed profiles
/// through inverse kinematics, inverse dynamics with leg inertia and
/// friction, and the steady valve equations. The result, a
/// `stewart.reports.DesignReport` (a dict whose keys are also typed
/// attributes), has the keys of the CLI's JSON, SI unless a key names its
/// unit:
///
/// - `motions`: "surge", "sway", "heave", "roll", "pitch", "yaw" and
///   "overall", each a dict of peaks: `stroke_m`, `max_joint_angle_rad`,
///   `peak_leg_force_n`, `peak_leg_forces_n` (one per leg),
///   `peak_piston_force_n`, `peak_pressure_pa`, `min_pressure_pa`,
///   `peak_valve_command_v` (`_a` for a servovalve),
///   `peak_supply_flow_m3s` and `_lpm` (valve leakage included),
///   `peak_displaced_flow_m3s` and `_lpm` (no leakage: [Bose]'s pump
///   flow), `peak_hydraulic_power_w`, `all_reachable`, and more;
/// - `overall`: the "overall" entry again;
/// - `checks`: the adequacy checks of the chosen set, dicts with `name`,
///   `unit` (SI), `required`, `available`, `upper_limit`, `margin`,
///   `relative_margin` and `ok`; `adequate`: every check passes;
/// - `preset`, `theta_s_deg` (bose), `command_unit` ("V" or "A"),
///   `supply_pressure_pa`, `supply_pressure_bar`, `tank_pressure_pa`;
/// - bose only: `bose_comparison` (the heave pump flow against [Bose]'s
///   49.91 L/min) and `theta_sweep` (the layout at each θs from 2° to 28°,
///   dicts as in `design_search`);
/// - `natural_frequencies`: the undamped hydraulic natural frequencies
///   (`Plant.natural_frequencies` with the report's legs): `neutral_hz` (6,
///   ascending) and `neutral_dominant`, the lowest over the sampled poses of
///   the runs `lowest_hz` with `lowest_dominant`, `lowest_motion` and
///   `lowest_time_s`, `frequency_ratio`, `control_bandwidth_hz` (None when not
///   given) and `max_control_bandwidth_hz` (`lowest_hz / frequency_ratio`);
///   with a bandwidth, `checks` holds the check against it;
/// - `assumptions`: every assumption behind the numbers, as text;
/// - `runs` (not in the CLI's JSON): the analysed runs by name ("surge+",
///   "surge-", …, "yaw-"; only the "+" runs with `one_direction`), each a
///   dict with `axis` (str), `direction` (1.0 or -1.0) and numpy arrays
///   over its N samples: `time` (N,) [s]; the desired pose `position`
///   (N, 3) [m] and `orientation_wxyz` (N, 4); per leg, shape (N, 6):
///   `lengths`, `piston_positions` [m], `base_joint_angles`,
///   `platform_joint_angles` [rad], `leg_speeds` [m/s],
///   `leg_accelerations` [m/s²], `leg_forces` (axial, on the platform),
///   `friction_forces`, `piston_forces`, `transverse_forces`,
///   `platform_joint_forces`, `base_joint_forces` [N], `cap_pressures`,
///   `rod_pressures` [Pa absolute], `commands` [V or A], `reachable`
///   (bool), `cap_flows`, `rod_flows`, `valve_supply_flows`,
///   `valve_tank_flows` [m³/s]; shape (N,): `supply_flow`,
///   `displaced_flow` [m³/s], `supply_pressure` [Pa], `hydraulic_power`
///   [W]. The keys are the fields of the Rust `InverseSample`.
///
/// A bad value raises ValueError naming the argument, as does a `dt` that
/// gives the runs more than 250000 samples in all (finer than about 23 µs
/// for the bose envelope; the report keeps every sample, about 1 kB each).
/// The GIL is released while the report is computed, and Ctrl-C stops it
/// (KeyboardInterrupt, checked every 20 ms).
#[pyfunction]
#[pyo3(signature = (**options))]
pub fn design<'py>(py: Python<'py>, options: Option<&Bound<'py, PyDict>>) -> Result<Bound<'py, PyAny>, Error> {
    let config: DesignConfig = table_options(options)?;
    let setup = config.build()?;
    let (report, sweep) = detach_interruptible(py, |cancel| {
        let report = size_design(&setup.plant, &setup.options, cancel)?;
        let sweep = setup.theta_s.map(|t| design_report::theta_sweep(&setup.plant, t, setup.options.legs, cancel));
        Ok::<_, DesignError>((report, sweep.transpose()?))
    })??;
    let value =
        design_report::report_json(config.preset.name(), setup.theta_s, &setup.plant, &report, sweep.as_deref(), None)
            .map_err(internal)?;
    let out = convert::json(py, &value)?;
    let runs = PyDict::new(py);
    for run in &report.runs {
        runs.set_item(&run.analysis.name, run_dict(py, run)?)?;
    }
    out.set_item("runs", runs)?;
    Ok(as_report(py, "DesignReport", out)?)
}

/// The values of one axis of the search grid, or the default axis.
fn axis(name: &'static str, given: Option<&Bound<'_, PyAny>>, default: Vec<f64>) -> Result<Vec<f64>, Error> {
    match given {
        Some(obj) => {
            let values = convert::floats(name, obj)?;
            if values.is_empty() {
                return Err(Error::argument(name, "is empty; give at least one value"));
            }
            Ok(values)
        }
        None => Ok(default),
    }
}

/// Search the layout of the bose platform (θs, disc height, stroke, joint
/// circles) and pick a design, as `stewart design --search` does.
///
/// `design_search(theta_s_deg=None, *, massless_legs=False,
/// theta_s_values_deg=None, height=None, stroke=None, base_radius=None,
/// platform_radius=None, executor=None, progress=False, **options)`:
///
/// - `theta_s_deg` [deg]: the bose layout the grid varies (None: the
///   preset's θs, as in `design`); its body, cylinder areas, valve, supply
///   and friction are kept;
/// - `massless_legs`: drop the bose leg inertia estimate (both as in `design`);
/// - `theta_s_values_deg` [deg], `height` [m] (disc above the base at neutral),
///   `stroke` [m], `base_radius` [m], `platform_radius` [m]: the values
///   each axis of the grid takes, 1-D sequences (None: θs 2°–28° every 2°,
///   height 0.7–1.1 m every 0.1 m, stroke 0.25–0.45 m every 0.05 m, the
///   joint circles of the layout, 0.5 m and 0.3 m, or those of
///   `search_joint_radii`); arrays are not a kind of the option tables, so
///   these axes are keywords of their own.
///
/// The other keywords are the flags of `stewart design --search` with
/// underscores, one table for both (`option_table("design_search")`):
///
/// - `criterion` (str, default 'least-pump-flow'): how the design is picked
///   among the feasible candidates: least-pump-flow, least-stroke,
///   least-force, largest-joint-margin;
/// - `search_joint_radii` (bool, default False): also vary the joint
///   circles: base 0.40/0.50/0.60 m, disc 0.25/0.30/0.35 m (9x the candidates);
/// - `search_dt` (float or None [s], default None): sample step of the
///   basic motions in the search; the core's default when not given;
/// - `dead_length` (float or None [m], default None): retracted length a
///   cylinder needs beyond its stroke; the core's default when not given;
/// - `leg_diameter` (float or None [m], default None): legs whose axes come
///   closer than this collide; the core's default when not given;
///
/// The core's defaults are the values `stewart design --search` prints in
/// its constraints line. A candidate is feasible when it stays within the
/// stroke ends and the
/// joint limits on both directions of every basic motion, meets the
/// retracted length (`l_min ≥ stroke + dead_length`), keeps its legs
/// `leg_diameter` apart and needs piston
/// forces inside the stall band of the supply. Returns a dict:
/// `criterion` (str); `candidates`, every layout evaluated in grid order
/// (θs outermost, then height, stroke, base and platform radius), each a
/// dict with `theta_s_deg`, `height_m`, `stroke_m`, `base_radius_m`,
/// `platform_radius_m`, `feasible`, `violations` (list of str),
/// `stroke_used_m`, `min_clearance_m`, `retracted_length_m`,
/// `max_base_joint_angle_rad`, `max_platform_joint_angle_rad`,
/// `peak_displaced_flow_m3s`, `peak_displaced_flow_lpm`,
/// `peak_piston_force_n` and `min_leg_distance_m`; `feasible` (int, how
/// many are); `best_index` (int, or None when none is feasible) and `best`
/// (that candidate, or None); `pareto_by_theta_s`, the best feasible
/// candidate at each θs. `best` and `pareto_by_theta_s` are the `search`
/// entry of `stewart design --search --json`. The dict is a
/// `stewart.reports.SearchReport` (its keys are also typed attributes).
///
/// `executor` (a `concurrent.futures.Executor`, as in `simulate_many`)
/// spreads the search over its workers, one part per θs value, and joins
/// the parts in grid order: the result is the same as without, bit for
/// bit; a part that fails raises its exception here, and Ctrl-C cancels
/// the parts that have not started. `progress=True` shows the parts done
/// on stderr.
///
/// A bad value raises ValueError naming the argument. The GIL is released
/// while the search runs, and Ctrl-C stops it (KeyboardInterrupt, checked
/// every 20 ms).
#[pyfunction]
#[pyo3(signature = (
    theta_s_deg = None,
    *,
    massless_legs = false,
    theta_s_values_deg = None,
    height = None,
    stroke = None,
    base_radius = None,
    platform_radius = None,
    executor = None,
    progress = false,
    **options,
))]
#[allow(clippy::too_many_arguments)]
pub fn design_search<'py>(
    py: Python<'py>,
    theta_s_deg: Option<Real>,
    massless_legs: bool,
    theta_s_values_deg: Option<&Bound<'py, PyAny>>,
    height: Option<&Bound<'py, PyAny>>,
    stroke: Option<&Bound<'py, PyAny>>,
    base_radius: Option<&Bound<'py, PyAny>>,
    platform_radius: Option<&Bound<'py, PyAny>>,
    executor: Option<&Bound<'py, PyAny>>,
    progress: bool,
    options: Option<&Bound<'py, PyDict>>,
) -> Result<Bound<'py, PyAny>, Error> {
    let theta_s_deg = Real::optional(theta_s_deg, "theta_s_deg")?;
    let axes = [height, stroke, base_radius, platform_radius];
    let (plant, layout, search) = search_setup(theta_s_deg, massless_legs, theta_s_values_deg, axes, options)?;
    let result = match executor {
        None => detach_interruptible(py, |cancel| search_geometry(&plant, &layout, &search, cancel))??,
        Some(executor) => search_on(py, executor, progress, &search, (theta_s_deg, massless_legs, axes, options))?,
    };
    let value = design_report::search_json(&result);
    Ok(as_report(py, "SearchReport", convert::json(py, &value)?)?)
}

/// The plant, base layout and search options that `design_search`'s
/// arguments describe (the grid's axes: height, stroke, base and platform
/// radius).
fn search_setup(
    theta_s_deg: Option<f64>,
    massless_legs: bool,
    theta_s_values_deg: Option<&Bound<'_, PyAny>>,
    [height, stroke, base_radius, platform_radius]: [Option<&Bound<'_, PyAny>>; 4],
    options: Option<&Bound<'_, PyDict>>,
) -> Result<(Plant, BoseLayout, SearchOptions), Error> {
    let config: SearchConfig = table_options(options)?;
    let (plant, theta_s) = bose_plant(theta_s_deg)?;
    let layout = BoseLayout::bose(theta_s);
    let legs = if massless_legs { LegInertia::massless() } else { LegInertia::bose() };
    let mut search = config.search_options(&layout, legs)?;
    let defaults = search.space.clone();
    search.space = SearchSpace {
        theta_s: match theta_s_values_deg {
            Some(_) => {
                axis("theta_s_values_deg", theta_s_values_deg, Vec::new())?.into_iter().map(f64::to_radians).collect()
            }
            None => defaults.theta_s,
        },
        height: axis("height", height, defaults.height)?,
        stroke: axis("stroke", stroke, defaults.stroke)?,
        base_radius: axis("base_radius", base_radius, defaults.base_radius)?,
        platform_radius: axis("platform_radius", platform_radius, defaults.platform_radius)?,
    };
    Ok((plant, layout, search))
}

type SearchArguments<'a, 'py> = (Option<f64>, bool, [Option<&'a Bound<'py, PyAny>>; 4], Option<&'a Bound<'py, PyDict>>);

/// The search on an executor's workers: one part per θs (θs is the grid's
/// outermost axis), each the whole search of the other axes at that θs,
/// sent as `design_search`'s arguments with θs in radians (exact); the
/// parts' candidates joined in grid order and the best picked as one
/// search picks it, so the result is the one search's, bit for bit. A part
/// that fails raises its exception.
fn search_on<'py>(
    py: Python<'py>,
    executor: &Bound<'py, PyAny>,
    progress: bool,
    search: &SearchOptions,
    (theta_s_deg, massless_legs, axes, options): SearchArguments<'_, 'py>,
) -> Result<SearchResult, Error> {
    let part = py.import("stewart._stewart")?.getattr("_design_search_part")?;
    let options = match options {
        Some(d) => d.copy()?,
        None => PyDict::new(py),
    };
    let items = PyList::empty(py);
    for theta_s in &search.space.theta_s {
        let args = (*theta_s, theta_s_deg, massless_legs, axes[0], axes[1], axes[2], axes[3], &options);
        items.append(args.into_pyobject(py)?)?;
    }
    let distribute = py.import("stewart._distribute")?;
    let futures = distribute.getattr("submit_all")?.call1((executor, part, items))?;
    let done = distribute.getattr("collect")?.call1((futures, progress))?;
    let mut candidates = Vec::new();
    for item in done.try_iter()? {
        let item = item?;
        if item.is_instance_of::<pyo3::exceptions::PyBaseException>() {
            return Err(Error::Python(PyErr::from_value(item)));
        }
        let part: SearchResult = crate::pickle::load("design_search part", &item.extract::<String>()?)?;
        candidates.extend(part.candidates);
    }
    let best = pick_best(&candidates, search.criterion);
    Ok(SearchResult { candidates, best, criterion: search.criterion })
}

/// One part of `design_search(executor=...)`, run on a worker: the search at
/// θs = `theta_s_rad` alone, as JSON text of the core's result.
#[pyfunction]
#[pyo3(signature = (theta_s_rad, theta_s_deg, massless_legs, height, stroke, base_radius, platform_radius, options))]
#[allow(clippy::too_many_arguments)]
fn _design_search_part(
    py: Python<'_>,
    theta_s_rad: f64,
    theta_s_deg: Option<f64>,
    massless_legs: bool,
    height: Option<&Bound<'_, PyAny>>,
    stroke: Option<&Bound<'_, PyAny>>,
    base_radius: Option<&Bound<'_, PyAny>>,
    platform_radius: Option<&Bound<'_, PyAny>>,
    options: Option<&Bound<'_, PyDict>>,
) -> Result<String, Error> {
    let axes = [height, stroke, base_radius, platform_radius];
    let (plant, layout, mut search) = search_setup(theta_s_deg, massless_legs, None, axes, options)?;
    search.space.theta_s = vec![theta_s_rad];
    let result = detach_interruptible(py, |cancel| search_geometry(&plant, &layout, &search, cancel))??;
    crate::pickle::dump("design_search part", &result)
}

// ---------------------------------------------------------------------------
// identification

/// The file's text, or an OSError naming it.
fn read_text(path: &Path) -> Result<String, Error> {
    stewart_sim::input::read_text(path).map_err(|error| Error::Read { path: path.display().to_string(), error })
}

/// A malformed file as `file:line:column: what`, like `stewart identify`.
fn csv_error(path: &Path, e: &DataError) -> Error {
    e.clone().in_file(path.display().to_string()).into()
}

/// Equal lengths of the named data arrays.
fn same_length(arrays: &[(&'static str, usize)]) -> Result<(), Error> {
    let (first, n) = arrays[0];
    for &(name, m) in &arrays[1..] {
        if m != n {
            return Err(Error::argument(name, format!("has {m} values; {first} has {n}")));
        }
    }
    Ok(())
}

/// The valve fit as `stewart identify valve --json` gives it (`file` when
/// read from one), with `residual_max_m3s` and the per-point values.
fn valve_dict<'py>(
    py: Python<'py>,
    file: Option<&str>,
    points: &[ValvePoint],
    fit: &ValveFit,
    tied: bool,
) -> PyResult<Bound<'py, PyAny>> {
    let value = design_report::valve_fit_json(file, points.len(), fit, tied);
    let d = convert::json(py, &value)?;
    d.set_item("residual_max_m3s", fit.residual_max)?;
    d.set_item("predicted_m3s", convert::array1(py, &fit.predicted))?;
    let residuals: Vec<f64> = points.iter().zip(&fit.predicted).map(|(p, q)| p.flow - q).collect();
    d.set_item("residuals_m3s", convert::array1(py, &residuals))?;
    as_report(py, "ValveFit", d)
}

/// Identify a proportional valve's flow coefficient `c_v` and leakage
/// coefficient `c_l` from catalogue points ([Bose] eq. 17, constrained
/// least squares), as `stewart identify valve` does.
///
/// `identify_valve(pressure_drop, command, flow, **options)`:
/// `pressure_drop` [Pa], `command` [V], `flow` [m³/s] are 1-D arrays of
/// equal length N, SI (from a catalogue in bar and L/min, multiply by 1e5
/// and by 1e-3/60); `pressure_drop` is the total drop across the two
/// metered ports (> 0), `command`'s magnitude is used, `flow` ≥ 0. The
/// keywords are the flags of `stewart identify valve` with underscores
/// (`option_table("identify_valve")`):
///
/// - `dead_band` (float [V], default 0.5): dead band e0 of the valve;
/// - `max_command` (float [V], default 10.0): rated command e_max of the
///   valve;
/// - `leakage_fraction` (float or None, default None): tie c_l to c_v by
///   this leakage fraction of rated flow, in [0, 1), as [Bose] does; c_l is
///   fitted when not given;
/// - `flow_coefficient_min` (float [m³/(s V √Pa)], default 0.0): lower
///   bound on the flow coefficient c_v, at most 1e-2 (a thousand times the
///   largest valves);
/// - `flow_coefficient_max` (float [m³/(s V √Pa)], default inf): upper
///   bound on the flow coefficient c_v;
///
/// The model is `Q = (c_v (|e| − e0)⁺ + 2 c_l) √(Δp / 2)` with `c_v ≥ 0`,
/// `c_l ≥ 0`. Returns a `stewart.reports.ValveFit` (a dict) with the keys
/// of `stewart identify valve --json` (less `file`): `flow_coefficient_si` [m³/(s V √Pa)] and
/// `leakage_coefficient_si` [m³/(s √Pa)], their standard errors
/// `flow_coefficient_std_si` and `leakage_coefficient_std_si` (None when
/// unknown: a coefficient on its bound, or no more points than parameters;
/// with `leakage_fraction`, `c_l = κ c_v` and its error is κ times that of
/// c_v), the same in catalogue units `c_v_lpm_per_v_sqrt_bar`,
/// `c_l_lpm_per_sqrt_bar`, `c_v_std_lpm_per_v_sqrt_bar`,
/// `c_l_std_lpm_per_sqrt_bar`, `leakage_fraction` (implied),
/// `leakage_model` ("free" or "fraction"), `dead_band_v`,
/// `max_command_v`, `points` (N), `residual_rms_m3s`, `residual_rms_lpm`,
/// `residual_max_lpm`; and, not in the CLI's JSON, `residual_max_m3s`,
/// `predicted_m3s` (N,) (the model's flow at each point) and
/// `residuals_m3s` (N,) (`flow` − predicted).
///
/// A bad value raises ValueError naming it, as do too few points (2, or 1
/// with `leakage_fraction`) and data that cannot determine the
/// coefficients (fewer than two distinct openings `(|e| − e0)⁺`, nearly
/// proportional regressors, results that overflow); the residuals are
/// those of the returned coefficients; a solver that fails raises
/// StewartError. Ctrl-C stops the fit (KeyboardInterrupt).
#[pyfunction]
#[pyo3(signature = (pressure_drop, command, flow, **options))]
pub fn identify_valve<'py>(
    py: Python<'py>,
    pressure_drop: &Bound<'py, PyAny>,
    command: &Bound<'py, PyAny>,
    flow: &Bound<'py, PyAny>,
    options: Option<&Bound<'py, PyDict>>,
) -> Result<Bound<'py, PyAny>, Error> {
    let config: ValveFitConfig = table_options(options)?;
    let dp = convert::floats("pressure_drop", pressure_drop)?;
    let e = convert::floats("command", command)?;
    let q = convert::floats("flow", flow)?;
    same_length(&[("pressure_drop", dp.len()), ("command", e.len()), ("flow", q.len())])?;
    let points: Vec<ValvePoint> =
        (0..dp.len()).map(|k| ValvePoint { pressure_drop: dp[k], command: e[k], flow: q[k] }).collect();
    let fit = detach_interruptible(py, |cancel| fit_valve(&points, &config.fit_options()?, cancel))??;
    Ok(valve_dict(py, None, &points, &fit, config.leakage_fraction.is_some())?)
}

/// `identify_valve` on a CSV file of catalogue points, as `stewart
/// identify valve FILE.csv` reads it.
///
/// `identify_valve_csv(path, **options)`, with the keywords of
/// `identify_valve`: the columns, in any order (a line starting with '#' is a comment), are
/// `pressure_drop_bar` (or `pressure_drop_pa`), `command_v` and `flow_lpm`
/// (or `flow_m3s`). Returns the dict of `identify_valve` with `file` (the
/// path as given) and the data read, in SI: `pressure_drop_pa`,
/// `command_v` and `flow_m3s`, each (N,).
///
/// A file that cannot be read raises OSError (e.g. FileNotFoundError); a
/// malformed one ValueError with `file:line:column: what`; bad data or
/// options ValueError naming the file and the value.
#[pyfunction]
#[pyo3(signature = (path, **options))]
pub fn identify_valve_csv<'py>(
    py: Python<'py>,
    path: PathBuf,
    options: Option<&Bound<'py, PyDict>>,
) -> Result<Bound<'py, PyAny>, Error> {
    let config: ValveFitConfig = table_options(options)?;
    let file = path.display().to_string();
    let points = valve_points_from_csv(&read_text(&path)?).map_err(|e| csv_error(&path, &e))?;
    let fit = detach_interruptible(py, |cancel| fit_valve(&points, &config.fit_options()?, cancel))?
        .map_err(|e| Error::from(e).in_file(&file))?;
    let d = valve_dict(py, Some(file.as_str()), &points, &fit, config.leakage_fraction.is_some())?;
    let column = |f: fn(&ValvePoint) -> f64| convert::array1(py, &points.iter().map(f).collect::<Vec<_>>());
    d.set_item("pressure_drop_pa", column(|p| p.pressure_drop))?;
    d.set_item("command_v", column(|p| p.command))?;
    d.set_item("flow_m3s", column(|p| p.flow))?;
    Ok(d)
}

/// The friction fit as `stewart identify friction --json` gives it (`file`
/// when read from one), with the per-sample values.
fn friction_dict<'py>(
    py: Python<'py>,
    file: Option<&str>,
    samples: &[FrictionSample],
    fit: &FrictionFit,
) -> PyResult<Bound<'py, PyAny>> {
    let value = design_report::friction_fit_json(file, samples.len(), fit);
    let d = convert::json(py, &value)?;
    d.set_item("predicted_n", convert::array1(py, &fit.predicted))?;
    let residuals: Vec<f64> = samples.iter().zip(&fit.predicted).map(|(s, f)| s.force - f).collect();
    d.set_item("residuals_n", convert::array1(py, &residuals))?;
    as_report(py, "FrictionFit", d)
}

/// Identify the friction curve of a leg from (speed, force) samples
/// (docs/model.md §7, constrained least squares per side of motion), as
/// `stewart identify friction` does.
///
/// `identify_friction(speed, force, **options)`: `speed` [m/s] and
/// `force` [N] are 1-D arrays of equal length N, the leg speed and the
/// friction force, signed like the speed (samples at zero speed are
/// skipped; each side needs at least three). The keywords are the flags of
/// `stewart identify friction` with underscores
/// (`option_table("identify_friction")`):
///
/// - `regularisation_speed` (float [m/s], default 0.001): regularisation
///   speed v_ε of the tanh (given, not fitted);
/// - `stribeck_speed` (float or None [m/s], default None): the Stribeck
///   speed v_s; searched between the two bounds below when not given;
/// - `stribeck_speed_min` (float [m/s], default 0.0001): lower end of the
///   Stribeck speed search;
/// - `stribeck_speed_max` (float [m/s], default 1.0): upper end of the
///   Stribeck speed search;
///
/// The model per side is `F = b v + (Fc + (Fs − Fc) exp(−(v/v_s)²))
/// tanh(v/v_ε)` with `b ≥ 0`, `Fc ≥ 0`, `Fs ≥ Fc`, one v_s for both sides.
/// Returns a `stewart.reports.FrictionFit` (a dict) with the keys of
/// `stewart identify friction --json` (less `file`): `extension` and `retraction`, each a dict with
/// `viscous_n_s_m` (b), `coulomb_n` (Fc), `static_n` (Fs, the breakaway
/// force), their standard errors `viscous_std`, `coulomb_std`,
/// `static_std`, and `samples` (used on that side);
/// `stribeck_speed_m_s`, `regularisation_speed_m_s`, `samples` (N),
/// `residual_rms_n`, `residual_max_n`; and, not in the CLI's JSON,
/// `predicted_n` (N,) (the model's force at each sample) and `residuals_n`
/// (N,) (`force` − predicted).
///
/// A bad value raises ValueError naming it, as do data that cannot
/// determine the curve: fewer than 3 samples or 3 distinct speeds on a
/// side, fewer than 7 distinct speeds in all when v_s is searched, nearly
/// proportional regressors at the chosen v_s, results that overflow. A
/// standard error is None when unknown (a parameter on its bound); the
/// residuals are those of the returned curve. A solver that fails raises
/// StewartError; Ctrl-C stops the fit (KeyboardInterrupt).
#[pyfunction]
#[pyo3(signature = (speed, force, **options))]
pub fn identify_friction<'py>(
    py: Python<'py>,
    speed: &Bound<'py, PyAny>,
    force: &Bound<'py, PyAny>,
    options: Option<&Bound<'py, PyDict>>,
) -> Result<Bound<'py, PyAny>, Error> {
    let config: FrictionFitConfig = table_options(options)?;
    let v = convert::floats("speed", speed)?;
    let f = convert::floats("force", force)?;
    same_length(&[("speed", v.len()), ("force", f.len())])?;
    let samples: Vec<FrictionSample> =
        v.iter().zip(&f).map(|(&speed, &force)| FrictionSample { speed, force }).collect();
    let fit = detach_interruptible(py, |cancel| fit_friction(&samples, &config.fit_options()?, cancel))??;
    Ok(friction_dict(py, None, &samples, &fit)?)
}

/// `identify_friction` on a CSV file of samples, as `stewart identify
/// friction FILE.csv` reads it.
///
/// `identify_friction_csv(path, **options)`, with the keywords of
/// `identify_friction`: the columns, in any order (a line starting with '#' is a comment), are `speed_m_s` (or
/// `speed_mm_s`) and `force_n`. Returns the dict of `identify_friction`
/// with `file` (the path as given) and the data read, in SI: `speed_m_s`
/// and `force_n`, each (N,).
///
/// A file that cannot be read raises OSError (e.g. FileNotFoundError); a
/// malformed one ValueError with `file:line:column: what`; bad data or
/// options ValueError naming the file and the value.
#[pyfunction]
#[pyo3(signature = (path, **options))]
pub fn identify_friction_csv<'py>(
    py: Python<'py>,
    path: PathBuf,
    options: Option<&Bound<'py, PyDict>>,
) -> Result<Bound<'py, PyAny>, Error> {
    let config: FrictionFitConfig = table_options(options)?;
    let file = path.display().to_string();
    let samples = friction_samples_from_csv(&read_text(&path)?).map_err(|e| csv_error(&path, &e))?;
    let fit = detach_interruptible(py, |cancel| fit_friction(&samples, &config.fit_options()?, cancel))?
        .map_err(|e| Error::from(e).in_file(&file))?;
    let d = friction_dict(py, Some(file.as_str()), &samples, &fit)?;
    d.set_item("speed_m_s", convert::array1(py, &samples.iter().map(|s| s.speed).collect::<Vec<_>>()))?;
    d.set_item("force_n", convert::array1(py, &samples.iter().map(|s| s.force).collect::<Vec<_>>()))?;
    Ok(d)
}

/// Register the functions on the module.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(design, m)?)?;
    m.add_function(wrap_pyfunction!(design_search, m)?)?;
    m.add_function(wrap_pyfunction!(_design_search_part, m)?)?;
    m.add_function(wrap_pyfunction!(identify_valve, m)?)?;
    m.add_function(wrap_pyfunction!(identify_valve_csv, m)?)?;
    m.add_function(wrap_pyfunction!(identify_friction, m)?)?;
    m.add_function(wrap_pyfunction!(identify_friction_csv, m)?)?;
    Ok(())
}
