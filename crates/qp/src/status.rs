//! Settings, outcome of a solve, and counters.

/// Settings of an [`crate::Allocator`].
#[derive(Clone, Debug, PartialEq)]
pub struct QpSettings {
    /// Relative tolerance of the closed-form feasibility test: u* is accepted as the optimum
    /// when every violation v of a row with right-hand side ρ satisfies v ≤ tol · (1 + |ρ|)
    /// (ρ = h_i, a bound, or the cone's t_i). Default 1e-9, below clarabel's own accuracy, so
    /// the accepted u* is at least as feasible as what clarabel would return.
    pub feasibility_tolerance: f64,
    /// Clarabel's gap and feasibility tolerances (`tol_gap_abs`, `tol_gap_rel`, `tol_feas`).
    /// Default 1e-8 (clarabel's default).
    pub tolerance: f64,
    /// Clarabel's iteration limit. Default 50 (these problems converge in 8–20 iterations).
    pub max_iterations: u32,
    /// Clarabel's time limit per solve, seconds; `f64::INFINITY` for none (default).
    pub time_limit: f64,
    /// Clarabel's Ruiz equilibration. Clarabel computes it once, from the data of the cycle
    /// that builds the solver, and reapplies that same scaling to every update, so with it
    /// the answer to a cycle depends (slightly, ~1e-5 relative measured) on which cycle came
    /// first. Default false: each cycle's answer is then a function of its data alone, and
    /// on the humanoid benchmark it takes fewer iterations (8 vs 11.5). Enable it for badly
    /// scaled data (rows or variables differing by orders of magnitude).
    pub equilibrate: bool,
    /// Clarabel's iterative refinement of each KKT solve. Default true (clarabel's default);
    /// false saves about a third of the clarabel time on the benchmark at about 10× larger
    /// stationarity residuals (still ~1e-9 relative there).
    pub iterative_refinement: bool,
    /// Try the closed form before clarabel. Default true; false forces every solve through
    /// clarabel (for comparisons and benchmarks).
    pub closed_form_first: bool,
}

impl Default for QpSettings {
    fn default() -> Self {
        QpSettings {
            feasibility_tolerance: 1e-9,
            tolerance: 1e-8,
            max_iterations: 50,
            time_limit: f64::INFINITY,
            equilibrate: false,
            iterative_refinement: true,
            closed_form_first: true,
        }
    }
}

/// Outcome of [`crate::Allocator::solve`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum QpStatus {
    /// The unconstrained minimizer u* = (AᵀWA + εI)⁻¹AᵀWb is feasible and was returned: it is
    /// the exact optimum of the QP.
    Unconstrained,
    /// Clarabel solved the constrained problem in `iterations` interior-point iterations.
    /// `reduced_accuracy` is clarabel's `AlmostSolved` (its reduced tolerances were met, not
    /// the full ones).
    Solved {
        /// Interior-point iterations.
        iterations: u32,
        /// Whether clarabel only reached its reduced tolerances.
        reduced_accuracy: bool,
    },
    /// No solution; the returned vector is the `fallback`.
    Failed {
        /// Why.
        reason: FailureReason,
        /// What was returned instead.
        fallback: Fallback,
    },
}

impl QpStatus {
    /// Whether the returned vector is an optimum (Unconstrained or Solved).
    pub fn is_optimal(&self) -> bool {
        !matches!(self, QpStatus::Failed { .. })
    }
}

/// Why a solve failed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FailureReason {
    /// The data does not have the shape's dimensions, or has NaN, a non-finite entry where
    /// only finite ones are allowed, a negative weight or a negative ε.
    InvalidData,
    /// The constraints admit no u (clarabel's certificate, or a trivially empty bound:
    /// lower > upper, h_i = −∞).
    Infeasible,
    /// Clarabel found the objective unbounded below (only possible with ε = 0 and a singular H).
    Unbounded,
    /// Clarabel's iteration limit was reached.
    MaxIterations,
    /// Clarabel's time limit was reached.
    MaxTime,
    /// Clarabel stopped on a numerical error, insufficient progress, or a non-finite iterate.
    Numerical,
    /// Clarabel could not be built or updated (its error is not kept: see the message of
    /// [`crate::Allocator::prepare_solver`]), or it panicked; the solver is rebuilt on the next
    /// constrained cycle.
    Solver,
}

/// What [`crate::Allocator::solve`] returns when it fails.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Fallback {
    /// The closed-form u* = (AᵀWA + εI)⁻¹AᵀWb clamped to the box formed by `lower`/`upper`
    /// and the pure bound rows of G (rows with a single nonzero coefficient). Where that box
    /// is empty on a coordinate, the midpoint of the crossed bounds (or the finite one).
    /// Other constraints may be violated.
    ClampedClosedForm,
    /// u = 0 clamped to the same box: used when u* could not be computed (invalid data, or
    /// H = AᵀWA + εI not positive definite).
    ClampedZero,
}

/// Counters of the paths taken by an [`crate::Allocator`] since its construction.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct QpStats {
    /// Calls to solve.
    pub solves: u64,
    /// Solves answered by the closed form.
    pub unconstrained: u64,
    /// Solves answered by clarabel (including reduced accuracy ones).
    pub solved: u64,
    /// Of `solved`, those at clarabel's reduced accuracy.
    pub reduced_accuracy: u64,
    /// Failed solves (fallback returned).
    pub failed: u64,
    /// Times clarabel's solver was built (1 normally; more after a solver error).
    pub solver_builds: u64,
    /// Clarabel interior-point iterations summed over all solves.
    pub solver_iterations: u64,
    /// Times the closed-form Cholesky factorization found H not positive definite.
    pub not_positive_definite: u64,
}
