//! Conversions at the border: Python numbers, sequences and numpy arrays
//! to the core's types, Python values to TOML values (the scenario's
//! keys), JSON-shaped Rust values to Python objects, columns to numpy and
//! pandas. Every message names the argument (`what`) and the shape or
//! type it needs.

use crate::errors::from_config;
use dualctl_core::math::{Pose, Wheels};
use dualctl_core::RefSample;
use dualctl_study::ConfigError as StudyConfigError;
use numpy::{PyArray1, PyArrayDescrMethods, PyArrayMethods, PyUntypedArray, PyUntypedArrayMethods};
use pyo3::exceptions::{PyImportError, PyRuntimeError, PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList, PyString, PyTuple};

/// A name of an option enum (case-insensitive), as the CLI parses it.
pub(crate) fn named<T: std::str::FromStr<Err = dualctl_sim::names::UnknownName>>(
    s: &str,
) -> PyResult<T> {
    s.parse()
        .map_err(|e: dualctl_sim::names::UnknownName| PyValueError::new_err(e.to_string()))
}

/// The name of `obj`'s type, for a message.
fn type_name(obj: &Bound<'_, PyAny>) -> String {
    obj.get_type()
        .name()
        .map(|s| s.to_string())
        .unwrap_or_else(|_| "?".into())
}

/// A TypeError unless `a` holds real numbers (float, int, uint or bool).
fn real_dtype(a: &Bound<'_, PyUntypedArray>, what: &str) -> PyResult<()> {
    if matches!(a.dtype().kind(), b'f' | b'i' | b'u' | b'b') {
        Ok(())
    } else {
        Err(PyTypeError::new_err(format!(
            "{what}: expected real numbers, got an array of dtype {}",
            a.dtype()
        )))
    }
}

/// A TypeError if `obj` is a str (a sequence, but not of numbers).
fn not_str(obj: &Bound<'_, PyAny>, want: &str, what: &str) -> PyResult<()> {
    if obj.is_instance_of::<PyString>() {
        Err(PyTypeError::new_err(format!(
            "{what}: expected {want} real numbers, got a str"
        )))
    } else {
        Ok(())
    }
}

/// `n` real numbers from a numpy array or a sequence; `what` names them.
fn reals(obj: &Bound<'_, PyAny>, n: usize, what: &str) -> PyResult<[f64; 3]> {
    let mut out = [0.0; 3];
    if let Ok(a) = obj.cast::<PyArray1<f64>>() {
        let a = if a.readonly().as_slice().is_ok() {
            a.clone()
        } else {
            // A strided view (a[::2]), a reversed or a misaligned array:
            // read through a fresh (contiguous, aligned) copy.
            let kw = PyDict::new(obj.py());
            kw.set_item("copy", true)?;
            kw.set_item("order", "C")?;
            obj.py()
                .import("numpy")?
                .getattr("array")?
                .call((obj, "float64"), Some(&kw))?
                .cast_into::<PyArray1<f64>>()?
        };
        let ro = a.readonly();
        let s = ro
            .as_slice()
            .map_err(|e| PyValueError::new_err(format!("{what}: {e}")))?;
        return fill(&mut out, s, n, what);
    }
    if let Ok(a) = obj.cast::<PyUntypedArray>() {
        real_dtype(a, what)?;
        if a.shape() != [n] {
            return Err(shape_error(what, &format!("({n},)"), a.shape()));
        }
        let f = obj.call_method1("astype", ("float64",))?;
        return reals(&f, n, what);
    }
    not_str(obj, &n.to_string(), what)?;
    let v: Vec<f64> = obj.extract().map_err(|_| {
        PyTypeError::new_err(format!(
            "{what}: expected {n} real numbers, got {}",
            type_name(obj)
        ))
    })?;
    if v.len() != n {
        return Err(shape_error(what, &format!("({n},)"), &[v.len()]));
    }
    out[..n].copy_from_slice(&v);
    Ok(out)
}

/// The one wording of a wrong shape or length, for arrays and lists alike
/// (a list of 3 numbers has shape `(3,)`): `pose: expected shape (3,), got
/// shape (2,)`.
pub(crate) fn shape_error(what: &str, expected: &str, got: &[usize]) -> PyErr {
    PyValueError::new_err(format!(
        "{what}: expected shape {expected}, got shape {}",
        shape_text(got)
    ))
}

/// A shape as Python writes it: `(3,)`, `(2, 5)`.
fn shape_text(shape: &[usize]) -> String {
    match shape {
        [n] => format!("({n},)"),
        _ => format!(
            "({})",
            shape
                .iter()
                .map(ToString::to_string)
                .collect::<Vec<_>>()
                .join(", ")
        ),
    }
}

/// `s` (shape (n,)) into `out`, or a ValueError naming the shape.
fn fill(out: &mut [f64; 3], s: &[f64], n: usize, what: &str) -> PyResult<[f64; 3]> {
    if s.len() != n {
        return Err(shape_error(what, &format!("({n},)"), &[s.len()]));
    }
    out[..n].copy_from_slice(s);
    Ok(*out)
}

