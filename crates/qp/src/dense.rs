//! Allocation-free dense kernels on column-major nalgebra buffers.

use multiversion::multiversion;
use nalgebra::{DMatrix, DVector};

/// Square-root weighting: `sb ← W^½ b` and `s ← W^½ A` (m × n), or its transpose
/// `s ← (W^½ A)ᵀ` (n × m) if `transposed`, so that ½‖Au − b‖²_W = ½‖S u − sb‖².
/// Buffers must have their final sizes.
#[multiversion(targets("x86_64+avx2"))]
pub(crate) fn sqrt_weighted(
    a: &DMatrix<f64>,
    b: &DVector<f64>,
    weights: &DVector<f64>,
    transposed: bool,
    s: &mut DMatrix<f64>,
    sb: &mut DVector<f64>,
) {
    let (m, n) = a.shape();
    // sb holds W^½ while S is scaled, then W^½ b.
    for (sbi, wi) in sb.iter_mut().zip(weights.iter()) {
        *sbi = wi.sqrt();
    }
    if m > 0 {
        let (a, sw) = (a.as_slice(), sb.as_slice());
        let s = s.as_mut_slice();
        if transposed {
            for (j, a_col) in a.chunks_exact(m).enumerate() {
                for (i, (ai, wi)) in a_col.iter().zip(sw).enumerate() {
                    s[i * n + j] = wi * ai;
                }
            }
        } else {
            for (s_col, a_col) in s.chunks_exact_mut(m).zip(a.chunks_exact(m)) {
                for ((x, ai), wi) in s_col.iter_mut().zip(a_col).zip(sw) {
                    *x = wi * ai;
                }
            }
        }
    }
    for (sbi, bi) in sb.iter_mut().zip(b.iter()) {
        *sbi *= bi;
    }
}

/// Gram matrix of the columns: `gram ← XᵀX + εI` (full symmetric), one contiguous dot
/// product per entry of the upper triangle.
#[multiversion(targets("x86_64+avx2"))]
pub(crate) fn column_gram(x: &DMatrix<f64>, regularization: f64, gram: &mut DMatrix<f64>) {
    let (rows, cols) = x.shape();
    let x = x.as_slice();
    let g = gram.as_mut_slice();
    let column = |i: usize| &x[i * rows..(i + 1) * rows];
    let mut j = 0;
    // Two columns j, j + 1 at a time against four columns i ≤ j: the four read once for both.
    while j + 1 < cols {
        let (xa, xb) = (column(j), column(j + 1));
        let blocks = (j + 1) / 4;
        for b in 0..blocks {
            let i = 4 * b;
            let y = [column(i), column(i + 1), column(i + 2), column(i + 3)];
            let (va, vb) = dots2x4(xa, xb, y);
            for k in 0..4 {
                set_symmetric(g, cols, i + k, j, va[k]);
                set_symmetric(g, cols, i + k, j + 1, vb[k]);
            }
        }
        for i in 4 * blocks..=j {
            set_symmetric(g, cols, i, j, dot(column(i), xa));
        }
        for i in 4 * blocks..=j + 1 {
            set_symmetric(g, cols, i, j + 1, dot(column(i), xb));
        }
        j += 2;
    }
    if j < cols {
        let xj = column(j);
        let blocks = (j + 1) / 4;
        for b in 0..blocks {
            let i = 4 * b;
            let values = dots4(xj, [column(i), column(i + 1), column(i + 2), column(i + 3)]);
            for (k, v) in values.into_iter().enumerate() {
                set_symmetric(g, cols, i + k, j, v);
            }
        }
        for i in 4 * blocks..=j {
            set_symmetric(g, cols, i, j, dot(column(i), xj));
        }
    }
    for j in 0..cols {
        g[j * cols + j] += regularization;
    }
}

/// Entries `(i, j)` and `(j, i)` of a column-major `cols × cols` matrix.
#[inline(always)]
fn set_symmetric(g: &mut [f64], cols: usize, i: usize, j: usize, v: f64) {
    g[j * cols + i] = v;
    g[i * cols + j] = v;
}

