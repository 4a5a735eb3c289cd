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
//!
//! [`rapier`] simulates any `saffron_multibody::Model` as a reduced-coordinate multibody with
//! contact shapes on a ground that can break away; [`standing`] places a robot on its soles
//! there, for a control loop of one's own. Scenario files and the runs with a controller in the
//! loop are the `saffron-scenario` crate's.

pub mod rapier;
pub mod saff;
pub mod standing;

pub use saff::{
    contact_force, ExactSaffSim, Ground, SaffParams, SaffState, SimError, StepRecord, DEFAULT_DT,
    EVENT_TIME_TOL,
};
