//! Configuration integration `q ⊕ v·dt` on the configuration manifold.

use crate::check;
use crate::joint::JointKind;
use crate::model::Model;
use crate::spatial::skew;
use nalgebra::{Matrix3, Quaternion, UnitQuaternion, Vector3};

/// `out = q ⊕ v·dt`. The free-flyer moves along the SE(3) exponential of its body twist,
/// `M ← M exp(v·dt)` (as Pinocchio); other joints add `q̇ dt`.
///
/// # Panics
/// If `q` or `out` does not have `model.nq()` entries, or `v` not `model.nv()`.
#[track_caller]
pub fn integrate(model: &Model, q: &[f64], v: &[f64], dt: f64, out: &mut [f64]) {
    check::configuration("integrate", "q", model, q);
    check::tangent("integrate", "v", model, v);
    check::configuration("integrate", "out", model, out);
    for joint in &model.joints {
        let (iq, iv) = (joint.idx_q, joint.idx_v);
        match joint.kind {
            JointKind::FreeFlyer => {
                let p = Vector3::new(q[iq], q[iq + 1], q[iq + 2]);
                let quat = UnitQuaternion::new_normalize(Quaternion::new(
                    q[iq + 6],
                    q[iq + 3],
                    q[iq + 4],
                    q[iq + 5],
                ));
                let linear = Vector3::new(v[iv], v[iv + 1], v[iv + 2]) * dt;
                let angular = Vector3::new(v[iv + 3], v[iv + 4], v[iv + 5]) * dt;
                let p_next = p + quat * (exp3_left_jacobian(&angular) * linear);
                let q_next = quat * UnitQuaternion::from_scaled_axis(angular);
                out[iq..iq + 3].copy_from_slice(p_next.as_slice());
                let c = q_next.as_ref().coords; // (x, y, z, w)
                out[iq + 3..iq + 7].copy_from_slice(c.as_slice());
            }
            _ => out[iq] = q[iq] + v[iv] * dt,
        }
    }
}

/// `V(w) = I + (1 - cos θ)/θ² [w]× + (θ - sin θ)/θ³ [w]×²`, θ = |w|: the translation part of
/// the SE(3) exponential.
fn exp3_left_jacobian(w: &Vector3<f64>) -> Matrix3<f64> {
    let theta2 = w.norm_squared();
    let (a, b) = if theta2 < 1e-8 {
        (0.5 - theta2 / 24.0, 1.0 / 6.0 - theta2 / 120.0)
    } else {
        let theta = theta2.sqrt();
        (
            (1.0 - theta.cos()) / theta2,
            (theta - theta.sin()) / (theta2 * theta),
        )
    };
    let k = skew(w);
    Matrix3::identity() + k * a + k * k * b
}
