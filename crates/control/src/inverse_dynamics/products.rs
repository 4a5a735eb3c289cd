//! Dense products on contiguous column slices, for the elimination and the task rows.

use nalgebra::DMatrix;

/// `out[out_row + i, j] = β out[out_row + i, j] + α Σ_k a[a_row + i, k] b[k, j]` for
/// `i < rows` over every column of `b`: column loops on contiguous slices (nalgebra's
/// products of dynamic matrices this size allocate a packing buffer).
#[allow(clippy::too_many_arguments)]
pub(super) fn gemm(
    out: &mut [f64],
    out_stride: usize,
    out_row: usize,
    beta: f64,
    alpha: f64,
    a: &DMatrix<f64>,
    a_row: usize,
    rows: usize,
    b: &[f64],
    b_rows: usize,
) {
    let a_stride = a.nrows();
    let a = a.as_slice();
    for (j, b_col) in b.chunks_exact(b_rows.max(1)).enumerate() {
        let out_col = &mut out[j * out_stride + out_row..j * out_stride + out_row + rows];
        if beta == 0.0 {
            out_col.fill(0.0);
        } else if beta != 1.0 {
            out_col.iter_mut().for_each(|x| *x *= beta);
        }
        for (k, &bkj) in b_col.iter().enumerate() {
            if bkj != 0.0 {
                let a_col = &a[k * a_stride + a_row..k * a_stride + a_row + rows];
                let s = alpha * bkj;
                for (o, &x) in out_col.iter_mut().zip(a_col) {
                    *o += s * x;
                }
            }
        }
    }
}

/// `out = α a b + β out` for whole column-major matrices: `out` with `a`'s rows, `b` with `a`'s
/// columns (a vector is a one-column matrix).
pub(super) fn product(out: &mut [f64], beta: f64, alpha: f64, a: &DMatrix<f64>, b: &[f64]) {
    let rows = a.nrows();
    gemm(out, rows, 0, beta, alpha, a, 0, rows, b, a.ncols());
}
