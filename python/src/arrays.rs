//! NumPy at the boundary: every argument is checked here once — its dtype (real numbers
//! only: floats, integers, booleans; never complex, strings or objects), its shape, and, for
//! `out=` arrays, that it is a writeable float64 array of the result's shape — with a
//! `TypeError` or `ValueError` naming the argument. Finiteness is the library's check (the
//! same message as the CLI's).

use numpy::{
    PyArray1, PyArray2, PyArray3, PyArrayDescrMethods, PyArrayDyn, PyArrayMethods,
    PyReadonlyArrayDyn, PyUntypedArray, PyUntypedArrayMethods,
};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyTuple;

/// `ValueError(message)`.
pub fn value_error(message: impl Into<String>) -> PyErr {
    PyValueError::new_err(message.into())
}

fn shape_text(shape: &[usize]) -> String {
    match shape {
        [n] => format!("({n},)"),
        _ => format!(
            "({})",
            shape
                .iter()
                .map(|d| d.to_string())
                .collect::<Vec<_>>()
                .join(", ")
        ),
    }
}

/// `x` as a float64 ndarray (C-contiguous or not): float64 arrays as they are, other real
/// dtypes and sequences converted by NumPy.
fn float_array<'py>(name: &str, x: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
    if let Ok(a) = x.cast::<PyArrayDyn<f64>>() {
        return Ok(a.clone());
    }
    let py = x.py();
    let numpy = py.import("numpy")?;
    let array = match x.cast::<PyUntypedArray>() {
        Ok(a) => a.clone(),
        Err(_) => numpy
            .call_method1("asarray", (x,))
            .map_err(|e| {
                PyTypeError::new_err(format!(
                    "{name}: expected an array of real numbers, got {} ({e})",
                    type_name(x)
                ))
            })?
            .cast_into::<PyUntypedArray>()
            .map_err(|_| {
                PyTypeError::new_err(format!("{name}: numpy.asarray did not give an array"))
            })?,
    };
    let dtype = array.dtype();
    let kind = dtype.kind();
    if !matches!(kind, b'f' | b'i' | b'u' | b'b') {
        return Err(PyTypeError::new_err(format!(
            "{name}: expected real numbers, got an array of dtype {}",
            dtype
                .str()
                .map(|s| s.to_string())
                .unwrap_or_else(|_| "?".into())
        )));
    }
    let converted = array.call_method1("astype", (numpy.getattr("float64")?,))?;
    converted
        .cast_into::<PyArrayDyn<f64>>()
        .map_err(|_| PyTypeError::new_err(format!("{name}: could not convert to float64")))
}

fn type_name(x: &Bound<'_, PyAny>) -> String {
    x.get_type()
        .name()
        .map(|n| n.to_string())
        .unwrap_or_else(|_| "an object".into())
}

/// A read-only float64 view of `x` with exactly `shape` (`None` entries: any length, e.g.
/// the batch size).
pub fn readonly<'py>(
    name: &str,
    x: &Bound<'py, PyAny>,
    shape: &[Option<usize>],
) -> PyResult<PyReadonlyArrayDyn<'py, f64>> {
    let a = float_array(name, x)?;
    let got = a.shape();
    if got.len() != shape.len()
        || got
            .iter()
            .zip(shape)
            .any(|(g, s)| s.is_some_and(|s| s != *g))
    {
        let want: Vec<String> = shape
            .iter()
            .map(|s| s.map_or("N".to_string(), |s| s.to_string()))
            .collect();
        let want = if want.len() == 1 {
            format!("({},)", want[0])
        } else {
            format!("({})", want.join(", "))
        };
        return Err(value_error(format!(
            "{name}: expected shape {want}, got {}",
            shape_text(got)
        )));
    }
    a.try_readonly()
        .map_err(|e| value_error(format!("{name}: {e}")))
}

