//! Stability of the sampled closed loop: a controller whose torque is held over each control
//! period (zero-order hold) on the robot's rigid-body dynamics, linearized at a state.
//!
//! The one-step map `x⁺ = Φ(x)`, `x = (q, v)`, is a semi-implicit Euler step of the plant under
//! the torque the controller computed at `x`: `v⁺ = v + dt v̇(q, v, τ(q, v))`,
//! `q⁺ = q ⊕ dt v⁺`. Its Jacobian `∂Φ/∂x` is taken by central differences in the tangent space
//! (`q = q₀ ⊕ δq`); its eigenvalues are summarized as the spectral radius of the *fast* modes
//! (the ones sampling can destabilize, [`FAST_MODE`]) and the growth rate of the slow ones
//! ([`LoopSpectrum`]). Two plants:
//! - [`Plant::Flight`]: free-floating (no contact). A uniform field accelerates every body
//!   alike and leaves the motion relative to the centre of mass unchanged, so the plant is
//!   linearized without gravity (the controller keeps its own gravity model);
//! - [`Plant::Stance`]: the given contact frames welded to the world (6D rigid contacts): each
//!   step's velocity is the one whose contacts do not move, by a velocity-level KKT solve (as
//!   rigid-contact simulators step).
//!
//! Conserved quantities give eigenvalues exactly at one: the free-floating base's position and
//! momentum in flight, the contacts' position drift in stance (which the welded plant never
//! corrects). [`STABILITY_TOLERANCE`] absorbs what the finite differences make of them.

use crate::checks::check_period;
use crate::error::ControlError;
use nalgebra::{DMatrix, DVector, Matrix6xX, Quaternion, UnitQuaternion, Vector3};
use saffron_multibody::spatial::log3;
use saffron_multibody::{self as mb, Data, JointKind, Model};

/// How far above one a spectral radius may lie and still count as stable: finite differences
/// split the conserved quantities' eigenvalues (at one) by about `√ε` of their error.
pub const STABILITY_TOLERANCE: f64 = 1e-4;

/// Relative size below which the QR iteration takes a subdiagonal entry as zero (machine
/// epsilon stalls on the clustered eigenvalues of these maps).
const SCHUR_TOLERANCE: f64 = 1e-12;

/// Step of the central differences, in the tangent space.
const STEP: f64 = 1e-6;

/// The plant the loop is closed on.
#[derive(Clone, Debug, PartialEq)]
pub enum Plant {
    /// Free-floating, no contact, no gravity (see the module documentation).
    Flight,
    /// The given frames welded to the world (6D rigid contacts).
    Stance { contacts: Vec<usize> },
}

/// A controller as the loop sees it: the full generalized torque (`nv`, zero on unactuated
/// DoFs) for a state.
pub trait Policy {
    fn torque(&mut self, q: &[f64], v: &[f64], tau: &mut [f64]) -> Result<(), ControlError>;
}

impl<F> Policy for F
where
    F: FnMut(&[f64], &[f64], &mut [f64]) -> Result<(), ControlError>,
{
    fn torque(&mut self, q: &[f64], v: &[f64], tau: &mut [f64]) -> Result<(), ControlError> {
        self(q, v, tau)
    }
}

/// Modes whose eigenvalue turns by more than this per step (`|ln λ| > 0.1`: faster than
/// 100 rad/s at a 1 ms period) are the *fast* modes, the ones sampling can destabilize.
pub const FAST_MODE: f64 = 0.1;

/// The sampled loop's spectrum, summarized.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct LoopSpectrum {
    /// Largest `|λ|` over the fast modes (`|ln λ| > FAST_MODE`): above one, sampling makes
    /// the loop unstable.
    pub fast_radius: f64,
    /// Largest `Re(ln λ)/dt` over the slow modes, 1/s: the continuous-time growth rate of the
    /// slowest-diverging motion (positive: it grows, whatever the sampling).
    pub slow_growth: f64,
}

