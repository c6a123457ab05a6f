//! numpy arrays in and out: one copy in (any memory order, float32 and integers converted
//! where lossless), none out (a Rust vector becomes the array's buffer), and the tools' CSV
//! rows as Python dicts.

use ndarray::Array2;
use numpy::{IntoPyArray, PyArray2, PyReadonlyArray2, PyUntypedArrayMethods};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use serde_json::Value;

/// `obj` as a numpy array (array-likes such as nested lists are converted by numpy).
fn as_ndarray<'py>(py: Python<'py>, obj: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyAny>> {
    py.import("numpy")?.call_method1("asarray", (obj,))
}

/// Refuse an array that is not 2-D, naming the argument and what it got.
fn require_2d(arr: &Bound<'_, PyAny>, name: &str) -> PyResult<(usize, usize)> {
    let shape: Vec<usize> = arr.getattr("shape")?.extract()?;
    match shape[..] {
        [ny, nx] => Ok((ny, nx)),
        _ => Err(PyTypeError::new_err(format!(
            "{name} must be a 2-D array of shape (ny, nx), got {}-D, shape {shape:?}",
            shape.len()
        ))),
    }
}

/// A view's values in C order: a slice copy where the array is C-contiguous (`as_slice` alone
/// would also take a Fortran-ordered buffer, in its memory order), else its elements in
/// logical order.
fn c_order<T: Copy + numpy::Element>(
    a: &PyReadonlyArray2<'_, T>,
    map: impl Fn(T) -> f64,
) -> Vec<f64> {
    match a.as_slice() {
        Ok(s) if a.is_c_contiguous() => s.iter().map(|v| map(*v)).collect(),
        _ => a.as_array().iter().map(|v| map(*v)).collect(),
    }
}

/// A 2-D field (heights, pressures) as float64 in C order, shape (ny, nx): float64 and float32
/// arrays in any memory order and byte order, float16 and integers whose values float64 holds
/// exactly. Anything else (bool, complex, object, float128, a 1-D or 3-D array) is a TypeError.
pub(crate) fn field_2d(
    py: Python<'_>,
    obj: &Bound<'_, PyAny>,
    name: &str,
) -> PyResult<Array2<f64>> {
    let arr = as_ndarray(py, obj)?;
    let (ny, nx) = require_2d(&arr, name)?;
    let values = if let Ok(a) = arr.extract::<PyReadonlyArray2<f64>>() {
        c_order(&a, |v| v)
    } else if let Ok(a) = arr.extract::<PyReadonlyArray2<f32>>() {
        c_order(&a, f64::from)
    } else {
        let dtype = arr.getattr("dtype")?;
        let kind: String = dtype.getattr("kind")?.extract()?;
        let size: usize = dtype.getattr("itemsize")?.extract()?;
        let lossless = match kind.as_str() {
            "f" => size <= 8,
            "i" | "u" if size < 8 => true,
            // 64-bit integers beyond 2⁵³ are not doubles.
            "i" | "u" => {
                let big = arr.call_method0("__abs__")?.call_method0("max")?;
                arr.getattr("size")?.extract::<usize>()? == 0 || big.le(1u64 << 53)?
            }
            _ => false,
        };
        if !lossless {
            return Err(PyTypeError::new_err(format!(
                "{name} must be a float64 array (float32, float16 and integers up to 2**53 are converted), got dtype {}",
                dtype.str()?
            )));
        }
        let converted = arr.call_method1("astype", ("float64",))?;
        c_order(&converted.extract::<PyReadonlyArray2<f64>>()?, |v| v)
    };
    Ok(Array2::from_shape_vec((ny, nx), values).expect("the shape of the array's own values"))
}

/// Cluster labels as uint32 in C order: uint32 arrays as they are, other integer arrays whose
/// values lie in 0 ..= 2³² − 1 converted; anything else is a TypeError.
pub(crate) fn labels_2d(
    py: Python<'_>,
    obj: &Bound<'_, PyAny>,
    name: &str,
) -> PyResult<Array2<u32>> {
    let arr = as_ndarray(py, obj)?;
    let (ny, nx) = require_2d(&arr, name)?;
    let arr = if arr.extract::<PyReadonlyArray2<u32>>().is_ok() {
        arr
    } else {
        let dtype = arr.getattr("dtype")?;
        let kind: String = dtype.getattr("kind")?.extract()?;
        if kind != "i" && kind != "u" {
            return Err(PyTypeError::new_err(format!(
                "{name} must be an array of uint32 labels (hk-label's, gfmd.label's), got dtype {}",
                dtype.str()?
            )));
        }
        if arr.getattr("size")?.extract::<usize>()? > 0
            && (arr.call_method0("min")?.lt(0)? || arr.call_method0("max")?.gt(u32::MAX)?)
        {
            return Err(PyValueError::new_err(format!(
                "{name}: labels must lie in 0 ..= {}",
                u32::MAX
            )));
        }
        arr.call_method1("astype", ("uint32",))?
    };
    let a = arr.extract::<PyReadonlyArray2<u32>>()?;
    let values: Vec<u32> = match a.as_slice() {
        Ok(s) if a.is_c_contiguous() => s.to_vec(),
        _ => a.as_array().iter().copied().collect(),
    };
    Ok(Array2::from_shape_vec((ny, nx), values).expect("the shape of the array's own values"))
}

