//! Sparse `M = Lᵀ D L` factorization exploiting the tree (Featherstone, *RBDA* §6.5, `LTDL`):
//! `L` has non-zeros only where one DoF supports another, so factorization and solves cost
//! `O(Σ depth²)` instead of `O(nv³)`.
//!
//! The factors are kept in the upper triangle of a column-major matrix, `U = Lᵀ` above the
//! diagonal and `D` on it, so every inner loop walks down one contiguous column. The ancestors
//! of an ancestor of `k` are the tail of `k`'s own ancestor list.

use crate::data::Data;
use crate::model::Model;

/// Factors `data.mass_matrix` (as left by [`crate::crba`]) into `Lᵀ D L`, kept in `Data`.
pub fn decompose(model: &Model, data: &mut Data) {
    let n = model.nv;
    let h = data.ltdl.as_mut_slice();
    let m = data.mass_matrix.as_slice();
    for k in 0..n {
        let column = k * n;
        h[column + k] = m[column + k];
        for &j in &model.dof_ancestors[k] {
            h[column + j] = m[column + j];
        }
    }
    let column_values = &mut data.ltdl_scratch;
    for k in (0..n).rev() {
        // Columns before k (mutable) and column k itself, split to borrow both.
        let (before, from_k) = h.split_at_mut(k * n);
        let column_k = &mut from_k[..n];
        let d_k = column_k[k];
        let ancestors = &model.dof_ancestors[k];
        // Column k's entries at its ancestors, gathered once: the inner loop reads them in order.
        for (value, &i) in column_values.iter_mut().zip(ancestors) {
            *value = column_k[i];
        }
        let values = &column_values[..ancestors.len()];
        for (p, &i) in ancestors.iter().enumerate() {
            let a = values[p] / d_k;
            let column_i = &mut before[i * n..i * n + n];
            column_i[i] -= a * values[p];
            for (&j, &value) in ancestors[p + 1..].iter().zip(&values[p + 1..]) {
                column_i[j] -= a * value;
            }
            column_k[i] = a;
        }
    }
}

/// Solves `M x = b` in place (`x` holds `b` on entry) with the factors of [`decompose`].
pub fn solve_in_place(model: &Model, data: &Data, x: &mut [f64]) {
    let n = model.nv;
    let h = data.ltdl.as_slice();
    // Lᵀ y = b, leaves to root.
    for i in (0..n).rev() {
        let xi = x[i];
        for &j in &model.dof_ancestors[i] {
            x[j] -= h[i * n + j] * xi;
        }
    }
    for (i, xi) in x.iter_mut().enumerate() {
        *xi /= h[i * n + i];
    }
    // L x = D⁻¹ y, root to leaves.
    for i in 0..n {
        let column = &h[i * n..i * n + n];
        let sum: f64 = model.dof_ancestors[i]
            .iter()
            .map(|&j| column[j] * x[j])
            .sum();
        x[i] -= sum;
    }
}
