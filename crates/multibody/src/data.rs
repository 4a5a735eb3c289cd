//! Every buffer the algorithms write, allocated once per model (Pinocchio's `Data`).

use crate::error::{ShapeMismatch, FRAMES};
use crate::model::Model;
use crate::spatial::{Force, Motion, OriginInertia, Se3};
use nalgebra::{DMatrix, DVector, Matrix3xX, Matrix6, Matrix6xX, Vector3, Vector6};

/// A result that a [`Data`] holds once one of the algorithms' passes has computed it, for the
/// configuration of that pass ([`Data::holds`]). A pass that places the bodies for another
/// configuration drops every result; one for the same configuration (bit for bit) keeps them.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Pass {
    /// `li_m_i`, `o_m_i`: every forward pass over the joints.
    Placements,
    /// `joint_jacobian`: [`crate::compute_joint_jacobians`], [`crate::crba()`],
    /// [`crate::crba::composite_inertias`], [`crate::centroidal_momentum_matrix`].
    JointJacobians,
    /// `o_m_f`: [`crate::update_frame_placements`].
    FramePlacements,
    /// `v`, body twists of the last pass that took a velocity: forward kinematics, the RNEA
    /// with a velocity, the ABA, or [`crate::kinematics::set_at_rest`].
    Twists,
    /// `a`, body accelerations with the twists above (`J̇ v` for [`crate::forward_kinematics_bias`]).
    Accelerations,
    /// `mass_matrix` (and `ycrb`): [`crate::crba()`].
    MassMatrix,
    /// The `U D Uᵀ` factors of `mass_matrix`: [`crate::cholesky::decompose`].
    Factorization,
    /// `subtree_mass`, `subtree_moment`, `com`: the centre-of-mass functions.
    SubtreeMasses,
}

impl Pass {
    const fn bit(self) -> u16 {
        1 << self as u16
    }

    /// What the pass computes, for messages.
    pub fn describe(self) -> &'static str {
        match self {
            Pass::Placements => {
                "the placements (run a forward pass such as forward_kinematics_positions)"
            }
            Pass::JointJacobians => "the joint Jacobians (run compute_joint_jacobians or crba)",
            Pass::FramePlacements => "the frame placements (run update_frame_placements)",
            Pass::Twists => "the body twists (run forward_kinematics_bias)",
            Pass::Accelerations => "the body accelerations (run forward_kinematics_bias)",
            Pass::MassMatrix => "the mass matrix (run crba)",
            Pass::Factorization => "the factorization of the mass matrix (run cholesky::decompose)",
            Pass::SubtreeMasses => "the subtree masses (run center_of_mass or com_jacobian)",
        }
    }
}

/// The sizes of a model that fix the sizes of a [`Data`]'s buffers.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
struct Shape {
    nv: usize,
    nq: usize,
    njoints: usize,
    frames: usize,
}

impl Shape {
    fn of(model: &Model) -> Shape {
        Shape {
            nv: model.nv,
            nq: model.nq,
            njoints: model.njoints(),
            frames: model.frames.len(),
        }
    }
}

/// Workspace and results of the algorithms for one [`Model`]. Creating it allocates;
/// the algorithms then allocate nothing.
///
/// A `Data` remembers the sizes of the model it was built for (`nv`, `nq`, the number of
/// joints and of frames); every algorithm checks them against the model it is given and
/// panics on a mismatch ([`Data::check_shape`] says so without panicking). A model changed
/// after `Data::new` — a frame added with [`Model::add_frame`] — needs a new `Data`.
///
/// A `Data` also records which results it holds ([`Pass`], [`Data::holds`]): functions that
/// read an earlier pass's results (frame Jacobians, velocities and bias accelerations, solves
/// with the factorization, gravity from the subtree masses) `debug_assert!` that it ran for
/// the current configuration. Writing the public fields by hand bypasses that record: call
/// [`Data::forget_passes`] after doing so.
#[derive(Clone, Debug)]
pub struct Data {
    /// Placement of each joint frame in its parent body (`liMi`).
    pub li_m_i: Vec<Se3>,
    /// Placement of each joint frame in the world (`oMi`).
    pub o_m_i: Vec<Se3>,
    /// Body twists in body frames.
    pub v: Vec<Motion>,
    /// Body spatial accelerations in body frames (without gravity).
    pub a: Vec<Motion>,
    /// Body spatial accelerations with the gravity offset `-g` at the root (RNEA, ABA).
    pub a_gf: Vec<Motion>,
    /// Body forces in body frames (RNEA).
    pub f: Vec<Force>,
    /// Placement of each frame in the world.
    pub o_m_f: Vec<Se3>,
    /// Motion subspace of every DoF in world coordinates, at the world origin (Pinocchio's `J`).
    pub joint_jacobian: Matrix6xX<f64>,
    /// Composite rigid-body inertia of each subtree, world coordinates, about the world origin.
    pub ycrb: Vec<OriginInertia>,
    /// Joint-space inertia matrix `M(q)`, full and symmetric.
    pub mass_matrix: DMatrix<f64>,
    /// Generalized forces (RNEA output, nonlinear effects, gravity torques).
    pub tau: DVector<f64>,
    pub nonlinear_effects: DVector<f64>,
    pub gravity_torques: DVector<f64>,
    /// Generalized accelerations (ABA output).
    pub ddq: DVector<f64>,
    /// Centre of mass, its Jacobian and its bias acceleration `J̇_com v`.
    pub com: Vector3<f64>,
    pub com_jacobian: Matrix3xX<f64>,
    pub com_bias_acceleration: Vector3<f64>,
    /// Mass and first moment `Σ m c` (world) of each subtree.
    pub subtree_mass: Vec<f64>,
    pub subtree_moment: Vec<Vector3<f64>>,
    /// Centroidal momentum matrix `A_G`.
    pub centroidal: Matrix6xX<f64>,
    /// ABA articulated inertias and bias forces (body frames).
    pub(crate) articulated_inertia: Vec<Matrix6<f64>>,
    pub(crate) articulated_bias: Vec<Vector6<f64>>,
    /// ABA `U = I^A S` per DoF and `u = τ - Sᵀ p^A`.
    pub(crate) aba_u: Matrix6xX<f64>,
    pub(crate) aba_small_u: DVector<f64>,
    /// ABA `D⁻¹` for each joint (top-left `nv × nv` block used).
    pub(crate) aba_dinv: Vec<Matrix6<f64>>,
    /// Sparse `U D Uᵀ` factors of `M`: row `k` of `U` stored as column `k`, below the diagonal.
    pub(crate) ltdl: DMatrix<f64>,
    /// `D` of the factorization, and a scratch row `U_k,s D_s`.
    pub(crate) ltdl_diagonal: Vec<f64>,
    pub(crate) ltdl_scratch: Vec<f64>,
    /// The sizes of the model this `Data` was built for.
    shape: Shape,
    /// The [`Pass`]es held, one bit each, for `configuration`.
    passes: u16,
    /// The configuration of the last pass over the placements (meaningful once `passes ≠ 0`).
    configuration: Vec<f64>,
}

