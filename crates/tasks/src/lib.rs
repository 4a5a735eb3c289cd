//! Modular Passive Tracking Control (MPTC) task machinery for any [`Model`] (paper Sec. III).
//!
//! A [`Task`] gives a coordinate `x`, its Jacobian `J` and bias acceleration `J̇v`
//! ([`task`]); [`mptc`] turns them into the task inertia `Λ = (J M⁻¹ Jᵀ)⁻¹`, the dynamically
//! consistent pseudo-inverse `T = Λ J M⁻¹` (eq. 15), the desired task force (eq. 16), the
//! actual task force (eq. 15) and the task Lyapunov function and its rate (eqs. 14, 17).
//! Every buffer lives in a [`TaskState`] allocated once per task.
//!
//! [`Model`]: saffron_multibody::Model

pub mod kinematics;
pub mod mptc;
pub mod state;
pub mod task;

pub use mptc::{TaskGains, TaskReference};
pub use state::TaskState;
pub use task::{Task, TaskError, TaskKind};
