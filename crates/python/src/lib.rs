//! Python bindings of Saffron (`import saffron`): the model and its algorithms with NumPy
//! arrays in and out, the whole-body controller for a user's own loop, the rapier simulator,
//! scenario runs, robustness trials and a trial's controller for another simulator.
//!
//! Conventions are the Rust library's: SI units, z up, `q = [x, y, z, qx, qy, qz, qw, joints]`
//! for a free-flyer, Jacobians 6×nv with linear rows first in world-aligned axes at the frame
//! origin. Bad input raises `ValueError` (or `FileNotFoundError` for a missing file) with the
//! library's one-line message; a Rust panic is caught and raised as `RuntimeError`.
//!
//! The GIL is held by the short calls (the algorithms, one control cycle, one simulation
//! step) and released by the long ones (`run_scenario`, `robustness_trial`, building a
//! controller, `Simulator.run`).

mod arrays;
mod control;
mod errors;
mod model;
mod sim;
mod trial;

use pyo3::prelude::*;

#[pymodule]
fn _saffron(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    model::register(m)?;
    control::register(m)?;
    sim::register(m)?;
    trial::register(m)?;
    Ok(())
}
