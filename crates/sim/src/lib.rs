//! Simulators for Saffron.
//!
//! # Conventions
//! - SI units, `f64`, z up, gravity `−g ẑ` with `g = 9.81` by default. The paper's z points
//!   down; its signs are mapped where its equations are cited.
//!
//! [`saff`] is an exact simulator of the Simplest Articulated Free-Floating (SAFF) model: two
//! point masses on a vertical line, one actuated prismatic joint between them, a rigid unilateral
//! ground that can break away to a lower ground. The control policy runs inside every integrator
//! stage (continuous-time control) and contact events are located in time, so the trajectory
//! converges at fourth order in the step size.

pub mod loop_controller;
pub mod rapier;
pub mod robustness;
pub mod run_error;
pub mod saff;
pub mod saff_run;
pub mod scenario;
pub mod standing;
pub mod support;
pub mod whole_body_run;
pub mod whole_body_scenario;

pub use saff::{
    contact_force, ExactSaffSim, Ground, SaffParams, SaffState, SimError, StepRecord, DEFAULT_DT,
    EVENT_TIME_TOL,
};
