//! The stacked least-squares rows of the tasks and the contact constraint rows, in `τ`.

use super::anchoring::pose_error;
use super::products::gemm;
use super::InverseDynamicsController;
use crate::contact_wrench::ContactConstraints;
use nalgebra::{DMatrix, DVector};
use saffron_multibody::spatial::log3;
use saffron_multibody::Data;
use saffron_qp::QpData;
use saffron_tasks::TaskState;

/// Rows of the stacked least-squares problem.
#[derive(Clone, Copy, Debug)]
pub(super) struct Layout {
    pub(super) trunk: usize,
    pub(super) feet: usize,
    pub(super) posture: usize,
    pub(super) wrenches: usize,
    pub(super) rows: usize,
}

impl Layout {
    pub(super) fn new(feet: usize, na: usize) -> Self {
        let trunk = 3;
        let feet_row = trunk + 3;
        let posture = feet_row + 6 * feet;
        let wrenches = posture + na;
        Layout {
            trunk,
            feet: feet_row,
            posture,
            wrenches,
            rows: wrenches + 6 * feet,
        }
    }
}

impl InverseDynamicsController {
    /// The least-squares rows of every task, in the order of [`Layout`].
    pub(super) fn assemble_costs(&mut self, data: &Data, v: &[f64]) {
        let g = &self.gains;
        let accel = (&self.acceleration_map, &self.acceleration_offset);
        let d = &mut self.qp_data;
        let layout = self.layout;
        // CoM.
        let [x_ref, xd_ref, xdd_ref] = &self.com_reference;
        let (x, xd) = (&self.com_state.x, &self.com_state.xdot);
        for axis in 0..3 {
            let kd = g.com_kd[if axis == 2 { 1 } else { 0 }];
            self.com_desired[axis] =
                xdd_ref[axis] + g.com_kp * (x_ref[axis] - x[axis]) + kd * (xd_ref[axis] - xd[axis]);
        }
        let desired = self.com_desired;
        // In flight the CoM accelerates with gravity whatever the torques: its rows would only
        // trade the reachable tasks against an unreachable one.
        let standing = self.active.iter().any(|&a| a);
        let com_weight = if standing { g.com_weight } else { 0.0 };
        task_rows(
            d,
            0,
            &self.com_state,
            0,
            desired.as_slice(),
            com_weight,
            accel,
        );
        // Trunk orientation.
        let rotation = data.o_m_f[self.trunk_frame].rotation;
        let turn = log3(&(self.trunk_reference * rotation.transpose()));
        let omega = self.trunk_state.xdot.fixed_rows::<3>(3);
        let alpha = turn * g.orientation_kp - omega * g.orientation_kd;
        let weight = g.orientation_weight;
        task_rows(
            d,
            layout.trunk,
            &self.trunk_state,
            3,
            alpha.as_slice(),
            weight,
            accel,
        );
        // Poses of the inactive feet.
        for (foot, state) in self.foot_states.iter().enumerate() {
            let row = layout.feet + 6 * foot;
            if self.active[foot] {
                clear_rows(d, row, 6);
                continue;
            }
            let frame = self.foot_frames[foot];
            let error = pose_error(&data.o_m_f[frame], &self.foot_references[foot]);
            let twist = state.xdot.fixed_rows::<6>(0);
            let desired = -error * g.foot_kp - twist * g.foot_kd;
            task_rows(d, row, state, 0, desired.as_slice(), g.foot_weight, accel);
        }
        // Posture: the actuated rows of v̇(τ).
        let m = layout.rows;
        for (r, &dof) in self.actuated.iter().enumerate() {
            let row = layout.posture + r;
            let joint_q = self.posture_state.x[r];
            let desired =
                g.posture_kp * (self.posture_reference[r] - joint_q) - g.posture_kd * v[dof];
            for (j, column) in d.a.as_mut_slice().chunks_exact_mut(m).enumerate() {
                column[row] = self.acceleration_map[(dof, j)];
            }
            d.b[row] = desired - self.acceleration_offset[dof];
            d.weights[row] = g.posture_weight;
        }
        // Wrench regularization: w(τ) of the active feet.
        let k = self.active.iter().filter(|&&a| a).count();
        let block = &self.blocks[k];
        self.wrench_reference[2] = self.weight / k.max(1) as f64;
        let mut slot = 0;
        for foot in 0..self.active.len() {
            let row = layout.wrenches + 6 * foot;
            if !self.active[foot] {
                clear_rows(d, row, 6);
                continue;
            }
            for r in 0..6 {
                for (j, column) in d.a.as_mut_slice().chunks_exact_mut(m).enumerate() {
                    column[row + r] = block.map[(6 * slot + r, j)];
                }
                d.b[row + r] = self.wrench_reference[r] - block.offset[6 * slot + r];
                d.weights[row + r] = g.wrench_weight;
            }
            slot += 1;
        }
        d.regularization = g.torque_weight;
    }

    /// The contact wrench cones ([`crate::contact_wrench`]) of the active feet on `w(τ)`, in
    /// each foot's frame; inactive feet get rows that always hold.
    pub(super) fn assemble_constraints(&mut self, data: &Data) {
        let limits = self.contact;
        let block = &self.blocks[self.active.iter().filter(|&&a| a).count()];
        let d = &mut self.qp_data;
        let na = self.actuated.len();
        let mut slot = 0;
        for (foot, &frame) in self.foot_frames.iter().enumerate() {
            if !self.active[foot] {
                ContactConstraints::clear_rows(d, foot);
                continue;
            }
            // Component `k` of the foot's world-aligned wrench, on τ_j or the offset.
            let world = |k: usize, column: Option<usize>| match column {
                Some(j) => block.map[(6 * slot + k, j)],
                None => block.offset[6 * slot + k],
            };
            limits.write_rows(d, foot, na, &data.o_m_f[frame].rotation, world);
            slot += 1;
        }
    }
}

/// Rows `row..row + rows` of the least squares as `√weight (J v̇(τ) + J̇ v − ẍ_des)`: the task
/// Jacobian rows `jacobian_row..` of `state` on `v̇(τ) = offset + map τ` (`accel`), with
/// `ẍ_des` in `desired`.
fn task_rows(
    d: &mut QpData,
    row: usize,
    state: &TaskState,
    jacobian_row: usize,
    desired: &[f64],
    weight: f64,
    accel: (&DMatrix<f64>, &DVector<f64>),
) {
    let (map, offset) = accel;
    let (rows, m, nv) = (desired.len(), d.a.nrows(), map.nrows());
    gemm(
        d.a.as_mut_slice(),
        m,
        row,
        0.0,
        1.0,
        &state.jacobian,
        jacobian_row,
        rows,
        map.as_slice(),
        nv,
    );
    for (r, &acceleration) in desired.iter().enumerate() {
        let jr = jacobian_row + r;
        let drift: f64 = (0..nv).map(|c| state.jacobian[(jr, c)] * offset[c]).sum();
        d.b[row + r] = acceleration - state.bias[jr] - drift;
        d.weights[row + r] = weight;
    }
}

/// Rows that do not count (zero, weight 0).
fn clear_rows(d: &mut QpData, row: usize, rows: usize) {
    for r in row..row + rows {
        d.a.row_mut(r).fill(0.0);
        d.b[r] = 0.0;
        d.weights[r] = 0.0;
    }
}
