//! The equalities eliminated: rigid-contact forward dynamics `w(τ)`, `v̇(τ)` (module
//! documentation of [`super`]).

use super::anchoring::pose_error;
use super::products::{gemm, product};
use super::InverseDynamicsController;
use crate::error::ControlError;
use nalgebra::{DMatrix, DVector};
use saffron_multibody::{cholesky, Data, Model};
use saffron_tasks::mptc::invert_spd_in_place;

/// The eliminated contact equalities for `k` active feet (one block per `k`, sized once).
#[derive(Clone, Debug)]
pub(super) struct ContactBlock {
    /// Stacked `J_c` (6k × nv) and `M⁻¹ J_cᵀ` (nv × 6k).
    pub(super) jacobian: DMatrix<f64>,
    pub(super) minv_jt: DMatrix<f64>,
    /// `Λ_c` (6k × 6k), after `J_c M⁻¹ J_cᵀ` in the same buffer.
    pub(super) inertia: DMatrix<f64>,
    /// `a_c + J_c M⁻¹ h` (6k).
    pub(super) rhs: DVector<f64>,
    /// `J_c M⁻¹ Sᵀ` (6k × na).
    pub(super) jc_minv_st: DMatrix<f64>,
    /// `w(τ) = offset + map τ`.
    pub(super) map: DMatrix<f64>,
    pub(super) offset: DVector<f64>,
}

impl ContactBlock {
    pub(super) fn new(rows: usize, nv: usize, na: usize) -> Self {
        ContactBlock {
            jacobian: DMatrix::zeros(rows, nv),
            minv_jt: DMatrix::zeros(nv, rows),
            inertia: DMatrix::zeros(rows, rows),
            rhs: DVector::zeros(rows),
            jc_minv_st: DMatrix::zeros(rows, na),
            map: DMatrix::zeros(rows, na),
            offset: DVector::zeros(rows),
        }
    }
}

impl InverseDynamicsController {
    /// `M⁻¹ Sᵀ`, `M⁻¹ h`, and `w(τ)`, `v̇(τ)` of the module documentation.
    pub(super) fn eliminate_equalities(
        &mut self,
        model: &Model,
        data: &Data,
    ) -> Result<(), ControlError> {
        let nv = model.nv();
        self.minv_st.fill(0.0);
        for (i, &dof) in self.actuated.iter().enumerate() {
            let column = &mut self.minv_st.as_mut_slice()[i * nv..(i + 1) * nv];
            column[dof] = 1.0;
            cholesky::solve_in_place(model, data, column);
        }
        self.minv_h.copy_from(&data.nonlinear_effects);
        cholesky::solve_in_place(model, data, self.minv_h.as_mut_slice());
        // Flight: v̇ = M⁻¹ Sᵀ τ − M⁻¹ h.
        self.acceleration_map.copy_from(&self.minv_st);
        self.acceleration_offset.copy_from(&self.minv_h);
        self.acceleration_offset.neg_mut();
        let k = self.active_count();
        if k == 0 {
            return Ok(());
        }
        self.stack_contacts(model, data);
        let block = &mut self.blocks[k];
        // Λ_c⁻¹ = J_c M⁻¹ J_cᵀ, then Λ_c.
        product(
            block.inertia.as_mut_slice(),
            0.0,
            1.0,
            &block.jacobian,
            block.minv_jt.as_slice(),
        );
        if !invert_spd_in_place(&mut block.inertia) {
            return Err(ControlError::SingularContacts);
        }
        // w = Λ_c (a_c + J_c M⁻¹ h) − Λ_c J_c M⁻¹ Sᵀ τ.
        gemm(
            block.rhs.as_mut_slice(),
            6 * k,
            0,
            1.0,
            1.0,
            &block.jacobian,
            0,
            6 * k,
            self.minv_h.as_slice(),
            nv,
        );
        product(
            block.offset.as_mut_slice(),
            0.0,
            1.0,
            &block.inertia,
            block.rhs.as_slice(),
        );
        // J_c M⁻¹ Sᵀ = ((M⁻¹ J_cᵀ) at the actuated rows)ᵀ, M being symmetric.
        for (j, &dof) in self.actuated.iter().enumerate() {
            for row in 0..6 * k {
                block.jc_minv_st[(row, j)] = block.minv_jt[(dof, row)];
            }
        }
        product(
            block.map.as_mut_slice(),
            0.0,
            -1.0,
            &block.inertia,
            block.jc_minv_st.as_slice(),
        );
        // v̇ = M⁻¹ Sᵀ τ − M⁻¹ h + M⁻¹ J_cᵀ w.
        product(
            self.acceleration_map.as_mut_slice(),
            1.0,
            1.0,
            &block.minv_jt,
            block.map.as_slice(),
        );
        product(
            self.acceleration_offset.as_mut_slice(),
            1.0,
            1.0,
            &block.minv_jt,
            block.offset.as_slice(),
        );
        Ok(())
    }

    /// The active feet's `J_c`, `M⁻¹ J_cᵀ` and `a_c = −K_p e − K_d ė − J̇_c v` into their block
    /// (the `J_c M⁻¹ h` part of its right side is added by the caller).
    pub(super) fn stack_contacts(&mut self, model: &Model, data: &Data) {
        let nv = model.nv();
        let k = self.active_count();
        let (kp, kd) = (self.gains.contact_kp, self.gains.contact_kd);
        let block = &mut self.blocks[k];
        let mut slot = 0;
        for (foot, state) in self.foot_states.iter().enumerate() {
            if !self.active[foot] {
                continue;
            }
            let frame = self.foot_frames[foot];
            let error = pose_error(&data.o_m_f[frame], &self.foot_references[foot]);
            for r in 0..6 {
                let row = 6 * slot + r;
                block.rhs[row] = -kp * error[r] - kd * state.xdot[r] - state.bias[r];
                for c in 0..nv {
                    block.jacobian[(row, c)] = state.jacobian[(r, c)];
                }
            }
            slot += 1;
        }
        for (c, column) in block
            .minv_jt
            .as_mut_slice()
            .chunks_exact_mut(nv)
            .enumerate()
        {
            for (i, x) in column.iter_mut().enumerate() {
                *x = block.jacobian[(c, i)];
            }
            cholesky::solve_in_place(model, data, column);
        }
    }

    /// `v̇ = v̇(τ)` and the wrenches `w(τ)` of the active feet at the solved `τ`.
    pub(super) fn recover_accelerations_and_wrenches(&mut self) {
        let k = self.active_count();
        let block = &self.blocks[k];
        self.accelerations.copy_from(&self.acceleration_offset);
        product(
            self.accelerations.as_mut_slice(),
            1.0,
            1.0,
            &self.acceleration_map,
            self.torques.as_slice(),
        );
        self.wrenches.fill(0.0);
        let mut slot = 0;
        for foot in 0..self.active.len() {
            if !self.active[foot] {
                continue;
            }
            for r in 0..6 {
                let s = 6 * slot + r;
                let tau = self.torques.iter().enumerate();
                let mapped: f64 = tau.map(|(j, t)| block.map[(s, j)] * t).sum();
                self.wrenches[6 * foot + r] = block.offset[s] + mapped;
            }
            slot += 1;
        }
    }
}
