//! Problem shape (fixed at construction) and problem data (supplied every cycle).

use nalgebra::{DMatrix, DVector};

/// Default Tikhonov regularization ε of [`QpData::new`]: small enough to bias a well-scaled
/// problem by about ε/σ²_min(W^½A) relative, large enough to make H = AᵀWA + εI positive
/// definite when A has fewer rows than columns or is rank deficient.
pub const DEFAULT_REGULARIZATION: f64 = 1e-8;

/// Dimensions and structure of the QP, fixed for the lifetime of an [`crate::Allocator`].
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct QpShape {
    /// Number of decision variables n (length of u).
    pub n: usize,
    /// Number of least-squares rows m (rows of A and length of b and of the weights).
    pub m: usize,
    /// Number of general linear inequality rows of G u ≤ h.
    pub inequalities: usize,
    /// Number of 3-D second-order cones ‖(x, y)‖ ≤ t.
    pub cones: usize,
    /// Whether the problem has a box lower ≤ u ≤ upper. Box rows are stored sparsely (one
    /// entry each) in clarabel's constraint matrix, unlike the dense rows of G: prefer them to
    /// ±identity rows in G for torque limits.
    pub bounds: bool,
}

impl QpShape {
    /// Number of rows of clarabel's constraint matrix: 2n box rows (if any), the rows of G,
    /// and three rows per cone.
    pub fn constraint_rows(&self) -> usize {
        self.box_rows() + self.inequalities + 3 * self.cones
    }

    /// Number of box rows: 2n (upper rows first, then lower rows) if [`QpShape::bounds`], else 0.
    pub fn box_rows(&self) -> usize {
        if self.bounds {
            2 * self.n
        } else {
            0
        }
    }
}

/// Data of one cycle's QP, dense, with the dimensions of its [`QpShape`].
///
/// The problem is
/// minimize ½ Σ_k w_k (a_kᵀu − b_k)² + ½ ε ‖u‖²
/// subject to G u ≤ h, lower ≤ u ≤ upper, and for every cone i
/// ‖(x_i, y_i)‖ ≤ t_i with [t_i; x_i; y_i] = rows 3i..3i+3 of (cone_matrix · u + cone_offset).
///
/// Infinite values are allowed only in `h` (+∞: the row is absent), `lower` (−∞) and
/// `upper` (+∞). All other entries must be finite, weights ≥ 0 and ε ≥ 0.
#[derive(Clone, Debug, PartialEq)]
pub struct QpData {
    /// A, m × n.
    pub a: DMatrix<f64>,
    /// b, length m.
    pub b: DVector<f64>,
    /// Diagonal of W, length m, each ≥ 0.
    pub weights: DVector<f64>,
    /// Regularization ε ≥ 0 added to the Hessian: H = AᵀWA + εI. Keep it > 0 unless A has
    /// full column rank; with ε = 0 and a singular H the closed form is skipped.
    pub regularization: f64,
    /// G, inequalities × n.
    pub g: DMatrix<f64>,
    /// h, length inequalities; +∞ disables a row.
    pub h: DVector<f64>,
    /// Box lower bounds, length n if the shape has bounds, else 0; −∞ disables a bound.
    pub lower: DVector<f64>,
    /// Box upper bounds, length n if the shape has bounds, else 0; +∞ disables a bound.
    pub upper: DVector<f64>,
    /// C, 3·cones × n: for cone i, rows 3i, 3i+1, 3i+2 give t, x, y.
    pub cone_matrix: DMatrix<f64>,
    /// c, length 3·cones.
    pub cone_offset: DVector<f64>,
}

