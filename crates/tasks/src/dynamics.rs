//! One pass of the multibody algorithms that every task reads.

use nalgebra::Vector3;
use saffron_multibody::{self as mb, cholesky, Data, Model};

/// Computes, for the state `(q, v)`, everything tasks read from `data`: `M` and its sparse
/// factors, `τ_g`, `h = C v + τ_g`, CoM, `J_com`, `J̇_com v`, joint Jacobian columns, frame
/// placements and the bias twists/accelerations of every body (`data.v`, `data.a` with q̈ = 0).
///
/// One pass over the joints' placements (the CRBA's) serves `M`, the joint columns, the
/// subtree masses of the CoM and its Jacobian, and the frames. At rest `h = τ_g` comes from
/// the subtree masses and moments as well ([`mb::com::gravity_torques_from_subtrees`]);
/// moving, the RNEA computes `h` and `τ_g`.
pub fn update_dynamics(model: &Model, data: &mut Data, q: &[f64], v: &[f64]) {
    mb::crba(model, data, q);
    cholesky::decompose(model, data);
    mb::com::com_jacobian_from_placements(model, data);
    let at_rest = v.iter().all(|&x| x == 0.0);
    if at_rest {
        // Every bias twist, bias acceleration and the CoM bias acceleration vanish.
        mb::com::gravity_torques_from_subtrees(model, data);
        data.nonlinear_effects.copy_from(&data.gravity_torques);
    } else {
        mb::nonlinear_effects(model, data, q, v);
        mb::gravity_torques(model, data, q);
    }
    if at_rest {
        mb::kinematics::set_at_rest(model, data);
        data.com_bias_acceleration = Vector3::zeros();
    } else {
        mb::com_bias_acceleration(model, data, q, v);
    }
    mb::update_frame_placements(model, data);
}
