//! Composite-rigid-body algorithm for the joint-space inertia matrix `M(q)`
//! (Featherstone, *RBDA* Table 6.2, `HandC`), in world coordinates as Pinocchio does:
//! with the motion subspaces and composite inertias all in the world frame, entry
//! `M[j, k] = S_jᵀ (I^c_i S_k)` needs no transform along the support chain, and only the
//! entries of ancestor pairs are visited (branch-induced sparsity).

use crate::check;
use crate::data::{Data, Pass};
use crate::jacobian::joint_column;
use crate::jacobian::update_joint_columns;
use crate::kinematics::update_placement;
use crate::model::Model;
use crate::spatial::OriginInertia;
use nalgebra::DMatrix;

/// Placements, world joint columns and the composite inertia `data.ycrb[i]` of every subtree
/// (world frame, about the world origin).
///
/// # Panics
/// If `q` does not have `model.nq()` entries or `data` was not built for a model of `model`'s
/// sizes ([`Data::new`]).
#[track_caller]
pub fn composite_inertias(model: &Model, data: &mut Data, q: &[f64]) {
    check::data("composite_inertias", model, data);
    check::configuration("composite_inertias", "q", model, q);
    data.begin_pass(q);
    for i in 0..model.njoints() {
        update_placement(model, data, i, q);
        update_joint_columns(model, data, i);
        data.ycrb[i] = OriginInertia::from_body(&model.inertias[i], &data.o_m_i[i]);
    }
    for i in (0..model.njoints()).rev() {
        if let Some(p) = model.joints[i].parent {
            let child = data.ycrb[i];
            data.ycrb[p] += child;
        }
    }
    data.record(Pass::Placements);
    data.record(Pass::JointJacobians);
}

/// Joint-space inertia matrix `M(q)` (full, symmetric) in `data.mass_matrix`.
///
/// # Panics
/// If `q` does not have `model.nq()` entries or `data` was not built for a model of `model`'s
/// sizes ([`Data::new`]).
#[track_caller]
pub fn crba<'d>(model: &Model, data: &'d mut Data, q: &[f64]) -> &'d DMatrix<f64> {
    check::data("crba", model, data);
    check::configuration("crba", "q", model, q);
    composite_inertias(model, data, q);
    for k in 0..model.nv {
        let body = model.dof_joint[k];
        let force = data.ycrb[body]
            .mul_motion(&joint_column(data, k))
            .to_vector();
        for j in model.dof_support(k) {
            let m_jk = data.joint_jacobian.column(j).dot(&force);
            data.mass_matrix[(j, k)] = m_jk;
            data.mass_matrix[(k, j)] = m_jk;
        }
    }
    // The factors of an earlier mass matrix of this configuration are those of this one.
    data.record(Pass::MassMatrix);
    &data.mass_matrix
}
