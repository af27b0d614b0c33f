//! Pickling: every class is reduced to its Rust value's serialised
//! parameters (the core's serde derives, as JSON text) and rebuilt through
//! the validating constructors by the class's `_from_state`. Floats keep
//! their bits: JSON text is written shortest-round-trip and read with
//! correct rounding (serde_json's `float_roundtrip`).

use crate::errors::Error;
use pyo3::prelude::*;
use serde::Serialize;
use serde::de::DeserializeOwned;

/// `value` as the JSON text of its parameters.
pub fn dump<T: Serialize>(class: &str, value: &T) -> Result<String, Error> {
    serde_json::to_string(value).map_err(|e| Error::Failed(format!("stewart.{class} cannot be pickled: {e}")))
}

/// The value whose parameters `state` holds, validated again.
pub fn load<T: DeserializeOwned>(class: &str, state: &str) -> Result<T, Error> {
    serde_json::from_str(state).map_err(|e| {
        Error::Python(pyo3::exceptions::PyValueError::new_err(format!(
            "state: not the pickled state of a stewart.{class}: {e}"
        )))
    })
}

/// `(type(obj)._from_state, (state,))`, the `__reduce__` of every class
/// (the class method pickles by reference to its class).
pub fn reduce<'py, T: Serialize>(
    obj: &Bound<'py, PyAny>,
    class: &str,
    value: &T,
) -> PyResult<(Bound<'py, PyAny>, (String,))> {
    Ok((obj.get_type().getattr("_from_state")?, (dump(class, value)?,)))
}

/// Whether two values have the same parameters, bit for bit.
pub fn same<T: Serialize>(a: &T, b: &T) -> bool {
    match (serde_json::to_string(a), serde_json::to_string(b)) {
        (Ok(a), Ok(b)) => a == b,
        _ => false,
    }
}
