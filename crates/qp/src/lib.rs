//! Convex allocation QP for whole-body torque controllers.
//!
//! One problem of fixed shape is solved every control cycle:
//!
//! ```text
//! minimize    ½ ‖A u − b‖²_W + ½ ε ‖u‖²              (W = diag(w), w ≥ 0, ε ≥ 0)
//! subject to  G u ≤ h                                  (linear inequalities)
//!             lower ≤ u ≤ upper                        (optional box, sparse rows)
//!             ‖(x_i, y_i)‖₂ ≤ t_i,  [t_i; x_i; y_i] = C_i u + c_i,  i = 1..k
//! ```
//!
//! with u ∈ ℝⁿ. Writing H = AᵀWA + εI and r = AᵀWb, the objective is
//! ½ uᵀHu − rᵀu + ½ bᵀWb. The cones are exact friction cones when the rows of C_i, c_i are
//! [μ f_z; f_x; f_y] of an affine contact force f = Φu + φ.
//!
//! # Strategy
//! 1. **Closed form.** u* = H⁻¹ r by an in-place Cholesky factorization on preallocated buffers.
//!    If u* satisfies every constraint (to [`QpSettings::feasibility_tolerance`]) it is the
//!    QP's optimum: the problem is convex and its unconstrained minimizer is feasible. Status
//!    [`QpStatus::Unconstrained`]. This path allocates nothing.
//! 2. **Clarabel.** Otherwise the conic interior-point solver clarabel solves the full problem.
//!    The solver is built once (on the first constrained cycle, or by
//!    [`Allocator::prepare_solver`]) with the complete fixed sparsity pattern (dense blocks are
//!    stored with explicit zeros) and afterwards only updated in place with
//!    `update_P/q/A/b`. Status [`QpStatus::Solved`].
//! 3. **Failure** (infeasible, iteration or time limit, numerical error, invalid data): a
//!    documented fallback — u* clamped to the box of pure bound rows — and
//!    [`QpStatus::Failed`] saying so. [`Allocator::solve`] never panics.
//!
//! See [`Allocator`] for the buffers, the clarabel layout and the cost of each path.

mod allocator;
mod conic;
mod dense;
mod problem;
mod status;

pub use allocator::Allocator;
pub use problem::{QpData, QpShape, DEFAULT_REGULARIZATION};
pub use status::{FailureReason, Fallback, QpSettings, QpStats, QpStatus};
