//! Checks of state vectors against a model, for input that comes from users.

use crate::error::StateError;
use crate::joint::JointKind;
use crate::model::Model;

/// Tolerance on the norm of free-flyer quaternions.
pub const QUATERNION_NORM_TOLERANCE: f64 = 1e-6;

fn check_vector(name: &'static str, x: &[f64], expected: usize) -> Result<(), StateError> {
    if x.len() != expected {
        return Err(StateError::WrongLength {
            name,
            got: x.len(),
            expected,
        });
    }
    match x.iter().position(|v| !v.is_finite()) {
        Some(index) => Err(StateError::NonFinite { name, index }),
        None => Ok(()),
    }
}

/// A configuration: `nq` finite entries, unit free-flyer quaternions.
pub fn check_configuration(model: &Model, name: &'static str, q: &[f64]) -> Result<(), StateError> {
    check_vector(name, q, model.nq)?;
    for joint in model
        .joints
        .iter()
        .filter(|j| j.kind == JointKind::FreeFlyer)
    {
        let quat = &q[joint.idx_q + 3..joint.idx_q + 7];
        let norm = quat.iter().map(|x| x * x).sum::<f64>().sqrt();
        if (norm - 1.0).abs() > QUATERNION_NORM_TOLERANCE {
            return Err(StateError::NotUnitQuaternion {
                name,
                joint: joint.name.clone(),
                norm,
            });
        }
    }
    Ok(())
}

/// A tangent vector (velocity, acceleration, torque): `nv` finite entries.
pub fn check_tangent(model: &Model, name: &'static str, x: &[f64]) -> Result<(), StateError> {
    check_vector(name, x, model.nv)
}
