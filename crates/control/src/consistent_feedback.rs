//! The impedance of some tasks applied through the planned contacts' dynamics: the paper's
//! task-force structure (eqs. 56–57) generalized to articulated robots.
//!
//! For the stacked coordinates `x_p` of the chosen tasks (Jacobian `J_p`, block-diagonal
//! free-floating task inertia `Λ_p = diag(Λ_k)`) and their impedance force
//! `f_fb = D x̃̇ + K x̃`, the joint torques are
//!
//! `τ_fb = S J_pᵀ F`,  `Φ_s F = Λ_p⁻¹ f_fb`,  `Φ_s = J_p M⁻¹ N_cᵀ Sᵀ S J_pᵀ`,
//!
//! with `N_cᵀ = I − J_cᵀ Λ_c J_c M⁻¹` the planned contacts' dynamically consistent null-space
//! projector (`M⁻¹ N_cᵀ` is the inverse inertia of the robot with its contacts held). While
//! the contacts hold, the feedback alone gives `Λ_k ẍ_k = f_fb,k` on every chosen task:
//! the task error dynamics of eq. (18) exactly, decoupled between the chosen tasks. When the
//! contacts are lost the same torques give `Λ_p ẍ_p = G f_fb` with
//! `G = Λ_p Φ_f Φ_s⁻¹ Λ_p⁻¹`, `Φ_f = J_p M⁻¹ Sᵀ S J_pᵀ`. For coordinates that are functions
//! of the joints alone (`Sᵀ S J_pᵀ = J_pᵀ`) `Φ_f` and `Φ_s` are symmetric positive definite
//! and `G` is similar to their product `Φ_f Φ_s⁻¹`, whose eigenvalues are real and positive:
//! the feedback stays a feedback in flight, amplified by how much lighter the task is without
//! its contacts. On SAFF (one joint, one task) every right inverse of the allocation is the
//! same and this is eq. (57); `G = m/m₂` is eq. (64)'s gain factor.
//!
//! `G`'s eigenvalues are the ratios of the task's stance inertia to its flight inertia, mode
//! by mode: on the biped with the CoM in the stance sole's axes and the trunk orientation
//! relative to it, 1.6 to 1.4·10⁴ (turning the trunk relative to the held sole takes the
//! whole body in stance, only the foot in flight). A sampled loop cannot follow a gain that
//! grows 10⁴-fold at the contact loss, so the law is bounded by a blend towards the flight
//! map: `((1 − β) Φ_s + β Φ_f) F = Λ_p⁻¹ f_fb` with `β = 1/G_max`. Where `Φ_s` and `Φ_f`
//! share a mode with ratio `g`, the stance gain is `1/(1 − β + β g)` (exact, 1, for
//! `g ≪ G_max`) and the flight gain `g/(1 − β + β g) < G_max`; `β = 1` is the passive law
//! for coordinates of the joints alone (`Φ_f = Λ_p⁻¹`, `F = f_fb`).
//!
//! Coordinates that the planned contacts fix (one held sole relative to the other) have a
//! singular `Φ_s` and cannot be chosen; they keep the passive law.

use nalgebra::{DMatrix, DVector};
use saffron_multibody::{cholesky, Data, Model};
use saffron_tasks::mptc::dot;
use saffron_tasks::TaskState;

/// Buffers and the chosen tasks of the dynamically consistent feedback.
#[derive(Clone, Debug)]
pub struct ConsistentFeedback {
    /// Indices of the chosen tasks, in stacking order.
    tasks: Vec<usize>,
    /// The blend `β = 1/G_max` towards the flight map.
    blend: f64,
    /// `Φ_f` of the cycle, for the blend.
    flight: DMatrix<f64>,
    /// `Sᵀ S J_pᵀ`, then overwritten with `M⁻¹ Sᵀ S J_pᵀ` (nv × m).
    actuated_jt: DMatrix<f64>,
    minv_actuated_jt: DMatrix<f64>,
    /// `J_c M⁻¹ Sᵀ S J_pᵀ` and `Λ_c` times it (contact rows × m).
    contact_response: DMatrix<f64>,
    lambda_response: DMatrix<f64>,
    /// `Φ_s` (m × m) and the right side / solution `F`.
    phi: DMatrix<f64>,
    force: DVector<f64>,
}

