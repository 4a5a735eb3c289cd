//! Controllers written once over the MPTC task machinery ([`saffron_tasks`]).
//!
//! [`TaskForceController`] chooses joint torques so that the task forces it *estimates* equal
//! the desired task forces (eq. 16). How contact forces enter the estimate is its
//! [`Allocation`]: estimated from the planned contacts' acceleration assumption (eq. 13), or
//! commanded as pseudo-inputs (eqs. 43–45). [`saff`] builds the paper's three controllers
//! (Sec. V) from it.

mod checks;
pub mod consistent_feedback;
pub mod contact_detection;
pub mod contact_wrench;
mod error;
pub mod inverse_dynamics;
pub mod reference;
pub mod saff;
pub mod sampled_loop;
pub mod saturation;
pub mod task_force;
pub mod whole_body;

pub use contact_detection::ContactDetector;
pub use inverse_dynamics::{InverseDynamicsController, InverseDynamicsGains};
pub use saturation::Saturation;
pub use task_force::{
    effort_limits, Allocation, AllocationSettings, ContactConstraints, ControlError, CycleTimings,
    Feedback, TaskForceController,
};
