//! Sparse `M = Lᵀ D L` factorization exploiting the tree (Featherstone, *RBDA* §6.5, `LTDL`):
//! `L` has non-zeros only where one DoF supports another, so factorization and solves cost
//! `O(Σ depth)` instead of `O(nv³)`.

use crate::data::Data;
use crate::model::Model;

/// Factors `data.mass_matrix` (as left by [`crate::crba`]) into `Lᵀ D L`, kept in `Data`.
pub fn decompose(model: &Model, data: &mut Data) {
    let h = &mut data.ltdl;
    h.copy_from(&data.mass_matrix);
    for k in (0..model.nv).rev() {
        let mut i = model.dof_parent[k];
        while let Some(ii) = i {
            let a = h[(k, ii)] / h[(k, k)];
            let mut j = Some(ii);
            while let Some(jj) = j {
                h[(ii, jj)] -= a * h[(k, jj)];
                j = model.dof_parent[jj];
            }
            h[(k, ii)] = a;
            i = model.dof_parent[ii];
        }
    }
}

/// Solves `M x = b` in place (`x` holds `b` on entry) with the factors of [`decompose`].
pub fn solve_in_place(model: &Model, data: &Data, x: &mut [f64]) {
    let h = &data.ltdl;
    // Lᵀ y = b, leaves to root.
    for i in (0..model.nv).rev() {
        let mut j = model.dof_parent[i];
        while let Some(jj) = j {
            x[jj] -= h[(i, jj)] * x[i];
            j = model.dof_parent[jj];
        }
    }
    for (i, xi) in x.iter_mut().enumerate() {
        *xi /= h[(i, i)];
    }
    // L x = D⁻¹ y, root to leaves.
    for i in 0..model.nv {
        let mut j = model.dof_parent[i];
        while let Some(jj) = j {
            x[i] -= h[(i, jj)] * x[jj];
            j = model.dof_parent[jj];
        }
    }
}