impl QpData {
    /// Data of the right sizes for `shape`: zero matrices and vectors, unit weights,
    /// ε = [`DEFAULT_REGULARIZATION`], h = 0, lower = −∞, upper = +∞.
    pub fn new(shape: &QpShape) -> Self {
        let nb = if shape.bounds { shape.n } else { 0 };
        QpData {
            a: DMatrix::zeros(shape.m, shape.n),
            b: DVector::zeros(shape.m),
            weights: DVector::from_element(shape.m, 1.0),
            regularization: DEFAULT_REGULARIZATION,
            g: DMatrix::zeros(shape.inequalities, shape.n),
            h: DVector::zeros(shape.inequalities),
            lower: DVector::from_element(nb, f64::NEG_INFINITY),
            upper: DVector::from_element(nb, f64::INFINITY),
            cone_matrix: DMatrix::zeros(3 * shape.cones, shape.n),
            cone_offset: DVector::zeros(3 * shape.cones),
        }
    }

    /// Whether every matrix and vector has the dimensions `shape` prescribes.
    pub fn has_shape(&self, shape: &QpShape) -> bool {
        let (n, m, p, k) = (shape.n, shape.m, shape.inequalities, 3 * shape.cones);
        let nb = if shape.bounds { n } else { 0 };
        self.a.shape() == (m, n)
            && self.b.len() == m
            && self.weights.len() == m
            && self.g.shape() == (p, n)
            && self.h.len() == p
            && self.lower.len() == nb
            && self.upper.len() == nb
            && self.cone_matrix.shape() == (k, n)
            && self.cone_offset.len() == k
    }

    /// Whether the values are admissible: A, b, G, C, c finite; w finite and ≥ 0; ε finite and
    /// ≥ 0; h, lower, upper not NaN.
    pub fn is_valid(&self) -> bool {
        let finite = |s: &[f64]| none_of(s, |bits| bits & EXPONENT == EXPONENT);
        let not_nan = |s: &[f64]| none_of(s, |bits| bits & !SIGN > EXPONENT);
        finite(self.a.as_slice())
            && finite(self.b.as_slice())
            && self.weights.iter().all(|w| w.is_finite() && *w >= 0.0)
            && self.regularization.is_finite()
            && self.regularization >= 0.0
            && finite(self.g.as_slice())
            && not_nan(self.h.as_slice())
            && not_nan(self.lower.as_slice())
            && not_nan(self.upper.as_slice())
            && finite(self.cone_matrix.as_slice())
            && finite(self.cone_offset.as_slice())
    }

    /// Whether some constraint is infeasible for every u regardless of the others:
    /// h_i = −∞, lower_j > upper_j, lower_j = +∞ or upper_j = −∞.
    pub(crate) fn is_trivially_infeasible(&self) -> bool {
        self.h.iter().any(|&h| h == f64::NEG_INFINITY)
            || self
                .lower
                .iter()
                .zip(self.upper.iter())
                .any(|(&l, &u)| l > u || l == f64::INFINITY || u == f64::NEG_INFINITY)
    }

    /// Objective ½ Σ_k w_k (a_kᵀu − b_k)² + ½ ε ‖u‖² (allocation-free).
    pub fn objective(&self, u: &DVector<f64>) -> f64 {
        let mut sum = 0.0;
        for k in 0..self.a.nrows() {
            let r = row_dot(&self.a, k, u) - self.b[k];
            sum += self.weights[k] * r * r;
        }
        0.5 * sum + 0.5 * self.regularization * u.norm_squared()
    }

    /// Largest absolute constraint violation of u (0 when u is feasible):
    /// max over g_iᵀu − h_i, u_j − upper_j, lower_j − u_j and ‖(x_i, y_i)‖ − t_i, clipped at 0
    /// (allocation-free).
    pub fn max_violation(&self, u: &DVector<f64>) -> f64 {
        let mut worst = 0.0f64;
        self.for_each_violation(u, |violation, _scale| worst = worst.max(violation));
        worst
    }

