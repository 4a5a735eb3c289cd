//! Sparse `M = U D Uᵀ` factorization exploiting the tree (Featherstone, *RBDA* §6.5; the
//! left-looking form of Pinocchio's `cholesky::decompose`): `U` is unit upper triangular with
//! `U[j, k] ≠ 0` only where DoF `j` supports DoF `k`, so factorization and solves cost
//! `O(Σ depth²)` instead of `O(nv³)`.
//!
//! With depth-first ordering the descendants of DoF `k` are the contiguous range
//! `k + 1 ..= k + n_k`. Row `k` of `U` is stored as column `k` of a column-major matrix (below
//! the diagonal), so every inner product runs over one contiguous slice; `D` is kept apart.

use crate::check;
use crate::data::{Data, Pass};
use crate::model::Model;
use multiversion::multiversion;

/// Inner product with four independent partial sums, so the compiler can vectorize it.
#[inline(always)]
fn dot(a: &[f64], b: &[f64]) -> f64 {
    let (a4, b4) = (a.chunks_exact(4), b.chunks_exact(4));
    let tail: f64 = a4
        .remainder()
        .iter()
        .zip(b4.remainder())
        .map(|(x, y)| x * y)
        .sum();
    let mut partial = [0.0; 4];
    for (x, y) in a4.zip(b4) {
        for k in 0..4 {
            partial[k] += x[k] * y[k];
        }
    }
    (partial[0] + partial[1]) + (partial[2] + partial[3]) + tail
}

/// Factors `data.mass_matrix` (as left by [`crate::crba()`]) into `U D Uᵀ`, kept in `Data`.
///
/// For `k` from the leaves up, with `s = k + 1 .. k + n_k` its descendants:
/// `D_k = M_kk − U_k,s D_s U_k,sᵀ` and, for each ancestor `j`,
/// `U_jk = (M_jk − U_j,s D_s U_k,sᵀ) / D_k`.
///
/// # Panics
/// If `data` was not built for a model of `model`'s sizes ([`Data::new`]).
#[track_caller]
#[multiversion(targets("x86_64+avx2"))]
pub fn decompose(model: &Model, data: &mut Data) {
    check::data("decompose", model, data);
    check::holds("decompose", data, Pass::MassMatrix);
    let n = model.nv;
    let u = data.ltdl.as_mut_slice();
    let m = data.mass_matrix.as_slice();
    let (d, weighted) = (&mut data.ltdl_diagonal, &mut data.ltdl_scratch);
    for k in (0..n).rev() {
        let s = k + 1..k + 1 + model.dof_descendants[k];
        let len = s.len();
        let row_k = &u[k * n + s.start..k * n + s.end];
        for ((w, &uk), &di) in weighted.iter_mut().zip(row_k).zip(&d[s.clone()]) {
            *w = uk * di;
        }
        let weighted = &weighted[..len];
        d[k] = m[k * n + k] - dot(row_k, weighted);
        for &j in &model.dof_ancestors[k] {
            let row_j = &u[j * n + s.start..j * n + s.end];
            // M is symmetric: M_jk is entry (j, k), column k.
            let u_jk = (m[k * n + j] - dot(row_j, weighted)) / d[k];
            u[j * n + k] = u_jk;
        }
    }
    data.record(Pass::Factorization);
}

/// Solves `M x = b` in place (`x` holds `b` on entry) with the factors of [`decompose`]:
/// `U y = b`, `z = D⁻¹ y`, `Uᵀ x = z`.
///
/// # Panics
/// If `x` does not have `model.nv()` entries or `data` was not built for a model of `model`'s
/// sizes ([`Data::new`]).
#[track_caller]
#[multiversion(targets("x86_64+avx2"))]
pub fn solve_in_place(model: &Model, data: &Data, x: &mut [f64]) {
    check::data("solve_in_place", model, data);
    check::tangent("solve_in_place", "x", model, x);
    check::holds("solve_in_place", data, Pass::Factorization);
    let n = model.nv;
    forward_substitution(model, data, x, (0..n).rev());
    diagonal_and_back_substitution(model, data, x);
}

/// [`solve_in_place`] for a `b` that is zero outside `support` (ascending, closed under
/// ancestors, as [`Model::dof_support`] chains are). `U y = b` then leaves `y` zero outside
/// `support` too — a DoF none of whose descendants is in the support sums only zeros — so
/// the first substitution visits the support only (Featherstone, *RBDA* §6.5, "exploiting
/// sparsity"), with the same sums as the full solve; the second skips the zeros of `z`.
///
/// # Panics
/// If `x` does not have `model.nv()` entries, `data` was not built for a model of `model`'s
/// sizes ([`Data::new`]), or `support` holds a DoF `≥ model.nv`.
#[track_caller]
#[multiversion(targets("x86_64+avx2"))]
pub fn solve_in_place_on(model: &Model, data: &Data, x: &mut [f64], support: &[usize]) {
    check::data("solve_in_place_on", model, data);
    check::tangent("solve_in_place_on", "x", model, x);
    check::holds("solve_in_place_on", data, Pass::Factorization);
    debug_assert!(
        support.windows(2).all(|w| w[0] < w[1]),
        "solve_in_place_on: support is not ascending"
    );
    forward_substitution(model, data, x, support.iter().rev().copied());
    diagonal_and_back_substitution(model, data, x);
}

