//! Numpy in, numpy out: the one module where arrays cross the boundary.
//!
//! Inputs are taken as any array-like (numpy array of any real dtype, list,
//! tuple) and read as float64 with numpy's `asarray` rules; complex,
//! boolean and date values are a `TypeError`, a wrong shape is a
//! `ValueError`, each naming the argument. Outputs are
//! new, C-ordered float64 arrays that the caller owns. Serialised results
//! (`serde_json` values) become plain Python objects through [`json`].

use crate::errors::Error;
use numpy::ndarray::{Array1, Array2, Array3};
use numpy::{
    AllowTypeChange, IntoPyArray, PyArray1, PyArray2, PyArray3, PyArrayDescrMethods, PyArrayLikeDyn, PyUntypedArray,
    PyUntypedArrayMethods,
};
use pyo3::exceptions::{PyException, PyOverflowError, PyTypeError};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyBytes, PyInt, PyString};
use stewart_core::math::{Mat3, Mat6, Vec3, Vec6};

/// What a Python value is, for messages: `None`, or its type's name.
pub fn kind_of(obj: &Bound<'_, PyAny>) -> String {
    if obj.is_none() {
        return "None".into();
    }
    obj.get_type().name().map(|n| n.to_string()).unwrap_or_default()
}

/// Whether `obj` is a bool (Python's or numpy's), which is not taken as a number.
fn is_bool(obj: &Bound<'_, PyAny>) -> bool {
    obj.is_instance_of::<PyBool>() || kind_of(obj) == "bool"
}

/// A number argument: an int or a float, or any object with `__float__`
/// (numpy scalars). Reading it never fails; [`Real::get`] refuses None, a
/// bool, text and other objects as a TypeError naming the argument
/// ("dt: expected a number, got None"), which pyo3's own conversion cannot.
#[derive(Clone, Debug, PartialEq)]
pub struct Real(Result<f64, String>);

impl Real {
    /// A default value.
    pub const fn of(v: f64) -> Self {
        Self(Ok(v))
    }

    /// The number, or the TypeError naming the argument `name`.
    pub fn get(self, name: &'static str) -> Result<f64, Error> {
        self.read(name, "")
    }

    /// An argument that may be None: None stays None, and the TypeError
    /// says that None is accepted too.
    pub fn optional(v: Option<Self>, name: &'static str) -> Result<Option<f64>, Error> {
        v.map(|r| r.read(name, " or None")).transpose()
    }

    fn read(self, name: &'static str, or_none: &str) -> Result<f64, Error> {
        self.0.map_err(|got| Error::ArgumentType { name, message: format!("expected a number{or_none}, got {got}") })
    }
}

impl<'a, 'py> FromPyObject<'a, 'py> for Real {
    type Error = PyErr;

    fn extract(obj: Borrowed<'a, 'py, PyAny>) -> PyResult<Self> {
        let obj = obj.to_owned();
        let text = obj.is_instance_of::<PyString>() || obj.is_instance_of::<PyBytes>();
        if text || is_bool(&obj) {
            return Ok(Self(Err(kind_of(&obj))));
        }
        Ok(Self(obj.extract::<f64>().map_err(|_| kind_of(&obj))))
    }
}

/// An integer argument: a Python int or any object with `__index__` (numpy
/// integers). Like [`Real`], reading it never fails; [`Whole::get`] refuses
/// other types as a TypeError and values outside its range as a ValueError,
/// both naming the argument.
#[derive(Clone, Debug, PartialEq)]
pub struct Whole(Result<i128, WrongInt>);

#[derive(Clone, Debug, PartialEq)]
enum WrongInt {
    /// not an integer: what it is
    Type(String),
    /// an integer beyond ±2¹²⁷
    Huge,
}

impl Whole {
    /// A default value.
    pub const fn of(v: i128) -> Self {
        Self(Ok(v))
    }

