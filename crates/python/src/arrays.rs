//! NumPy arrays in and out: inputs are read in place when they already are contiguous float64
//! vectors (anything else goes through `numpy.ascontiguousarray(x, dtype=float64)`), outputs
//! are new C-ordered float64 arrays.

use crate::errors::value_error;
use nalgebra::{Dim, Matrix, RawStorage};
use numpy::{PyArray1, PyArray2, PyArrayMethods, PyReadonlyArray1, PyUntypedArrayMethods};
use pyo3::prelude::*;

/// A read-only float64 vector view of `x`, named `name` in errors.
pub fn vector<'py>(x: &Bound<'py, PyAny>, name: &str) -> PyResult<PyReadonlyArray1<'py, f64>> {
    if let Ok(array) = x.cast::<PyArray1<f64>>() {
        if array.is_contiguous() {
            return Ok(array.readonly());
        }
    }
    let numpy = x.py().import("numpy")?;
    let converted = numpy
        .call_method1("ascontiguousarray", (x, "float64"))
        .map_err(|e| value_error(format!("{name}: not an array of numbers ({e})")))?;
    let array = converted
        .cast_into::<PyArray1<f64>>()
        .map_err(|_| value_error(format!("{name} must be a one-dimensional array of numbers")))?;
    Ok(array.readonly())
}

/// A new float64 vector holding `values`.
pub fn vector_out<'py>(py: Python<'py>, values: &[f64]) -> Bound<'py, PyArray1<f64>> {
    PyArray1::from_slice(py, values)
}

/// A new C-ordered float64 matrix holding `m`.
pub fn matrix_out<'py, R: Dim, C: Dim, S: RawStorage<f64, R, C>>(
    py: Python<'py>,
    m: &Matrix<f64, R, C, S>,
) -> Bound<'py, PyArray2<f64>> {
    let (rows, cols) = m.shape();
    let array = PyArray2::<f64>::zeros(py, [rows, cols], false);
    {
        let mut view = array.readwrite();
        let out = view
            .as_slice_mut()
            .expect("a new C-ordered array is contiguous");
        for i in 0..rows {
            for j in 0..cols {
                out[i * cols + j] = m[(i, j)];
            }
        }
    }
    array
}
