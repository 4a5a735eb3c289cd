//! Rigid-body dynamics of URDF robots on fixed-size spatial algebra.
//!
//! # Conventions
//! - SI units, `f64`, z up, gravity `(0, 0, -9.81)`.
//! - Free-flyer root as in Pinocchio: `q = [x, y, z, qx, qy, qz, qw, joints…]`,
//!   `v = [linear, angular (both in the base frame), joints…]`. Continuous joints take one
//!   angle (`nq = 1`).
//! - Joints depth-first from the root, siblings by joint name; fixed joints merged into their
//!   parent body, their links kept as frames.
//! - Frame Jacobians 6×nv, linear rows first, at the frame origin with world-aligned axes;
//!   bias accelerations `J̇ v` in the same convention (classical acceleration).
//! - Centroidal momentum matrix 6×nv about the CoM, world axes, linear rows first.
//!
//! A [`Model`] comes from [`load_urdf`]; a [`Data`] holds every buffer; the
//! algorithms take `(&Model, &mut Data, …)` and allocate nothing.
//!
//! # Sizes
//! Every algorithm checks its arguments' sizes on entry, as nalgebra checks dimensions:
//! configurations have `model.nq()` entries, velocities, accelerations and torques `model.nv()`,
//! frame ids are below `model.frames().len()`, and the `Data` was built by [`Data::new`] for a
//! model of these sizes. A mismatch panics with a message naming the algorithm, the argument
//! and both sizes (each function's `# Panics`). The checks are a few comparisons and allocate
//! nothing. Input that comes from users can be checked without panicking first:
//! [`state::check_configuration`], [`state::check_tangent`], [`Data::check_shape`].

pub mod aba;
pub mod all_terms;
pub mod centroidal;
mod check;
pub mod cholesky;
pub mod com;
pub mod configuration;
pub mod crba;
pub mod data;
pub mod error;
pub mod integrate;
pub mod jacobian;
pub mod joint;
pub mod kinematics;
pub mod model;
pub mod rnea;
pub mod sampling;
pub mod spatial;
pub mod state;
pub mod urdf;

pub use aba::aba;
pub use all_terms::compute_all_terms;
pub use centroidal::centroidal_momentum_matrix;
pub use com::{center_of_mass, com_bias_acceleration, com_jacobian};
pub use crba::crba;
pub use data::{Data, Pass};
pub use error::{LoadWarning, ModelError, ShapeMismatch, StateError};
pub use integrate::integrate;
pub use jacobian::{
    compute_frame_jacobian, compute_joint_jacobians, frame_bias_acceleration, frame_jacobian,
    frame_velocity,
};
pub use joint::JointKind;
pub use kinematics::{
    forward_kinematics, forward_kinematics_bias, forward_kinematics_positions, kinetic_energy,
    update_frame_placements,
};
pub use model::{Frame, Joint, JointLimits, Mimic, Model, Root};
pub use rnea::{gravity_torques, nonlinear_effects, rnea};
pub use sampling::{random_configuration, random_tangent, RandomState};
pub use urdf::{
    load_urdf, load_urdf_str, load_urdf_str_with, load_urdf_with, print_warnings, LoadOptions,
};