/// [`solve_in_place_on`] for several right-hand sides `columns` (consecutive, `model.nv()`
/// entries each, each zero outside `support`) that share one `support`: up to four columns
/// per pass over the factors, each column's sums in the order (and so with the values) of
/// [`solve_in_place_on`].
///
/// # Panics
/// If `columns` is not a whole number of `model.nv()`-long columns, `data` was not built for
/// a model of `model`'s sizes ([`Data::new`]), or `support` holds a DoF `≥ model.nv`.
#[track_caller]
#[multiversion(targets("x86_64+avx2"))]
pub fn solve_columns_in_place_on(
    model: &Model,
    data: &Data,
    columns: &mut [f64],
    support: &[usize],
) {
    check::data("solve_columns_in_place_on", model, data);
    check::holds("solve_columns_in_place_on", data, Pass::Factorization);
    let n = model.nv;
    assert!(
        n > 0 && columns.len() % n == 0,
        "solve_columns_in_place_on: {} entries are not whole columns of {n}",
        columns.len()
    );
    debug_assert!(
        columns.chunks_exact(n).all(|column| column
            .iter()
            .enumerate()
            .all(|(i, &b)| b == 0.0 || support.binary_search(&i).is_ok())),
        "solve_columns_in_place_on: a column is not zero outside the support"
    );
    let mut blocks = columns.chunks_exact_mut(4 * n);
    for block in blocks.by_ref() {
        let (x0, rest) = block.split_at_mut(n);
        let (x1, rest) = rest.split_at_mut(n);
        let (x2, x3) = rest.split_at_mut(n);
        solve_block(model, data, [x0, x1, x2, x3], support);
    }
    let rest = blocks.into_remainder();
    match rest.len() / n {
        3 => {
            let (x0, rest) = rest.split_at_mut(n);
            let (x1, x2) = rest.split_at_mut(n);
            solve_block(model, data, [x0, x1, x2], support);
        }
        2 => {
            let (x0, x1) = rest.split_at_mut(n);
            solve_block(model, data, [x0, x1], support);
        }
        1 => solve_block(model, data, [rest], support),
        _ => {}
    }
}

/// `K` columns of [`solve_columns_in_place_on`] in one pass: the rows of `U` read once for
/// all of them.
#[inline(always)]
fn solve_block<const K: usize>(model: &Model, data: &Data, x: [&mut [f64]; K], support: &[usize]) {
    let n = model.nv;
    let u = data.ltdl.as_slice();
    let mut x = x;
    for &k in support.iter().rev() {
        let s = k + 1..k + 1 + model.dof_descendants[k];
        let s = s.start..s.start + nonzero_prefix(support, &s);
        let row = &u[k * n + s.start..k * n + s.end];
        for x in x.iter_mut() {
            x[k] -= dot(row, &x[s.clone()]);
        }
    }
    for x in x.iter_mut() {
        for (xi, di) in x.iter_mut().zip(&data.ltdl_diagonal) {
            *xi /= di;
        }
    }
    for j in 0..n {
        let s = j + 1..j + 1 + model.dof_descendants[j];
        let row = &u[j * n + s.start..j * n + s.end];
        for x in x.iter_mut() {
            let xj = x[j];
            if xj != 0.0 {
                for (xk, &ujk) in x[s.clone()].iter_mut().zip(row) {
                    *xk -= ujk * xj;
                }
            }
        }
    }
}

/// How much of the descendants `s` of a DoF of `support` the first substitution's inner
/// product has to visit when the right-hand side is zero outside `support`: up to the last
/// DoF of `support` in `s`, rounded up to whole blocks of [`dot`]'s four partial sums (all of
/// `s` once that reaches its tail). The blocks left out hold products with zeros only, so
/// [`dot`] over the prefix is [`dot`] over `s`, bit for bit.
#[inline(always)]
fn nonzero_prefix(support: &[usize], s: &std::ops::Range<usize>) -> usize {
    let len = s.len();
    let last = support[..support.partition_point(|&p| p < s.end)]
        .last()
        .filter(|&&p| p >= s.start);
    match last {
        None => 0,
        Some(&p) => {
            let blocks = (p - s.start) / 4 + 1;
            if 4 * blocks > len - len % 4 {
                len
            } else {
                4 * blocks
            }
        }
    }
}

/// `U y = b` in place, row `k` for each `k` of `rows` (descending: every descendant of `k`
/// already final).
#[inline(always)]
fn forward_substitution(
    model: &Model,
    data: &Data,
    x: &mut [f64],
    rows: impl Iterator<Item = usize>,
) {
    let n = model.nv;
    let u = data.ltdl.as_slice();
    for k in rows {
        let s = k + 1..k + 1 + model.dof_descendants[k];
        x[k] -= dot(&u[k * n + s.start..k * n + s.end], &x[s]);
    }
}

/// `z = D⁻¹ y`, then `Uᵀ x = z`, in place.
#[inline(always)]
fn diagonal_and_back_substitution(model: &Model, data: &Data, x: &mut [f64]) {
    let n = model.nv;
    let u = data.ltdl.as_slice();
    for (xi, di) in x.iter_mut().zip(&data.ltdl_diagonal) {
        *xi /= di;
    }
    // Uᵀ x = z by columns of Uᵀ: x_j is final once its ancestors are done, then it updates its
    // (contiguous) descendants with the contiguous row j of U.
    for j in 0..n {
        let s = j + 1..j + 1 + model.dof_descendants[j];
        let xj = x[j];
        if xj != 0.0 {
            for (xk, &ujk) in x[s.clone()]
                .iter_mut()
                .zip(&u[j * n + s.start..j * n + s.end])
            {
                *xk -= ujk * xj;
            }
        }
    }
}
