//! Task coordinates `x`, Jacobian `J`, velocity `J v` and bias `J̇ v` at one state (Sec. IV).

use crate::state::{support_runs, TaskState};
use crate::task::{Task, TaskKind};
use nalgebra::{DMatrix, DVector, Dyn, Matrix, RawStorage, Vector3, Vector6, U3};
use saffron_multibody::{self as mb, Data, Model, Pass};

impl Task {
    /// Task coordinate, Jacobian, velocity and bias from a `data` prepared by
    /// [`saffron_multibody::compute_all_terms`] at `(q, v)`.
    pub fn update_kinematics(
        &self,
        model: &Model,
        data: &Data,
        q: &[f64],
        v: &[f64],
        state: &mut TaskState,
    ) {
        debug_assert!(
            [
                Pass::FramePlacements,
                Pass::SubtreeMasses,
                Pass::Accelerations
            ]
            .into_iter()
            .all(|pass| data.holds(pass)),
            "Task::update_kinematics: data is not prepared by compute_all_terms for this state"
        );
        state.x.as_mut_slice().fill(0.0);
        state.bias.as_mut_slice().fill(0.0);
        state.jacobian.as_mut_slice().fill(0.0);
        match &self.kind {
            TaskKind::CenterOfMass => add_com(self, data, state, 1.0),
            TaskKind::FramePosition { frame } => add_frame(self, model, data, *frame, state, 1.0),
            TaskKind::RelativeComToFrame { frame } => {
                add_com(self, data, state, 1.0);
                add_frame(self, model, data, *frame, state, -1.0);
            }
            TaskKind::RelativeComInFrame { frame } => {
                relative_com_in_frame(&self.axes, (model, data), v, *frame, state);
            }
            TaskKind::RelativeFramePosition { frame, base } => {
                add_frame(self, model, data, *frame, state, 1.0);
                add_frame(self, model, data, *base, state, -1.0);
            }
            TaskKind::RelativeOrientation { frame, base } => {
                relative_orientation(model, data, *frame, *base, state);
            }
            TaskKind::FrameMotions { frames } => {
                for (i, &frame) in frames.iter().enumerate() {
                    add_frame_motion(model, data, frame, 6 * i, state);
                }
            }
            TaskKind::JointPosture { joints } => {
                for (r, &j) in joints.iter().enumerate() {
                    let joint = &model.joints()[j];
                    state.x[r] = q[joint.idx_q];
                    state.jacobian[(r, joint.idx_v)] = 1.0;
                }
            }
        }
        // ẋ = J v, each row over its support (the other entries of the row are zero), the rows
        // of one support together: at each DoF their entries are contiguous in `J`.
        let (n, jacobian) = (state.x.len(), state.jacobian.as_slice());
        for (first, rows) in support_runs(&state.supports) {
            let support = &state.supports[first];
            let xdot = &mut state.xdot.as_mut_slice()[first..first + rows];
            match rows {
                6 => xdot.copy_from_slice(&rows_times_v::<6>(jacobian, n, first, support, v)),
                3 => xdot.copy_from_slice(&rows_times_v::<3>(jacobian, n, first, support, v)),
                _ => {
                    for (k, entry) in xdot.iter_mut().enumerate() {
                        *entry = rows_times_v::<1>(jacobian, n, first + k, support, v)[0];
                    }
                }
            }
        }
    }
}

/// Rows `first..first + K` of `J v` (`J` column-major with `n` rows) over their common
/// `support`, each summed in DoF order from `−0.0`, as [`Iterator::sum`] sums.
#[inline(always)]
fn rows_times_v<const K: usize>(
    jacobian: &[f64],
    n: usize,
    first: usize,
    support: &[usize],
    v: &[f64],
) -> [f64; K] {
    let mut sums = [-0.0; K];
    for &c in support {
        let column = &jacobian[c * n + first..][..K];
        for (sum, &entry) in sums.iter_mut().zip(column) {
            *sum += entry * v[c];
        }
    }
    sums
}

/// Adds `sign ×` the kept `axes` of a 3D point, its 3×nv Jacobian and its bias acceleration
/// to a task's coordinate `x`, bias `b` and Jacobian `j`.
#[allow(clippy::too_many_arguments)]
fn add_point<S: RawStorage<f64, U3, Dyn>>(
    axes: &[usize],
    sign: f64,
    point: &Vector3<f64>,
    point_bias: &Vector3<f64>,
    point_jacobian: &Matrix<f64, U3, Dyn, S>,
    x: &mut DVector<f64>,
    b: &mut DVector<f64>,
    j: &mut DMatrix<f64>,
) {
    for (r, &axis) in axes.iter().enumerate() {
        x[r] += sign * point[axis];
        b[r] += sign * point_bias[axis];
        for c in 0..point_jacobian.ncols() {
            j[(r, c)] += sign * point_jacobian[(axis, c)];
        }
    }
}

fn add_com(task: &Task, data: &Data, state: &mut TaskState, sign: f64) {
    let TaskState {
        x, bias, jacobian, ..
    } = state;
    add_point(
        &task.axes,
        sign,
        &data.com,
        &data.com_bias_acceleration,
        &data.com_jacobian,
        x,
        bias,
        jacobian,
    );
}

