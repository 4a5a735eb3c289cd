//! Problem generators shared by the tests and the benchmark.
#![allow(dead_code)]

use nalgebra::{DMatrix, DVector};
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};
use saffron_qp::{QpData, QpShape};

pub fn rng(seed: u64) -> StdRng {
    StdRng::seed_from_u64(seed)
}

/// Entries uniform in [−1, 1].
pub fn random_matrix(rng: &mut StdRng, rows: usize, cols: usize) -> DMatrix<f64> {
    DMatrix::from_fn(rows, cols, |_, _| rng.random_range(-1.0..1.0))
}

pub fn random_vector(rng: &mut StdRng, len: usize) -> DVector<f64> {
    DVector::from_fn(len, |_, _| rng.random_range(-1.0..1.0))
}

/// How the torque limits of [`humanoid`] are expressed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Limits {
    /// As the box lower ≤ u ≤ upper (2n sparse rows in clarabel).
    Box,
    /// As 2n dense rows ±e_jᵀ u ≤ τ_max of G (explicit zeros in clarabel).
    Rows,
}

pub const HUMANOID_DOF: usize = 30;
pub const TASK_ROWS: usize = 12;
pub const TORQUE_LIMIT: f64 = 100.0;
pub const MU: f64 = 0.5;
pub const HUMANOID_REGULARIZATION: f64 = 1e-4;

/// The benchmark problem: n = 30 joint torques, 12 task rows, 60 torque-limit rows, two feet
/// with a contact wrench (f, m) = Φ_c τ + φ_c each, 4 centre-of-pressure rows per foot
/// (|m_x| ≤ d_y f_z, |m_y| ≤ d_x f_z) and a friction cone [μ f_z; f_x; f_y] per foot.
///
/// `demand` scales the task target: small (≈ 0.2) gives a problem whose unconstrained optimum
/// is feasible, large (≈ 3) one where torque limits, CoP rows and cones bind.
pub fn humanoid(rng: &mut StdRng, limits: Limits, demand: f64) -> (QpShape, QpData) {
    let n = HUMANOID_DOF;
    let shape = QpShape {
        n,
        m: TASK_ROWS,
        inequalities: 8 + if limits == Limits::Rows { 2 * n } else { 0 },
        cones: 2,
        bounds: limits == Limits::Box,
    };
    let mut data = QpData::new(&shape);
    data.a = random_matrix(rng, TASK_ROWS, n);
    let target = random_vector(rng, n) * (demand * TORQUE_LIMIT);
    data.b = &data.a * target;
    data.weights = DVector::from_fn(TASK_ROWS, |_, _| rng.random_range(0.5..2.0));
    // Torque regularization ½ε‖τ‖²: 12 task rows leave 18 directions to ε alone.
    data.regularization = HUMANOID_REGULARIZATION;

    let mut row = 0;
    if limits == Limits::Rows {
        for j in 0..n {
            data.g[(row, j)] = 1.0;
            data.h[row] = TORQUE_LIMIT;
            data.g[(row + 1, j)] = -1.0;
            data.h[row + 1] = TORQUE_LIMIT;
            row += 2;
        }
    } else {
        data.lower.fill(-TORQUE_LIMIT);
        data.upper.fill(TORQUE_LIMIT);
    }

    let (dx, dy) = (0.1, 0.05);
    for foot in 0..2 {
        // Wrench sensitivity to torques (N per N·m) and the gravity share of a 60 kg robot.
        let phi = random_matrix(rng, 6, n) * 0.3;
        let mut offset = DVector::zeros(6);
        offset[2] = 300.0;
        offset[0] = rng.random_range(-20.0..20.0);
        offset[1] = rng.random_range(-20.0..20.0);
        // CoP rows: ±m_x − d_y f_z ≤ 0, ±m_y − d_x f_z ≤ 0, i.e. sᵀ(Φτ + φ) ≤ 0.
        for (moment, d) in [(3, dy), (4, dx)] {
            for sign in [1.0, -1.0] {
                let mut s = DVector::zeros(6);
                s[moment] = sign;
                s[2] = -d;
                let g_row = s.transpose() * &phi;
                data.g.row_mut(row).copy_from(&g_row);
                data.h[row] = -s.dot(&offset);
                row += 1;
            }
        }
        // Cone rows [μ f_z; f_x; f_y].
        for (k, (force, scale)) in [(2, MU), (0, 1.0), (1, 1.0)].into_iter().enumerate() {
            let r = 3 * foot + k;
            data.cone_matrix
                .row_mut(r)
                .copy_from(&(phi.row(force) * scale));
            data.cone_offset[r] = offset[force] * scale;
        }
    }
    (shape, data)
}

/// A random problem whose constraints have the strictly interior point `u0` (slack ≥ 0.1 in
/// every row and cone), and whose target b = A u_target pulls u away from it.
pub fn random_feasible(
    rng: &mut StdRng,
    n: usize,
    m: usize,
    inequalities: usize,
    cones: usize,
) -> (QpShape, QpData, DVector<f64>) {
    let shape = QpShape {
        n,
        m,
        inequalities,
        cones,
        bounds: false,
    };
    let mut data = QpData::new(&shape);
    let u0 = random_vector(rng, n);
    data.a = random_matrix(rng, m, n);
    data.b = &data.a * (random_vector(rng, n) * 4.0);
    data.weights = DVector::from_fn(m, |_, _| rng.random_range(0.1..3.0));
    data.regularization = 1e-6;
    data.g = random_matrix(rng, inequalities, n);
    data.h = &data.g * &u0 + DVector::from_fn(inequalities, |_, _| rng.random_range(0.1..1.0));
    data.cone_matrix = random_matrix(rng, 3 * cones, n);
    let cu0 = &data.cone_matrix * &u0;
    for i in 0..cones {
        let x = rng.random_range(-1.0..1.0);
        let y = rng.random_range(-1.0..1.0);
        let t = f64::hypot(x, y) + rng.random_range(0.1..1.0);
        data.cone_offset[3 * i] = t - cu0[3 * i];
        data.cone_offset[3 * i + 1] = x - cu0[3 * i + 1];
        data.cone_offset[3 * i + 2] = y - cu0[3 * i + 2];
    }
    (shape, data, u0)
}

/// Euclidean projection of f onto the friction cone {‖(f_x, f_y)‖ ≤ μ f_z}: f itself inside,
/// 0 in the polar cone {μ‖(f_x, f_y)‖ ≤ −f_z}, otherwise the nearest point of the boundary
/// ray through the tangential direction of f.
pub fn project_friction_cone(f: &DVector<f64>, mu: f64) -> DVector<f64> {
    let r = f[0].hypot(f[1]);
    let z = f[2];
    if r <= mu * z {
        return f.clone();
    }
    if mu * r <= -z {
        return DVector::zeros(3);
    }
    // Boundary ray direction (r, z) ∝ (μ, 1); coordinate along it t = (μ r + z) / (1 + μ²).
    let t = (mu * r + z) / (1.0 + mu * mu);
    DVector::from_vec(vec![t * mu * f[0] / r, t * mu * f[1] / r, t])
}