    /// The integer if it is in `[min, max]`, or the error naming `name`.
    pub fn get<T: TryFrom<i128> + Into<i128> + Copy>(self, name: &'static str, min: T, max: T) -> Result<T, Error> {
        self.read(name, min, max, "")
    }

    /// [`Whole::get`] of an argument that may be None: None stays None, and
    /// the TypeError says that None is accepted too.
    pub fn optional<T: TryFrom<i128> + Into<i128> + Copy>(
        v: Option<Self>,
        name: &'static str,
        min: T,
        max: T,
    ) -> Result<Option<T>, Error> {
        v.map(|w| w.read(name, min, max, " or None")).transpose()
    }

    fn read<T: TryFrom<i128> + Into<i128> + Copy>(
        self,
        name: &'static str,
        min: T,
        max: T,
        or_none: &str,
    ) -> Result<T, Error> {
        let (lo, hi) = (min.into(), max.into());
        let range = || format!("must be an integer in [{lo}, {hi}]");
        match self.0 {
            Ok(v) if (lo..=hi).contains(&v) => T::try_from(v).map_err(|_| Error::argument(name, range())),
            Ok(v) => Err(Error::argument(name, format!("is {v}; {}", range()))),
            Err(WrongInt::Huge) => Err(Error::argument(name, format!("is beyond ±2**127; {}", range()))),
            Err(WrongInt::Type(got)) => {
                Err(Error::ArgumentType { name, message: format!("expected an integer{or_none}, got {got}") })
            }
        }
    }
}

impl<'a, 'py> FromPyObject<'a, 'py> for Whole {
    type Error = PyErr;

    fn extract(obj: Borrowed<'a, 'py, PyAny>) -> PyResult<Self> {
        let obj = obj.to_owned();
        let integer = !is_bool(&obj) && (obj.is_instance_of::<PyInt>() || obj.hasattr("__index__")?);
        if !integer {
            return Ok(Self(Err(WrongInt::Type(kind_of(&obj)))));
        }
        Ok(Self(match obj.extract::<i128>() {
            Ok(v) => Ok(v),
            Err(e) if e.is_instance_of::<PyOverflowError>(obj.py()) => Err(WrongInt::Huge),
            Err(_) => Err(WrongInt::Type(kind_of(&obj))),
        }))
    }
}

/// `obj` as a float64 array, with its shape; None is a TypeError.
fn read<'py>(name: &'static str, obj: &Bound<'py, PyAny>) -> Result<PyArrayLikeDyn<'py, f64, AllowTypeChange>, Error> {
    if obj.is_none() {
        return Err(Error::ArgumentType { name, message: "expected an array of numbers, got None".into() });
    }
    refuse_non_real(name, obj)?;
    obj.extract::<PyArrayLikeDyn<'py, f64, AllowTypeChange>>().map_err(|e| {
        let message = format!("cannot be read as an array of floats ({e})");
        if e.is_instance_of::<PyTypeError>(obj.py()) {
            Error::ArgumentType { name, message }
        } else {
            Error::argument(name, message)
        }
    })
}

/// A TypeError for values numpy would turn into floats by dropping or
/// reinterpreting them: complex numbers (the imaginary part, with only a
/// warning), booleans (as bool scalars are refused), dates and durations.
/// Text is left to numpy's parsing, as is what numpy cannot read at all.
/// A numpy array's kind is read from its descriptor, without running any
/// Python; anything else is looked at as `numpy.asarray` reads it. An
/// error numpy raises there is left to the conversion, but a
/// KeyboardInterrupt (any error that is not an `Exception`) is passed on:
/// a Ctrl-C must never be lost in a check.
fn refuse_non_real(name: &'static str, obj: &Bound<'_, PyAny>) -> Result<(), Error> {
    let descr = match obj.cast::<PyUntypedArray>() {
        Ok(array) => array.dtype(),
        Err(_) => {
            let read = obj.py().import("numpy").and_then(|np| np.call_method1("asarray", (obj,)));
            match read {
                Ok(array) => match array.cast::<PyUntypedArray>() {
                    Ok(array) => array.dtype(),
                    Err(_) => return Ok(()),
                },
                Err(e) if e.is_instance_of::<PyException>(obj.py()) => return Ok(()),
                Err(e) => return Err(Error::Python(e)),
            }
        }
    };
    if !matches!(descr.kind(), b'c' | b'b' | b'M' | b'm') {
        return Ok(());
    }
    let what = descr.str().map(|s| s.to_string()).unwrap_or_else(|_| (descr.kind() as char).to_string());
    Err(Error::ArgumentType { name, message: format!("expected real numbers, got values of dtype {what}") })
}