/// Why the consistent feedback cannot be applied.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct SingularStanceTasks;

impl ConsistentFeedback {
    /// Buffers for the tasks `tasks` (indices into the controller's tasks, `dims` their
    /// dimensions) on `model` with `contact_rows` planned contact rows, the flight gain
    /// bounded by `max_flight_gain` (`G_max ≥ 1`; infinite: the unblended law).
    pub fn new(
        model: &Model,
        tasks: &[usize],
        dims: &[usize],
        contact_rows: usize,
        max_flight_gain: f64,
    ) -> Self {
        let m: usize = tasks.iter().map(|&k| dims[k]).sum();
        let nv = model.nv();
        ConsistentFeedback {
            tasks: tasks.to_vec(),
            blend: 1.0 / max_flight_gain.max(1.0),
            flight: DMatrix::zeros(m, m),
            actuated_jt: DMatrix::zeros(nv, m),
            minv_actuated_jt: DMatrix::zeros(nv, m),
            contact_response: DMatrix::zeros(contact_rows, m),
            lambda_response: DMatrix::zeros(contact_rows, m),
            phi: DMatrix::zeros(m, m),
            force: DVector::zeros(m),
        }
    }

    /// Whether task `k` is one of the chosen tasks.
    pub fn applies_to(&self, k: usize) -> bool {
        self.tasks.contains(&k)
    }

    /// Adds `S J_pᵀ F` to `torque` (one entry per actuated DoF, `actuated` their indices in
    /// `v`), for the chosen tasks' impedance forces `feedback[k]`, with `tasks` and `contacts`
    /// updated for this cycle ([`saffron_tasks::mptc::update_task_dynamics`]) and `data`
    /// holding the factors of `M`. One stacked contact task is exact; several are treated as
    /// independent.
    pub fn add_torque(
        &mut self,
        (model, data): (&Model, &Data),
        (tasks, contacts): (&[TaskState], &[TaskState]),
        feedback: &[DVector<f64>],
        actuated: &[usize],
        torque: &mut DVector<f64>,
    ) -> Result<(), SingularStanceTasks> {
        if self.tasks.is_empty() {
            return Ok(());
        }
        self.stance_map(model, data, tasks, contacts, actuated);
        let beta = self.blend;
        for (phi, &flight) in self.phi.iter_mut().zip(self.flight.iter()) {
            *phi = (1.0 - beta) * *phi + beta * flight;
        }
        self.task_space_accelerations(tasks, feedback);
        if !solve_in_place(&mut self.phi, &mut self.force) {
            return Err(SingularStanceTasks);
        }
        let nv = model.nv();
        let jt = self.actuated_jt.as_slice();
        for (r, &f) in self.force.iter().enumerate() {
            let column = &jt[r * nv..(r + 1) * nv];
            for (t, &dof) in torque.iter_mut().zip(actuated) {
                *t += column[dof] * f;
            }
        }
        Ok(())
    }