/// Copy the 1-D argument `x` (`n` values) into `buffer[..n]`.
pub fn copy_vector(name: &str, x: &Bound<'_, PyAny>, n: usize, buffer: &mut [f64]) -> PyResult<()> {
    // Fast path: a contiguous float64 vector of the right length, read in place.
    if let Ok(a) = x.cast::<PyArray1<f64>>() {
        if a.is_contiguous() && a.len() == n {
            // SAFETY: the GIL is held for the whole copy (the module declares it needs the
            // GIL), so no Python code runs meanwhile, and this crate never keeps a Rust
            // borrow of a caller's array beyond one call: nothing writes the data while it
            // is read.
            let s = unsafe { a.as_slice() }.map_err(|e| value_error(format!("{name}: {e}")))?;
            buffer[..n].copy_from_slice(s);
            return Ok(());
        }
    }
    let view = readonly(name, x, &[Some(n)])?;
    for (b, v) in buffer[..n].iter_mut().zip(view.as_array().iter()) {
        *b = *v;
    }
    Ok(())
}

/// Where a result goes: a new C-ordered array of `shape`, or the caller's `out=` (checked:
/// float64, C-contiguous, writeable, the result's shape). `write` fills every entry of the
/// row-major slice it is given.
pub fn store<'py>(
    py: Python<'py>,
    out: Option<Bound<'py, PyAny>>,
    shape: &[usize],
    write: impl FnOnce(&mut [f64]),
) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
    match out {
        None => {
            // SAFETY: a new array no one else references yet; `write` fills every entry
            // before Python sees it.
            let a = unsafe { PyArrayDyn::<f64>::new(py, shape, false) };
            write(unsafe { a.as_slice_mut() }.map_err(|e| value_error(e.to_string()))?);
            Ok(a)
        }
        Some(o) => {
            let a = o.cast_into::<PyArrayDyn<f64>>().map_err(|e| {
                PyTypeError::new_err(format!(
                    "out: expected a float64 numpy array of shape {}, got {}",
                    shape_text(shape),
                    type_name(&e.into_inner())
                ))
            })?;
            if a.shape() != shape {
                return Err(value_error(format!(
                    "out: expected shape {}, got {}",
                    shape_text(shape),
                    shape_text(a.shape())
                )));
            }
            if !a.is_c_contiguous() {
                return Err(value_error("out: must be C-contiguous"));
            }
            {
                let mut rw = a
                    .try_readwrite()
                    .map_err(|e| value_error(format!("out: {e}")))?;
                write(
                    rw.as_slice_mut()
                        .map_err(|e| value_error(format!("out: {e}")))?,
                );
            }
            Ok(a)
        }
    }
}

/// Copy the column-major `rows × cols` matrix `values` into the row-major `target`.
pub fn transpose_into(target: &mut [f64], values: &[f64], rows: usize, cols: usize) {
    for r in 0..rows {
        for c in 0..cols {
            target[r * cols + c] = values[c * rows + r];
        }
    }
}

/// A new 1-D array with `values`.
pub fn vector_out<'py>(py: Python<'py>, values: &[f64]) -> Bound<'py, PyArray1<f64>> {
    PyArray1::from_slice(py, values)
}

/// A new `rows × cols` array from a row-major flat vector.
pub fn matrix_out<'py>(
    py: Python<'py>,
    values: Vec<f64>,
    rows: usize,
    cols: usize,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    PyArray1::from_vec(py, values).reshape([rows, cols])
}

/// A new `a × b × c` array from a row-major flat vector.
pub fn tensor_out<'py>(
    py: Python<'py>,
    values: Vec<f64>,
    shape: [usize; 3],
) -> PyResult<Bound<'py, PyArray3<f64>>> {
    PyArray1::from_vec(py, values).reshape(shape)
}

/// A tuple of the given objects.
pub fn tuple<'py>(py: Python<'py>, items: Vec<Bound<'py, PyAny>>) -> PyResult<Bound<'py, PyTuple>> {
    PyTuple::new(py, items)
}
