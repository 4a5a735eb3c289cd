//! The allocator: closed form first, clarabel when a constraint binds.

use nalgebra::{DMatrix, DVector};

use crate::conic::{ConicOutcome, ConicSolver};
use crate::dense::{
    cholesky_in_place, cholesky_solve_in_place, column_gram, mat_tr_vec, mat_vec, row_gram,
    sqrt_weighted,
};
use crate::problem::{cone_holds, row_holds, QpData, QpShape};
use crate::status::{FailureReason, Fallback, QpSettings, QpStats, QpStatus};

/// Solver of the allocation QP of a fixed [`QpShape`] (see the crate documentation for the
/// problem), holding every buffer it needs.
///
/// Each [`Allocator::solve`]:
/// 1. checks the data's dimensions and values (O(size), no allocation);
/// 2. computes u* = (AᵀWA + εI)⁻¹AᵀWb with S = W^½A by a Cholesky factorization in place,
///    in the smaller of two equivalent forms: if m ≥ n, H = SᵀS + εI = LLᵀ and u* = H⁻¹SᵀW^½b
///    (≈ n²m + n³/3 flops); if m < n, the push-through identity
///    (SᵀS + εI)⁻¹Sᵀ = Sᵀ(SSᵀ + εI)⁻¹ gives u* = Sᵀ(SSᵀ + εI)⁻¹W^½b (≈ m²n + m³/3 flops, and a
///    far better conditioned matrix when ε is small: for ε = 0 it is the minimum-norm
///    minimizer);
/// 3. returns u* with [`QpStatus::Unconstrained`] if it is feasible — nothing allocated;
/// 4. otherwise updates clarabel (built on the first such cycle, or by
///    [`Allocator::prepare_solver`]) with this cycle's values and solves. Its setup
///    (≈ 110 allocations: symbolic KKT factorization, buffers) is not repeated; an update and
///    solve allocates once (404 bytes: clarabel's internal timer map, measured by the
///    crate's `alloc` test).
pub struct Allocator {
    shape: QpShape,
    settings: QpSettings,
    /// S = W^½ A (m × n), or Sᵀ (n × m) in row form.
    s: DMatrix<f64>,
    /// W^½ b, m.
    sb: DVector<f64>,
    /// H = AᵀWA + εI, n × n (formed only when needed: m ≥ n, or for clarabel).
    hess: DMatrix<f64>,
    /// r = AᵀWb, n.
    rhs: DVector<f64>,
    /// Whether `hess` and `rhs` hold this cycle's values.
    hess_current: bool,
    /// Whether the closed form uses the m × m row form (m < n).
    row_form: bool,
    /// Cholesky factor (lower triangle) of H (n × n), or of SSᵀ + εI (m × m) in row form.
    factor: DMatrix<f64>,
    /// Right-hand side and solution of the row form, m.
    row_rhs: DVector<f64>,
    /// The unconstrained minimizer u* = H⁻¹r, n.
    closed_form: DVector<f64>,
    /// The returned vector, n.
    solution: DVector<f64>,
    /// Constraint multipliers, one per clarabel constraint row.
    multipliers: DVector<f64>,
    /// G u*, one per row of G.
    g_u: Vec<f64>,
    /// C u*, one per cone row.
    cone_u: Vec<f64>,
    /// Box of the fallback: lower and upper bounds per coordinate.
    fallback_lower: DVector<f64>,
    fallback_upper: DVector<f64>,
    conic: Option<ConicSolver>,
    stats: QpStats,
}

