//! Running a whole-body scenario: the robot placed with its soles level on the ground, the
//! whole-body controller in the loop of rapier, one row per step from t = 0.
//!
//! [`setup()`] builds the model, the initial state and the contact shapes; the run functions
//! close the loop on them and record [`WholeBodyRow`]s.

mod record;
mod run;
mod setup;

pub use record::{QpPath, WholeBodyRow, WholeBodyRun, CSV_HEADER};
pub use run::{
    com_offset, run_whole_body, run_whole_body_observed, run_whole_body_with, RunObserver,
    StepView, StopWhen, Unobserved,
};
pub use setup::{base_rotation, setup, Setup};
