//! The constrained path: clarabel built once with a fixed sparsity pattern, updated in place.
//!
//! Clarabel solves min ½xᵀPx + qᵀx s.t. A_c x + s = b_c, s ∈ K. The QP maps to it as
//!
//! ```text
//! P   = AᵀWA + εI (upper triangle, dense)         q = −AᵀWb
//! A_c = [ I ; −I ; G ; −C ]                        b_c = [ upper ; −lower ; h ; c ]
//! K   = ℝ₊^(2n + p) × SOC(3) × … × SOC(3)
//! ```
//!
//! (the ±I box rows only when the shape has bounds). For a cone block s = c + C u must lie in
//! SOC(3) = {(t, x, y) : ‖(x, y)‖ ≤ t}, hence the rows −C with right-hand side c.
//!
//! Clarabel's `update_P/q/A/b` keep the solver (its symbolic KKT factorization, its
//! equilibration) only if the sparsity pattern never changes, so:
//! - P's upper triangle and the G and C blocks are stored dense, with explicit zeros;
//! - presolve is disabled (it would drop rows with |b| ≥ 1e20 and then refuse updates), and
//!   rows that are absent in a cycle (h_i = +∞, lower_j = −∞, upper_j = +∞) become the
//!   trivially satisfied row 0·u ≤ 1: their stored values are set to zero and b to 1, so the
//!   pattern is unchanged and no infinity reaches the solver.

use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSettings, DefaultSolver, IPSolver, SolverStatus, SupportedConeT};
use nalgebra::{DMatrix, DVector};
use std::panic::{catch_unwind, AssertUnwindSafe};

use crate::problem::{QpData, QpShape};
use crate::status::{FailureReason, QpSettings};

/// Clarabel's solver plus the value buffers written each cycle.
pub(crate) struct ConicSolver {
    solver: DefaultSolver<f64>,
    values: Values,
}

/// Clarabel's problem values, in the order of the stored nonzeros of its P and A_c.
struct Values {
    p_values: Vec<f64>,
    q: Vec<f64>,
    a_values: Vec<f64>,
    b: Vec<f64>,
}

/// Result of one clarabel solve.
pub(crate) enum ConicOutcome {
    Solved {
        iterations: u32,
        reduced_accuracy: bool,
    },
    Failed {
        reason: FailureReason,
        iterations: u32,
    },
}

impl ConicSolver {
    /// Builds clarabel for `shape` with the full fixed pattern, its values and its
    /// equilibration taken from this cycle's `hess` = AᵀWA + εI, `rhs` = AᵀWb and `data`.
    /// Allocates (clarabel's setup); call once.
    pub(crate) fn new(
        shape: &QpShape,
        settings: &QpSettings,
        hess: &DMatrix<f64>,
        rhs: &DVector<f64>,
        data: &QpData,
    ) -> Result<Self, String> {
        let n = shape.n;
        let rows = shape.constraint_rows();
        let dense_rows = shape.inequalities + 3 * shape.cones;

        // P: upper triangle, column j holds rows 0..=j.
        let mut p_colptr = Vec::with_capacity(n + 1);
        let mut p_rowval = Vec::with_capacity(n * (n + 1) / 2);
        p_colptr.push(0);
        for j in 0..n {
            p_rowval.extend(0..=j);
            p_colptr.push(p_rowval.len());
        }

        // A_c: column j holds the box rows j (upper) and n + j (lower), then every row of G
        // and of −C.
        let box_rows = shape.box_rows();
        let per_col = if shape.bounds { 2 } else { 0 } + dense_rows;
        let mut a_colptr = Vec::with_capacity(n + 1);
        let mut a_rowval = Vec::with_capacity(n * per_col);
        a_colptr.push(0);
        for j in 0..n {
            if shape.bounds {
                a_rowval.push(j);
                a_rowval.push(n + j);
            }
            a_rowval.extend(box_rows..rows);
            a_colptr.push(a_rowval.len());
        }

        let mut values = Values {
            p_values: vec![0.0; p_rowval.len()],
            q: vec![0.0; n],
            a_values: vec![0.0; a_rowval.len()],
            b: vec![0.0; rows],
        };
        values.fill(shape, hess, rhs, data);

        let p = CscMatrix::new(n, n, p_colptr, p_rowval, values.p_values.clone());
        let a = CscMatrix::new(rows, n, a_colptr, a_rowval, values.a_values.clone());
        let mut cones = Vec::with_capacity(1 + shape.cones);
        if box_rows + shape.inequalities > 0 {
            cones.push(SupportedConeT::NonnegativeConeT(
                box_rows + shape.inequalities,
            ));
        }
        for _ in 0..shape.cones {
            cones.push(SupportedConeT::SecondOrderConeT(3));
        }
        let clarabel_settings = DefaultSettings {
            verbose: false,
            max_iter: settings.max_iterations,
            time_limit: settings.time_limit,
            tol_gap_abs: settings.tolerance,
            tol_gap_rel: settings.tolerance,
            tol_feas: settings.tolerance,
            equilibrate_enable: settings.equilibrate,
            iterative_refinement_enable: settings.iterative_refinement,
            presolve_enable: false,
            input_sparse_dropzeros: false,
            ..DefaultSettings::default()
        };
        let solver = DefaultSolver::new(&p, &values.q, &a, &values.b, &cones, clarabel_settings)
            .map_err(|e| e.to_string())?;
        if !solver.is_data_update_allowed() {
            return Err("clarabel modified the problem structure; updates refused".into());
        }
        Ok(ConicSolver { solver, values })
    }

