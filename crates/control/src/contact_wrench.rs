//! The wrenches a flat rectangular sole can take from the ground, as QP rows: the contact
//! wrench cone of a rectangle (Caron, Pham, Nakamura, "Stability of surface contacts for
//! humanoid robots: closed-form formulae of the contact wrench cone for rectangular support
//! areas", ICRA 2015), with the friction of the resultant force kept as an exact cone.
//!
//! In the contact frame, with the local wrench `[f; n]` at the sole centre, half-length `X`
//! (along x), half-width `Y` and friction `μ`:
//! - Coulomb friction on the resultant: `‖(f_x, f_y)‖ ≤ μ f_z` (so `f_z ≥ 0`), one
//!   second-order cone;
//! - the centre of pressure inside the sole: `|n_y| ≤ X f_z`, `|n_x| ≤ Y f_z`;
//! - the yaw moment between its bounds, `τ_min ≤ n_z ≤ τ_max`, with
//!   `τ_min = −μ(X+Y) f_z + |Y f_x − μ n_x| + |X f_y − μ n_y|` and
//!   `τ_max = μ(X+Y) f_z − |Y f_x + μ n_x| − |X f_y + μ n_y|`: what the sole's corners can
//!   resist by friction (forces in friction pyramids at the four corners). Without it a QP
//!   may ask a sole for a twist it cannot take: on the biped, 150 N·m about the vertical
//!   with 250 N of normal force, where the corners hold at most 0.8 · 0.16 · 250 = 32 N·m.
//!
//! Each row is a fixed combination of the six local wrench components, written here once
//! for every allocation that constrains sole wrenches.

use nalgebra::Matrix3;
use saffron_qp::QpData;

/// A flat rectangular sole on the ground: friction `μ` and the rectangle `|x| ≤ half_length`,
/// `|y| ≤ half_width` centred on the contact frame. The wrenches it can take (an exact
/// Coulomb cone, the centre of pressure inside the sole, the yaw moment its corners can
/// hold) are written as QP rows by this module.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ContactConstraints {
    pub friction: f64,
    pub half_length: f64,
    pub half_width: f64,
}

/// Linear rows per contact: four for the centre of pressure, eight for the yaw moment.
pub const LINEAR_ROWS: usize = 12;

/// Rows of the friction cone per contact, `(t, x, y)` with `‖(x, y)‖ ≤ t`.
pub const CONE_ROWS: usize = 3;

/// Coefficients of one row on the local wrench `[f_x, f_y, f_z, n_x, n_y, n_z]`.
pub type WrenchRow = [f64; 6];

impl ContactConstraints {
    /// The friction cone's rows `(μ f_z, f_x, f_y)`.
    pub fn cone_rows(&self) -> [WrenchRow; CONE_ROWS] {
        let mu = self.friction;
        [
            [0.0, 0.0, mu, 0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0, 0.0, 0.0, 0.0],
            [0.0, 1.0, 0.0, 0.0, 0.0, 0.0],
        ]
    }

    /// The rows `r` with `r · [f; n] ≤ 0`: the centre of pressure, then the yaw moment's
    /// lower and upper bounds with each absolute value expanded into its two signs.
    pub fn linear_rows(&self) -> [WrenchRow; LINEAR_ROWS] {
        let (x, y, mu) = (self.half_length, self.half_width, self.friction);
        let torsion = -mu * (x + y);
        let mut rows = [[0.0; 6]; LINEAR_ROWS];
        for (k, sign) in [1.0, -1.0].into_iter().enumerate() {
            rows[k] = [0.0, 0.0, -x, 0.0, sign, 0.0];
            rows[2 + k] = [0.0, 0.0, -y, sign, 0.0, 0.0];
        }
        let signs = [(1.0, 1.0), (1.0, -1.0), (-1.0, 1.0), (-1.0, -1.0)];
        for (k, (s1, s2)) in signs.into_iter().enumerate() {
            // −n_z ≤ −τ_min and n_z ≤ τ_max, one sign pattern of the absolute values each.
            rows[4 + k] = [s1 * y, s2 * x, torsion, -s1 * mu, -s2 * mu, -1.0];
            rows[8 + k] = [s1 * y, s2 * x, torsion, s1 * mu, s2 * mu, 1.0];
        }
        rows
    }

