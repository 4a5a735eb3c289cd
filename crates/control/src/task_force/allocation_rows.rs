//! The rows of the allocation: `f_est = A u + c` for the stacked task forces, and the contact
//! wrench cones on the estimated contact wrenches.

use super::{Allocation, TaskForceController};
use saffron_multibody::Data;
use saffron_tasks::mptc::{add_combination, add_combinations2, gathered_dots};
use saffron_tasks::{Task, TaskKind, TaskState};

impl TaskForceController {
    /// Fills `A` and `c` of `f_est = A u + c`, row by row of the stacked task forces.
    pub(super) fn assemble_allocation(&mut self) {
        let nu = self.a_t.nrows();
        let mut col = 0;
        for contact in &self.contact_states {
            let nv = contact.pinv_t.nrows();
            for s in 0..contact.x.len() {
                let t_cs = &contact.pinv_t.as_slice()[s * nv..(s + 1) * nv];
                for (i, &dof) in self.actuated.iter().enumerate() {
                    self.contact_b_t[(i, col)] = t_cs[dof];
                }
                col += 1;
            }
        }
        let nc = self.coupling.nrows();
        let mut row = 0;
        for state in &self.task_states {
            for r in 0..state.x.len() {
                let coupling = &mut self.coupling.as_mut_slice()[row * nc..(row + 1) * nc];
                contact_coupling(
                    state,
                    r,
                    &self.contact_states,
                    (&self.contact_supports, &self.contact_runs),
                    coupling,
                );
                let column = &mut self.a_t.as_mut_slice()[row * nu..(row + 1) * nu];
                self.c[row] = fill_row(
                    self.allocation,
                    &self.actuated,
                    state,
                    r,
                    &self.contact_states,
                    coupling,
                    column,
                );
                row += 1;
            }
        }
        if self.allocation == Allocation::ContactEstimate {
            // A = T_k Sᵀ − (T_k J_cᵀ)(T_c Sᵀ): two rows per pass over T_c Sᵀ.
            let na = self.actuated.len();
            let b = self.contact_b_t.as_slice();
            let weights = self.coupling.as_slice();
            let mut rows = self.a_t.as_mut_slice().chunks_exact_mut(nu).enumerate();
            while let Some((r0, first)) = rows.next() {
                let w0 = &weights[r0 * nc..(r0 + 1) * nc];
                match rows.next() {
                    Some((r1, second)) => add_combinations2(
                        [&mut first[..na], &mut second[..na]],
                        -1.0,
                        [w0, &weights[r1 * nc..(r1 + 1) * nc]],
                        b,
                    ),
                    None => add_combination(&mut first[..na], -1.0, w0, b),
                }
            }
        }
    }

    /// The contact wrench cones ([`crate::contact_wrench`]) on the estimated contact wrenches
    /// `w = w₀ + B τ_j` (`w₀ = T_c h − Λ_c J̇_c v`, `B = −T_c Sᵀ`), each rotated into its
    /// contact frame.
    pub(super) fn assemble_contact_constraints(&mut self, data: &Data) {
        let Some(limits) = self.settings.contact else {
            return;
        };
        let Some(contact) = self.contact_states.first() else {
            return;
        };
        let Some(TaskKind::FrameMotions { frames }) = self.contacts.first().map(|t| &t.kind) else {
            return;
        };
        let d = &mut self.qp_data;
        for (i, &frame) in frames.iter().enumerate() {
            // Component `k` of contact i's world-aligned wrench: on actuated τ_col, offset.
            let world = |k: usize, column: Option<usize>| match column {
                Some(col) => -contact.pinv[(6 * i + k, self.actuated[col])],
                None => contact.nonlinear_force[6 * i + k],
            };
            let rotation = &data.o_m_f[frame].rotation;
            limits.write_rows(d, i, self.actuated.len(), rotation, world);
        }
    }
}

/// For each stacked contact row, how many rows from it on (itself included, at most four,
/// within its contact) have the same support.
pub(super) fn same_support_runs(contacts: &[Task], supports: &[Vec<usize>]) -> Vec<usize> {
    let mut runs = Vec::with_capacity(supports.len());
    let mut row0 = 0;
    for contact in contacts {
        let rows = &supports[row0..row0 + contact.dim()];
        for (s, support) in rows.iter().enumerate() {
            let same = rows[s..].iter().take(4).take_while(|o| *o == support);
            runs.push(same.count());
        }
        row0 += contact.dim();
    }
    runs
}

/// Number of 6D contact frames among the planned contacts.
pub(super) fn contact_frame_count(contacts: &[Task]) -> usize {
    contacts
        .iter()
        .map(|t| match &t.kind {
            TaskKind::FrameMotions { frames } => frames.len(),
            _ => 0,
        })
        .sum()
}

/// `T_k J_cᵀ` for row `r` of task `k`, over all contacts: one inner product per contact row,
/// over that row's support (`supports`, stacked like the rows) only — the terms left out are
/// products with structural zeros of `J_c`, so each sum is the full one's. Consecutive rows
/// with the same support (the six rows of a frame) are summed together, up to four at a time.
fn contact_coupling(
    state: &TaskState,
    r: usize,
    contacts: &[TaskState],
    (supports, runs): (&[Vec<usize>], &[usize]),
    out: &mut [f64],
) {
    let nv = state.pinv_t.nrows();
    let t = &state.pinv_t.as_slice()[r * nv..(r + 1) * nv];
    let mut row0 = 0;
    for contact in contacts {
        let rows = contact.jacobian_t.as_slice();
        let mut s = 0;
        while s < contact.x.len() {
            let support = &supports[row0 + s];
            let same = runs[row0 + s];
            let row = |k: usize| &rows[(s + k) * nv..(s + k + 1) * nv];
            let out = &mut out[row0 + s..];
            match same {
                4 => out[..4].copy_from_slice(&gathered_dots(
                    t,
                    [row(0), row(1), row(2), row(3)],
                    support,
                )),
                2 | 3 => out[..2].copy_from_slice(&gathered_dots(t, [row(0), row(1)], support)),
                _ => out[..1].copy_from_slice(&gathered_dots(t, [row(0)], support)),
            }
            s += match same {
                4 => 4,
                2 | 3 => 2,
                _ => 1,
            };
        }
        row0 += contact.x.len();
    }
}

/// Row `r` of a task's block of `A` (written into `column`, a column of `Aᵀ`), but for the
/// contact estimate's `−(T_k J_cᵀ)(T_c Sᵀ)`, which [`TaskForceController::assemble_allocation`]
/// subtracts afterwards; returns that row's offset `c`.
fn fill_row(
    allocation: Allocation,
    actuated: &[usize],
    state: &TaskState,
    r: usize,
    contacts: &[TaskState],
    coupling: &[f64],
    column: &mut [f64],
) -> f64 {
    let nv = state.pinv_t.nrows();
    let t = &state.pinv_t.as_slice()[r * nv..(r + 1) * nv];
    for (a, &dof) in column.iter_mut().zip(actuated) {
        *a = t[dof];
    }
    match allocation {
        Allocation::ContactEstimate => {
            // c = (T_k J_cᵀ) (T_c h − Λ_c J̇_c v).
            let mut offset = 0.0;
            let nonlinear = contacts.iter().flat_map(|c| c.nonlinear_force.iter());
            for (&weight, &h_s) in coupling.iter().zip(nonlinear) {
                offset += weight * h_s;
            }
            offset
        }
        Allocation::PseudoControl => {
            // A = T_k [Sᵀ  J_cᵀ],  c = 0.
            column[actuated.len()..].copy_from_slice(coupling);
            0.0
        }
    }
}