/// The spectrum of the sampled loop's one-step Jacobian at `(q, v)`. In stance the map is
/// taken on the states that keep the contacts still (the others only add eigenvalues at zero,
/// for velocities the contacts stop, and at one, for position drift the welds never correct).
/// [`ControlError::BadPeriod`] unless `dt` is finite and positive.
pub fn spectrum(
    model: &Model,
    plant: &Plant,
    dt: f64,
    q: &[f64],
    v: &[f64],
    policy: &mut impl Policy,
) -> Result<LoopSpectrum, ControlError> {
    let jacobian = one_step_jacobian(model, plant, dt, q, v, policy)?;
    let tangent = match plant {
        Plant::Stance { contacts } if !contacts.is_empty() => {
            contact_null_space(model, contacts, q)
        }
        _ => DMatrix::identity(model.nv(), model.nv()),
    };
    // With the contacts welded, every step's velocity keeps them still and so, to first order,
    // does every position it reaches: B = diag(V, V) spans an invariant subspace (V a basis of
    // the motions that keep the contacts still, all motions in flight), and Bᵀ Φ B is Φ on it.
    let (nv, k) = (model.nv(), tangent.ncols());
    let mut basis = DMatrix::zeros(2 * nv, 2 * k);
    basis.view_mut((0, 0), (nv, k)).copy_from(&tangent);
    basis.view_mut((nv, k), (nv, k)).copy_from(&tangent);
    let mut reduced = basis.transpose() * &jacobian * &basis;
    // Balanced units, velocities as `dt · v`: a similarity, the same eigenvalues.
    reduced.view_mut((0, k), (k, k)).scale_mut(1.0 / dt);
    reduced.view_mut((k, 0), (k, k)).scale_mut(dt);
    Ok(summarize(&reduced, dt))
}

/// An orthonormal basis (nv × (nv − rank J_c)) of the velocities that keep the contacts still.
fn contact_null_space(model: &Model, contacts: &[usize], q: &[f64]) -> DMatrix<f64> {
    let nv = model.nv();
    let mut data = Data::new(model);
    mb::compute_joint_jacobians(model, &mut data, q);
    let mut jc = DMatrix::zeros(6 * contacts.len(), nv);
    let mut frame_jacobian = Matrix6xX::zeros(nv);
    for (c, &frame) in contacts.iter().enumerate() {
        mb::frame_jacobian(model, &data, frame, &mut frame_jacobian);
        jc.view_mut((6 * c, 0), (6, nv)).copy_from(&frame_jacobian);
    }
    // Right singular vectors of the zero singular values.
    let svd = jc.transpose().svd(true, false);
    let u = svd.u.expect("requested");
    let scale = svd.singular_values.max().max(1.0);
    let rank = svd
        .singular_values
        .iter()
        .filter(|&&s| s > 1e-9 * scale)
        .count();
    // Complete the column space of J_cᵀ to an orthonormal basis of R^nv: the rest of a QR.
    let range = u.columns(0, rank).into_owned();
    let mut full = DMatrix::zeros(nv, nv);
    full.view_mut((0, 0), (nv, rank)).copy_from(&range);
    full.view_mut((0, rank), (nv, nv - rank))
        .copy_from(&DMatrix::identity(nv, nv).columns(0, nv - rank));
    let q_factor = full.qr().q();
    // Gram-Schmidt keeps the first `rank` columns' span; the others are orthogonal to it.
    q_factor.columns(rank, nv - rank).into_owned()
}

/// Fast radius and slow growth of a (reduced) one-step map.
fn summarize(matrix: &DMatrix<f64>, dt: f64) -> LoopSpectrum {
    match nalgebra::linalg::Schur::try_new(matrix.clone(), SCHUR_TOLERANCE, 10_000) {
        Some(schur) => {
            let mut summary = LoopSpectrum {
                fast_radius: 0.0,
                slow_growth: f64::NEG_INFINITY,
            };
            for z in schur.complex_eigenvalues().iter() {
                let log = z.ln();
                if log.norm() > FAST_MODE {
                    summary.fast_radius = summary.fast_radius.max(z.norm());
                } else {
                    summary.slow_growth = summary.slow_growth.max(log.re / dt);
                }
            }
            summary
        }
        // No eigenvalues: every mode is counted as fast (the conservative answer).
        None => LoopSpectrum {
            fast_radius: radius_by_squaring(matrix, 16),
            slow_growth: f64::NAN,
        },
    }
}