    /// Writes contact `contact`'s rows into `d`: cone rows from `CONE_ROWS · contact`, linear
    /// rows from `LINEAR_ROWS · contact`, for a wrench affine in the `n` QP variables and
    /// given in world axes: `world(k, Some(j))` is component `k` of the world-aligned
    /// `[f; n]`'s coefficient on variable `j`, `world(k, None)` its constant part. `rotation`
    /// is the contact frame's (its columns the frame's axes in world), which turns each
    /// world-aligned wrench into the local one, `[Rᵀ f; Rᵀ n]`.
    pub fn write_rows(
        &self,
        d: &mut QpData,
        contact: usize,
        n: usize,
        rotation: &Matrix3<f64>,
        world: impl Fn(usize, Option<usize>) -> f64,
    ) {
        // The local wrench `[Rᵀ f; Rᵀ n]` of one variable's coefficients (or the constant part),
        // computed once and shared by every row.
        let local = |column: Option<usize>| -> WrenchRow {
            let world: WrenchRow = std::array::from_fn(|k| world(k, column));
            std::array::from_fn(|k| {
                let base = 3 * (k / 3);
                (0..3).map(|r| rotation[(r, k % 3)] * world[base + r]).sum()
            })
        };
        let (cone, linear) = (self.cone_rows().map(sparse), self.linear_rows().map(sparse));
        let (cone_row0, linear_row0) = (CONE_ROWS * contact, LINEAR_ROWS * contact);
        // The variables LANES at a time: each row's few terms added to all of them at once.
        for j0 in (0..n).step_by(LANES) {
            let width = LANES.min(n - j0);
            let mut wrenches = [[0.0; LANES]; 6];
            for l in 0..width {
                for (component, value) in wrenches.iter_mut().zip(local(Some(j0 + l))) {
                    component[l] = value;
                }
            }
            for (k, row) in cone.iter().enumerate() {
                let values = combine_lanes(row, &wrenches);
                for (l, &value) in values[..width].iter().enumerate() {
                    d.cone_matrix[(cone_row0 + k, j0 + l)] = value;
                }
            }
            for (k, row) in linear.iter().enumerate() {
                let values = combine_lanes(row, &wrenches);
                for (l, &value) in values[..width].iter().enumerate() {
                    d.g[(linear_row0 + k, j0 + l)] = value;
                }
            }
        }
        let offset = local(None);
        for (k, row) in cone.iter().enumerate() {
            d.cone_offset[cone_row0 + k] = combine(row, &offset);
        }
        for (k, row) in linear.iter().enumerate() {
            d.h[linear_row0 + k] = -combine(row, &offset);
        }
    }

    /// Disables contact `contact`'s rows in `d` (a foot that is not in contact): the cone
    /// becomes `(1, 0, 0)`, the linear rows `+∞` bounds.
    pub fn clear_rows(d: &mut QpData, contact: usize) {
        for k in 0..CONE_ROWS {
            let r = CONE_ROWS * contact + k;
            d.cone_matrix.row_mut(r).fill(0.0);
            d.cone_offset[r] = if k == 0 { 1.0 } else { 0.0 };
        }
        for k in 0..LINEAR_ROWS {
            let r = LINEAR_ROWS * contact + k;
            d.g.row_mut(r).fill(0.0);
            d.h[r] = f64::INFINITY;
        }
    }
}

/// The non-zero coefficients of a [`WrenchRow`], `(component, coefficient)` in component
/// order: the rows are fixed, so which terms count is decided once per call, not per term.
#[derive(Clone, Copy)]
struct SparseRow {
    terms: [(usize, f64); 6],
    len: usize,
}

#[inline(always)]
fn sparse(row: WrenchRow) -> SparseRow {
    let mut sparse = SparseRow {
        terms: [(0, 0.0); 6],
        len: 0,
    };
    for (k, &coefficient) in row.iter().enumerate() {
        if coefficient != 0.0 {
            sparse.terms[sparse.len] = (k, coefficient);
            sparse.len += 1;
        }
    }
    sparse
}

/// Variables whose rows [`ContactConstraints::write_rows`] forms together.
const LANES: usize = 8;

/// `row · local`, summed in component order from −0.0 over the row's non-zero coefficients:
/// in the full sum a zero coefficient's term would be −0.0, the exact identity of addition, so
/// this is that sum — without the product with a zero, which would be NaN for an infinite
/// `local`.
#[inline(always)]
fn combine(row: &SparseRow, local: &WrenchRow) -> f64 {
    row.terms[..row.len]
        .iter()
        .fold(-0.0, |sum, &(k, coefficient)| sum + coefficient * local[k])
}

