//! The size checks at the algorithms' entry points. Each is a few comparisons; the message,
//! which names the algorithm, the argument and both sizes, is formatted only when the check
//! fails, so a passing check allocates nothing. `#[track_caller]` reports the caller's line.

use crate::data::{Data, Pass};
use crate::model::Model;

/// `data` was built for a model of `model`'s sizes.
#[track_caller]
#[inline]
pub(crate) fn data(algorithm: &str, model: &Model, data: &Data) {
    if let Err(mismatch) = data.check_shape(model) {
        panic!("{algorithm}: {mismatch}");
    }
}

/// A configuration `name` has `model.nq()` entries.
#[track_caller]
#[inline]
pub(crate) fn configuration(algorithm: &str, name: &str, model: &Model, q: &[f64]) {
    assert!(
        q.len() == model.nq,
        "{algorithm}: {name} has length {}, the model has nq = {}",
        q.len(),
        model.nq
    );
}

/// A tangent vector `name` (velocity, acceleration, torque) has `model.nv()` entries.
#[track_caller]
#[inline]
pub(crate) fn tangent(algorithm: &str, name: &str, model: &Model, x: &[f64]) {
    assert!(
        x.len() == model.nv,
        "{algorithm}: {name} has length {}, the model has nv = {}",
        x.len(),
        model.nv
    );
}

/// A matrix `name` has one column per degree of freedom.
#[track_caller]
#[inline]
pub(crate) fn columns(algorithm: &str, name: &str, model: &Model, columns: usize) {
    assert!(
        columns == model.nv,
        "{algorithm}: {name} has {columns} columns, the model has nv = {}",
        model.nv
    );
}

/// `frame_id` names a frame of `model` and of `data`'s frame table (check [`data`] first).
#[track_caller]
#[inline]
pub(crate) fn frame(algorithm: &str, model: &Model, data: &Data, frame_id: usize) {
    let frames = model.frames.len().min(data.o_m_f.len());
    assert!(
        frame_id < frames,
        "{algorithm}: frame_id {frame_id} is out of range, the model has {} frames",
        model.frames.len()
    );
}

/// `data` holds `pass`'s results (debug builds only: a missing prerequisite pass is a
/// programming error, and release builds skip the check).
#[track_caller]
#[inline]
pub(crate) fn holds(algorithm: &str, data: &Data, pass: Pass) {
    debug_assert!(
        data.holds(pass),
        "{algorithm}: data does not hold {} for this configuration",
        pass.describe()
    );
}
