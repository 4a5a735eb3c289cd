//! Joint and frame Jacobians. Frame Jacobians are 6×nv, linear rows first, taken at the frame
//! origin with world-aligned axes (Pinocchio's `LOCAL_WORLD_ALIGNED`).

use crate::check;
use crate::data::{Data, Pass};
use crate::joint::MotionSubspace;
use crate::kinematics::{frame_placement, update_placement};
use crate::model::Model;
use crate::spatial::Motion;
use nalgebra::{Matrix6xX, Vector3, Vector6};

/// Writes the world-frame motion subspace of joint `i` (about the world origin) into
/// `data.joint_jacobian`, from its placement `data.o_m_i[i]`.
#[inline]
pub(crate) fn update_joint_columns(model: &Model, data: &mut Data, i: usize) {
    let joint = &model.joints[i];
    let o_m_i = data.o_m_i[i];
    let mut set = |column: usize, m: Motion| {
        data.joint_jacobian
            .fixed_view_mut::<3, 1>(0, column)
            .copy_from(&m.linear);
        data.joint_jacobian
            .fixed_view_mut::<3, 1>(3, column)
            .copy_from(&m.angular);
    };
    match joint.kind.motion_subspace() {
        MotionSubspace::Axis(s) => set(joint.idx_v, o_m_i.act_motion(&s)),
        MotionSubspace::Identity => {
            for k in 0..3 {
                let axis = Vector3::ith(k, 1.0);
                set(
                    joint.idx_v + k,
                    o_m_i.act_motion(&Motion::new(axis, Vector3::zeros())),
                );
                set(
                    joint.idx_v + 3 + k,
                    o_m_i.act_motion(&Motion::new(Vector3::zeros(), axis)),
                );
            }
        }
    }
}

/// Placements and the world-frame joint Jacobian columns of every DoF (`data.joint_jacobian`):
/// everything the frame Jacobians need, in one pass.
///
/// # Panics
/// If `q` does not have `model.nq()` entries or `data` was not built for a model of `model`'s
/// sizes ([`Data::new`]).
#[track_caller]
pub fn compute_joint_jacobians(model: &Model, data: &mut Data, q: &[f64]) {
    check::data("compute_joint_jacobians", model, data);
    check::configuration("compute_joint_jacobians", "q", model, q);
    data.begin_pass(q);
    for i in 0..model.njoints() {
        update_placement(model, data, i, q);
        update_joint_columns(model, data, i);
    }
    data.record(Pass::Placements);
    data.record(Pass::JointJacobians);
}

/// World-frame motion subspace column of DoF `k` as a twist.
#[inline]
pub(crate) fn joint_column(data: &Data, k: usize) -> Motion {
    let column = data.joint_jacobian.column(k);
    Motion::new(
        column.fixed_rows::<3>(0).into(),
        column.fixed_rows::<3>(3).into(),
    )
}

/// The last DoF of a body, where its support chain starts.
#[inline]
pub(crate) fn last_dof(model: &Model, body: usize) -> usize {
    let joint = &model.joints[body];
    joint.idx_v + joint.nv() - 1
}

/// Frame Jacobian (6×nv, `LOCAL_WORLD_ALIGNED`) of frame `frame_id` into `out`, after
/// [`compute_joint_jacobians`]. Only the columns of the frame's support are non-zero.
///
/// # Panics
/// If `frame_id` is not below `model.frames.len()`, `out` does not have `model.nv()` columns,
/// or `data` was not built for a model of `model`'s sizes ([`Data::new`]).
#[track_caller]
pub fn frame_jacobian(model: &Model, data: &Data, frame_id: usize, out: &mut Matrix6xX<f64>) {
    check::data("frame_jacobian", model, data);
    check::frame("frame_jacobian", model, data, frame_id);
    check::columns("frame_jacobian", "out", model, out.ncols());
    check::holds("frame_jacobian", data, Pass::JointJacobians);
    out.as_mut_slice().fill(0.0);
    let frame = &model.frames[frame_id];
    let Some(body) = frame.body else { return };
    let p = frame_placement(data, frame.body, &frame.placement).translation;
    for k in model.dof_support(last_dof(model, body)) {
        let column = data.joint_jacobian.column(k);
        let linear: Vector3<f64> = column.fixed_rows::<3>(0).into();
        let angular: Vector3<f64> = column.fixed_rows::<3>(3).into();
        out.fixed_view_mut::<3, 1>(0, k)
            .copy_from(&(linear + angular.cross(&p)));
        out.fixed_view_mut::<3, 1>(3, k).copy_from(&angular);
    }
}

