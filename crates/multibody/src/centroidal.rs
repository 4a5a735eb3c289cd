//! Centroidal momentum matrix `A_G` (Orin & Goswami): the spatial momentum about the CoM,
//! world axes, `h_G = A_G v`, linear rows first.

use crate::check;
use crate::crba::composite_inertias;
use crate::data::Data;
use crate::jacobian::joint_column;
use crate::model::Model;
use nalgebra::{Matrix6xX, Vector3};

/// `A_G` in `data.centroidal`; also updates `data.com`. Column `k` of joint `i` is the momentum
/// `I^c_i S_k` of the subtree of `i`, moved from the world origin to the CoM.
///
/// # Panics
/// If `q` does not have `model.nq()` entries or `data` was not built for a model of `model`'s
/// sizes ([`Data::new`]).
#[track_caller]
pub fn centroidal_momentum_matrix<'d>(
    model: &Model,
    data: &'d mut Data,
    q: &[f64],
) -> &'d Matrix6xX<f64> {
    check::data("centroidal_momentum_matrix", model, data);
    check::configuration("centroidal_momentum_matrix", "q", model, q);
    composite_inertias(model, data, q);
    let (mut mass, mut moment) = (0.0, Vector3::zeros());
    for i in (0..model.njoints()).filter(|&i| model.joints[i].parent.is_none()) {
        mass += data.ycrb[i].mass;
        moment += data.ycrb[i].moment;
    }
    data.com = if mass > 0.0 {
        moment / mass
    } else {
        Vector3::zeros()
    };
    for k in 0..model.nv {
        let momentum = data.ycrb[model.dof_joint[k]].mul_motion(&joint_column(data, k));
        let about_com = momentum.angular - data.com.cross(&momentum.linear);
        data.centroidal
            .fixed_view_mut::<3, 1>(0, k)
            .copy_from(&momentum.linear);
        data.centroidal
            .fixed_view_mut::<3, 1>(3, k)
            .copy_from(&about_com);
    }
    &data.centroidal
}
