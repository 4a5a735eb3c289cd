//! Why a controller could not be built or could not compute a cycle: one error type for every
//! controller of the crate, naming the task, contact, joint or gain at fault.

use saffron_multibody::ShapeMismatch;
use saffron_tasks::TaskError;
use thiserror::Error;

/// Why a controller could not be built or could not compute a cycle.
#[derive(Debug, Error, PartialEq)]
pub enum ControlError {
    /// A task (named by [`Task::describe`](saffron_tasks::Task::describe)) failed.
    #[error("task {task}: {source}")]
    Task { task: String, source: TaskError },
    /// The planned contacts (named by [`Task::describe`](saffron_tasks::Task::describe)) failed.
    #[error("{contact}: {source}")]
    Contact { contact: String, source: TaskError },
    /// A foot, trunk or joint name the model does not have, when a controller is built.
    #[error(transparent)]
    UnknownName(TaskError),
    #[error("a whole-body controller needs at least one foot (none given)")]
    NoFeet,
    #[error("the task forces do not determine the inputs (singular allocation)")]
    SingularAllocation,
    #[error("expected {expected} references, got {got}")]
    References { expected: usize, got: usize },
    #[error("{0} is not finite")]
    NonFiniteInput(String),
    #[error("the sampled closed loop is unstable at the lowest gain caps (spectral radius {flight:.3} in flight, {stance:.3} in stance)")]
    UnstableSampledLoop { flight: f64, stance: f64 },
    #[error("the torque of DoF {dof} came out non-finite from a finite state and references")]
    NonFiniteTorque { dof: usize },
    #[error("{what}: expected {expected} values, got {got}")]
    WrongLength {
        what: &'static str,
        expected: usize,
        got: usize,
    },
    /// The `Data` passed was built for a model of other sizes.
    #[error(transparent)]
    Data(#[from] ShapeMismatch),
    #[error("the model has nv = {got}, the controller was built for a model with nv = {expected}")]
    ModelMismatch { expected: usize, got: usize },
    #[error("dt = {dt} s: the control period must be finite and positive")]
    BadPeriod { dt: f64 },
    #[error("gain {name} = {value} is not finite")]
    NonFiniteGain { name: String, value: f64 },
    #[error("task {task}: {what} has {got} values, the task has {expected} rows")]
    GainLength {
        task: String,
        what: &'static str,
        expected: usize,
        got: usize,
    },
    #[error("the active contacts are not independent (J_c M⁻¹ J_cᵀ is singular)")]
    SingularContacts,
    #[error("the tasks of the consistent feedback are not controllable with the planned contacts held (Φ_s is singular)")]
    SingularStanceTasks,
    #[error("joints that move no mass make the task inertia singular: {}; lock them (a scenario's [robot] locked_joints)", joints.join(", "))]
    MasslessJoints { joints: Vec<String> },
}