fn shape_text(shape: &[usize]) -> String {
    match shape {
        [n] => format!("({n},)"),
        _ => format!("({})", shape.iter().map(|n| n.to_string()).collect::<Vec<_>>().join(", ")),
    }
}

/// A vector of exactly `N` floats, shape `(N,)`.
pub fn vector<const N: usize>(name: &'static str, obj: &Bound<'_, PyAny>) -> Result<[f64; N], Error> {
    let array = read(name, obj)?;
    let view = array.as_array();
    if view.shape() != [N] {
        return Err(Error::argument(name, format!("expected shape ({N},), got {}", shape_text(view.shape()))));
    }
    let mut out = [0.0; N];
    for (o, v) in out.iter_mut().zip(view.iter()) {
        *o = *v;
    }
    Ok(out)
}

/// Like [`vector`], and every element finite.
pub fn finite_vector<const N: usize>(name: &'static str, obj: &Bound<'_, PyAny>) -> Result<[f64; N], Error> {
    let v = vector::<N>(name, obj)?;
    require_finite(name, &v)?;
    Ok(v)
}

/// Reject NaN and infinities.
pub fn require_finite(name: &'static str, values: &[f64]) -> Result<(), Error> {
    match values.iter().position(|v| !v.is_finite()) {
        Some(k) => Err(Error::argument(name, format!("element {k} is {}; values must be finite", values[k]))),
        None => Ok(()),
    }
}

/// A `(rows, N)` array as rows; `rows = Some(m)` also fixes the row count.
pub fn rows<const N: usize>(
    name: &'static str,
    obj: &Bound<'_, PyAny>,
    rows: Option<usize>,
) -> Result<Vec<[f64; N]>, Error> {
    let array = read(name, obj)?;
    let view = array.as_array();
    let shape = view.shape();
    let ok = shape.len() == 2 && shape[1] == N && rows.is_none_or(|m| shape[0] == m);
    if !ok {
        let want = match rows {
            Some(m) => format!("({m}, {N})"),
            None => format!("(N, {N})"),
        };
        return Err(Error::argument(name, format!("expected shape {want}, got {}", shape_text(shape))));
    }
    Ok(view
        .outer_iter()
        .map(|row| {
            let mut out = [0.0; N];
            for (o, v) in out.iter_mut().zip(row.iter()) {
                *o = *v;
            }
            out
        })
        .collect())
}

/// Six points, shape `(6, 3)`.
pub fn points6(name: &'static str, obj: &Bound<'_, PyAny>) -> Result<[Vec3; 6], Error> {
    let r = rows::<3>(name, obj, Some(6))?;
    Ok(std::array::from_fn(|i| Vec3::from(r[i])))
}

/// A new `(n,)` array.
pub fn array1<'py>(py: Python<'py>, values: &[f64]) -> Bound<'py, PyArray1<f64>> {
    PyArray1::from_slice(py, values)
}

/// A new `(rows, cols)` C-ordered array from a row-major buffer.
pub fn array2<'py>(py: Python<'py>, rows: usize, cols: usize, row_major: Vec<f64>) -> Bound<'py, PyArray2<f64>> {
    debug_assert_eq!(row_major.len(), rows * cols);
    Array2::from_shape_vec((rows, cols), row_major).expect("buffer sized rows * cols").into_pyarray(py)
}

