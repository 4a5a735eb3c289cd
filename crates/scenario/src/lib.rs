//! Scenarios for Saffron: what to simulate, and the runs that simulate it.
//!
//! A scenario file (TOML) names its kind in a top-level `kind` key ([`scenario`]): a SAFF
//! scenario ([`saff_scenario`], `kind = "saff"`) runs the paper's two-mass model under one of
//! its controllers in the exact simulator or in rapier ([`saff_run`]); a whole-body scenario
//! ([`whole_body_scenario`], `kind = "whole-body"`) stands a floating-base URDF on its feet in
//! rapier under the whole-body controller ([`whole_body_run`], with [`loop_controller`]
//! choosing the controller and [`support`] the support polygon it records). Each run records
//! one row per step (CSV). [`robustness`] runs whole-body scenarios from random initial
//! perturbations and drop heights and says which stand again. [`run_error`] says why a run
//! could not start or stopped.
//!
//! # Conventions
//! - SI units, `f64`, z up, gravity `−g ẑ` with `g = 9.81` by default.
//! - The simulators are `saffron-sim`'s; this crate adds the controllers and the files.

pub mod file;
pub mod loop_controller;
pub mod robustness;
pub mod run_error;
pub mod saff_run;
pub mod saff_scenario;
pub mod scenario;
pub mod support;
pub mod whole_body_run;
pub mod whole_body_scenario;

pub use saff_scenario::SaffScenario;
pub use scenario::{Scenario, ScenarioError, ScenarioKind};
pub use whole_body_scenario::WholeBodyScenario;
