//! Modular Passive Tracking Control quantities of one task (paper Sec. III, eqs. 14–18).
//!
//! With `x̃ = x_ref − x` and `x̃̇ = ẋ_ref − J v`, the task dynamics `Λ ẍ = T τ − T h + Λ J̇ v`
//! (from `M v̇ + h = τ`) give the task error dynamics of eq. (18),
//! `Λ x̃̈ + D x̃̇ + K x̃ = f_des − f`, for the desired task force
//! `f_des = T h − Λ J̇ v + Λ ẍ_ref + D x̃̇ + K x̃`. Its first term contains eq. (16)'s gravity term
//! `T τ_g`; the rest, `T (h − τ_g) − Λ J̇ v`, compensates the task's Coriolis effects exactly
//! where the paper splits them into `Λ Q q̇ + C x̃̇` (both vanish on SAFF, where `M` is constant).
//! Eq. (17) then holds up to `½ x̃̇ᵀ Λ̇ x̃̇`, which is zero whenever `Λ` is constant (SAFF).

use crate::state::{support_runs, TaskState};
use crate::task::TaskError;
use multiversion::multiversion;
use nalgebra::{DMatrix, DVector};
use saffron_multibody::{cholesky, Data, Model};

/// Task stiffness `K` and damping `D`, diagonal and positive.
#[derive(Clone, Debug, PartialEq)]
pub struct TaskGains {
    pub stiffness: DVector<f64>,
    pub damping: DVector<f64>,
}

impl TaskGains {
    /// The same stiffness and damping on every task direction.
    pub fn uniform(dim: usize, stiffness: f64, damping: f64) -> TaskGains {
        TaskGains {
            stiffness: DVector::from_element(dim, stiffness),
            damping: DVector::from_element(dim, damping),
        }
    }
}

/// Reference trajectory of a task at one instant: `x_ref`, `ẋ_ref`, `ẍ_ref`.
#[derive(Clone, Debug, PartialEq)]
pub struct TaskReference {
    pub x: DVector<f64>,
    pub xdot: DVector<f64>,
    pub xddot: DVector<f64>,
}

impl TaskReference {
    /// Whether `x`, `ẋ` and `ẍ` are all finite.
    pub fn is_finite(&self) -> bool {
        [&self.x, &self.xdot, &self.xddot]
            .iter()
            .all(|part| all_finite(part.as_slice()))
    }

    /// A constant reference (regulation).
    pub fn constant(x: DVector<f64>) -> TaskReference {
        let n = x.len();
        TaskReference {
            x,
            xdot: DVector::zeros(n),
            xddot: DVector::zeros(n),
        }
    }
}

/// Whether every value is finite, tested eight at a time without an early exit inside a block
/// so that the test vectorizes (a control cycle checks some hundreds of inputs).
pub fn all_finite(values: &[f64]) -> bool {
    let blocks = values.chunks_exact(8);
    let rest = blocks.remainder();
    blocks
        .into_iter()
        .all(|block| block.iter().fold(true, |finite, x| finite & x.is_finite()))
        && rest.iter().all(|x| x.is_finite())
}

/// `dst ← srcᵀ` (`dst` already `src.ncols() × src.nrows()`), four columns of `src` per pass:
/// each pass reads them in step and writes four contiguous entries of every column of `dst`.
pub fn transpose_into(src: &DMatrix<f64>, dst: &mut DMatrix<f64>) {
    let (rows, cols) = src.shape();
    assert_eq!(
        dst.shape(),
        (cols, rows),
        "transpose_into: dst is not src's transpose shape"
    );
    let (s, d) = (src.as_slice(), dst.as_mut_slice());
    let full = cols - cols % 4;
    for j in (0..full).step_by(4) {
        let [c0, c1, c2, c3] = [j, j + 1, j + 2, j + 3].map(|c| &s[c * rows..(c + 1) * rows]);
        for (i, (((&a, &b), &c), &e)) in c0.iter().zip(c1).zip(c2).zip(c3).enumerate() {
            d[i * cols + j..i * cols + j + 4].copy_from_slice(&[a, b, c, e]);
        }
    }
    for j in full..cols {
        for (i, &value) in s[j * rows..(j + 1) * rows].iter().enumerate() {
            d[i * cols + j] = value;
        }
    }
}

