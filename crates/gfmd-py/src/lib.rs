//! The Python module `gfmd` (its native part, `gfmd._gfmd`): the tools' work as functions on
//! numpy arrays, each calling the library's own code.
//!
//! Every refusal is an exception carrying the tool's one-line message: bad values raise
//! ValueError, a wrong dtype or shape TypeError, a file that cannot be opened or read OSError,
//! a solve that stops short of its tolerance [`ConvergenceError`] (a RuntimeError). A panic
//! never crosses into Python: [`guarded`] turns it into a RuntimeError.

mod arrays;
mod relax;
mod surfaces;
mod tables;

use pyo3::exceptions::{PyOSError, PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use std::panic::{catch_unwind, AssertUnwindSafe};

pyo3::create_exception!(
    gfmd,
    ConvergenceError,
    PyRuntimeError,
    "A solve that did not reach its tolerance within max_iter iterations, or stagnated above \
     it (gfmd-relax exits 1 then). The message gives the residual reached, the iterations and \
     the seconds."
);

/// The exception of a library error: Input → ValueError, Io → OSError (with the system's errno,
/// so that a missing file is FileNotFoundError), Failed → RuntimeError.
pub(crate) fn to_py(e: gfmd::Error) -> PyErr {
    let text = e.to_string();
    match e {
        gfmd::Error::Input { .. } => PyValueError::new_err(text),
        gfmd::Error::Io { source, .. } => match source.raw_os_error() {
            Some(errno) => PyOSError::new_err((errno, text)),
            None => PyOSError::new_err(text),
        },
        gfmd::Error::Failed(_) => PyRuntimeError::new_err(text),
    }
}

/// What a progress callback unwinds the solve with when it has raised (its exception is kept
/// aside and raised once the solve is left).
pub(crate) struct Interrupted;

/// Run `f`; a panic inside becomes a RuntimeError naming it, so that no panic reaches the
/// interpreter (pyo3 would raise a PanicException, which `except Exception` does not catch).
pub(crate) fn guarded<T>(f: impl FnOnce() -> PyResult<T>) -> PyResult<T> {
    match catch_unwind(AssertUnwindSafe(f)) {
        Ok(r) => r,
        Err(payload) => {
            let what = payload
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| payload.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "unknown".into());
            Err(PyRuntimeError::new_err(format!(
                "gfmd: internal error (a bug, please report): {what}"
            )))
        }
    }
}

/// The native module; `gfmd/__init__.py` re-exports it.
#[pymodule]
fn _gfmd(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("ConvergenceError", m.py().get_type::<ConvergenceError>())?;
    m.add("LATTICE_MODULUS", gfmd::elastic::LATTICE_MODULUS)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add_class::<relax::RelaxResult>()?;
    m.add_function(wrap_pyfunction!(surfaces::surface, m)?)?;
    m.add_function(wrap_pyfunction!(surfaces::read_surface, m)?)?;
    m.add_function(wrap_pyfunction!(surfaces::stats, m)?)?;
    m.add_function(wrap_pyfunction!(relax::relax, m)?)?;
    m.add_function(wrap_pyfunction!(tables::label, m)?)?;
    m.add_function(wrap_pyfunction!(tables::clusters, m)?)?;
    m.add_function(wrap_pyfunction!(tables::hertz_fraction, m)?)?;
    m.add_function(wrap_pyfunction!(tables::asperity_model, m)?)?;
    Ok(())
}