/// A pair (right, left) of wheel values.
pub(crate) fn wheels(obj: &Bound<'_, PyAny>, what: &str) -> PyResult<Wheels> {
    let v = reals(obj, 2, what)?;
    Ok(Wheels::new(v[0], v[1]))
}

/// `wheels` of an optional argument, zero when left out.
pub(crate) fn wheels_or_zero(obj: Option<&Bound<'_, PyAny>>, what: &str) -> PyResult<Wheels> {
    Ok(obj
        .map(|o| wheels(o, what))
        .transpose()?
        .unwrap_or_else(Wheels::zeros))
}

/// A pose (x m, y m, phi rad).
pub(crate) fn pose(obj: &Bound<'_, PyAny>, what: &str) -> PyResult<Pose> {
    let v = reals(obj, 3, what)?;
    Ok(Pose::new(v[0], v[1], v[2]))
}

/// A finite number, or a `ValueError` naming it and its range.
pub(crate) fn finite(v: f64, what: &str, allowed: &str) -> PyResult<f64> {
    if v.is_finite() {
        Ok(v)
    } else {
        Err(PyValueError::new_err(format!(
            "{what} = {v}: must be {allowed}"
        )))
    }
}

/// A reference sample as a row: [x_r m, y_r m, phi_r rad, v_r m/s,
/// omega_r rad/s].
pub(crate) fn reference_row(r: &RefSample) -> [f64; 5] {
    [r.pose[0], r.pose[1], r.pose[2], r.v, r.omega]
}

/// The row [`reference_row`] writes, read back.
fn reference_of(v: &[f64]) -> RefSample {
    RefSample {
        pose: Pose::new(v[0], v[1], v[2]),
        v: v[3],
        omega: v[4],
    }
}

/// `reference=` of `Controller.step`: shape (2, 5), rows t and t + T.
pub(crate) fn reference_rows(r: &Bound<'_, PyAny>) -> PyResult<(RefSample, RefSample)> {
    let flat = r.call_method0("__iter__").ok().and_then(|_| {
        let rows: Option<Vec<Bound<'_, PyAny>>> = r.extract().ok();
        rows
    });
    let rows = flat.ok_or_else(|| {
        PyTypeError::new_err("reference: expected shape (2, 5): rows t and t + T, columns x_r, y_r, phi_r, v_r, omega_r")
    })?;
    if rows.len() != 2 {
        // The rows' own length, if they all have one and the same.
        let lens: Vec<usize> = rows.iter().filter_map(|r| r.len().ok()).collect();
        let got = match lens.first() {
            Some(&w) if lens.len() == rows.len() && lens.iter().all(|&l| l == w) => {
                vec![rows.len(), w]
            }
            _ => vec![rows.len()],
        };
        return Err(shape_error("reference", "(2, 5)", &got));
    }
    let row = |o: &Bound<'_, PyAny>| vector(o, 5, "reference row").map(|v| reference_of(&v));
    Ok((row(&rows[0])?, row(&rows[1])?))
}

/// `n` real numbers (any length check included).
pub(crate) fn vector(obj: &Bound<'_, PyAny>, n: usize, what: &str) -> PyResult<Vec<f64>> {
    numbers(obj, Some(n), what)
}

/// Real numbers from a 1-D array of any layout and real dtype, a list or
/// a tuple; `n`: the length required, if any. A wrong dtype or type is a
/// TypeError, a wrong shape or length a ValueError, each naming `what`.
pub(crate) fn numbers(obj: &Bound<'_, PyAny>, n: Option<usize>, what: &str) -> PyResult<Vec<f64>> {
    let want = n.map_or_else(|| "n".to_string(), |n| n.to_string());
    if let Ok(a) = obj.cast::<PyUntypedArray>() {
        real_dtype(a, what)?;
        if a.ndim() != 1 || n.is_some_and(|n| a.shape() != [n]) {
            return Err(shape_error(what, &format!("({want},)"), a.shape()));
        }
        // tolist() reads any strides; astype converts any real dtype.
        return obj
            .call_method1("astype", ("float64",))?
            .call_method0("tolist")?
            .extract();
    }
    not_str(obj, &want, what)?;
    let v: Vec<f64> = obj
        .extract()
        .map_err(|_| PyTypeError::new_err(format!("{what}: expected {want} real numbers")))?;
    if let Some(n) = n.filter(|n| v.len() != *n) {
        return Err(shape_error(what, &format!("({n},)"), &[v.len()]));
    }
    Ok(v)
}