/// `‖A^(2^k)‖^(1/2^k)` (Frobenius norm), rescaled at every squaring against overflow.
fn radius_by_squaring(matrix: &DMatrix<f64>, k: u32) -> f64 {
    let mut power = matrix.clone();
    let mut log_scale = 0.0; // log of the factor divided out of `power`
    for _ in 0..k {
        power = &power * &power;
        log_scale *= 2.0;
        let norm = power.norm();
        if norm == 0.0 || !norm.is_finite() {
            return if norm == 0.0 { 0.0 } else { f64::INFINITY };
        }
        power /= norm;
        log_scale += norm.ln();
    }
    (log_scale / 2f64.powi(k as i32)).exp()
}

/// `∂(δq⁺, v⁺)/∂(δq, v)` (2nv × 2nv) of the sampled loop at `(q, v)`.
/// [`ControlError::BadPeriod`] unless `dt` is finite and positive.
pub fn one_step_jacobian(
    model: &Model,
    plant: &Plant,
    dt: f64,
    q: &[f64],
    v: &[f64],
    policy: &mut impl Policy,
) -> Result<DMatrix<f64>, ControlError> {
    check_period(dt)?;
    let nv = model.nv();
    let mut stepper = Stepper::new(model, plant);
    let (q_ref, v_ref) = stepper.step(policy, dt, q, v)?;
    let mut jacobian = DMatrix::zeros(2 * nv, 2 * nv);
    let mut tangent = vec![0.0; nv];
    let mut q_start = vec![0.0; model.nq()];
    let mut v_start = v.to_vec();
    for column in 0..2 * nv {
        let mut sides = [DVector::zeros(2 * nv), DVector::zeros(2 * nv)];
        for (side, sign) in sides.iter_mut().zip([1.0, -1.0]) {
            tangent.fill(0.0);
            v_start.copy_from_slice(v);
            if column < nv {
                tangent[column] = sign * STEP;
            } else {
                v_start[column - nv] += sign * STEP;
            }
            mb::integrate(model, q, &tangent, 1.0, &mut q_start);
            let (q_next, v_next) = stepper.step(policy, dt, &q_start, &v_start)?;
            difference(model, &q_ref, &q_next, side.rows_mut(0, nv).as_mut_slice());
            for i in 0..nv {
                side[nv + i] = v_next[i] - v_ref[i];
            }
        }
        let derivative = (&sides[0] - &sides[1]) / (2.0 * STEP);
        jacobian.set_column(column, &derivative);
    }
    Ok(jacobian)
}

/// One semi-implicit Euler step of a plant under a held torque.
struct Stepper<'m> {
    model: &'m Model,
    /// The model the plant's accelerations come from (without gravity in flight).
    plant_model: Model,
    contacts: Vec<usize>,
    data: Data,
    tau: Vec<f64>,
    frame_jacobian: Matrix6xX<f64>,
}

impl<'m> Stepper<'m> {
    fn new(model: &'m Model, plant: &Plant) -> Self {
        let mut plant_model = model.clone();
        let contacts = match plant {
            Plant::Flight => {
                plant_model.gravity = Vector3::zeros();
                Vec::new()
            }
            Plant::Stance { contacts } => contacts.clone(),
        };
        Stepper {
            model,
            data: Data::new(&plant_model),
            plant_model,
            contacts,
            tau: vec![0.0; model.nv()],
            frame_jacobian: Matrix6xX::zeros(model.nv()),
        }
    }

    fn step(
        &mut self,
        policy: &mut impl Policy,
        dt: f64,
        q: &[f64],
        v: &[f64],
    ) -> Result<(Vec<f64>, Vec<f64>), ControlError> {
        self.tau.fill(0.0);
        policy.torque(q, v, &mut self.tau)?;
        let v_next = self.next_velocity(q, v, dt)?;
        let mut q_next = vec![0.0; self.model.nq()];
        mb::integrate(self.model, q, v_next.as_slice(), dt, &mut q_next);
        Ok((q_next, v_next.as_slice().to_vec()))
    }