/// [`combine`] of one row with the local wrenches of [`LANES`] variables (`wrenches[k][l]`:
/// component `k` of variable `l`'s), each sum in the same order.
#[inline(always)]
fn combine_lanes(row: &SparseRow, wrenches: &[[f64; LANES]; 6]) -> [f64; LANES] {
    let mut sums = [-0.0; LANES];
    for &(k, coefficient) in &row.terms[..row.len] {
        for (sum, &w) in sums.iter_mut().zip(&wrenches[k]) {
            *sum += coefficient * w;
        }
    }
    sums
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::rngs::StdRng;
    use rand::{Rng, SeedableRng};

    const SOLE: ContactConstraints = ContactConstraints {
        friction: 0.8,
        half_length: 0.1,
        half_width: 0.06,
    };

    /// The wrench at the sole centre of forces `f[i]` at the sole's four corners.
    fn corner_wrench(forces: &[[f64; 3]; 4]) -> WrenchRow {
        let (x, y) = (SOLE.half_length, SOLE.half_width);
        let corners = [(x, y), (x, -y), (-x, y), (-x, -y)];
        let mut w = [0.0; 6];
        for (&(px, py), f) in corners.iter().zip(forces) {
            w[0] += f[0];
            w[1] += f[1];
            w[2] += f[2];
            w[3] += py * f[2];
            w[4] += -px * f[2];
            w[5] += px * f[1] - py * f[0];
        }
        w
    }

    fn value(row: &WrenchRow, w: &WrenchRow) -> f64 {
        row.iter().zip(w).map(|(r, w)| r * w).sum()
    }

    #[test]
    fn every_corner_force_distribution_satisfies_the_rows() {
        let mut rng = StdRng::seed_from_u64(7);
        let mu = SOLE.friction;
        for _ in 0..20_000 {
            let mut forces = [[0.0; 3]; 4];
            for f in &mut forces {
                let fz: f64 = rng.random_range(0.0..100.0);
                *f = [
                    rng.random_range(-mu..mu) * fz,
                    rng.random_range(-mu..mu) * fz,
                    fz,
                ];
            }
            let w = corner_wrench(&forces);
            for row in SOLE.linear_rows() {
                assert!(value(&row, &w) <= 1e-9, "{row:?} on {w:?}");
            }
        }
    }

    #[test]
    fn the_yaw_bound_is_reached_and_a_larger_twist_is_refused() {
        // Pure torsion: each corner pushes μ f_z/4 along x and along y, the most a pyramid
        // allows, all turning the same way: n_z = μ (X + Y) f_z.
        let (x, y, mu, fz) = (SOLE.half_length, SOLE.half_width, SOLE.friction, 100.0);
        let share = fz / 4.0;
        let corners = [(x, y), (x, -y), (-x, y), (-x, -y)];
        let mut forces = [[0.0; 3]; 4];
        for (f, &(px, py)) in forces.iter_mut().zip(&corners) {
            *f = [-py.signum() * mu * share, px.signum() * mu * share, share];
        }
        let w = corner_wrench(&forces);
        assert!((w[5] - mu * (x + y) * fz).abs() < 1e-9);
        let worst = SOLE
            .linear_rows()
            .iter()
            .map(|r| value(r, &w))
            .fold(f64::NEG_INFINITY, f64::max);
        assert!(worst.abs() < 1e-9, "the bound is tight: {worst}");
        let mut twisted = w;
        twisted[5] *= 1.01;
        assert!(SOLE.linear_rows().iter().any(|r| value(r, &twisted) > 0.0));
        twisted[5] = -twisted[5];
        assert!(SOLE.linear_rows().iter().any(|r| value(r, &twisted) > 0.0));
    }

    #[test]
    fn the_centre_of_pressure_rows_bound_the_sole() {
        // All the normal force at the front edge: n_y = −X f_z, on the bound; beyond, refused.
        let fz = 50.0;
        let mut w = [0.0, 0.0, fz, 0.0, -SOLE.half_length * fz, 0.0];
        let worst = |w: &WrenchRow| {
            SOLE.linear_rows()
                .iter()
                .map(|r| value(r, w))
                .fold(f64::NEG_INFINITY, f64::max)
        };
        assert!(worst(&w).abs() < 1e-9);
        w[4] *= 1.01;
        assert!(worst(&w) > 0.0);
    }
}
