//! Centre of mass, its Jacobian and its bias acceleration, from subtree masses.

use crate::check;
use crate::data::{Data, Pass};
use crate::jacobian::compute_joint_jacobians;
use crate::kinematics::{forward_kinematics_bias, forward_kinematics_positions};
use crate::model::Model;
use nalgebra::{DVector, Matrix3xX, Vector3};

/// Mass and first moment `Σ m c` (world) of every subtree, from `data.o_m_i`; returns the
/// total mass.
fn subtree_masses(model: &Model, data: &mut Data) -> f64 {
    check::holds("subtree_masses", data, Pass::Placements);
    for i in 0..model.njoints() {
        let inertia = &model.inertias[i];
        data.subtree_mass[i] = inertia.mass;
        data.subtree_moment[i] = data.o_m_i[i].act_point(&inertia.lever) * inertia.mass;
    }
    let mut total_moment = Vector3::zeros();
    let mut total_mass = 0.0;
    for i in (0..model.njoints()).rev() {
        match model.joints[i].parent {
            Some(p) => {
                let (m, h) = (data.subtree_mass[i], data.subtree_moment[i]);
                data.subtree_mass[p] += m;
                data.subtree_moment[p] += h;
            }
            None => {
                total_mass += data.subtree_mass[i];
                total_moment += data.subtree_moment[i];
            }
        }
    }
    data.com = if total_mass > 0.0 {
        total_moment / total_mass
    } else {
        Vector3::zeros()
    };
    data.record(Pass::SubtreeMasses);
    total_mass
}

/// Centre of mass in the world, in `data.com`.
///
/// # Panics
/// If `q` does not have `model.nq()` entries or `data` was not built for a model of `model`'s
/// sizes ([`Data::new`]).
#[track_caller]
pub fn center_of_mass(model: &Model, data: &mut Data, q: &[f64]) -> Vector3<f64> {
    check::data("center_of_mass", model, data);
    check::configuration("center_of_mass", "q", model, q);
    forward_kinematics_positions(model, data, q);
    subtree_masses(model, data);
    data.com
}

/// CoM Jacobian `J_com` (3×nv, world axes) in `data.com_jacobian`; also updates `data.com`.
/// Column `k` of joint `i`: `(m_i S_k,lin + S_k,ang × Σ_i m c) / m` over the subtree of `i`.
///
/// # Panics
/// If `q` does not have `model.nq()` entries or `data` was not built for a model of `model`'s
/// sizes ([`Data::new`]).
#[track_caller]
pub fn com_jacobian<'d>(model: &Model, data: &'d mut Data, q: &[f64]) -> &'d Matrix3xX<f64> {
    check::data("com_jacobian", model, data);
    check::configuration("com_jacobian", "q", model, q);
    compute_joint_jacobians(model, data, q);
    com_jacobian_from_placements(model, data)
}

/// [`com_jacobian`] from the placements and joint columns already in `data` (as
/// [`crate::crba()`] or [`compute_joint_jacobians`] leave them): subtree masses and moments,
/// CoM and its Jacobian without another pass over the joints' placements.
///
/// # Panics
/// If `data` was not built for a model of `model`'s sizes ([`Data::new`]).
#[track_caller]
pub fn com_jacobian_from_placements<'d>(model: &Model, data: &'d mut Data) -> &'d Matrix3xX<f64> {
    check::data("com_jacobian_from_placements", model, data);
    check::holds("com_jacobian_from_placements", data, Pass::JointJacobians);
    let mass = subtree_masses(model, data);
    for k in 0..model.nv {
        let body = model.dof_joint[k];
        let column = data.joint_jacobian.column(k);
        let linear: Vector3<f64> = column.fixed_rows::<3>(0).into();
        let angular: Vector3<f64> = column.fixed_rows::<3>(3).into();
        let velocity =
            (linear * data.subtree_mass[body] + angular.cross(&data.subtree_moment[body])) / mass;
        data.com_jacobian.set_column(k, &velocity);
    }
    &data.com_jacobian
}

/// Generalized gravity from the subtree masses `m_i` and first moments `h_i = Σ m c` of the
/// last [`com_jacobian`]: the wrench that holds subtree `i` against gravity is the force
/// `−m_i g` with moment `g × h_i` about the world origin, so, with the world-frame joint
/// columns `S_k` about the origin (linear, angular), `τ_g,k = S_k,linᵀ (−m_i g) +
/// S_k,angᵀ (g × h_i)` for DoF `k` of joint `i` (Featherstone, *RBDA* §5.3: the RNEA's
/// backward pass at rest, summed per subtree). Equals [`crate::gravity_torques`] up to
/// rounding, without a pass over the joints. Written to and returned from
/// `data.gravity_torques`.
///
/// # Panics
/// If `data` was not built for a model of `model`'s sizes ([`Data::new`]).
#[track_caller]
pub fn gravity_torques_from_subtrees<'d>(model: &Model, data: &'d mut Data) -> &'d DVector<f64> {
    check::data("gravity_torques_from_subtrees", model, data);
    check::holds("gravity_torques_from_subtrees", data, Pass::JointJacobians);
    check::holds("gravity_torques_from_subtrees", data, Pass::SubtreeMasses);
    let g = model.gravity;
    for k in 0..model.nv {
        let body = model.dof_joint[k];
        let column = data.joint_jacobian.column(k);
        let linear: Vector3<f64> = column.fixed_rows::<3>(0).into();
        let angular: Vector3<f64> = column.fixed_rows::<3>(3).into();
        let force = -g * data.subtree_mass[body];
        let moment = g.cross(&data.subtree_moment[body]);
        data.gravity_torques[k] = linear.dot(&force) + angular.dot(&moment);
    }
    &data.gravity_torques
}

/// CoM bias acceleration `J̇_com v` (world), in `data.com_bias_acceleration`: the mass-weighted
/// classical acceleration of every body's centre of mass with q̈ = 0.
///
/// # Panics
/// If `q` does not have `model.nq()` entries, `v` not `model.nv()`, or `data` was not built for a
/// model of `model`'s sizes ([`Data::new`]).
#[track_caller]
pub fn com_bias_acceleration(model: &Model, data: &mut Data, q: &[f64], v: &[f64]) -> Vector3<f64> {
    check::data("com_bias_acceleration", model, data);
    check::configuration("com_bias_acceleration", "q", model, q);
    check::tangent("com_bias_acceleration", "v", model, v);
    forward_kinematics_bias(model, data, q, v);
    let mass = subtree_masses(model, data);
    let mut sum = Vector3::zeros();
    for i in 0..model.njoints() {
        let inertia = &model.inertias[i];
        let (v_i, a_i, c) = (&data.v[i], &data.a[i], &inertia.lever);
        let point_acceleration = a_i.point_velocity(c) + v_i.angular.cross(&v_i.point_velocity(c));
        sum += data.o_m_i[i].rotation * point_acceleration * inertia.mass;
    }
    data.com_bias_acceleration = if mass > 0.0 {
        sum / mass
    } else {
        Vector3::zeros()
    };
    data.com_bias_acceleration
}