/// Inverts a small symmetric positive definite matrix in place (Gauss–Jordan without pivoting,
/// which SPD matrices do not need). Returns false when a pivot is not positive.
#[inline(always)]
pub fn invert_spd_in_place(a: &mut DMatrix<f64>) -> bool {
    let n = a.nrows();
    let m = a.as_mut_slice(); // column-major: (i, j) at j * n + i
    let scale = (0..n).map(|i| m[i * n + i].abs()).fold(0.0, f64::max);
    for k in 0..n {
        let pivot = m[k * n + k];
        if pivot.is_nan() || pivot <= 1e-14 * scale {
            return false;
        }
        let inv = 1.0 / pivot;
        // Row k scaled by 1/pivot; the pivot entry held at 0 while the other columns are
        // eliminated, so that the column loops below run over whole contiguous columns.
        for j in 0..n {
            m[j * n + k] *= inv;
        }
        m[k * n + k] = 0.0;
        let (before, rest) = m.split_at_mut(k * n);
        let (column_k, after) = rest.split_at_mut(n);
        for column in before.chunks_exact_mut(n).chain(after.chunks_exact_mut(n)) {
            let akj = column[k];
            if akj != 0.0 {
                for (x, &c) in column.iter_mut().zip(column_k.iter()) {
                    *x -= c * akj;
                }
            }
        }
        for x in column_k.iter_mut() {
            *x *= -inv;
        }
        column_k[k] = inv;
    }
    true
}

/// Task inertia `Λ = (J M⁻¹ Jᵀ)⁻¹`, dynamically consistent pseudo-inverse `T = Λ J M⁻¹`
/// (eq. 15), gravity task force `T τ_g` and nonlinear task force `T h − Λ J̇ v`, from the
/// task's Jacobian and a `data` prepared by [`saffron_multibody::compute_all_terms`].
///
/// Written with contiguous column loops rather than nalgebra products: the products of dynamic
/// matrices this size allocate a packing buffer (matrixmultiply), which a control cycle must
/// not, and the strided element access they would replace is slower.
#[multiversion(targets("x86_64+avx2"))]
pub fn update_task_dynamics(
    model: &Model,
    data: &Data,
    state: &mut TaskState,
) -> Result<(), TaskError> {
    if state.full_posture {
        return full_posture_dynamics(data, state);
    }
    let (n, nv) = (state.x.len(), model.nv());
    // Jᵀ, then M⁻¹ Jᵀ column by column (the sparse factorization of M).
    transpose_into(&state.jacobian, &mut state.jacobian_t);
    state
        .minv_jt
        .as_mut_slice()
        .copy_from_slice(state.jacobian_t.as_slice());
    // Consecutive rows with one support (a frame's six, a point's three) solved together.
    for (r, run) in support_runs(&state.supports) {
        let columns = &mut state.minv_jt.as_mut_slice()[r * nv..(r + run) * nv];
        cholesky::solve_columns_in_place_on(model, data, columns, &state.supports[r]);
    }
    // Λ⁻¹ = J (M⁻¹ Jᵀ), symmetric: row r from its diagonal on, mirrored.
    {
        let jt = state.jacobian_t.as_slice();
        let x = state.minv_jt.as_slice();
        let inertia = state.inertia.as_mut_slice();
        for r in 0..n {
            let row = &mut state.row_scratch[r..n];
            let support = &state.supports[r];
            let (jt_r, x_from_r) = (&jt[r * nv..(r + 1) * nv], &x[r * nv..n * nv]);
            dots_with_columns(jt_r, x_from_r, support, row);
            for (c, &value) in (r..n).zip(row.iter()) {
                inertia[c * n + r] = value;
                inertia[r * n + c] = value;
            }
        }
    }
    if !invert_spd_in_place(&mut state.inertia) {
        return Err(TaskError::SingularTaskInertia);
    }
    // Tᵀ = (M⁻¹ Jᵀ) Λ (Λ and M symmetric), column r = Σ_s (M⁻¹Jᵀ)_s Λ_sr.
    {
        let x = state.minv_jt.as_slice();
        let t = state.pinv_t.as_mut_slice();
        t.fill(0.0);
        let lambda = state.inertia.as_slice();
        for (r, column) in t.chunks_exact_mut(nv).enumerate() {
            add_combination(column, 1.0, &lambda[r * n..(r + 1) * n], x);
        }
    }
    state.pinv.tr_copy_from(&state.pinv_t);
    let t = state.pinv_t.as_slice();
    let (g, h) = (
        data.gravity_torques.as_slice(),
        data.nonlinear_effects.as_slice(),
    );
    for r in 0..n {
        let [gravity, nonlinear] = dots(&t[r * nv..(r + 1) * nv], [g, h]);
        state.gravity_force[r] = gravity;
        state.nonlinear_force[r] = nonlinear;
    }
    state
        .nonlinear_force
        .gemv(-1.0, &state.inertia, &state.bias, 1.0);
    Ok(())
}

