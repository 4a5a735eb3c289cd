//! Saffron: floating-base robot dynamics, whole-body control and contact simulation.
//!
//! This facade re-exports the workspace crates so that examples, integration tests and
//! benchmarks use one path: `saffron::multibody`.

pub use saffron_multibody as multibody;