    /// `v⁺` of the plant: `v + dt v̇` with ABA's `v̇` when free; with welded contacts the
    /// velocity-level KKT system `[M  J_cᵀ; J_c  0] [v⁺; −p] = [M v + dt (τ − h); 0]` (an
    /// impulse `p` that stops the contacts, as a rigid-contact simulator's step does).
    fn next_velocity(
        &mut self,
        q: &[f64],
        v: &[f64],
        dt: f64,
    ) -> Result<DVector<f64>, ControlError> {
        let (model, data) = (&self.plant_model, &mut self.data);
        let v0 = DVector::from_column_slice(v);
        if self.contacts.is_empty() {
            return Ok(v0 + dt * mb::aba(model, data, q, v, &self.tau));
        }
        let nv = model.nv();
        let rows = 6 * self.contacts.len();
        let mut kkt = DMatrix::zeros(nv + rows, nv + rows);
        let mut rhs = DVector::zeros(nv + rows);
        let mass = mb::crba(model, data, q).clone();
        let h = mb::nonlinear_effects(model, data, q, v);
        let tau = DVector::from_column_slice(&self.tau);
        rhs.rows_mut(0, nv)
            .copy_from(&(&mass * &v0 + dt * (tau - h)));
        kkt.view_mut((0, 0), (nv, nv)).copy_from(&mass);
        mb::compute_joint_jacobians(model, data, q);
        for (c, &frame) in self.contacts.iter().enumerate() {
            mb::frame_jacobian(model, data, frame, &mut self.frame_jacobian);
            let row = nv + 6 * c;
            kkt.view_mut((row, 0), (6, nv))
                .copy_from(&self.frame_jacobian);
            kkt.view_mut((0, row), (nv, 6))
                .copy_from(&self.frame_jacobian.transpose());
        }
        match kkt.lu().solve(&rhs) {
            Some(solution) => Ok(solution.rows(0, nv).into_owned()),
            // Contacts that constrain fewer than six directions (e.g. a point foot on a chain
            // of prismatic joints): the same step on the motions that keep them still.
            None => self.constrained_velocity(q, &rhs.rows(0, nv).into_owned(), &mass),
        }
    }

    /// `v⁺ = V (Vᵀ M V)⁻¹ Vᵀ (M v + dt (τ − h))`, V a basis of the velocities that keep the
    /// contacts still: the KKT step's solution, also where `J_c` has dependent rows.
    fn constrained_velocity(
        &self,
        q: &[f64],
        momentum: &DVector<f64>,
        mass: &DMatrix<f64>,
    ) -> Result<DVector<f64>, ControlError> {
        let basis = contact_null_space(&self.plant_model, &self.contacts, q);
        let reduced_mass = basis.transpose() * mass * &basis;
        let reduced = reduced_mass
            .cholesky()
            .ok_or(ControlError::SingularAllocation)?
            .solve(&(basis.transpose() * momentum));
        Ok(basis * reduced)
    }
}

/// `out = q₁ ⊖ q₀` in the tangent space at `q₀`, to first order the inverse of
/// [`mb::integrate`] (free-flyer: base-frame translation and the rotation's log).
fn difference(model: &Model, q0: &[f64], q1: &[f64], out: &mut [f64]) {
    for joint in model.joints() {
        let (iq, iv) = (joint.idx_q, joint.idx_v);
        match joint.kind {
            JointKind::FreeFlyer => {
                let rotation = |q: &[f64]| {
                    UnitQuaternion::new_normalize(Quaternion::new(
                        q[iq + 6],
                        q[iq + 3],
                        q[iq + 4],
                        q[iq + 5],
                    ))
                    .to_rotation_matrix()
                    .into_inner()
                };
                let (r0, r1) = (rotation(q0), rotation(q1));
                let dp = Vector3::new(
                    q1[iq] - q0[iq],
                    q1[iq + 1] - q0[iq + 1],
                    q1[iq + 2] - q0[iq + 2],
                );
                let linear = r0.transpose() * dp;
                let angular = log3(&(r0.transpose() * r1));
                out[iv..iv + 3].copy_from_slice(linear.as_slice());
                out[iv + 3..iv + 6].copy_from_slice(angular.as_slice());
            }
            _ => out[iv] = q1[iq] - q0[iq],
        }
    }
}