/// The task dynamics of a posture over every joint `j` of a free-flyer robot (base `b`), in
/// closed form from the blocks of `M`: with the Schur complement, `(M⁻¹)_jj = Λ⁻¹` for
/// `Λ = M_jj − M_jb M_bb⁻¹ M_bj` and `(M⁻¹)_jb = −Λ⁻¹ M_jb M_bb⁻¹`, so
/// `T = Λ S M⁻¹ = [−M_jb M_bb⁻¹, I]`: no inversion of the joint-space block, one 6 × 6 solve.
/// (`M⁻¹ Jᵀ` is not formed on this path.) The constant blocks — the identity and zeros of `T`
/// and `Tᵀ`, and `Jᵀ = [0; I]` — were written when the state was made
/// ([`TaskState::new`]); this writes the base block `−M_jb M_bb⁻¹` of `T` and `Tᵀ` only.
#[inline(always)]
fn full_posture_dynamics(data: &Data, state: &mut TaskState) -> Result<(), TaskError> {
    let m = &data.mass_matrix;
    let n = state.x.len();
    let mut base = nalgebra::Matrix6::<f64>::zeros();
    for r in 0..6 {
        for c in 0..6 {
            base[(r, c)] = m[(r, c)];
        }
    }
    let Some(base) = base.cholesky() else {
        return Err(TaskError::SingularTaskInertia);
    };
    // X = M_bb⁻¹ M_bj column by column, kept as Xᵀ (n × 6): each row of X contiguous.
    let xt = state.base_coupling_t.as_mut_slice();
    for c in 0..n {
        let mut column = nalgebra::Vector6::from_fn(|r, _| m[(r, 6 + c)]);
        base.solve_mut(&mut column);
        for (b, &value) in column.iter().enumerate() {
            xt[b * n + c] = value;
        }
    }
    let xt = state.base_coupling_t.as_slice();
    let x_row = |b: usize| &xt[b * n..(b + 1) * n];
    // Row r of Λ from its diagonal on: Λ_rc = M_rc − Σ_b (M_jb)_rb X_bc, each sum over b in
    // order, for all c at once (M_jb's row r is M's column 6 + r above row 6).
    let nv = m.nrows();
    for r in 0..n {
        let m_br = &m.as_slice()[(6 + r) * nv..(6 + r) * nv + 6];
        let row = &mut state.row_scratch[r..n];
        row.fill(0.0);
        for (b, &weight) in m_br.iter().enumerate() {
            for (sum, &x) in row.iter_mut().zip(&x_row(b)[r..]) {
                *sum += weight * x;
            }
        }
        for (c, &coupling) in (r..n).zip(row.iter()) {
            let value = m[(6 + r, 6 + c)] - coupling;
            state.inertia[(r, c)] = value;
            state.inertia[(c, r)] = value;
        }
    }
    // The base block of T = [−Xᵀ, I]: columns 0..6 of T, rows 0..6 of Tᵀ's columns.
    for (b, column) in state.pinv.as_mut_slice()[..6 * n]
        .chunks_exact_mut(n)
        .enumerate()
    {
        for (entry, &x) in column.iter_mut().zip(x_row(b)) {
            *entry = -x;
        }
    }
    let nv_t = state.pinv_t.nrows();
    for (r, column) in state
        .pinv_t
        .as_mut_slice()
        .chunks_exact_mut(nv_t)
        .enumerate()
    {
        for (b, entry) in column[..6].iter_mut().enumerate() {
            *entry = -xt[b * n + r];
        }
    }
    let (g, h) = (&data.gravity_torques, &data.nonlinear_effects);
    for r in 0..n {
        let (mut gr, mut hr) = (g[6 + r], h[6 + r]);
        for b in 0..6 {
            let x = xt[b * n + r];
            gr -= x * g[b];
            hr -= x * h[b];
        }
        state.gravity_force[r] = gr;
        // A posture's bias acceleration J̇ v is zero.
        state.nonlinear_force[r] = hr;
    }
    Ok(())
}