/// A float64 array of shape (ny, nx) that takes over `values` (no copy).
pub(crate) fn to_numpy(
    py: Python<'_>,
    values: Vec<f64>,
    shape: (usize, usize),
) -> Py<PyArray2<f64>> {
    Array2::from_shape_vec(shape, values)
        .expect("a field of the grid's size")
        .into_pyarray(py)
        .unbind()
}

/// A JSON value as the Python object json.loads would give.
pub(crate) fn json_to_py(py: Python<'_>, v: &Value) -> PyResult<Py<PyAny>> {
    Ok(match v {
        Value::Null => py.None(),
        Value::Bool(b) => b.into_pyobject(py)?.to_owned().into_any().unbind(),
        Value::Number(n) => match (n.as_u64(), n.as_i64(), n.as_f64()) {
            (Some(u), _, _) => u.into_pyobject(py)?.into_any().unbind(),
            (None, Some(i), _) => i.into_pyobject(py)?.into_any().unbind(),
            (_, _, f) => f.unwrap_or(f64::NAN).into_pyobject(py)?.into_any().unbind(),
        },
        Value::String(s) => s.into_pyobject(py)?.into_any().unbind(),
        Value::Array(a) => {
            let items: PyResult<Vec<Py<PyAny>>> = a.iter().map(|x| json_to_py(py, x)).collect();
            PyList::new(py, items?)?.into_any().unbind()
        }
        Value::Object(m) => {
            let d = PyDict::new(py);
            for (k, x) in m {
                d.set_item(k, json_to_py(py, x)?)?;
            }
            d.into_any().unbind()
        }
    })
}

/// The column names of a table of `T` in the order the tools write them, and each row's values
/// by name.
fn table<T: serde::Serialize + Default>(rows: &[T]) -> PyResult<(Vec<String>, Vec<Value>)> {
    let header = gfmd::field::csv_table::<T>(&[]).map_err(crate::to_py)?;
    let names = header.trim_end().split(',').map(str::to_string).collect();
    let values = rows
        .iter()
        .map(|r| serde_json::to_value(r).map_err(|e| PyValueError::new_err(e.to_string())))
        .collect::<PyResult<_>>()?;
    Ok((names, values))
}

/// One CSV row as a dict, its columns in the tool's order; an empty field is None.
pub(crate) fn row_dict<T: serde::Serialize + Default>(
    py: Python<'_>,
    row: &T,
) -> PyResult<Py<PyDict>> {
    let (names, values) = table(std::slice::from_ref(row))?;
    let d = PyDict::new(py);
    for name in &names {
        d.set_item(name, json_to_py(py, &values[0][name])?)?;
    }
    Ok(d.unbind())
}

/// A table as a dict of numpy columns named as in the tool's CSV, in its order: integer
/// columns int64, numbers float64 (an empty field NaN), booleans bool, text str.
pub(crate) fn column_dict<T: serde::Serialize + Default>(
    py: Python<'_>,
    rows: &[T],
) -> PyResult<Py<PyDict>> {
    let (names, values) = table(rows)?;
    let numpy = py.import("numpy")?;
    let d = PyDict::new(py);
    for name in &names {
        let column: Vec<&Value> = values.iter().map(|r| &r[name]).collect();
        let dtype = if column.iter().all(|v| v.is_u64() || v.is_i64()) && !column.is_empty() {
            "int64"
        } else if column.iter().all(|v| v.is_boolean()) && !column.is_empty() {
            "bool"
        } else if column.iter().any(|v| v.is_string()) {
            "str"
        } else {
            "float64"
        };
        let items: Vec<Py<PyAny>> = column
            .iter()
            .map(|v| match v {
                Value::Null => Ok(f64::NAN.into_pyobject(py)?.into_any().unbind()),
                v => json_to_py(py, v),
            })
            .collect::<PyResult<_>>()?;
        d.set_item(name, numpy.call_method1("array", (items, dtype))?)?;
    }
    Ok(d.unbind())
}
