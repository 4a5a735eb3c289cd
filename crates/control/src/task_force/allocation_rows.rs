//! The rows of the allocation: `f_est = A u + c` for the stacked task forces, and the contact
//! wrench cones on the estimated contact wrenches.

use super::{Allocation, TaskForceController};
use saffron_multibody::Data;
use saffron_tasks::mptc::{add_combination, add_combinations2};
use saffron_tasks::state::support_runs;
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
                let na = self.actuated.len();
                let b_col = &mut self.contact_b_t.as_mut_slice()[col * na..(col + 1) * na];
                self.actuated.select(t_cs, b_col);
                col += 1;
            }
        }
        let nc = self.coupling.nrows();
        // The planned contacts' T_c h − Λ_c J̇_c v, stacked, for the offsets c.
        let mut s = 0;
        for contact in &self.contact_states {
            let rows = contact.x.len();
            self.contact_nonlinear
                .rows_mut(s, rows)
                .copy_from(&contact.nonlinear_force);
            s += rows;
        }
        let mut row = 0;
        for state in &self.task_states {
            for r in 0..state.x.len() {
                let coupling = &mut self.coupling.as_mut_slice()[row * nc..(row + 1) * nc];
                contact_coupling(
                    state,
                    r,
                    &self.contact_states,
                    &self.contact_blocks,
                    coupling,
                );
                let column = &mut self.a_t.as_mut_slice()[row * nu..(row + 1) * nu];
                self.c[row] = fill_row(
                    self.allocation,
                    &self.actuated,
                    state,
                    r,
                    self.contact_nonlinear.as_slice(),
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

/// The actuated DoFs ([`super::actuated_dofs`]; the slice of them through `Deref`), and whether
/// they are one contiguous range (every joint but a free-flyer root), where selecting them is
/// a copy.
pub(crate) struct ActuatedDofs {
    dofs: Vec<usize>,
    contiguous: bool,
}

impl std::ops::Deref for ActuatedDofs {
    type Target = [usize];

    fn deref(&self) -> &[usize] {
        &self.dofs
    }
}

impl ActuatedDofs {
    pub(super) fn new(dofs: Vec<usize>) -> Self {
        let contiguous = dofs.windows(2).all(|w| w[1] == w[0] + 1);
        ActuatedDofs { dofs, contiguous }
    }

    /// `out[i] = values[dofs[i]]`, `S values` for the selection `S` of the actuated DoFs.
    pub(super) fn select(&self, values: &[f64], out: &mut [f64]) {
        match (self.contiguous, self.dofs.first()) {
            (true, Some(&first)) => out.copy_from_slice(&values[first..first + self.dofs.len()]),
            _ => {
                for (o, &dof) in out.iter_mut().zip(&self.dofs) {
                    *o = values[dof];
                }
            }
        }
    }
}

/// Consecutive rows of one planned contact with one support ([`Task::row_supports`]): a
/// frame's six, a point's three.
pub(super) struct ContactBlock {
    /// The planned contact, and its first row of the block.
    contact: usize,
    first: usize,
    rows: usize,
    /// The DoFs where the block's rows of `J_c` can be non-zero, ascending.
    support: Vec<usize>,
}

/// The planned contacts' rows in [`ContactBlock`]s, in stacked order, from the row supports
/// their states hold.
pub(super) fn contact_blocks(contacts: &[TaskState]) -> Vec<ContactBlock> {
    let mut blocks = Vec::new();
    for (contact, state) in contacts.iter().enumerate() {
        for (first, rows) in support_runs(&state.supports) {
            blocks.push(ContactBlock {
                contact,
                first,
                rows,
                support: state.supports[first].clone(),
            });
        }
    }
    blocks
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

/// `T_k J_cᵀ` for row `r` of task `k`, over all contacts: each entry the inner product of the
/// task row with a contact row over that row's support only — the terms left out are products
/// with structural zeros of `J_c`, so each sum is the full one's, in the order of the DoFs.
/// A block's rows are summed together: at each DoF of the support, the block's entries of
/// `J_c` are one contiguous slice of its column.
fn contact_coupling(
    state: &TaskState,
    r: usize,
    contacts: &[TaskState],
    blocks: &[ContactBlock],
    out: &mut [f64],
) {
    let nv = state.pinv_t.nrows();
    let t = &state.pinv_t.as_slice()[r * nv..(r + 1) * nv];
    let mut row0 = 0;
    for block in blocks {
        let contact = &contacts[block.contact];
        let jacobian = (contact.jacobian.as_slice(), contact.x.len());
        let out = &mut out[row0..row0 + block.rows];
        let support = &block.support;
        match block.rows {
            6 => out.copy_from_slice(&block_dots::<6>(t, jacobian, block.first, support)),
            3 => out.copy_from_slice(&block_dots::<3>(t, jacobian, block.first, support)),
            // Any other block row by row, each row's sum as in a block.
            _ => {
                for (k, entry) in out.iter_mut().enumerate() {
                    *entry = block_dots::<1>(t, jacobian, block.first + k, support)[0];
                }
            }
        }
        row0 += block.rows;
    }
}

/// [`contact_coupling`] of `K` consecutive contact rows from `first`, its sums in registers:
/// `[Σ_(i ∈ support) t_i J_(first + k, i)]_k`, for `J` column-major with `dim` rows.
#[inline(always)]
fn block_dots<const K: usize>(
    t: &[f64],
    (jacobian, dim): (&[f64], usize),
    first: usize,
    support: &[usize],
) -> [f64; K] {
    let mut sums = [0.0; K];
    for &dof in support {
        let x = t[dof];
        let column = &jacobian[dof * dim + first..][..K];
        for (sum, &j) in sums.iter_mut().zip(column) {
            *sum += x * j;
        }
    }
    sums
}

/// Row `r` of a task's block of `A` (written into `column`, a column of `Aᵀ`), but for the
/// contact estimate's `−(T_k J_cᵀ)(T_c Sᵀ)`, which [`TaskForceController::assemble_allocation`]
/// subtracts afterwards; returns that row's offset `c` (`contact_nonlinear`: the planned
/// contacts' `T_c h − Λ_c J̇_c v`, stacked).
fn fill_row(
    allocation: Allocation,
    actuated: &ActuatedDofs,
    state: &TaskState,
    r: usize,
    contact_nonlinear: &[f64],
    coupling: &[f64],
    column: &mut [f64],
) -> f64 {
    let nv = state.pinv_t.nrows();
    let t = &state.pinv_t.as_slice()[r * nv..(r + 1) * nv];
    actuated.select(t, &mut column[..actuated.len()]);
    match allocation {
        Allocation::ContactEstimate => {
            // c = (T_k J_cᵀ) (T_c h − Λ_c J̇_c v).
            let mut offset = 0.0;
            for (&weight, &h_s) in coupling.iter().zip(contact_nonlinear) {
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

#[cfg(test)]
mod tests {
    use super::*;
    use saffron_multibody::{compute_all_terms, load_urdf, Model, Root};
    use saffron_tasks::mptc::{dot, update_task_dynamics};

    fn biped() -> Model {
        let urdf = concat!(env!("CARGO_MANIFEST_DIR"), "/../../models/biped.urdf");
        load_urdf(urdf, Root::FreeFlyer).unwrap()
    }

    /// Every entry of `T_k J_cᵀ` summed over its block's support is the full inner product
    /// of the task row with the contact row (the same value; only a zero's sign could differ).
    #[test]
    fn each_coupling_entry_is_the_full_inner_product_of_its_rows() {
        let model = biped();
        let mut data = Data::new(&model);
        let mut q = model.neutral();
        q[2] = 0.98;
        for (i, value) in q.iter_mut().enumerate().skip(7) {
            *value = 0.1 * (i as f64).sin();
        }
        let v: Vec<f64> = (0..model.nv()).map(|i| 0.2 * (i as f64).cos()).collect();
        compute_all_terms(&model, &mut data, q.as_slice(), &v);
        let contacts = [Task::contact_frames(&model, &["left_sole", "right_sole"]).unwrap()];
        let task = Task::relative_com_to_frame(&model, "left_sole", &[0, 1, 2]).unwrap();
        let mut states: Vec<TaskState> = contacts
            .iter()
            .chain([&task])
            .map(|t| TaskState::new(&model, t))
            .collect();
        for (t, state) in contacts.iter().chain([&task]).zip(&mut states) {
            t.update_kinematics(&model, &data, q.as_slice(), &v, state);
            update_task_dynamics(&model, &data, state).unwrap();
        }
        let (contact_states, task_state) = states.split_at(1);
        let blocks = contact_blocks(contact_states);
        assert_eq!(blocks.iter().map(|b| b.rows).collect::<Vec<_>>(), [6, 6]);
        let (contact, task_state) = (&contact_states[0], &task_state[0]);
        let nv = model.nv();
        let mut coupling = vec![f64::NAN; 12];
        let mut non_zero = 0;
        for r in 0..3 {
            contact_coupling(task_state, r, contact_states, &blocks, &mut coupling);
            let t = &task_state.pinv_t.as_slice()[r * nv..(r + 1) * nv];
            for (s, &entry) in coupling.iter().enumerate() {
                let j = &contact.jacobian_t.as_slice()[s * nv..(s + 1) * nv];
                assert_eq!(entry, dot(t, j), "task row {r}, contact row {s}");
                non_zero += usize::from(entry != 0.0);
            }
        }
        assert!(non_zero > 30, "{non_zero} of 36 entries non-zero");
    }

    #[test]
    fn a_contiguous_selection_is_a_copy_and_a_scattered_one_gathers() {
        let values = [10.0, 11.0, 12.0, 13.0, 14.0];
        let mut out = [0.0; 3];
        ActuatedDofs::new(vec![1, 2, 3]).select(&values, &mut out);
        assert_eq!(out, [11.0, 12.0, 13.0]);
        ActuatedDofs::new(vec![0, 2, 4]).select(&values, &mut out);
        assert_eq!(out, [10.0, 12.0, 14.0]);
    }
}
