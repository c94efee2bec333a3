//! Values between Rust and Python: JSON documents and TOML tables to
//! dicts, lists and floats; Python values to TOML values for a change;
//! vectors and matrices to numpy arrays.

use isolator_model::C64;
use numpy::{PyArray1, PyArrayMethods};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList, PyString, PyTuple};

/// A JSON document as Python values: objects as dicts, arrays as lists,
/// numbers as int or float as the document holds them, null as None.
pub fn json<'py>(py: Python<'py>, v: &serde_json::Value) -> PyResult<Bound<'py, PyAny>> {
    use serde_json::Value;
    Ok(match v {
        Value::Null => py.None().into_bound(py),
        Value::Bool(b) => PyBool::new(py, *b).to_owned().into_any(),
        Value::Number(n) => match (n.as_i64(), n.as_u64()) {
            (Some(i), _) if !n.is_f64() => i.into_pyobject(py)?.into_any(),
            (_, Some(u)) if !n.is_f64() => u.into_pyobject(py)?.into_any(),
            _ => PyFloat::new(py, n.as_f64().unwrap_or(f64::NAN)).into_any(),
        },
        Value::String(s) => PyString::new(py, s).into_any(),
        Value::Array(a) => PyList::new(py, a.iter().map(|x| json(py, x)).collect::<PyResult<Vec<_>>>()?)?.into_any(),
        Value::Object(m) => {
            let d = PyDict::new(py);
            for (k, x) in m {
                d.set_item(k, json(py, x)?)?;
            }
            d.into_any()
        }
    })
}

/// A TOML value as Python values (a date as its TOML text).
pub fn toml<'py>(py: Python<'py>, v: &toml::Value) -> PyResult<Bound<'py, PyAny>> {
    use toml::Value;
    Ok(match v {
        Value::String(s) => PyString::new(py, s).into_any(),
        Value::Integer(i) => i.into_pyobject(py)?.into_any(),
        Value::Float(x) => PyFloat::new(py, *x).into_any(),
        Value::Boolean(b) => PyBool::new(py, *b).to_owned().into_any(),
        Value::Datetime(d) => PyString::new(py, &d.to_string()).into_any(),
        Value::Array(a) => PyList::new(py, a.iter().map(|x| toml(py, x)).collect::<PyResult<Vec<_>>>()?)?.into_any(),
        Value::Table(t) => table(py, t)?.into_any(),
    })
}

/// A TOML table as a dict.
pub fn table<'py>(py: Python<'py>, t: &toml::Table) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    for (k, x) in t {
        d.set_item(k, toml(py, x)?)?;
    }
    Ok(d)
}

/// A change's value: `None` removes the key, anything else is [`to_toml`].
pub fn change(path: &str, obj: &Bound<'_, PyAny>) -> PyResult<Option<toml_edit::Value>> {
    if obj.is_none() {
        return Ok(None);
    }
    to_toml(path, obj).map(Some)
}

/// A Python value as the TOML value a change writes (bool, int, float,
/// str, a list or tuple of them, a dict as an inline table; numpy values
/// through their `tolist()`); anything else is an error naming `path`.
pub fn to_toml(path: &str, obj: &Bound<'_, PyAny>) -> PyResult<toml_edit::Value> {
    use toml_edit::Value;
    if let Ok(b) = obj.cast::<PyBool>() {
        return Ok(Value::from(b.is_true()));
    }
    if obj.is_instance_of::<PyInt>() {
        let i: i64 = obj
            .extract()
            .map_err(|_| PyValueError::new_err(format!("{path}: the integer {obj} does not fit in TOML's 64 bits")))?;
        return Ok(Value::from(i));
    }
    if let Ok(x) = obj.cast::<PyFloat>() {
        return Ok(Value::from(x.value()));
    }
    if obj.is_instance_of::<PyString>() {
        return Ok(Value::from(obj.extract::<String>()?));
    }
    if let Ok(d) = obj.cast::<PyDict>() {
        let mut t = toml_edit::InlineTable::new();
        for (k, v) in d.iter() {
            let k: String = k
                .extract()
                .map_err(|_| PyValueError::new_err(format!("{path}: a table's keys are strings, got {k}")))?;
            let v = to_toml(&format!("{path}.{k}"), &v)?;
            t.insert(&k, v);
        }
        return Ok(Value::InlineTable(t));
    }
    if obj.is_instance_of::<PyList>() || obj.is_instance_of::<PyTuple>() {
        let mut a = toml_edit::Array::new();
        for (i, v) in obj.try_iter()?.enumerate() {
            a.push(to_toml(&format!("{path}[{i}]"), &v?)?);
        }
        return Ok(Value::Array(a));
    }
    if obj.hasattr("tolist")? {
        let plain = obj.call_method0("tolist")?;
        if plain.as_ptr() != obj.as_ptr() {
            return to_toml(path, &plain);
        }
    }
    Err(PyValueError::new_err(format!(
        "{path}: a {} cannot be written in TOML (numbers, strings, booleans, lists and dicts can)",
        obj.get_type().name()?
    )))
}

/// `v` as a 1-D numpy array.
pub fn array1<'py, T: numpy::Element>(py: Python<'py>, v: Vec<T>) -> Bound<'py, PyArray1<T>> {
    PyArray1::from_vec(py, v)
}

/// `v` (row-major, `shape`'s product long) as a numpy array of `shape`.
pub fn array<'py, T: numpy::Element>(py: Python<'py>, v: Vec<T>, shape: &[usize]) -> PyResult<Bound<'py, PyAny>> {
    Ok(PyArray1::from_vec(py, v).reshape(shape)?.into_any())
}

/// Six complex amplitudes.
pub fn complex6<'py>(py: Python<'py>, v: &nalgebra::Vector6<C64>) -> Bound<'py, PyArray1<C64>> {
    PyArray1::from_vec(py, v.iter().copied().collect())
}