/// Inner product of two slices, summed in order (the task dynamics' kernel).
pub fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// `[a · b_0, …, a · b_(K−1)]`, each summed in order like [`dot`] (the same values as `K`
/// calls), the `K` sums interleaved so that none waits on the previous one's additions.
#[inline(always)]
pub fn dots<const K: usize>(a: &[f64], b: [&[f64]; K]) -> [f64; K] {
    let b = b.map(|b| &b[..a.len()]);
    let mut sums = [0.0; K];
    for (i, &x) in a.iter().enumerate() {
        for (sum, b) in sums.iter_mut().zip(&b) {
            *sum += x * b[i];
        }
    }
    sums
}

/// `[Σ_(i ∈ support) a_i b_k,i]_k`, each summed in the order of `support`, the `K` sums
/// interleaved so that none waits on the previous one's additions. With `a` zero outside
/// `support` (ascending) each is the in-order [`dot`] of `a` and `b_k`: the terms left out
/// are products with zeros.
#[inline(always)]
pub fn gathered_dots<const K: usize>(a: &[f64], b: [&[f64]; K], support: &[usize]) -> [f64; K] {
    let mut sums = [0.0; K];
    for &i in support {
        let x = a[i];
        for (sum, b) in sums.iter_mut().zip(&b) {
            *sum += x * b[i];
        }
    }
    sums
}

/// `out[c] = a · b_c` for the consecutive columns `b_c` of `b` (`a.len()` entries each), for
/// an `a` zero outside `support`: four at a time with [`gathered_dots`].
#[inline(always)]
fn dots_with_columns(a: &[f64], b: &[f64], support: &[usize], out: &mut [f64]) {
    let n = a.len();
    let mut columns = b.chunks_exact(n);
    let mut blocks = out.chunks_exact_mut(4);
    for block in blocks.by_ref() {
        let mut next = || columns.next().unwrap_or(&[]);
        block.copy_from_slice(&gathered_dots(a, [next(), next(), next(), next()], support));
    }
    for (value, column) in blocks.into_remainder().iter_mut().zip(columns) {
        *value = gathered_dots(a, [column], support)[0];
    }
}

