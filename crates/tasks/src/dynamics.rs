//! One pass of the multibody algorithms that every task reads.

use nalgebra::Vector3;
use saffron_multibody::spatial::Motion;
use saffron_multibody::{self as mb, cholesky, Data, Model};

/// Computes, for the state `(q, v)`, everything tasks read from `data`: `M` and its sparse
/// factors, `τ_g`, `h = C v + τ_g`, CoM, `J_com`, `J̇_com v`, joint Jacobian columns, frame
/// placements and the bias twists/accelerations of every body (`data.v`, `data.a` with q̈ = 0).
pub fn update_dynamics(model: &Model, data: &mut Data, q: &[f64], v: &[f64]) {
    mb::crba(model, data, q);
    cholesky::decompose(model, data);
    mb::nonlinear_effects(model, data, q, v);
    let at_rest = v.iter().all(|&x| x == 0.0);
    if at_rest {
        // At rest h = τ_g (one RNEA pass instead of two), and every bias twist, bias
        // acceleration and the CoM bias acceleration vanish.
        data.gravity_torques.copy_from(&data.nonlinear_effects);
    } else {
        mb::gravity_torques(model, data, q);
    }
    mb::com_jacobian(model, data, q);
    if at_rest {
        data.v.fill(Motion::zero());
        data.a.fill(Motion::zero());
        data.com_bias_acceleration = Vector3::zeros();
    } else {
        mb::com_bias_acceleration(model, data, q, v);
    }
    mb::update_frame_placements(model, data);
}
