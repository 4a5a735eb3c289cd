//! Articulated-body algorithm for forward dynamics `q̈ = M⁻¹ (τ - h)`
//! (Featherstone, *RBDA* Table 7.1, `FDab`), in body frames.

use crate::check;
use crate::data::{Data, Pass};
use crate::joint::MotionSubspace;
use crate::kinematics::{parent_motion, update_placement};
use crate::model::Model;
use crate::rnea::world_acceleration;
use crate::spatial::{Force, Motion, Se3};
use nalgebra::{DVector, Matrix6, Vector6};

/// Forward dynamics: generalized accelerations for torques `tau`, in `data.ddq`.
///
/// # Panics
/// If `q` does not have `model.nq()` entries, `v` or `tau` not `model.nv()`, or `data` was not
/// built for a model of `model`'s sizes ([`Data::new`]).
#[track_caller]
pub fn aba<'d>(
    model: &Model,
    data: &'d mut Data,
    q: &[f64],
    v: &[f64],
    tau: &[f64],
) -> &'d DVector<f64> {
    check::data("aba", model, data);
    check::configuration("aba", "q", model, q);
    check::tangent("aba", "v", model, v);
    check::tangent("aba", "tau", model, tau);
    articulated_bodies_forward(model, data, q, v);
    articulated_bodies_backward(model, data, tau);
    accelerations_forward(model, data);
    &data.ddq
}

/// Pass 1: twists, velocity-product accelerations `c_i = v_i × v_J` (kept in `data.a`),
/// rigid-body inertias and bias forces `p_i = v_i ×* I_i v_i`.
fn articulated_bodies_forward(model: &Model, data: &mut Data, q: &[f64], v: &[f64]) {
    data.begin_pass(q);
    for i in 0..model.njoints() {
        update_placement(model, data, i, q);
        let joint = &model.joints[i];
        let v_joint = joint
            .kind
            .velocity(&v[joint.idx_v..joint.idx_v + joint.nv()]);
        let v_i =
            data.li_m_i[i].act_inv_motion(&parent_motion(&data.v, joint.parent, Motion::zero()))
                + v_joint;
        let inertia = &model.inertias[i];
        data.v[i] = v_i;
        data.a[i] = v_i.cross_motion(&v_joint);
        data.articulated_inertia[i] = inertia.matrix();
        data.articulated_bias[i] = v_i.cross_force(&inertia.mul_motion(&v_i)).to_vector();
    }
    data.record(Pass::Placements);
    // `data.a` holds the velocity-product terms `c_i`, not the bodies' accelerations.
    data.record(Pass::Twists);
    data.forget(Pass::Accelerations);
}

/// Pass 2: articulated inertias `I^A` and bias forces `p^A`, leaves to root.
fn articulated_bodies_backward(model: &Model, data: &mut Data, tau: &[f64]) {
    for i in (0..model.njoints()).rev() {
        let joint = &model.joints[i];
        let (iv, ia, pa) = (
            joint.idx_v,
            data.articulated_inertia[i],
            data.articulated_bias[i],
        );
        // Articulated inertia and bias the parent sees through this joint.
        let (ia_passed, pa_passed) = match joint.kind.motion_subspace() {
            MotionSubspace::Axis(s) => {
                let s = s.to_vector();
                let u_col = ia * s;
                let d_inv = 1.0 / s.dot(&u_col);
                let u = tau[iv] - s.dot(&pa);
                data.aba_u.set_column(iv, &u_col);
                data.aba_small_u[iv] = u;
                data.aba_dinv[i][(0, 0)] = d_inv;
                (
                    ia - u_col * u_col.transpose() * d_inv,
                    pa + u_col * (d_inv * u),
                )
            }
            MotionSubspace::Identity => {
                // S = I₆: U = D = I^A, so I^A - U D⁻¹ Uᵀ = 0 and p^A + U D⁻¹ u = τ.
                let tau_joint = Vector6::from_column_slice(&tau[iv..iv + 6]);
                data.aba_small_u
                    .fixed_rows_mut::<6>(iv)
                    .copy_from(&(tau_joint - pa));
                data.aba_dinv[i] = ia.cholesky().map_or(Matrix6::zeros(), |c| c.inverse());
                (Matrix6::zeros(), tau_joint)
            }
        };
        if let Some(p) = joint.parent {
            let x = data.li_m_i[i];
            let bias = Force::from_vector(&(pa_passed + ia_passed * data.a[i].to_vector()));
            data.articulated_inertia[p] += x.congruence_force(&ia_passed);
            data.articulated_bias[p] += x.act_force(&bias).to_vector();
        }
    }
}

/// Pass 3: accelerations, root to leaves.
fn accelerations_forward(model: &Model, data: &mut Data) {
    let a_world = world_acceleration(model);
    for i in 0..model.njoints() {
        let joint = &model.joints[i];
        let iv = joint.idx_v;
        let x: Se3 = data.li_m_i[i];
        let a_before =
            x.act_inv_motion(&parent_motion(&data.a_gf, joint.parent, a_world)) + data.a[i];
        let a_vec = a_before.to_vector();
        let a_i = match joint.kind.motion_subspace() {
            MotionSubspace::Axis(s) => {
                let u_col: Vector6<f64> = data.aba_u.column(iv).into();
                let qdd = data.aba_dinv[i][(0, 0)] * (data.aba_small_u[iv] - u_col.dot(&a_vec));
                data.ddq[iv] = qdd;
                a_before + s * qdd
            }
            MotionSubspace::Identity => {
                let ia = data.articulated_inertia[i];
                let u: Vector6<f64> = data.aba_small_u.fixed_rows::<6>(iv).into();
                let qdd = data.aba_dinv[i] * (u - ia * a_vec);
                data.ddq.fixed_rows_mut::<6>(iv).copy_from(&qdd);
                Motion::from_vector(&(a_vec + qdd))
            }
        };
        data.a_gf[i] = a_i;
    }
}