/// Gram matrix of the rows: `gram ← XXᵀ + εI` (full symmetric), accumulated as Σ_k x_k x_kᵀ
/// over the columns x_k of X (contiguous rank-one updates of the lower triangle, mirrored).
#[multiversion(targets("x86_64+avx2"))]
pub(crate) fn row_gram(x: &DMatrix<f64>, regularization: f64, gram: &mut DMatrix<f64>) {
    let rows = x.nrows();
    gram.fill(0.0);
    if rows == 0 {
        return;
    }
    let g = gram.as_mut_slice();
    for col in x.as_slice().chunks_exact(rows) {
        for k in 0..rows {
            let ck = col[k];
            if ck != 0.0 {
                for (v, ci) in g[k * rows + k..(k + 1) * rows].iter_mut().zip(&col[k..]) {
                    *v += ci * ck;
                }
            }
        }
    }
    for k in 0..rows {
        g[k * rows + k] += regularization;
        for i in k + 1..rows {
            g[i * rows + k] = g[k * rows + i];
        }
    }
}

/// y ← Mᵀ x for a column-major matrix (one contiguous dot product per column).
#[multiversion(targets("x86_64+avx2"))]
pub(crate) fn mat_tr_vec(mat: &DMatrix<f64>, x: &DVector<f64>, y: &mut DVector<f64>) {
    let rows = mat.nrows();
    if rows == 0 {
        y.fill(0.0);
        return;
    }
    for (yj, col) in y.iter_mut().zip(mat.as_slice().chunks_exact(rows)) {
        *yj = dot(col, x.as_slice());
    }
}

/// Σ_k x_k y_k over two slices of equal length (four accumulators, so that it vectorizes).
#[inline(always)]
pub(crate) fn dot(x: &[f64], y: &[f64]) -> f64 {
    let mut acc = [0.0f64; 4];
    let (xc, yc) = (x.chunks_exact(4), y.chunks_exact(4));
    let (xr, yr) = (xc.remainder(), yc.remainder());
    for (a, b) in xc.zip(yc) {
        for l in 0..4 {
            acc[l] += a[l] * b[l];
        }
    }
    let mut sum = (acc[0] + acc[1]) + (acc[2] + acc[3]);
    for (a, b) in xr.iter().zip(yr) {
        sum += a * b;
    }
    sum
}

/// `[dot(y_0, x), …, dot(y_3, x)]`, each summed exactly as [`dot`] sums it, the four
/// interleaved so that their additions do not wait on each other.
#[inline(always)]
fn dots4(x: &[f64], y: [&[f64]; 4]) -> [f64; 4] {
    let n = x.len();
    let [y0, y1, y2, y3] = y.map(|y| &y[..n]);
    let mut acc = [[0.0f64; 4]; 4];
    let chunks = x
        .chunks_exact(4)
        .zip(y0.chunks_exact(4))
        .zip(y1.chunks_exact(4))
        .zip(y2.chunks_exact(4))
        .zip(y3.chunks_exact(4));
    for ((((x, y0), y1), y2), y3) in chunks {
        for l in 0..4 {
            acc[0][l] += y0[l] * x[l];
            acc[1][l] += y1[l] * x[l];
            acc[2][l] += y2[l] * x[l];
            acc[3][l] += y3[l] * x[l];
        }
    }
    let full = n - n % 4;
    let mut out = [0.0; 4];
    for ((out, acc), y) in out.iter_mut().zip(&acc).zip([y0, y1, y2, y3]) {
        let mut sum = (acc[0] + acc[1]) + (acc[2] + acc[3]);
        for (a, b) in y[full..].iter().zip(&x[full..]) {
            sum += a * b;
        }
        *out = sum;
    }
    out
}

/// [`dots4`] of `a` and of `b` with the same four `y`, in one pass: each of the eight sums
/// exactly as [`dot`] sums it.
#[inline(always)]
fn dots2x4(a: &[f64], b: &[f64], y: [&[f64]; 4]) -> ([f64; 4], [f64; 4]) {
    let n = a.len();
    let b = &b[..n];
    let [y0, y1, y2, y3] = y.map(|y| &y[..n]);
    let (mut acc_a, mut acc_b) = ([[0.0f64; 4]; 4], [[0.0f64; 4]; 4]);
    let chunks = a
        .chunks_exact(4)
        .zip(b.chunks_exact(4))
        .zip(y0.chunks_exact(4))
        .zip(y1.chunks_exact(4))
        .zip(y2.chunks_exact(4))
        .zip(y3.chunks_exact(4));
    for (((((a, b), y0), y1), y2), y3) in chunks {
        for l in 0..4 {
            acc_a[0][l] += y0[l] * a[l];
            acc_a[1][l] += y1[l] * a[l];
            acc_a[2][l] += y2[l] * a[l];
            acc_a[3][l] += y3[l] * a[l];
            acc_b[0][l] += y0[l] * b[l];
            acc_b[1][l] += y1[l] * b[l];
            acc_b[2][l] += y2[l] * b[l];
            acc_b[3][l] += y3[l] * b[l];
        }
    }
    let full = n - n % 4;
    let finish = |acc: &[[f64; 4]; 4], x: &[f64]| -> [f64; 4] {
        let mut out = [0.0; 4];
        for ((out, acc), y) in out.iter_mut().zip(acc).zip([y0, y1, y2, y3]) {
            let mut sum = (acc[0] + acc[1]) + (acc[2] + acc[3]);
            for (p, q) in y[full..].iter().zip(&x[full..]) {
                sum += p * q;
            }
            *out = sum;
        }
        out
    };
    (finish(&acc_a, a), finish(&acc_b, b))
}