impl Allocator {
    /// Allocates every buffer for `shape`. Clarabel itself is built later, from real data,
    /// on the first constrained cycle or by [`Allocator::prepare_solver`].
    pub fn new(shape: QpShape, settings: QpSettings) -> Self {
        let (n, m) = (shape.n, shape.m);
        let row_form = m < n;
        let k = if row_form { m } else { n };
        Allocator {
            s: if row_form {
                DMatrix::zeros(n, m)
            } else {
                DMatrix::zeros(m, n)
            },
            sb: DVector::zeros(m),
            hess: DMatrix::zeros(n, n),
            rhs: DVector::zeros(n),
            hess_current: false,
            row_form,
            factor: DMatrix::zeros(k, k),
            row_rhs: DVector::zeros(if row_form { m } else { 0 }),
            closed_form: DVector::zeros(n),
            solution: DVector::zeros(n),
            multipliers: DVector::zeros(shape.constraint_rows()),
            g_u: vec![0.0; shape.inequalities],
            cone_u: vec![0.0; 3 * shape.cones],
            fallback_lower: DVector::zeros(n),
            fallback_upper: DVector::zeros(n),
            conic: None,
            stats: QpStats::default(),
            shape,
            settings,
        }
    }

    /// The problem's shape.
    pub fn shape(&self) -> &QpShape {
        &self.shape
    }

    /// The settings.
    pub fn settings(&self) -> &QpSettings {
        &self.settings
    }

    /// Counters of the paths taken so far.
    pub fn stats(&self) -> &QpStats {
        &self.stats
    }

    /// Whether clarabel's solver has been built.
    pub fn has_solver(&self) -> bool {
        self.conic.is_some()
    }

    /// The unconstrained minimizer u* = (AᵀWA + εI)⁻¹AᵀWb of the last solve (stale if that
    /// solve had invalid data or a singular H).
    pub fn closed_form(&self) -> &DVector<f64> {
        &self.closed_form
    }

    /// Multipliers z ≥ 0 (z ∈ SOC for the cone blocks) of the last solve, one per constraint
    /// row in the order [upper bounds (n); lower bounds (n); G rows; cone rows (3 per cone)],
    /// the box rows only if the shape has bounds. At the optimum
    /// H u − r + Σ_rows z_row · a_row = 0, where a_row is e_j for an upper bound, −e_j for a
    /// lower bound, g_i for a row of G and −C for the cone rows. All zero after an
    /// Unconstrained or Failed solve.
    pub fn multipliers(&self) -> &DVector<f64> {
        &self.multipliers
    }

    /// Builds clarabel's solver now from `data` (whose values fix clarabel's equilibration if
    /// [`QpSettings::equilibrate`] is on), so that the first constrained cycle does not pay
    /// the setup (≈ 110 allocations, ≈ 80 µs on the benchmark). Does nothing if the solver
    /// exists. Errors if the data is invalid or clarabel refuses it.
    pub fn prepare_solver(&mut self, data: &QpData) -> Result<(), String> {
        if self.conic.is_some() {
            return Ok(());
        }
        if !data.has_shape(&self.shape) || !data.is_valid() {
            return Err("data does not match the shape or has invalid values".into());
        }
        self.load_rows(data);
        self.ensure_hessian(data);
        self.build_solver(data)
    }

    /// Takes this cycle's rows: S = W^½A (stored as the closed form needs it) and W^½b; the
    /// Hessian is stale until [`Self::ensure_hessian`].
    fn load_rows(&mut self, data: &QpData) {
        sqrt_weighted(
            &data.a,
            &data.b,
            &data.weights,
            self.row_form,
            &mut self.s,
            &mut self.sb,
        );
        self.hess_current = false;
    }

    /// Forms H = SᵀS + εI and r = SᵀW^½b from this cycle's S (once per cycle).
    fn ensure_hessian(&mut self, data: &QpData) {
        if self.hess_current {
            return;
        }
        if self.row_form {
            row_gram(&self.s, data.regularization, &mut self.hess);
            mat_vec(&self.s, self.sb.as_slice(), self.rhs.as_mut_slice());
        } else {
            column_gram(&self.s, data.regularization, &mut self.hess);
            mat_tr_vec(&self.s, &self.sb, &mut self.rhs);
        }
        self.hess_current = true;
    }