/// `column ← column + σ Σ_s w_s b_s` for `σ = sign` (±1) over the columns `b_s` of `b`
/// (`column.len()` entries each, as many as `weights`): every entry gets its terms `σ w_s b_s`
/// added in order of `s` — the values of one pass per `s`, `a − w b` for `σ = −1` — four
/// columns of `b` per pass over `column`.
#[multiversion(targets("x86_64+avx2"))]
pub fn add_combination(column: &mut [f64], sign: f64, weights: &[f64], b: &[f64]) {
    let n = column.len();
    let groups = weights.len() / 4;
    for g in 0..groups {
        let w: [f64; 4] = std::array::from_fn(|k| sign * weights[4 * g + k]);
        let b = &b[4 * g * n..(4 * g + 4) * n];
        let (b0, rest) = b.split_at(n);
        let (b1, rest) = rest.split_at(n);
        let (b2, b3) = rest.split_at(n);
        for ((((a, &x0), &x1), &x2), &x3) in column.iter_mut().zip(b0).zip(b1).zip(b2).zip(b3) {
            *a = *a + w[0] * x0 + w[1] * x1 + w[2] * x2 + w[3] * x3;
        }
    }
    for (s, &weight) in weights.iter().enumerate().skip(4 * groups) {
        let w = sign * weight;
        for (a, &x) in column.iter_mut().zip(&b[s * n..(s + 1) * n]) {
            *a += w * x;
        }
    }
}

/// [`add_combination`] of two columns with the same `b` in one pass over `b`: each entry of
/// each column gets its terms added as [`add_combination`] adds them.
#[multiversion(targets("x86_64+avx2"))]
pub fn add_combinations2(columns: [&mut [f64]; 2], sign: f64, weights: [&[f64]; 2], b: &[f64]) {
    let [first, second] = columns;
    let n = first.len();
    let second = &mut second[..n];
    let count = weights[0].len();
    let (w0, w1) = (&weights[0][..count], &weights[1][..count]);
    let groups = count / 4;
    for g in 0..groups {
        let wa: [f64; 4] = std::array::from_fn(|k| sign * w0[4 * g + k]);
        let wb: [f64; 4] = std::array::from_fn(|k| sign * w1[4 * g + k]);
        let b = &b[4 * g * n..(4 * g + 4) * n];
        let (b0, rest) = b.split_at(n);
        let (b1, rest) = rest.split_at(n);
        let (b2, b3) = rest.split_at(n);
        let entries = first.iter_mut().zip(second.iter_mut());
        for (((((a, c), &x0), &x1), &x2), &x3) in entries.zip(b0).zip(b1).zip(b2).zip(b3) {
            *a = *a + wa[0] * x0 + wa[1] * x1 + wa[2] * x2 + wa[3] * x3;
            *c = *c + wb[0] * x0 + wb[1] * x1 + wb[2] * x2 + wb[3] * x3;
        }
    }
    for s in 4 * groups..count {
        let (wa, wb) = (sign * w0[s], sign * w1[s]);
        let entries = first.iter_mut().zip(second.iter_mut());
        for ((a, c), &x) in entries.zip(&b[s * n..(s + 1) * n]) {
            *a += wa * x;
            *c += wb * x;
        }
    }
}

/// Task position error `x̃ = x_ref − x` and velocity error `x̃̇ = ẋ_ref − J v`, at index `r`.
#[inline]
fn errors(state: &TaskState, reference: &TaskReference, r: usize) -> (f64, f64) {
    (
        reference.x[r] - state.x[r],
        reference.xdot[r] - state.xdot[r],
    )
}

/// Desired task force, eq. (16) (with the exact Coriolis compensation described above):
/// `f_des = T h − Λ J̇ v + Λ ẍ_ref + D x̃̇ + K x̃`, the sum of [`feedforward_task_force`] and
/// [`feedback_task_force`].
pub fn desired_task_force(
    state: &TaskState,
    gains: &TaskGains,
    reference: &TaskReference,
    out: &mut DVector<f64>,
) {
    feedforward_task_force(state, reference, out);
    add_feedback_task_force(state, gains, reference, out);
}

