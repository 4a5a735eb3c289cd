//! Why the simulator could not be built or could not take a step.

use thiserror::Error;

/// Why the rapier simulator could not be built or could not take a step.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum RapierError {
    #[error("option {name} {why}, got {value}")]
    BadOption {
        name: &'static str,
        value: f64,
        why: &'static str,
    },
    #[error("model joint '{joint}' {why}")]
    UnsupportedModel { joint: String, why: &'static str },
    #[error("contact shape #{index}: {why}")]
    BadContactShape { index: usize, why: String },
    #[error("rapier refused the multibody joint '{joint}'")]
    JointRejected { joint: String },
    #[error("{quantity} has length {got}, expected {expected}")]
    WrongLength {
        quantity: &'static str,
        expected: usize,
        got: usize,
    },
    #[error("{quantity} must be finite, got {value}")]
    NonFiniteInput { quantity: String, value: f64 },
    #[error("step {step}: joint torque {quantity} is {value:e}")]
    NonFiniteTorque {
        step: u64,
        quantity: String,
        value: f64,
    },
    #[error("step {step} (t = {t} s): {quantity} is {value:e}")]
    NonFiniteState {
        step: u64,
        t: f64,
        quantity: String,
        value: f64,
    },
    #[error(
        "step {step} (t = {t} s): rapier quarantined the rigid body of {body} \
         (its pose or velocity went non-finite)"
    )]
    Quarantined { step: u64, t: f64, body: String },
    #[error("URDF {path}: {message}")]
    Urdf { path: String, message: String },
}
