//! Library errors as Python exceptions, and panics kept on the Rust side of the boundary.

use pyo3::exceptions::{PyFileNotFoundError, PyRuntimeError, PyValueError};
use pyo3::PyErr;
use saffron_multibody::ModelError;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::Path;

/// A `ValueError` with `message`.
pub fn value_error(message: impl std::fmt::Display) -> PyErr {
    PyValueError::new_err(message.to_string())
}

/// `FileNotFoundError` for a file that does not exist, `ValueError` for any other model error.
pub fn model_error(error: ModelError) -> PyErr {
    match &error {
        ModelError::Io { source, .. } if source.kind() == std::io::ErrorKind::NotFound => {
            PyFileNotFoundError::new_err(error.to_string())
        }
        _ => value_error(error),
    }
}

/// `FileNotFoundError` naming `path` when it does not exist.
pub fn require_file(path: &Path) -> Result<(), PyErr> {
    if path.is_file() {
        Ok(())
    } else {
        Err(PyFileNotFoundError::new_err(format!(
            "{}: cannot read file: no such file",
            path.display()
        )))
    }
}

/// Runs `f`, turning a panic into `RuntimeError` (a panic is a bug in Saffron; the message
/// says so) instead of letting it unwind into the interpreter.
pub fn guard<T>(f: impl FnOnce() -> Result<T, PyErr>) -> Result<T, PyErr> {
    match catch_unwind(AssertUnwindSafe(f)) {
        Ok(result) => result,
        Err(payload) => {
            let what = payload
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| payload.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "unknown panic".into());
            Err(PyRuntimeError::new_err(format!(
                "saffron: internal error (please report): {what}"
            )))
        }
    }
}