/// The state-feedback-free part of eq. (16): `T h − Λ J̇ v + Λ ẍ_ref` (at `v = 0`, the gravity
/// term `T τ_g` of eq. 16 plus the reference acceleration).
pub fn feedforward_task_force(
    state: &TaskState,
    reference: &TaskReference,
    out: &mut DVector<f64>,
) {
    out.copy_from(&state.nonlinear_force);
    out.gemv(1.0, &state.inertia, &reference.xddot, 1.0);
}

/// The impedance part of eq. (16), `D x̃̇ + K x̃`, written into `out`.
pub fn feedback_task_force(
    state: &TaskState,
    gains: &TaskGains,
    reference: &TaskReference,
    out: &mut DVector<f64>,
) {
    out.fill(0.0);
    add_feedback_task_force(state, gains, reference, out);
}

fn add_feedback_task_force(
    state: &TaskState,
    gains: &TaskGains,
    reference: &TaskReference,
    out: &mut DVector<f64>,
) {
    for r in 0..out.len() {
        let (e, edot) = errors(state, reference, r);
        out[r] += gains.damping[r] * edot + gains.stiffness[r] * e;
    }
}

/// Actual task force `f = T τ` for generalized forces `τ` (eq. 15).
pub fn task_force(state: &TaskState, tau: &DVector<f64>, out: &mut DVector<f64>) {
    state.pinv.mul_to(tau, out);
}

/// Task Lyapunov function `V = ½ x̃̇ᵀ Λ x̃̇ + ½ x̃ᵀ K x̃`, eq. (14).
pub fn lyapunov(state: &TaskState, gains: &TaskGains, reference: &TaskReference) -> f64 {
    let n = state.x.len();
    let mut v = 0.0;
    for r in 0..n {
        let (e, edot_r) = errors(state, reference, r);
        v += 0.5 * gains.stiffness[r] * e * e;
        for s in 0..n {
            let (_, edot_s) = errors(state, reference, s);
            v += 0.5 * edot_r * state.inertia[(r, s)] * edot_s;
        }
    }
    v
}

/// Lyapunov rate `V̇ = −x̃̇ᵀ D x̃̇ + x̃̇ᵀ (f_des − f)`, eq. (17).
pub fn lyapunov_rate(
    state: &TaskState,
    gains: &TaskGains,
    reference: &TaskReference,
    desired: &DVector<f64>,
    actual: &DVector<f64>,
) -> f64 {
    (0..state.x.len())
        .map(|r| {
            let (_, edot) = errors(state, reference, r);
            -gains.damping[r] * edot * edot + edot * (desired[r] - actual[r])
        })
        .sum()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn spd_inverse() {
        let mut a = DMatrix::from_row_slice(3, 3, &[4.0, 1.0, 0.5, 1.0, 3.0, 0.2, 0.5, 0.2, 2.0]);
        let original = a.clone();
        assert!(invert_spd_in_place(&mut a));
        assert!((&original * &a - DMatrix::identity(3, 3)).amax() < 1e-14);
        let mut singular = DMatrix::from_row_slice(2, 2, &[1.0, 1.0, 1.0, 1.0]);
        assert!(!invert_spd_in_place(&mut singular));
    }

    #[test]
    fn transpose_into_is_the_transpose() {
        for (rows, cols) in [(1, 1), (43, 55), (3, 49), (6, 4), (12, 9), (7, 0)] {
            let src = DMatrix::from_fn(rows, cols, |i, j| (i * 31 + j) as f64 - 0.5);
            let mut dst = DMatrix::from_element(cols, rows, f64::NAN);
            transpose_into(&src, &mut dst);
            assert_eq!(dst, src.transpose(), "{rows} × {cols}");
        }
    }

    #[test]
    fn all_finite_finds_a_non_finite_value_anywhere() {
        for len in [0, 1, 7, 8, 9, 16, 43] {
            let mut values = vec![1.0; len];
            assert!(all_finite(&values));
            for i in 0..len {
                for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
                    values[i] = bad;
                    assert!(!all_finite(&values), "{bad} at {i} of {len}");
                }
                values[i] = 1.0;
            }
        }
    }
}