/// Convenience: placements, joint Jacobians and the frame Jacobian of one frame.
///
/// # Panics
/// If `q` does not have `model.nq()` entries, `frame_id` is not below `model.frames.len()`,
/// `out` does not have `model.nv()` columns, or `data` was not built for a model of `model`'s
/// sizes ([`Data::new`]).
#[track_caller]
pub fn compute_frame_jacobian(
    model: &Model,
    data: &mut Data,
    q: &[f64],
    frame_id: usize,
    out: &mut Matrix6xX<f64>,
) {
    check::data("compute_frame_jacobian", model, data);
    check::configuration("compute_frame_jacobian", "q", model, q);
    check::frame("compute_frame_jacobian", model, data, frame_id);
    check::columns("compute_frame_jacobian", "out", model, out.ncols());
    compute_joint_jacobians(model, data, q);
    frame_jacobian(model, data, frame_id, out);
}

/// Twist of a frame's origin, world-aligned `[linear; angular]`, from the body twists of the
/// last [`crate::forward_kinematics_bias`] (`J v` without forming `J`).
///
/// # Panics
/// If `frame_id` is not below `model.frames.len()` or `data` was not built for a model of
/// `model`'s sizes ([`Data::new`]).
#[track_caller]
pub fn frame_velocity(model: &Model, data: &Data, frame_id: usize) -> Vector6<f64> {
    check::data("frame_velocity", model, data);
    check::frame("frame_velocity", model, data, frame_id);
    check::holds("frame_velocity", data, Pass::Placements);
    check::holds("frame_velocity", data, Pass::Twists);
    let frame = &model.frames[frame_id];
    let Some(body) = frame.body else {
        return Vector6::zeros();
    };
    let v = frame.placement.act_inv_motion(&data.v[body]);
    let rotation = frame_placement(data, frame.body, &frame.placement).rotation;
    let (linear, angular) = (rotation * v.linear, rotation * v.angular);
    Vector6::new(
        linear.x, linear.y, linear.z, angular.x, angular.y, angular.z,
    )
}

/// Bias acceleration `J̇ v` of a frame: classical acceleration of its origin with q̈ = 0,
/// world-aligned axes, `[linear; angular]`. Needs [`crate::forward_kinematics_bias`] first.
///
/// # Panics
/// If `frame_id` is not below `model.frames.len()` or `data` was not built for a model of
/// `model`'s sizes ([`Data::new`]).
#[track_caller]
pub fn frame_bias_acceleration(model: &Model, data: &Data, frame_id: usize) -> Vector6<f64> {
    check::data("frame_bias_acceleration", model, data);
    check::frame("frame_bias_acceleration", model, data, frame_id);
    check::holds("frame_bias_acceleration", data, Pass::Placements);
    check::holds("frame_bias_acceleration", data, Pass::Accelerations);
    let frame = &model.frames[frame_id];
    let Some(body) = frame.body else {
        return Vector6::zeros();
    };
    let v = frame.placement.act_inv_motion(&data.v[body]);
    let a = frame.placement.act_inv_motion(&data.a[body]);
    let rotation = frame_placement(data, frame.body, &frame.placement).rotation;
    let linear = rotation * (a.linear + v.angular.cross(&v.linear));
    let angular = rotation * a.angular;
    Vector6::new(
        linear.x, linear.y, linear.z, angular.x, angular.y, angular.z,
    )
}