fn add_frame(
    task: &Task,
    model: &Model,
    data: &Data,
    frame: usize,
    state: &mut TaskState,
    sign: f64,
) {
    let TaskState {
        x,
        bias,
        jacobian,
        frame_jacobian,
        ..
    } = state;
    mb::frame_jacobian(model, data, frame, frame_jacobian);
    let a = mb::frame_bias_acceleration(model, data, frame);
    let linear_bias = Vector3::new(a[0], a[1], a[2]);
    let point = data.o_m_f[frame].translation;
    let linear_jacobian = frame_jacobian.fixed_rows::<3>(0);
    add_point(
        &task.axes,
        sign,
        &point,
        &linear_bias,
        &linear_jacobian,
        x,
        bias,
        jacobian,
    );
}

fn angular(v: &Vector6<f64>) -> Vector3<f64> {
    v.fixed_rows::<3>(3).into()
}

/// `x = log(R_bᵀ R_f)`, the rotation of `frame` relative to `base` in `base`'s axes, with
/// `ẋ = R_bᵀ (ω_f − ω_b)`, `J = R_bᵀ (J_ω,f − J_ω,b)` and
/// `J̇ v = R_bᵀ (α_f − α_b − ω_b × (ω_f − ω_b))`.
fn relative_orientation(
    model: &Model,
    data: &Data,
    frame: usize,
    base: usize,
    state: &mut TaskState,
) {
    mb::frame_jacobian(model, data, frame, &mut state.frame_jacobian);
    state
        .jacobian
        .copy_from(&state.frame_jacobian.fixed_rows::<3>(3));
    mb::frame_jacobian(model, data, base, &mut state.frame_jacobian);
    state.jacobian -= state.frame_jacobian.fixed_rows::<3>(3);
    let (r_f, r_b) = (data.o_m_f[frame].rotation, data.o_m_f[base].rotation);
    let rotation_t = r_b.transpose();
    state.x.copy_from(&mb::spatial::log3(&(rotation_t * r_f)));
    let omega = |f| angular(&mb::frame_velocity(model, data, f));
    let alpha = |f| angular(&mb::frame_bias_acceleration(model, data, f));
    let omega_b = omega(base);
    let b = rotation_t * (alpha(frame) - alpha(base) - omega_b.cross(&(omega(frame) - omega_b)));
    state.bias.copy_from(&b);
    for c in 0..model.nv() {
        let mut column = state.jacobian.fixed_view_mut::<3, 1>(0, c);
        let world: Vector3<f64> = column.clone_owned();
        column.copy_from(&(rotation_t * world));
    }
}

/// `x = R_fᵀ d` with `d = p_com − p_f`: `ẋ = R_fᵀ (ḋ − ω × d)`, so
/// `J = R_fᵀ (J_com − J_v,f + [d]× J_ω,f)` and
/// `J̇ v = R_fᵀ (a_com − a_f − α_f × d − 2 ω × ḋ + ω × (ω × d))` (bias accelerations `a`, `α`),
/// kept rows `axes` of the frame's axes.
fn relative_com_in_frame(
    axes: &[usize],
    (model, data): (&Model, &Data),
    v: &[f64],
    frame: usize,
    state: &mut TaskState,
) {
    mb::frame_jacobian(model, data, frame, &mut state.frame_jacobian);
    let placement = &data.o_m_f[frame];
    let rotation_t = placement.rotation.transpose();
    let d = data.com - placement.translation;
    let skew_d = mb::spatial::skew(&d);
    let twist = mb::frame_velocity(model, data, frame);
    let bias = mb::frame_bias_acceleration(model, data, frame);
    let (velocity, omega) = (Vector3::new(twist[0], twist[1], twist[2]), angular(&twist));
    let mut com_velocity = Vector3::zeros();
    for (c, &vc) in v.iter().enumerate() {
        com_velocity += data.com_jacobian.column(c) * vc;
    }
    let d_dot = com_velocity - velocity;
    let linear_bias = Vector3::new(bias[0], bias[1], bias[2]);
    let relative_bias = data.com_bias_acceleration
        - linear_bias
        - angular(&bias).cross(&d)
        - 2.0 * omega.cross(&d_dot)
        + omega.cross(&omega.cross(&d));
    let x = rotation_t * d;
    let b = rotation_t * relative_bias;
    for (r, &axis) in axes.iter().enumerate() {
        state.x[r] = x[axis];
        state.bias[r] = b[axis];
    }
    for c in 0..model.nv() {
        let linear = data.com_jacobian.column(c) - state.frame_jacobian.fixed_view::<3, 1>(0, c);
        let angular = state.frame_jacobian.fixed_view::<3, 1>(3, c);
        let local = rotation_t * (linear + skew_d * angular);
        for (r, &axis) in axes.iter().enumerate() {
            state.jacobian[(r, c)] = local[axis];
        }
    }
}

/// Rows `row0 .. row0 + 6` of a stacked contact task: the frame's 6D Jacobian and bias.
fn add_frame_motion(model: &Model, data: &Data, frame: usize, row0: usize, state: &mut TaskState) {
    let TaskState {
        x,
        bias,
        jacobian,
        frame_jacobian,
        ..
    } = state;
    mb::frame_jacobian(model, data, frame, frame_jacobian);
    let a = mb::frame_bias_acceleration(model, data, frame);
    let p = data.o_m_f[frame].translation;
    for r in 0..6 {
        x[row0 + r] = if r < 3 { p[r] } else { 0.0 };
        bias[row0 + r] = a[r];
    }
    // Column c of the frame Jacobian is rows row0..row0 + 6 of the task Jacobian's column c.
    let dim = jacobian.nrows();
    let columns = jacobian.as_mut_slice().chunks_exact_mut(dim);
    for (column, frame_column) in columns.zip(frame_jacobian.as_slice().chunks_exact(6)) {
        column[row0..row0 + 6].copy_from_slice(frame_column);
    }
}