/// A `(3, 3)` array.
pub fn mat3<'py>(py: Python<'py>, m: &Mat3) -> Bound<'py, PyArray2<f64>> {
    array2(py, 3, 3, (0..9).map(|k| m[(k / 3, k % 3)]).collect())
}

/// A `(6, 6)` array.
pub fn mat6<'py>(py: Python<'py>, m: &Mat6) -> Bound<'py, PyArray2<f64>> {
    array2(py, 6, 6, (0..36).map(|k| m[(k / 6, k % 6)]).collect())
}

/// Six points as a `(6, 3)` array.
pub fn points6_array<'py>(py: Python<'py>, points: &[Vec3; 6]) -> Bound<'py, PyArray2<f64>> {
    array2(py, 6, 3, points.iter().flat_map(|p| [p.x, p.y, p.z]).collect())
}

/// A new `(n,)` bool array.
pub fn bools<'py>(py: Python<'py>, values: Vec<bool>) -> Bound<'py, PyArray1<bool>> {
    Array1::from_vec(values).into_pyarray(py)
}

/// A new `(rows, cols)` bool array from a row-major buffer.
pub fn bools2<'py>(py: Python<'py>, rows: usize, cols: usize, row_major: Vec<bool>) -> Bound<'py, PyArray2<bool>> {
    debug_assert_eq!(row_major.len(), rows * cols);
    Array2::from_shape_vec((rows, cols), row_major).expect("buffer sized rows * cols").into_pyarray(py)
}

/// A serialised value as Python objects (dict, list, str, float, int,
/// bool, None), through Python's `json` module.
pub fn json<'py>(py: Python<'py>, v: &serde_json::Value) -> PyResult<Bound<'py, PyAny>> {
    let text = serde_json::to_string(v).map_err(|e| Error::Internal(e.to_string()))?;
    py.import("json")?.call_method1("loads", (text,))
}

/// Six pairs, shape `(6, 2)` (e.g. cap and rod chamber pressures per leg).
pub fn pairs6(name: &'static str, obj: &Bound<'_, PyAny>) -> Result<[[f64; 2]; 6], Error> {
    let r = rows::<2>(name, obj, Some(6))?;
    require_finite(name, r.as_flattened())?;
    Ok(std::array::from_fn(|i| r[i]))
}

/// Six pairs as a `(6, 2)` array.
pub fn pairs6_array<'py>(py: Python<'py>, pairs: &[[f64; 2]; 6]) -> Bound<'py, PyArray2<f64>> {
    array2(py, 6, 2, pairs.as_flattened().to_vec())
}

/// A new `(rows, a, b)` C-ordered array from a row-major buffer.
pub fn array3<'py>(py: Python<'py>, rows: usize, a: usize, b: usize, row_major: Vec<f64>) -> Bound<'py, PyArray3<f64>> {
    debug_assert_eq!(row_major.len(), rows * a * b);
    Array3::from_shape_vec((rows, a, b), row_major).expect("buffer sized rows * a * b").into_pyarray(py)
}

/// A `(6,)` array of a `Vec6`.
pub fn vec6<'py>(py: Python<'py>, v: &Vec6) -> Bound<'py, PyArray1<f64>> {
    array1(py, v.as_slice())
}

/// A `(3,)` array of a `Vec3`.
pub fn vec3<'py>(py: Python<'py>, v: &Vec3) -> Bound<'py, PyArray1<f64>> {
    array1(py, v.as_slice())
}

/// A 1-D array of any length, shape `(N,)`, every element finite.
pub fn floats(name: &'static str, obj: &Bound<'_, PyAny>) -> Result<Vec<f64>, Error> {
    let array = read(name, obj)?;
    let view = array.as_array();
    if view.ndim() != 1 {
        return Err(Error::argument(name, format!("expected shape (N,), got {}", shape_text(view.shape()))));
    }
    let v: Vec<f64> = view.iter().copied().collect();
    require_finite(name, &v)?;
    Ok(v)
}
