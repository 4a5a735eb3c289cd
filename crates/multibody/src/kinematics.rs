//! Forward kinematics: placements, body twists and body accelerations, one forward pass
//! over the tree (Featherstone, *RBDA* §4.1).

use crate::check;
use crate::data::{Data, Pass};
use crate::model::Model;
use crate::spatial::{Motion, Se3};

/// `liMi = placement · X_J(q_i)` and `oMi = oMλ(i) · liMi` for joint `i`.
#[inline]
pub(crate) fn update_placement(model: &Model, data: &mut Data, i: usize, q: &[f64]) {
    let joint = &model.joints[i];
    let li_m_i = joint.placement.compose(
        &joint
            .kind
            .transform(&q[joint.idx_q..joint.idx_q + joint.nq()]),
    );
    data.o_m_i[i] = match joint.parent {
        Some(p) => data.o_m_i[p].compose(&li_m_i),
        None => li_m_i,
    };
    data.li_m_i[i] = li_m_i;
}

/// Twist of the parent body, zero for the world.
#[inline]
pub(crate) fn parent_motion(values: &[Motion], parent: Option<usize>, world: Motion) -> Motion {
    parent.map_or(world, |p| values[p])
}

/// Placements `oMi` of every body.
///
/// # Panics
/// If `q` does not have `model.nq()` entries or `data` was not built for a model of `model`'s
/// sizes ([`Data::new`]).
#[track_caller]
pub fn forward_kinematics_positions(model: &Model, data: &mut Data, q: &[f64]) {
    check::data("forward_kinematics_positions", model, data);
    check::configuration("forward_kinematics_positions", "q", model, q);
    data.begin_pass(q);
    for i in 0..model.njoints() {
        update_placement(model, data, i, q);
    }
    data.record(Pass::Placements);
}

/// Placements, twists `v_i` and accelerations `a_i` (body frames, no gravity) of every body.
///
/// # Panics
/// If `q` does not have `model.nq()` entries, `v` or `a` not `model.nv()`, or `data` was not
/// built for a model of `model`'s sizes ([`Data::new`]).
#[track_caller]
pub fn forward_kinematics(model: &Model, data: &mut Data, q: &[f64], v: &[f64], a: &[f64]) {
    check::data("forward_kinematics", model, data);
    check::configuration("forward_kinematics", "q", model, q);
    check::tangent("forward_kinematics", "v", model, v);
    check::tangent("forward_kinematics", "a", model, a);
    forward_kinematics_impl(model, data, q, v, Some(a));
}

/// Forward kinematics with zero generalized acceleration: `data.a` then holds the bias
/// accelerations `J̇ v` of every body.
///
/// # Panics
/// If `q` does not have `model.nq()` entries, `v` not `model.nv()`, or `data` was not built for a
/// model of `model`'s sizes ([`Data::new`]).
#[track_caller]
pub fn forward_kinematics_bias(model: &Model, data: &mut Data, q: &[f64], v: &[f64]) {
    check::data("forward_kinematics_bias", model, data);
    check::configuration("forward_kinematics_bias", "q", model, q);
    check::tangent("forward_kinematics_bias", "v", model, v);
    forward_kinematics_impl(model, data, q, v, None);
}

fn forward_kinematics_impl(
    model: &Model,
    data: &mut Data,
    q: &[f64],
    v: &[f64],
    a: Option<&[f64]>,
) {
    data.begin_pass(q);
    for i in 0..model.njoints() {
        update_placement(model, data, i, q);
        let joint = &model.joints[i];
        let dofs = joint.idx_v..joint.idx_v + joint.nv();
        let v_joint = joint.kind.velocity(&v[dofs.clone()]);
        let x = data.li_m_i[i];
        let v_i = x.act_inv_motion(&parent_motion(&data.v, joint.parent, Motion::zero())) + v_joint;
        let mut a_i = x.act_inv_motion(&parent_motion(&data.a, joint.parent, Motion::zero()))
            + v_i.cross_motion(&v_joint);
        if let Some(a) = a {
            a_i = a_i + joint.kind.velocity(&a[dofs]);
        }
        data.v[i] = v_i;
        data.a[i] = a_i;
    }
    data.record(Pass::Placements);
    data.record(Pass::Twists);
    data.record(Pass::Accelerations);
}

/// The body twists and bias accelerations of the robot at rest (`v = 0`): all zero, without a
/// pass over the joints (what [`forward_kinematics_bias`] computes for `v = 0`).
///
/// # Panics
/// If `data` was not built for a model of `model`'s sizes ([`Data::new`]).
#[track_caller]
pub fn set_at_rest(model: &Model, data: &mut Data) {
    check::data("set_at_rest", model, data);
    data.v.fill(Motion::zero());
    data.a.fill(Motion::zero());
    data.record(Pass::Twists);
    data.record(Pass::Accelerations);
}

/// Placement of every frame in the world from the body placements `data.o_m_i`.
///
/// # Panics
/// If `data` was not built for a model of `model`'s sizes ([`Data::new`]), e.g. a frame was
/// added to the model after it.
#[track_caller]
pub fn update_frame_placements(model: &Model, data: &mut Data) {
    check::data("update_frame_placements", model, data);
    check::holds("update_frame_placements", data, Pass::Placements);
    for (f, frame) in model.frames.iter().enumerate() {
        data.o_m_f[f] = frame_placement(data, frame.body, &frame.placement);
    }
    data.record(Pass::FramePlacements);
}

#[inline]
pub(crate) fn frame_placement(data: &Data, body: Option<usize>, placement: &Se3) -> Se3 {
    match body {
        Some(b) => data.o_m_i[b].compose(placement),
        None => *placement,
    }
}

/// Kinetic energy `½ vᵀ M v = Σ ½ v_iᵀ I_i v_i` from the twists of the last forward kinematics.
///
/// # Panics
/// If `data` was not built for a model of `model`'s sizes ([`Data::new`]).
#[track_caller]
pub fn kinetic_energy(model: &Model, data: &Data) -> f64 {
    check::data("kinetic_energy", model, data);
    check::holds("kinetic_energy", data, Pass::Twists);
    model
        .inertias
        .iter()
        .zip(&data.v)
        .map(|(inertia, v)| inertia.kinetic_energy(v))
        .sum()
}