/// y ← M x for a column-major matrix (column axpys, contiguous access).
#[multiversion(targets("x86_64+avx2"))]
pub(crate) fn mat_vec(mat: &DMatrix<f64>, x: &[f64], y: &mut [f64]) {
    let rows = mat.nrows();
    y.fill(0.0);
    if rows == 0 {
        return;
    }
    for (col, xj) in mat.as_slice().chunks_exact(rows).zip(x.iter()) {
        for (yi, mij) in y.iter_mut().zip(col) {
            *yi += mij * xj;
        }
    }
}

/// In-place Cholesky factorization H = L Lᵀ (left-looking, column oriented): on entry `l`
/// holds H (only its lower triangle is read), on success its lower triangle holds L (the
/// strict upper triangle is left untouched). Returns false when a pivot is not positive, not
/// finite, or below `1e-14 · max_j H_jj` — H is then treated as not positive definite.
///
/// Column k is `H_ik − Σ_(j<k) L_ij L_kj` for i ≥ k, the terms subtracted in order of j (four
/// columns of L per pass over column k), then scaled by its pivot `√d`.
#[multiversion(targets("x86_64+avx2"))]
pub(crate) fn cholesky_in_place(l: &mut DMatrix<f64>) -> bool {
    let n = l.nrows();
    let l = l.as_mut_slice();
    let mut max_diag = 0.0f64;
    for j in 0..n {
        max_diag = max_diag.max(l[j * n + j].abs());
    }
    let threshold = 1e-14 * max_diag;
    for k in 0..n {
        let (done, rest) = l.split_at_mut(k * n);
        let col_k = &mut rest[k..n];
        // Rows k.. of column j of L, and its entry L_kj.
        let column = |j: usize| (&done[j * n + k..(j + 1) * n], done[j * n + k]);
        let blocks = k / 4;
        for b in 0..blocks {
            let [(c0, w0), (c1, w1), (c2, w2), (c3, w3)] = [0, 1, 2, 3].map(|i| column(4 * b + i));
            for ((((x, &a0), &a1), &a2), &a3) in col_k.iter_mut().zip(c0).zip(c1).zip(c2).zip(c3) {
                *x = *x - a0 * w0 - a1 * w1 - a2 * w2 - a3 * w3;
            }
        }
        for j in 4 * blocks..k {
            let (c, w) = column(j);
            for (x, &a) in col_k.iter_mut().zip(c) {
                *x -= a * w;
            }
        }
        let d = col_k[0];
        // NaN fails `d > threshold`: a NaN pivot is rejected too.
        let accepted = d > threshold && d.is_finite();
        if !accepted {
            return false;
        }
        let s = d.sqrt();
        let inv = 1.0 / s;
        col_k[0] = s;
        for x in &mut col_k[1..] {
            *x *= inv;
        }
    }
    true
}