    /// u* = (AᵀWA + εI)⁻¹AᵀWb into `closed_form`, in row form Sᵀ(SSᵀ + εI)⁻¹W^½b when
    /// m < n. Returns false if the factored matrix is not numerically positive definite.
    fn compute_closed_form(&mut self, data: &QpData) -> bool {
        if self.row_form {
            // self.s holds Sᵀ: SSᵀ is the Gram matrix of its columns.
            column_gram(&self.s, data.regularization, &mut self.factor);
            if !cholesky_in_place(&mut self.factor) {
                return false;
            }
            self.row_rhs.copy_from(&self.sb);
            cholesky_solve_in_place(&self.factor, &mut self.row_rhs);
            mat_vec(
                &self.s,
                self.row_rhs.as_slice(),
                self.closed_form.as_mut_slice(),
            );
        } else {
            self.ensure_hessian(data);
            self.factor
                .as_mut_slice()
                .copy_from_slice(self.hess.as_slice());
            if !cholesky_in_place(&mut self.factor) {
                return false;
            }
            self.closed_form.copy_from(&self.rhs);
            cholesky_solve_in_place(&self.factor, &mut self.closed_form);
        }
        true
    }

    fn build_solver(&mut self, data: &QpData) -> Result<(), String> {
        let conic = ConicSolver::new(&self.shape, &self.settings, &self.hess, &self.rhs, data)?;
        self.conic = Some(conic);
        self.stats.solver_builds += 1;
        Ok(())
    }

    /// Solves the QP for this cycle's `data` and returns the minimizer with its status.
    ///
    /// Unconstrained: u = (AᵀWA + εI)⁻¹AᵀWb, feasible within
    /// [`QpSettings::feasibility_tolerance`], exact. Solved: clarabel's optimum (its tolerance
    /// [`QpSettings::tolerance`]). Failed: the [`Fallback`] named in the status. Never panics;
    /// allocates nothing on the Unconstrained path.
    pub fn solve(&mut self, data: &QpData) -> (&DVector<f64>, QpStatus) {
        self.stats.solves += 1;
        let status = self.solve_inner(data);
        match status {
            QpStatus::Unconstrained => self.stats.unconstrained += 1,
            QpStatus::Solved {
                reduced_accuracy, ..
            } => {
                self.stats.solved += 1;
                if reduced_accuracy {
                    self.stats.reduced_accuracy += 1;
                }
            }
            QpStatus::Failed { .. } => self.stats.failed += 1,
        }
        (&self.solution, status)
    }

    fn solve_inner(&mut self, data: &QpData) -> QpStatus {
        self.multipliers.fill(0.0);
        if !data.has_shape(&self.shape) {
            self.solution.fill(0.0);
            return QpStatus::Failed {
                reason: FailureReason::InvalidData,
                fallback: Fallback::ClampedZero,
            };
        }
        if !data.is_valid() {
            return self.fail(data, FailureReason::InvalidData, false);
        }

        self.load_rows(data);
        let positive_definite = self.compute_closed_form(data);
        if !positive_definite {
            self.stats.not_positive_definite += 1;
        }

        if data.is_trivially_infeasible() {
            return self.fail(data, FailureReason::Infeasible, positive_definite);
        }
        if positive_definite
            && self.settings.closed_form_first
            && self.closed_form_is_feasible(data)
        {
            self.solution.copy_from(&self.closed_form);
            return QpStatus::Unconstrained;
        }

        self.ensure_hessian(data);
        if self.conic.is_none() && self.build_solver(data).is_err() {
            return self.fail(data, FailureReason::Solver, positive_definite);
        }
        let Some(conic) = self.conic.as_mut() else {
            return self.fail(data, FailureReason::Solver, positive_definite);
        };
        let outcome = conic.solve(
            &self.shape,
            &self.hess,
            &self.rhs,
            data,
            &mut self.solution,
            &mut self.multipliers,
        );
        match outcome {
            ConicOutcome::Solved {
                iterations,
                reduced_accuracy,
            } => {
                self.stats.solver_iterations += u64::from(iterations);
                QpStatus::Solved {
                    iterations,
                    reduced_accuracy,
                }
            }
            ConicOutcome::Failed { reason, iterations } => {
                self.stats.solver_iterations += u64::from(iterations);
                if reason == FailureReason::Solver {
                    // Rebuilt from fresh data on the next constrained cycle.
                    self.conic = None;
                }
                self.multipliers.fill(0.0);
                self.fail(data, reason, positive_definite)
            }
        }
    }

