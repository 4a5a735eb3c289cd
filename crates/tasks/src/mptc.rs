//! Modular Passive Tracking Control quantities of one task (paper Sec. III, eqs. 14–18).
//!
//! With `x̃ = x_ref − x` and `x̃̇ = ẋ_ref − J v`, the task dynamics `Λ ẍ = T τ − T h + Λ J̇ v`
//! (from `M v̇ + h = τ`) give the task error dynamics of eq. (18),
//! `Λ x̃̈ + D x̃̇ + K x̃ = f_des − f`, for the desired task force
//! `f_des = T h − Λ J̇ v + Λ ẍ_ref + D x̃̇ + K x̃`. Its first term contains eq. (16)'s gravity term
//! `T τ_g`; the rest, `T (h − τ_g) − Λ J̇ v`, compensates the task's Coriolis effects exactly
//! where the paper splits them into `Λ Q q̇ + C x̃̇` (both vanish on SAFF, where `M` is constant).
//! Eq. (17) then holds up to `½ x̃̇ᵀ Λ̇ x̃̇`, which is zero whenever `Λ` is constant (SAFF).

use crate::task::{TaskError, TaskState};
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

/// Inverts a small symmetric positive definite matrix in place (Gauss–Jordan without pivoting,
/// which SPD matrices do not need). Returns false when a pivot is not positive.
pub fn invert_spd_in_place(a: &mut DMatrix<f64>) -> bool {
    let n = a.nrows();
    let scale = (0..n).map(|i| a[(i, i)].abs()).fold(0.0, f64::max);
    for k in 0..n {
        let pivot = a[(k, k)];
        if pivot.is_nan() || pivot <= 1e-14 * scale {
            return false;
        }
        let inv = 1.0 / pivot;
        for j in 0..n {
            a[(k, j)] *= inv;
        }
        a[(k, k)] = inv;
        for i in (0..n).filter(|&i| i != k) {
            let factor = a[(i, k)];
            if factor != 0.0 {
                for j in 0..n {
                    let akj = if j == k { inv } else { a[(k, j)] };
                    a[(i, j)] -= factor * akj;
                }
                a[(i, k)] = -factor * inv;
            }
        }
    }
    true
}

/// Task inertia `Λ = (J M⁻¹ Jᵀ)⁻¹`, dynamically consistent pseudo-inverse `T = Λ J M⁻¹`
/// (eq. 15), gravity task force `T τ_g` and nonlinear task force `T h − Λ J̇ v`, from the
/// task's Jacobian and a `data` prepared by [`crate::update_dynamics`].
pub fn update_task_dynamics(
    model: &Model,
    data: &Data,
    state: &mut TaskState,
) -> Result<(), TaskError> {
    let n = state.x.len();
    for r in 0..n {
        for c in 0..model.nv {
            state.column[c] = state.jacobian[(r, c)];
        }
        cholesky::solve_in_place(model, data, state.column.as_mut_slice());
        state.minv_jt.set_column(r, &state.column);
    }
    // J (M⁻¹ Jᵀ), by hand: nalgebra's product of dynamic matrices this size allocates a
    // packing buffer (matrixmultiply), which a control cycle must not.
    for r in 0..n {
        for c in 0..n {
            state.inertia[(r, c)] = (0..model.nv)
                .map(|d| state.jacobian[(r, d)] * state.minv_jt[(d, c)])
                .sum();
        }
    }
    if !invert_spd_in_place(&mut state.inertia) {
        return Err(TaskError::SingularTaskInertia);
    }
    // T = Λ (M⁻¹ Jᵀ)ᵀ, as M is symmetric.
    for r in 0..n {
        for c in 0..model.nv {
            state.pinv[(r, c)] = (0..n)
                .map(|s| state.inertia[(r, s)] * state.minv_jt[(c, s)])
                .sum();
        }
    }
    state
        .pinv
        .mul_to(&data.gravity_torques, &mut state.gravity_force);
    state
        .pinv
        .mul_to(&data.nonlinear_effects, &mut state.nonlinear_force);
    state
        .nonlinear_force
        .gemv(-1.0, &state.inertia, &state.bias, 1.0);
    Ok(())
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
}