/// Solves L Lᵀ x = x in place, with L the lower triangle of `l` from [`cholesky_in_place`]:
/// forward substitution L y = x, then backward substitution Lᵀ x = y.
#[multiversion(targets("x86_64+avx2"))]
pub(crate) fn cholesky_solve_in_place(l: &DMatrix<f64>, x: &mut DVector<f64>) {
    let n = l.nrows();
    let l = l.as_slice();
    let x = x.as_mut_slice();
    for j in 0..n {
        let col = &l[j * n..(j + 1) * n];
        let yj = x[j] / col[j];
        x[j] = yj;
        for (xi, lij) in x[j + 1..].iter_mut().zip(&col[j + 1..]) {
            *xi -= lij * yj;
        }
    }
    for j in (0..n).rev() {
        let col = &l[j * n..(j + 1) * n];
        let s = x[j] - dot(&col[j + 1..], &x[j + 1..]);
        x[j] = s / col[j];
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_gram_entry_is_the_dot_of_its_two_columns_bit_for_bit() {
        // The blocked passes (two columns against four) must sum each entry as `dot` does.
        for rows in [1, 3, 4, 7, 12] {
            for cols in 1..=10 {
                let x = DMatrix::from_fn(rows, cols, |i, j| {
                    ((i * 31 + j * 17) % 13) as f64 / 3.7 - 1.3
                });
                let mut gram = DMatrix::zeros(cols, cols);
                column_gram(&x, 0.25, &mut gram);
                for i in 0..cols {
                    for j in 0..cols {
                        let expected = dot(x.column(i).as_slice(), x.column(j).as_slice())
                            + if i == j { 0.25 } else { 0.0 };
                        assert_eq!(
                            gram[(i, j)].to_bits(),
                            expected.to_bits(),
                            "({i}, {j}) of {rows} × {cols}"
                        );
                    }
                }
            }
        }
    }

    #[test]
    fn cholesky_matches_nalgebra() {
        // H = BᵀB + I for a fixed pseudo-random B; compare L and the solve with nalgebra.
        let n = 17;
        let b = DMatrix::from_fn(n + 3, n, |i, j| ((i * 7 + j * 13) % 11) as f64 / 5.0 - 1.0);
        let h = b.transpose() * &b + DMatrix::identity(n, n);
        let mut l = h.clone();
        assert!(cholesky_in_place(&mut l));
        let reference = h.clone().cholesky().unwrap();
        let lower = l.lower_triangle();
        assert!((&lower - reference.l()).amax() < 1e-12);
        let rhs = DVector::from_fn(n, |i, _| i as f64 - 3.0);
        let mut x = rhs.clone();
        cholesky_solve_in_place(&l, &mut x);
        assert!((&h * &x - &rhs).amax() < 1e-10);
    }

    #[test]
    fn cholesky_rejects_indefinite_and_singular() {
        let mut indefinite = DMatrix::from_row_slice(2, 2, &[1.0, 2.0, 2.0, 1.0]);
        assert!(!cholesky_in_place(&mut indefinite));
        let mut singular = DMatrix::from_row_slice(2, 2, &[1.0, 1.0, 1.0, 1.0]);
        assert!(!cholesky_in_place(&mut singular));
        let mut nan = DMatrix::from_row_slice(1, 1, &[f64::NAN]);
        assert!(!cholesky_in_place(&mut nan));
    }

    #[test]
    fn weighting_and_grams_match_dense_products() {
        let (m, n) = (5, 7);
        let a = DMatrix::from_fn(m, n, |i, j| (i as f64 + 1.0) * 0.3 - j as f64 * 0.7);
        let b = DVector::from_fn(m, |i, _| i as f64 * 0.5 - 1.0);
        let w = DVector::from_fn(m, |i, _| 1.0 + i as f64);
        let (mut s, mut sb) = (DMatrix::zeros(m, n), DVector::zeros(m));
        sqrt_weighted(&a, &b, &w, false, &mut s, &mut sb);
        let mut st = DMatrix::zeros(n, m);
        sqrt_weighted(&a, &b, &w, true, &mut st, &mut sb);
        assert_eq!(st, s.transpose());
        let wd = DMatrix::from_diagonal(&w);
        let h_ref = a.transpose() * &wd * &a + DMatrix::identity(n, n) * 0.25;
        let (mut h1, mut h2) = (DMatrix::zeros(n, n), DMatrix::zeros(n, n));
        column_gram(&s, 0.25, &mut h1);
        row_gram(&st, 0.25, &mut h2);
        assert!((h1 - &h_ref).amax() < 1e-12);
        assert!((h2 - &h_ref).amax() < 1e-12);
        let mut r = DVector::zeros(n);
        mat_tr_vec(&s, &sb, &mut r);
        let r_ref = a.transpose() * &wd * &b;
        assert!((&r - &r_ref).amax() < 1e-12);
        mat_vec(&st, sb.as_slice(), r.as_mut_slice());
        assert!((&r - &r_ref).amax() < 1e-12);
    }
}
