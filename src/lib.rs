//! Saffron: floating-base robot dynamics, whole-body control and contact simulation.
//!
//! This facade re-exports the workspace crates so that examples, integration tests and
//! benchmarks use one path: `saffron::multibody`, `saffron::tasks`, `saffron::control`,
//! `saffron::sim`, `saffron::scenario`.

pub use saffron_control as control;
pub use saffron_multibody as multibody;
pub use saffron_qp as qp;
pub use saffron_scenario as scenario;
pub use saffron_sim as sim;
pub use saffron_tasks as tasks;