/// An `n x n` matrix, returned column-major.
pub(crate) fn matrix(obj: &Bound<'_, PyAny>, n: usize, what: &str) -> PyResult<Vec<f64>> {
    let np = obj.py().import("numpy")?;
    let a = np.call_method1("asarray", (obj, "float64")).map_err(|_| {
        PyTypeError::new_err(format!(
            "{what}: expected an {n} x {n} array of real numbers"
        ))
    })?;
    let shape: Vec<usize> = a.getattr("shape")?.extract()?;
    if shape != [n, n] {
        return Err(shape_error(what, &format!("({n}, {n})"), &shape));
    }
    // Fortran order is column-major.
    a.call_method1("flatten", ("F",))?
        .call_method0("tolist")?
        .extract()
}

/// A Python value as a TOML value (dict, list, bool, int, float, str);
/// `key` names it in an error.
pub(crate) fn to_toml(obj: &Bound<'_, PyAny>, key: &str) -> PyResult<toml::Value> {
    if obj.is_instance_of::<PyBool>() {
        return Ok(toml::Value::Boolean(obj.extract()?));
    }
    if obj.is_instance_of::<PyInt>() {
        if let Ok(i) = obj.extract::<i64>() {
            return Ok(toml::Value::Integer(i));
        }
        // No TOML integer (above i64::MAX, or beyond 64 bits either way):
        // the key's own range, as the study layer states it for any
        // integer above i64::MAX (a seed's is 2^63 - 1).
        let u = obj.extract::<u64>().unwrap_or(u64::MAX);
        return dualctl_study::config::integer_value(key, u).map_err(|e| {
            from_config(StudyConfigError {
                value: obj.to_string(),
                ..e
            })
        });
    }
    if obj.is_instance_of::<PyFloat>() {
        return Ok(toml::Value::Float(obj.extract()?));
    }
    if let Ok(s) = obj.cast::<PyString>() {
        return Ok(toml::Value::String(s.extract::<String>()?));
    }
    if let Ok(d) = obj.cast::<PyDict>() {
        let mut t = toml::map::Map::new();
        for (k, v) in d.iter() {
            let k: String = k
                .extract()
                .map_err(|_| PyTypeError::new_err(format!("{key}: keys must be str")))?;
            let sub = if key.is_empty() {
                k.clone()
            } else {
                format!("{key}.{k}")
            };
            t.insert(k, to_toml(&v, &sub)?);
        }
        return Ok(toml::Value::Table(t));
    }
    if let Ok(a) = obj.cast::<PyUntypedArray>() {
        let l = a.call_method0("tolist")?;
        return to_toml(&l, key);
    }
    if obj.is_instance_of::<PyList>() || obj.is_instance_of::<PyTuple>() {
        let items: Vec<Bound<'_, PyAny>> = obj.extract()?;
        return items
            .iter()
            .enumerate()
            .map(|(i, v)| to_toml(v, &format!("{key}[{i}]")))
            .collect::<PyResult<Vec<_>>>()
            .map(toml::Value::Array);
    }
    // numpy integer scalars (np.int64(5)) are integers, as an int is.
    if obj.hasattr("__index__")? {
        if let Ok(i) = obj.extract::<i64>() {
            return Ok(toml::Value::Integer(i));
        }
    }
    // numpy float scalars and other numbers.
    if let Ok(f) = obj.extract::<f64>() {
        return Ok(toml::Value::Float(f));
    }
    Err(PyTypeError::new_err(format!(
        "{key}: a {} is not a scenario value (bool, int, float, str, list or dict)",
        type_name(obj)
    )))
}

/// A JSON value as a Python object (via `json.loads`, exact for floats).
pub(crate) fn json_to_py<'py>(
    py: Python<'py>,
    v: &impl serde::Serialize,
) -> PyResult<Bound<'py, PyAny>> {
    let text = serde_json::to_string(v).map_err(|e| PyRuntimeError::new_err(e.to_string()))?;
    py.import("json")?.call_method1("loads", (text,))
}

/// `names` as a numpy str array.
pub(crate) fn str_array<'py>(py: Python<'py>, names: &[&str]) -> PyResult<Bound<'py, PyAny>> {
    py.import("numpy")?
        .call_method1("array", (PyList::new(py, names)?, "U"))
}

/// `columns` as a pandas DataFrame (pandas imported only here: it is the
/// `pandas` extra, not a dependency of the core install).
pub(crate) fn data_frame<'py>(
    py: Python<'py>,
    columns: &Py<PyDict>,
) -> PyResult<Bound<'py, PyAny>> {
    let pandas = py.import("pandas").map_err(|e| {
        if e.is_instance_of::<PyImportError>(py) {
            let err = PyImportError::new_err(
                "to_pandas() needs pandas, which dualctl does not install by default: \
                 pip install 'dualctl[pandas]' (or pip install pandas); the columns are \
                 numpy arrays without it",
            );
            err.set_cause(py, Some(e));
            err
        } else {
            e
        }
    })?;
    pandas.call_method1("DataFrame", (columns.bind(py).copy()?,))
}

/// An optional number as Python shows it (`None` or the number).
pub(crate) fn py_opt(v: Option<f64>) -> String {
    v.map_or_else(|| "None".into(), |x| x.to_string())
}