    /// `Φ_s = J_p M⁻¹ Sᵀ S J_pᵀ − Σ_c (J_p M⁻¹ J_cᵀ) Λ_c (J_c M⁻¹ Sᵀ S J_pᵀ)` (m × m) for
    /// `tasks` and `contacts` updated this cycle (with no contacts, `Φ_f`, which is also
    /// kept for the blend).
    pub fn stance_map(
        &mut self,
        model: &Model,
        data: &Data,
        tasks: &[TaskState],
        contacts: &[TaskState],
        actuated: &[usize],
    ) -> &DMatrix<f64> {
        let nv = model.nv();
        // Sᵀ S J_pᵀ: the chosen tasks' Jᵀ columns on the actuated DoFs only.
        self.actuated_jt.fill(0.0);
        let mut col = 0;
        for &k in &self.tasks {
            let jt = tasks[k].jacobian_t.as_slice();
            for r in 0..tasks[k].x.len() {
                let source = &jt[r * nv..(r + 1) * nv];
                for &dof in actuated {
                    self.actuated_jt[(dof, col)] = source[dof];
                }
                col += 1;
            }
        }
        self.minv_actuated_jt.copy_from(&self.actuated_jt);
        for column in self.minv_actuated_jt.as_mut_slice().chunks_exact_mut(nv) {
            cholesky::solve_in_place(model, data, column);
        }
        let y = self.minv_actuated_jt.as_slice();
        for_each_task_row(&self.tasks, tasks, nv, |r, jt_r| {
            for c in 0..col {
                self.flight[(r, c)] = dot(jt_r, &y[c * nv..(c + 1) * nv]);
            }
        });
        self.phi.copy_from(&self.flight);
        for contact in contacts {
            let nc = contact.x.len();
            let jc_t = contact.jacobian_t.as_slice();
            let minv_jc_t = contact.minv_jt.as_slice();
            for c in 0..col {
                for s in 0..nc {
                    self.contact_response[(s, c)] =
                        dot(&jc_t[s * nv..(s + 1) * nv], &y[c * nv..(c + 1) * nv]);
                }
            }
            for c in 0..col {
                for s in 0..nc {
                    self.lambda_response[(s, c)] = (0..nc)
                        .map(|t| contact.inertia[(s, t)] * self.contact_response[(t, c)])
                        .sum();
                }
            }
            for_each_task_row(&self.tasks, tasks, nv, |r, jt_r| {
                for s in 0..nc {
                    let coupling = dot(jt_r, &minv_jc_t[s * nv..(s + 1) * nv]);
                    for c in 0..col {
                        self.phi[(r, c)] -= coupling * self.lambda_response[(s, c)];
                    }
                }
            });
        }
        &self.phi
    }

    /// `Λ_p⁻¹ f_fb` into `force`: per task `(J_k M⁻¹ J_kᵀ) f_fb,k`.
    fn task_space_accelerations(&mut self, tasks: &[TaskState], feedback: &[DVector<f64>]) {
        let mut row = 0;
        for &k in &self.tasks {
            let state = &tasks[k];
            let nv = state.jacobian_t.nrows();
            let n = state.x.len();
            let jt = state.jacobian_t.as_slice();
            let minv_jt = state.minv_jt.as_slice();
            for r in 0..n {
                self.force[row + r] = (0..n)
                    .map(|s| {
                        dot(&jt[r * nv..(r + 1) * nv], &minv_jt[s * nv..(s + 1) * nv])
                            * feedback[k][s]
                    })
                    .sum();
            }
            row += n;
        }
    }
}

/// Calls `f(row, Jᵀ column)` for every row of the chosen tasks, in stacking order.
fn for_each_task_row(
    chosen: &[usize],
    tasks: &[TaskState],
    nv: usize,
    mut f: impl FnMut(usize, &[f64]),
) {
    let mut row = 0;
    for &k in chosen {
        let jt = tasks[k].jacobian_t.as_slice();
        for r in 0..tasks[k].x.len() {
            f(row, &jt[r * nv..(r + 1) * nv]);
            row += 1;
        }
    }
}

/// Solves `a x = b` in place (`b` becomes `x`, `a` is destroyed) by Gaussian elimination with
/// partial pivoting; false when a pivot is zero relative to the matrix's largest entry.
fn solve_in_place(a: &mut DMatrix<f64>, b: &mut DVector<f64>) -> bool {
    let n = a.nrows();
    let scale = a.iter().fold(0.0_f64, |s, x| s.max(x.abs()));
    for k in 0..n {
        let (pivot_row, pivot) = (k..n)
            .map(|r| (r, a[(r, k)].abs()))
            .fold((k, -1.0), |best, x| if x.1 > best.1 { x } else { best });
        if pivot.is_nan() || pivot <= 1e-12 * scale {
            return false;
        }
        if pivot_row != k {
            a.swap_rows(k, pivot_row);
            b.swap_rows(k, pivot_row);
        }
        for r in k + 1..n {
            let factor = a[(r, k)] / a[(k, k)];
            if factor != 0.0 {
                for c in k..n {
                    a[(r, c)] -= factor * a[(k, c)];
                }
                b[r] -= factor * b[k];
            }
        }
    }
    for k in (0..n).rev() {
        let tail: f64 = (k + 1..n).map(|c| a[(k, c)] * b[c]).sum();
        b[k] = (b[k] - tail) / a[(k, k)];
    }
    true
}