    /// Calls `f(violation, |rhs|)` for every constraint row that is present (rows with an
    /// infinite right-hand side of the permissive sign are skipped, those of the infeasible
    /// sign report +∞).
    fn for_each_violation(&self, u: &DVector<f64>, mut f: impl FnMut(f64, f64)) {
        let mut check = |lhs: f64, rhs: f64| {
            if rhs == f64::INFINITY {
                return;
            }
            if rhs == f64::NEG_INFINITY {
                f(f64::INFINITY, 0.0);
                return;
            }
            f(lhs - rhs, rhs.abs());
        };
        for i in 0..self.g.nrows() {
            check(row_dot(&self.g, i, u), self.h[i]);
        }
        for j in 0..self.upper.len() {
            check(u[j], self.upper[j]);
            check(-u[j], -self.lower[j]);
        }
        for i in 0..self.cone_offset.len() / 3 {
            let t = row_dot(&self.cone_matrix, 3 * i, u) + self.cone_offset[3 * i];
            let x = row_dot(&self.cone_matrix, 3 * i + 1, u) + self.cone_offset[3 * i + 1];
            let y = row_dot(&self.cone_matrix, 3 * i + 2, u) + self.cone_offset[3 * i + 2];
            f(x.hypot(y) - t, t.abs());
        }
    }
}

/// Whether the row lhs ≤ rhs holds with relative tolerance `tol`: lhs − rhs ≤ tol·(1 + |rhs|);
/// always true for rhs = +∞, false for rhs = −∞ and for NaN.
#[inline]
pub(crate) fn row_holds(lhs: f64, rhs: f64, tol: f64) -> bool {
    if rhs == f64::INFINITY {
        return true;
    }
    if rhs == f64::NEG_INFINITY {
        return false;
    }
    lhs - rhs <= tol * (1.0 + rhs.abs())
}

/// Whether ‖(x, y)‖ ≤ t holds with relative tolerance `tol`: ‖(x, y)‖ − t ≤ tol·(1 + |t|).
#[inline]
pub(crate) fn cone_holds(t: f64, x: f64, y: f64, tol: f64) -> bool {
    x.hypot(y) - t <= tol * (1.0 + t.abs())
}

/// Row `i` of `mat` dotted with `u`: Σ_j mat_ij u_j (strided access, no allocation).
pub(crate) fn row_dot(mat: &DMatrix<f64>, i: usize, u: &DVector<f64>) -> f64 {
    let mut s = 0.0;
    for j in 0..mat.ncols() {
        s += mat[(i, j)] * u[j];
    }
    s
}

/// The exponent bits of an `f64`: all set for ±∞ and NaN, which a NaN's mantissa tells apart.
const EXPONENT: u64 = 0x7ff0_0000_0000_0000;
/// The sign bit of an `f64`.
const SIGN: u64 = 0x8000_0000_0000_0000;

/// Whether no entry's bit pattern satisfies `bad`: eight entries per test, without an early
/// exit inside a block and on integers, so that it vectorizes.
#[inline(always)]
fn none_of(s: &[f64], bad: impl Fn(u64) -> bool + Copy) -> bool {
    let blocks = s.chunks_exact(8);
    let rest = blocks.remainder();
    blocks
        .map(|block| block.iter().fold(false, |any, x| any | bad(x.to_bits())))
        .chain(std::iter::once(rest.iter().any(|x| bad(x.to_bits()))))
        .all(|any| !any)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `is_valid` on every special value, in every position of a block of eight and of the
    /// remainder, against its definition written with `f64::is_finite` and `f64::is_nan`.
    #[test]
    fn validity_tests_every_entry_as_its_definition_says() {
        let shape = QpShape {
            n: 5,
            m: 11,
            inequalities: 3,
            cones: 1,
            bounds: true,
        };
        let specials = [
            0.0,
            -0.0,
            1.5,
            f64::MAX,
            f64::MIN_POSITIVE / 2.0,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NAN,
            -f64::NAN,
        ];
        for &value in &specials {
            for entry in 0..55 {
                let mut data = QpData::new(&shape);
                data.a.as_mut_slice()[entry] = value;
                assert_eq!(data.is_valid(), value.is_finite(), "A[{entry}] = {value}");
                let mut data = QpData::new(&shape);
                data.h[entry % 3] = value;
                assert_eq!(data.is_valid(), !value.is_nan(), "h = {value}");
                let mut data = QpData::new(&shape);
                data.upper[entry % 5] = value;
                assert_eq!(data.is_valid(), !value.is_nan(), "upper = {value}");
            }
        }
    }
}