    /// Whether u* satisfies every row of G, the box and every cone within
    /// [`QpSettings::feasibility_tolerance`]: lhs − rhs ≤ tol·(1 + |rhs|) per row, and
    /// ‖(x, y)‖ − t ≤ tol·(1 + |t|) per cone. Rows with rhs = +∞ hold, NaN fails.
    fn closed_form_is_feasible(&mut self, data: &QpData) -> bool {
        let tol = self.settings.feasibility_tolerance;
        let u = &self.closed_form;
        for j in 0..data.upper.len() {
            if !row_holds(u[j], data.upper[j], tol) || !row_holds(-u[j], -data.lower[j], tol) {
                return false;
            }
        }
        mat_vec(&data.g, u.as_slice(), &mut self.g_u);
        if !self
            .g_u
            .iter()
            .zip(data.h.iter())
            .all(|(&gu, &h)| row_holds(gu, h, tol))
        {
            return false;
        }
        mat_vec(&data.cone_matrix, u.as_slice(), &mut self.cone_u);
        for (c, offset) in self
            .cone_u
            .chunks_exact(3)
            .zip(data.cone_offset.as_slice().chunks_exact(3))
        {
            if !cone_holds(c[0] + offset[0], c[1] + offset[1], c[2] + offset[2], tol) {
                return false;
            }
        }
        true
    }

    /// Writes the fallback into the solution: u* (if `have_closed_form`, else 0) clamped to
    /// the box of `lower`/`upper` and of the rows of G with exactly one nonzero coefficient
    /// g_ij and finite h_i (u_j ≤ h_i/g_ij if g_ij > 0, u_j ≥ h_i/g_ij if g_ij < 0). NaN
    /// entries of the data are ignored. Where the box is empty, the midpoint of the crossed
    /// bounds is used (the finite one of them if the other is infinite), so the fallback is
    /// finite.
    fn fail(&mut self, data: &QpData, reason: FailureReason, have_closed_form: bool) -> QpStatus {
        let n = self.shape.n;
        if have_closed_form {
            self.solution.copy_from(&self.closed_form);
        } else {
            self.solution.fill(0.0);
        }
        self.fallback_lower.fill(f64::NEG_INFINITY);
        self.fallback_upper.fill(f64::INFINITY);
        for j in 0..data.lower.len() {
            if data.lower[j] > self.fallback_lower[j] {
                self.fallback_lower[j] = data.lower[j];
            }
            if data.upper[j] < self.fallback_upper[j] {
                self.fallback_upper[j] = data.upper[j];
            }
        }
        for i in 0..data.g.nrows() {
            let h = data.h[i];
            if !h.is_finite() {
                continue;
            }
            let mut single = None;
            let mut count = 0;
            for j in 0..n {
                let g = data.g[(i, j)];
                if g != 0.0 {
                    count += 1;
                    single = Some((j, g));
                }
            }
            if let (1, Some((j, g))) = (count, single) {
                let bound = h / g;
                if !bound.is_finite() {
                    continue;
                }
                if g > 0.0 && bound < self.fallback_upper[j] {
                    self.fallback_upper[j] = bound;
                } else if g < 0.0 && bound > self.fallback_lower[j] {
                    self.fallback_lower[j] = bound;
                }
            }
        }
        for j in 0..n {
            let (lo, hi) = (self.fallback_lower[j], self.fallback_upper[j]);
            let x = &mut self.solution[j];
            if lo > hi {
                *x = match (lo.is_finite(), hi.is_finite()) {
                    (true, true) => 0.5 * (lo + hi),
                    (true, false) => lo,
                    (false, true) => hi,
                    (false, false) => *x,
                };
            } else if *x < lo {
                *x = lo;
            } else if *x > hi {
                *x = hi;
            }
        }
        QpStatus::Failed {
            reason,
            fallback: if have_closed_form {
                Fallback::ClampedClosedForm
            } else {
                Fallback::ClampedZero
            },
        }
    }
}
