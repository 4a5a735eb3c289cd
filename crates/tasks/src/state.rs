//! The buffers of one task: its coordinates and their dynamics, allocated once, reused every cycle.

use crate::task::{Task, TaskKind};
use nalgebra::{DMatrix, DVector, Matrix6xX};
use saffron_multibody::{JointKind, Model};

/// Everything MPTC computes for one task at one state; allocated once, reused every cycle.
#[derive(Clone, Debug)]
pub struct TaskState {
    /// Task coordinate `x`.
    pub x: DVector<f64>,
    /// Task velocity `ẋ = J v`.
    pub xdot: DVector<f64>,
    /// Task Jacobian `J` (dim × nv).
    pub jacobian: DMatrix<f64>,
    /// Bias acceleration `J̇ v`.
    pub bias: DVector<f64>,
    /// `Jᵀ` (nv × dim), contiguous columns.
    pub jacobian_t: DMatrix<f64>,
    /// `M⁻¹ Jᵀ` (nv × dim); not formed for a posture over every joint of a free-flyer robot.
    pub minv_jt: DMatrix<f64>,
    /// Task inertia `Λ = (J M⁻¹ Jᵀ)⁻¹` (the paper's `M_k`).
    pub inertia: DMatrix<f64>,
    /// Dynamically consistent pseudo-inverse of `Jᵀ`, `T = Λ J M⁻¹` (eq. 15).
    pub pinv: DMatrix<f64>,
    /// `Tᵀ` (nv × dim), contiguous columns.
    pub pinv_t: DMatrix<f64>,
    /// Gravity task force `T τ_g` (first term of eq. 16).
    pub gravity_force: DVector<f64>,
    /// Nonlinear task force `T h − Λ J̇ v`.
    pub nonlinear_force: DVector<f64>,
    pub(crate) frame_jacobian: Matrix6xX<f64>,
    /// A posture task over every joint of a free-flyer robot, in DoF order: its task dynamics
    /// have a closed form (see [`crate::mptc::update_task_dynamics`]).
    pub(crate) full_posture: bool,
    /// `(M_bb⁻¹ M_bj)ᵀ` (dim × 6) of the closed form.
    pub(crate) base_coupling_t: DMatrix<f64>,
    /// One row of `Λ⁻¹` while it is formed (dim).
    pub(crate) row_scratch: Vec<f64>,
    /// [`Task::row_supports`] of the task.
    pub supports: Vec<Vec<usize>>,
}

impl TaskState {
    pub fn new(model: &Model, task: &Task) -> TaskState {
        let (n, nv) = (task.dim(), model.nv());
        let mut state = TaskState {
            x: DVector::zeros(n),
            xdot: DVector::zeros(n),
            jacobian: DMatrix::zeros(n, nv),
            bias: DVector::zeros(n),
            jacobian_t: DMatrix::zeros(nv, n),
            minv_jt: DMatrix::zeros(nv, n),
            inertia: DMatrix::zeros(n, n),
            pinv: DMatrix::zeros(n, nv),
            pinv_t: DMatrix::zeros(nv, n),
            gravity_force: DVector::zeros(n),
            nonlinear_force: DVector::zeros(n),
            frame_jacobian: Matrix6xX::zeros(nv),
            full_posture: is_full_posture(model, task),
            base_coupling_t: DMatrix::zeros(n, 6),
            row_scratch: vec![0.0; n],
            supports: task.row_supports(model),
        };
        if state.full_posture {
            // The constant blocks of the closed form: T = [−Xᵀ, I], Tᵀ, Jᵀ = [0; I].
            for r in 0..n {
                state.pinv[(r, 6 + r)] = 1.0;
                state.pinv_t[(6 + r, r)] = 1.0;
                state.jacobian_t[(6 + r, r)] = 1.0;
            }
        }
        state
    }
}

impl TaskState {
    /// `out ← Jᵀ f` for a task force `f`, each entry `Σ_r J_rc f_r` summed in row order over
    /// the rows whose support holds DoF `c` (the other terms are products with zeros of `J`):
    /// for a posture one term per DoF instead of a dense `nv × dim` product.
    pub fn jacobian_tr_mul(&self, f: &DVector<f64>, out: &mut DVector<f64>) {
        out.fill(0.0);
        for (r, support) in self.supports.iter().enumerate() {
            for &c in support {
                out[c] += self.jacobian[(r, c)] * f[r];
            }
        }
    }
}

/// The runs of consecutive rows with one support (a frame's six rows, a point's three) in
/// `supports` ([`TaskState::supports`]), as `(first row, rows)`, in order.
pub fn support_runs(supports: &[Vec<usize>]) -> impl Iterator<Item = (usize, usize)> + '_ {
    let mut first = 0;
    std::iter::from_fn(move || {
        let support = supports.get(first)?;
        let rows = supports[first..]
            .iter()
            .take_while(|s| *s == support)
            .count();
        let run = (first, rows);
        first += rows;
        Some(run)
    })
}

/// Whether `task` is a posture over all joints of a free-flyer robot, row r on DoF 6 + r.
fn is_full_posture(model: &Model, task: &Task) -> bool {
    let TaskKind::JointPosture { joints } = &task.kind else {
        return false;
    };
    model.joints().first().map(|j| j.kind) == Some(JointKind::FreeFlyer)
        && joints.len() + 6 == model.nv()
        && joints
            .iter()
            .enumerate()
            .all(|(r, &j)| model.joints()[j].idx_v == 6 + r && model.joints()[j].nv() == 1)
}
