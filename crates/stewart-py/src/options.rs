//! Keyword arguments through the option tables of `stewart_sim::options`.
//!
//! Each keyword is converted by the [`Kind`] its table declares: a Python
//! object of the wrong type is a `TypeError` here; the typed value is then
//! set on the options struct, whose checks make a bad value a `ValueError`.
//! `option_table(command)` hands the table itself to Python (the docstrings
//! and the stubs are tested against it).

use crate::convert::{self, kind_of};
use crate::errors::Error;
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyInt, PyString};
use stewart_core::ParameterError;
use stewart_sim::config::RunConfig;
use stewart_sim::design_options::{DesignConfig, FrictionFitConfig, SearchConfig, ValveFitConfig};
use stewart_sim::live::LiveConfig;
use stewart_sim::options::{Field, Given, Kind, OptionSpec, Options, specs};

/// A Python value as the typed value of `field`; the wrong type is a TypeError.
pub fn given(field: &Field, v: &Bound<'_, PyAny>) -> Result<Given, Error> {
    let wrong = || {
        let want = match field.kind {
            Kind::Float => "a number",
            Kind::Int => "an integer",
            k => k.tag(),
        };
        Error::ArgumentType {
            name: field.name,
            message: format!("expected {want}{}, got {}", if field.optional { " or None" } else { "" }, kind_of(v)),
        }
    };
    if v.is_none() {
        return if field.optional { Ok(Given::Nothing) } else { Err(wrong()) };
    }
    let is_bool = v.is_instance_of::<PyBool>();
    let is_text = v.is_instance_of::<PyString>();
    let number = || if is_bool || is_text { None } else { v.extract::<f64>().ok() };
    match field.kind {
        Kind::Flag if is_bool => Ok(Given::Flag(v.is_truthy()?)),
        Kind::Text | Kind::Choice(_) | Kind::Rate if is_text => Ok(Given::Text(v.extract::<String>()?)),
        Kind::Float | Kind::Rate => number().map(Given::Float).ok_or_else(wrong),
        Kind::Int if !is_bool && (v.is_instance_of::<PyInt>() || v.hasattr("__index__")?) => match v.extract::<u64>() {
            Ok(n) => Ok(Given::Int(n)),
            Err(_) => {
                let shown = v.str().map_or_else(|_| "a very large integer".to_string(), |t| t.to_string());
                Err(ParameterError::new(field.name, shown, "must be an integer >= 0").into())
            }
        },
        _ => Err(wrong()),
    }
}

/// Set the keywords of `kwargs` on `options`, except those `skip` accepts
/// (it takes the name and the value, and returns whether it used them).
pub fn set_all<T: Options>(
    options: &mut T,
    kwargs: Option<&Bound<'_, PyDict>>,
    mut skip: impl FnMut(&str, &Bound<'_, PyAny>) -> Result<bool, Error>,
) -> Result<(), Error> {
    let Some(kwargs) = kwargs else { return Ok(()) };
    for (k, v) in kwargs.iter() {
        let key: String = k.extract().map_err(|_| Error::argument("options", "keys must be strings"))?;
        let Some(field) = T::FIELDS.iter().find(|f| f.name == key) else {
            let names: Vec<&str> = T::FIELDS.iter().map(|f| f.name).collect();
            let key = stewart_core::error::quoted(&key);
            return Err(Error::Unknown(format!("unknown option '{key}'; expected one of {}", names.join(", "))));
        };
        if skip(&key, &v)? {
            continue;
        }
        options.set(field.name, given(field, &v)?)?;
    }
    Ok(())
}

fn table(specs: &[OptionSpec]) -> serde_json::Value {
    let rows: Vec<serde_json::Value> = specs
        .iter()
        .map(|s| {
            let kind = match s.field.kind {
                Kind::Choice(names) => serde_json::json!(names),
                k => serde_json::json!(k.tag()),
            };
            serde_json::json!({
                "name": s.field.name,
                "type": kind,
                "optional": s.field.optional,
                "unit": s.field.unit,
                "default": s.default,
                "doc": s.field.doc,
                "help": s.help(),
            })
        })
        .collect();
    serde_json::Value::Array(rows)
}

/// The option table of a function: "simulate" (its keywords, the TOML keys
/// and the flags of `stewart simulate`), "design", "design_search" (its
/// scalar keywords and the flags of `stewart design --search`), "identify_valve" or
/// "identify_friction" (their keywords and the flags of the commands; the
/// `_csv` forms take the same), or "live" (the keys of `simulate`'s `live`
/// dict and the flags that go with `stewart simulate --live`). Each row
/// is a dict with `name`,
/// `type` ("float", "int", "str", "bool", "float or str", or the list of the
/// names it takes), `optional` (None allowed), `unit`, `default` (as typed
/// on the command line; "none" for None), `doc` and `help` (the line of
/// `--help`).
#[pyfunction]
pub fn option_table<'py>(py: Python<'py>, function: &str) -> Result<Bound<'py, PyAny>, Error> {
    let rows = match function {
        "simulate" => table(&specs::<RunConfig>()),
        "design" => table(&specs::<DesignConfig>()),
        "design_search" => table(&specs::<SearchConfig>()),
        "identify_valve" | "identify_valve_csv" => table(&specs::<ValveFitConfig>()),
        "identify_friction" | "identify_friction_csv" => table(&specs::<FrictionFitConfig>()),
        "live" => table(&specs::<LiveConfig>()),
        other => {
            return Err(Error::argument(
                "function",
                format!(
                    "is {other:?}; expected \"simulate\", \"design\", \"design_search\", \"identify_valve\", \"identify_friction\" or \"live\""
                ),
            ));
        }
    };
    Ok(convert::json(py, &rows)?)
}