impl Data {
    /// Every buffer sized for `model`.
    pub fn new(model: &Model) -> Data {
        let nb = model.njoints();
        let nv = model.nv;
        Data {
            li_m_i: vec![Se3::identity(); nb],
            o_m_i: vec![Se3::identity(); nb],
            v: vec![Motion::zero(); nb],
            a: vec![Motion::zero(); nb],
            a_gf: vec![Motion::zero(); nb],
            f: vec![Force::zero(); nb],
            o_m_f: vec![Se3::identity(); model.frames.len()],
            joint_jacobian: Matrix6xX::zeros(nv),
            ycrb: vec![OriginInertia::default(); nb],
            mass_matrix: DMatrix::zeros(nv, nv),
            tau: DVector::zeros(nv),
            nonlinear_effects: DVector::zeros(nv),
            gravity_torques: DVector::zeros(nv),
            ddq: DVector::zeros(nv),
            com: Vector3::zeros(),
            com_jacobian: Matrix3xX::zeros(nv),
            com_bias_acceleration: Vector3::zeros(),
            subtree_mass: vec![0.0; nb],
            subtree_moment: vec![Vector3::zeros(); nb],
            centroidal: Matrix6xX::zeros(nv),
            articulated_inertia: vec![Matrix6::zeros(); nb],
            articulated_bias: vec![Vector6::zeros(); nb],
            aba_u: Matrix6xX::zeros(nv),
            aba_small_u: DVector::zeros(nv),
            aba_dinv: vec![Matrix6::zeros(); nb],
            ltdl: DMatrix::zeros(nv, nv),
            ltdl_diagonal: vec![0.0; nv],
            ltdl_scratch: vec![0.0; nv],
            shape: Shape::of(model),
            passes: 0,
            configuration: vec![0.0; model.nq],
        }
    }

    /// Whether this `Data` holds `pass`'s results for the configuration of its last pass over
    /// the placements.
    pub fn holds(&self, pass: Pass) -> bool {
        self.passes & pass.bit() != 0
    }

    /// Drops the record of every pass (after writing the public fields by hand).
    pub fn forget_passes(&mut self) {
        self.passes = 0;
    }

    /// Starts a pass over the placements for `q`: the results held stay if they are for `q`
    /// (bit for bit), else they are dropped. Allocates nothing.
    pub(crate) fn begin_pass(&mut self, q: &[f64]) {
        let same = self.holds(Pass::Placements)
            && self
                .configuration
                .iter()
                .zip(q)
                .all(|(a, b)| a.to_bits() == b.to_bits());
        if !same {
            self.configuration.copy_from_slice(q);
            self.passes = 0;
        }
    }

    /// Records that `pass`'s results are now held.
    pub(crate) fn record(&mut self, pass: Pass) {
        self.passes |= pass.bit();
    }

    /// Records that `pass`'s results were overwritten.
    pub(crate) fn forget(&mut self, pass: Pass) {
        self.passes &= !pass.bit();
    }

    /// `Ok` when `model` has the sizes of the model this `Data` was built for; otherwise the
    /// first size that differs (`nv`, `nq`, the number of joints, the number of frames).
    /// Costs four comparisons and allocates nothing.
    pub fn check_shape(&self, model: &Model) -> Result<(), ShapeMismatch> {
        let (built, given) = (self.shape, Shape::of(model));
        let sizes = [
            ("nv", built.nv, given.nv),
            ("nq", built.nq, given.nq),
            ("njoints", built.njoints, given.njoints),
            (FRAMES, built.frames, given.frames),
        ];
        match sizes.into_iter().find(|(_, data, model)| data != model) {
            Some((what, data, model)) => Err(ShapeMismatch { what, data, model }),
            None => Ok(()),
        }
    }
}
