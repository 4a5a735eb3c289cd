//! Every term a whole-body controller reads at one state, in one pass over the placements
//! (Pinocchio's `computeAllTerms`).

use crate::{cholesky, Data, Model};
use nalgebra::Vector3;

/// Computes, for the state `(q, v)`, everything tasks and controllers read from `data`: `M` and its sparse
/// factors, `τ_g`, `h = C v + τ_g`, CoM, `J_com`, `J̇_com v`, joint Jacobian columns, frame
/// placements and the bias twists/accelerations of every body (`data.v`, `data.a` with q̈ = 0).
///
/// One pass over the joints' placements (the CRBA's) serves `M`, the joint columns, the
/// subtree masses of the CoM and its Jacobian, and the frames. At rest `h = τ_g` comes from
/// the subtree masses and moments as well ([`crate::com::gravity_torques_from_subtrees`]);
/// moving, the RNEA computes `h` and `τ_g`.
pub fn compute_all_terms(model: &Model, data: &mut Data, q: &[f64], v: &[f64]) {
    crate::crba(model, data, q);
    cholesky::decompose(model, data);
    crate::com::com_jacobian_from_placements(model, data);
    let at_rest = v.iter().all(|&x| x == 0.0);
    if at_rest {
        // Every bias twist, bias acceleration and the CoM bias acceleration vanish.
        crate::com::gravity_torques_from_subtrees(model, data);
        data.nonlinear_effects.copy_from(&data.gravity_torques);
    } else {
        crate::nonlinear_effects(model, data, q, v);
        crate::gravity_torques(model, data, q);
    }
    if at_rest {
        crate::kinematics::set_at_rest(model, data);
        data.com_bias_acceleration = Vector3::zeros();
    } else {
        crate::com_bias_acceleration(model, data, q, v);
    }
    crate::update_frame_placements(model, data);
}