    /// Updates clarabel with this cycle's data (`update_P`, `update_q`, `update_A`,
    /// `update_b`, which copy into its buffers and reapply the stored equilibration) and
    /// solves. The primal solution is written to `u` and the constraint multipliers z (rows
    /// in the order [upper; lower; G; cones]) to `multipliers`.
    pub(crate) fn solve(
        &mut self,
        shape: &QpShape,
        hess: &DMatrix<f64>,
        rhs: &DVector<f64>,
        data: &QpData,
        u: &mut DVector<f64>,
        multipliers: &mut DVector<f64>,
    ) -> ConicOutcome {
        let values = &mut self.values;
        values.fill(shape, hess, rhs, data);
        let solver = &mut self.solver;
        let updated = solver
            .update_P(&values.p_values)
            .and_then(|_| solver.update_q(&values.q))
            .and_then(|_| solver.update_A(&values.a_values))
            .and_then(|_| solver.update_b(&values.b));
        if updated.is_err() {
            return ConicOutcome::Failed {
                reason: FailureReason::Solver,
                iterations: 0,
            };
        }
        // Clarabel has internal asserts and unwraps: a panic must not escape a control
        // cycle. The caller drops this solver after a `Solver` failure.
        if catch_unwind(AssertUnwindSafe(|| solver.solve())).is_err() {
            return ConicOutcome::Failed {
                reason: FailureReason::Solver,
                iterations: 0,
            };
        }
        let solution = &self.solver.solution;
        let iterations = solution.iterations;
        let reason = match solution.status {
            SolverStatus::Solved | SolverStatus::AlmostSolved => None,
            SolverStatus::PrimalInfeasible | SolverStatus::AlmostPrimalInfeasible => {
                Some(FailureReason::Infeasible)
            }
            SolverStatus::DualInfeasible | SolverStatus::AlmostDualInfeasible => {
                Some(FailureReason::Unbounded)
            }
            SolverStatus::MaxIterations => Some(FailureReason::MaxIterations),
            SolverStatus::MaxTime => Some(FailureReason::MaxTime),
            SolverStatus::NumericalError | SolverStatus::InsufficientProgress => {
                Some(FailureReason::Numerical)
            }
            SolverStatus::Unsolved | SolverStatus::CallbackTerminated => {
                Some(FailureReason::Solver)
            }
        };
        if let Some(reason) = reason {
            return ConicOutcome::Failed { reason, iterations };
        }
        if !solution.x.iter().all(|x| x.is_finite()) {
            return ConicOutcome::Failed {
                reason: FailureReason::Numerical,
                iterations,
            };
        }
        u.as_mut_slice().copy_from_slice(&solution.x);
        multipliers.as_mut_slice().copy_from_slice(&solution.z);
        ConicOutcome::Solved {
            iterations,
            reduced_accuracy: solution.status == SolverStatus::AlmostSolved,
        }
    }
}

impl Values {
    /// Writes this cycle's values into the buffers: P = upper triangle of `hess`, q = −rhs,
    /// A_c = [I; −I; G; −C] with absent rows zeroed, b_c = [upper; −lower; h; c] with 1 for
    /// absent rows. No allocation.
    fn fill(&mut self, shape: &QpShape, hess: &DMatrix<f64>, rhs: &DVector<f64>, data: &QpData) {
        let n = shape.n;
        let mut k = 0;
        for j in 0..n {
            for i in 0..=j {
                self.p_values[k] = hess[(i, j)];
                k += 1;
            }
        }
        for j in 0..n {
            self.q[j] = -rhs[j];
        }

        let p = shape.inequalities;
        let mut k = 0;
        for j in 0..n {
            if shape.bounds {
                self.a_values[k] = if data.upper[j].is_finite() { 1.0 } else { 0.0 };
                self.a_values[k + 1] = if data.lower[j].is_finite() { -1.0 } else { 0.0 };
                k += 2;
            }
            for i in 0..p {
                self.a_values[k] = if data.h[i].is_finite() {
                    data.g[(i, j)]
                } else {
                    0.0
                };
                k += 1;
            }
            for i in 0..3 * shape.cones {
                self.a_values[k] = -data.cone_matrix[(i, j)];
                k += 1;
            }
        }

        let mut r = 0;
        if shape.bounds {
            for j in 0..n {
                self.b[j] = finite_or_one(data.upper[j]);
                self.b[n + j] = finite_or_one(-data.lower[j]);
            }
            r = 2 * n;
        }
        for i in 0..p {
            self.b[r + i] = finite_or_one(data.h[i]);
        }
        r += p;
        for i in 0..3 * shape.cones {
            self.b[r + i] = data.cone_offset[i];
        }
    }
}

/// x if finite, else 1 (the right-hand side of the trivially satisfied row 0·u ≤ 1).
fn finite_or_one(x: f64) -> f64 {
    if x.is_finite() {
        x
    } else {
        1.0
    }
}
