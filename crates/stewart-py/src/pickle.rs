//! Pickling: every class is reduced to its Rust value's serialised
//! parameters (the core's serde derives, as JSON text) and rebuilt through
//! the validating constructors by the class's `_from_state`. Finite floats
//! keep their bits: JSON text is written shortest-round-trip and read with
//! correct rounding (serde_json's `float_roundtrip`). JSON has no NaN or
//! infinity, so a non-finite float (the state of a diverged step) is the
//! object `{"$f64": "NaN"}` (`"inf"`, `"-inf"`; a NaN comes back as the
//! quiet NaN, without its sign or payload): the value passes through
//! ciborium's value model, which holds every float, on its way to and from
//! the text.

use crate::errors::Error;
use ciborium::value::{Integer, Value};
use pyo3::prelude::*;
use serde::Serialize;
use serde::de::DeserializeOwned;

/// The key of the object that stands for a non-finite float.
const NON_FINITE: &str = "$f64";

/// `value` as JSON, with non-finite floats as `{"$f64": …}`.
fn to_json(value: Value) -> Result<serde_json::Value, String> {
    Ok(match value {
        Value::Null => serde_json::Value::Null,
        Value::Bool(b) => serde_json::Value::Bool(b),
        Value::Text(t) => serde_json::Value::String(t),
        Value::Integer(i) => {
            let i = i128::from(i);
            match (u64::try_from(i), i64::try_from(i)) {
                (Ok(u), _) => u.into(),
                (_, Ok(s)) => s.into(),
                _ => return Err(format!("the integer {i} does not fit 64 bits")),
            }
        }
        Value::Float(f) => match serde_json::Number::from_f64(f) {
            Some(n) => serde_json::Value::Number(n),
            None => {
                let name = if f.is_nan() {
                    "NaN"
                } else if f > 0.0 {
                    "inf"
                } else {
                    "-inf"
                };
                serde_json::json!({ NON_FINITE: name })
            }
        },
        Value::Bytes(b) => b.into_iter().map(serde_json::Value::from).collect(),
        Value::Tag(_, inner) => to_json(*inner)?,
        Value::Array(items) => items.into_iter().map(to_json).collect::<Result<_, _>>()?,
        Value::Map(entries) => {
            let mut map = serde_json::Map::new();
            for (k, v) in entries {
                let Value::Text(k) = k else { return Err(format!("a map key that is not text: {k:?}")) };
                map.insert(k, to_json(v)?);
            }
            serde_json::Value::Object(map)
        }
        other => return Err(format!("a value JSON cannot hold: {other:?}")),
    })
}

/// The value model of JSON written by [`to_json`].
fn from_json(value: serde_json::Value) -> Result<Value, String> {
    Ok(match value {
        serde_json::Value::Null => Value::Null,
        serde_json::Value::Bool(b) => Value::Bool(b),
        serde_json::Value::String(t) => Value::Text(t),
        serde_json::Value::Number(n) => match (n.as_u64(), n.as_i64(), n.as_f64()) {
            (Some(u), _, _) => Value::Integer(Integer::from(u)),
            (_, Some(i), _) => Value::Integer(Integer::from(i)),
            (_, _, Some(f)) => Value::Float(f),
            _ => return Err(format!("the number {n} is out of range")),
        },
        serde_json::Value::Array(items) => Value::Array(items.into_iter().map(from_json).collect::<Result<_, _>>()?),
        serde_json::Value::Object(map) => {
            if let (1, Some(serde_json::Value::String(name))) = (map.len(), map.get(NON_FINITE)) {
                return match name.as_str() {
                    "NaN" => Ok(Value::Float(f64::NAN)),
                    "inf" => Ok(Value::Float(f64::INFINITY)),
                    "-inf" => Ok(Value::Float(f64::NEG_INFINITY)),
                    other => Err(format!("{NON_FINITE}: {other:?} is not NaN, inf or -inf")),
                };
            }
            let entries = map.into_iter().map(|(k, v)| Ok((Value::Text(k), from_json(v)?)));
            Value::Map(entries.collect::<Result<_, String>>()?)
        }
    })
}

/// `value` as the JSON text of its parameters.
pub fn dump<T: Serialize>(class: &str, value: &T) -> Result<String, Error> {
    let failed = |e: String| Error::Failed(format!("stewart.{class} cannot be pickled: {e}"));
    let model = Value::serialized(value).map_err(|e| failed(e.to_string()))?;
    serde_json::to_string(&to_json(model).map_err(failed)?).map_err(|e| failed(e.to_string()))
}

/// The value whose parameters `state` holds, validated again.
pub fn load<T: DeserializeOwned>(class: &str, state: &str) -> Result<T, Error> {
    let refused = |e: String| {
        Error::Python(pyo3::exceptions::PyValueError::new_err(format!(
            "state: not the pickled state of a stewart.{class}: {e}"
        )))
    };
    let json: serde_json::Value = serde_json::from_str(state).map_err(|e| refused(e.to_string()))?;
    from_json(json).map_err(refused)?.deserialized().map_err(|e| refused(e.to_string()))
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

/// Whether two values have the same parameters, bit for bit (a NaN equals
/// a NaN here: a restored diverged state equals the original).
pub fn same<T: Serialize>(a: &T, b: &T) -> bool {
    match (dump("", a), dump("", b)) {
        (Ok(a), Ok(b)) => a == b,
        _ => false,
    }
}
