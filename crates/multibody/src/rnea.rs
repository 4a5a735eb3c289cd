//! Recursive Newton–Euler inverse dynamics, `τ = M(q) q̈ + h(q, q̇)`
//! (Featherstone, *RBDA* Table 5.1, algorithm `ID`).

use crate::check;
use crate::data::{Data, Pass};
use crate::kinematics::{parent_motion, update_placement};
use crate::model::Model;
use crate::spatial::Motion;
use nalgebra::DVector;

/// Inverse dynamics `τ = M q̈ + C q̇ + τ_g`, written to and returned from `data.tau`.
///
/// # Panics
/// If `q` does not have `model.nq()` entries, `v` or `a` not `model.nv()`, or `data` was not
/// built for a model of `model`'s sizes ([`Data::new`]).
#[track_caller]
pub fn rnea<'d>(
    model: &Model,
    data: &'d mut Data,
    q: &[f64],
    v: &[f64],
    a: &[f64],
) -> &'d DVector<f64> {
    check::data("rnea", model, data);
    check::configuration("rnea", "q", model, q);
    check::tangent("rnea", "v", model, v);
    check::tangent("rnea", "a", model, a);
    rnea_impl(model, data, q, Some(v), Some(a));
    &data.tau
}

/// Nonlinear effects `h(q, q̇) = C q̇ + τ_g` (RNEA with q̈ = 0), in `data.nonlinear_effects`.
///
/// # Panics
/// If `q` does not have `model.nq()` entries, `v` not `model.nv()`, or `data` was not built for a
/// model of `model`'s sizes ([`Data::new`]).
#[track_caller]
pub fn nonlinear_effects<'d>(
    model: &Model,
    data: &'d mut Data,
    q: &[f64],
    v: &[f64],
) -> &'d DVector<f64> {
    check::data("nonlinear_effects", model, data);
    check::configuration("nonlinear_effects", "q", model, q);
    check::tangent("nonlinear_effects", "v", model, v);
    rnea_impl(model, data, q, Some(v), None);
    data.nonlinear_effects.copy_from(&data.tau);
    &data.nonlinear_effects
}

/// Generalized gravity `τ_g(q)` (RNEA with q̇ = q̈ = 0), in `data.gravity_torques`.
///
/// # Panics
/// If `q` does not have `model.nq()` entries or `data` was not built for a model of `model`'s
/// sizes ([`Data::new`]).
#[track_caller]
pub fn gravity_torques<'d>(model: &Model, data: &'d mut Data, q: &[f64]) -> &'d DVector<f64> {
    check::data("gravity_torques", model, data);
    check::configuration("gravity_torques", "q", model, q);
    rnea_impl(model, data, q, None, None);
    data.gravity_torques.copy_from(&data.tau);
    &data.gravity_torques
}

/// Spatial acceleration of the world in RNEA: `-g`, so gravity acts on every body.
pub(crate) fn world_acceleration(model: &Model) -> Motion {
    Motion::new(-model.gravity, nalgebra::Vector3::zeros())
}

fn rnea_impl(model: &Model, data: &mut Data, q: &[f64], v: Option<&[f64]>, a: Option<&[f64]>) {
    let a_world = world_acceleration(model);
    data.begin_pass(q);
    // Forward pass: twists, accelerations and the force each body needs.
    for i in 0..model.njoints() {
        update_placement(model, data, i, q);
        let joint = &model.joints[i];
        let dofs = joint.idx_v..joint.idx_v + joint.nv();
        let x = data.li_m_i[i];
        let mut a_i = x.act_inv_motion(&parent_motion(&data.a_gf, joint.parent, a_world));
        let v_i = match v {
            Some(v) => {
                let v_joint = joint.kind.velocity(&v[dofs.clone()]);
                let v_i = x.act_inv_motion(&parent_motion(&data.v, joint.parent, Motion::zero()))
                    + v_joint;
                a_i = a_i + v_i.cross_motion(&v_joint);
                v_i
            }
            None => Motion::zero(),
        };
        if let Some(a) = a {
            a_i = a_i + joint.kind.velocity(&a[dofs]);
        }
        let inertia = &model.inertias[i];
        data.f[i] = inertia.mul_motion(&a_i) + v_i.cross_force(&inertia.mul_motion(&v_i));
        data.v[i] = v_i;
        data.a_gf[i] = a_i;
    }
    data.record(Pass::Placements);
    // `data.v` now holds the twists for `v` (zero without one); `data.a` is not written and
    // no longer goes with them.
    match v {
        Some(_) => data.record(Pass::Twists),
        None => data.forget(Pass::Twists),
    }
    data.forget(Pass::Accelerations);
    // Backward pass: project onto the joint, pass the rest to the parent.
    for i in (0..model.njoints()).rev() {
        let joint = &model.joints[i];
        let dofs = joint.idx_v..joint.idx_v + joint.nv();
        joint
            .kind
            .project_force(&data.f[i], &mut data.tau.as_mut_slice()[dofs]);
        if let Some(p) = joint.parent {
            let f_parent = data.li_m_i[i].act_force(&data.f[i]);
            data.f[p] += f_parent;
        }
    }
}
