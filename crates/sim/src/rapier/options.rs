//! The options of the simulator ([`RapierOptions`]) and their defaults: step, substeps,
//! gravity, friction, the ground and the contact shapes.

use super::{ContactShape, RapierError, TorqueMechanism};
use nalgebra::Vector3;

/// Default step, 1 ms.
pub const DEFAULT_DT: f64 = 1e-3;

/// Default number of rapier substeps per step: rapier's own default `num_solver_iterations`.
/// Each substep re-assembles the multibody's dense mass matrix and LU-factors it, so the cost is
/// close to linear in them (the biped standing, nv = 31: 12× real time with 1 substep, 5.2×
/// with 4; `vendor/rapier3d-f64/SAFFRON.md`); the integration error is first order in the
/// substep `dt / n` (`tests/rapier_free_fall.rs`), and contacts with the ground are soft
/// constraints (rapier's `static_contact_softness`, 60 Hz, ζ = 10) re-solved at every substep.
/// The published robustness tables were measured with 4 (`docs/measurements.md` shows what 2
/// and 3 change).
pub const DEFAULT_SUBSTEPS: usize = 4;

/// Default Coulomb friction coefficient of the ground and the robot's contact shapes.
pub const DEFAULT_FRICTION: f64 = 0.8;

/// The ground: a half-space with its surface at height 0, optionally breaking away.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct GroundSpec {
    /// Time (s) at which the ground is removed; `None`: it never breaks.
    pub breaks_at: Option<f64>,
    /// Depth (m, ≥ 0) of the lower ground that replaces it, at height `−drop`.
    pub drop: f64,
}

/// Options of [`RapierSim::new`](super::RapierSim::new).
#[derive(Clone, Debug, PartialEq)]
pub struct RapierOptions {
    /// Step (s), the step of rapier's `IntegrationParameters` (whose default is 1/60 s).
    pub dt: f64,
    /// Gravity, world frame (m/s²).
    pub gravity: Vector3<f64>,
    /// Coulomb friction coefficient of the ground and of the contact shapes.
    pub friction: f64,
    /// `None`: no ground at all.
    pub ground: Option<GroundSpec>,
    /// Shapes that can touch the ground.
    pub contact_shapes: Vec<ContactShape>,
    /// Rapier substeps per step (its `num_solver_iterations`), ≥ 1.
    pub substeps: usize,
    pub torque_mechanism: TorqueMechanism,
    /// How the multibody's mass matrices are factored at each substep.
    pub factorization: MassFactorization,
}

/// How rapier's multibody factors its two mass matrices (the plain one and the linearly
/// implicit integrator's) at each substep.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum MassFactorization {
    /// Rapier's own: dense LU with partial pivoting, `O(nv³)` (the published tables' setting).
    #[default]
    Dense,
    /// Elimination with the tree's sparsity, leaves first, without pivoting or fill-in:
    /// `O(Σ depth²)`. The same system solved; the trajectories agree with `Dense` to rounding,
    /// not bit for bit (`vendor/rapier3d-f64/SAFFRON.md`).
    Tree,
}

impl MassFactorization {
    /// The name of the factorization in scenario files: `"dense"` or `"tree"`.
    pub fn name(self) -> &'static str {
        match self {
            MassFactorization::Dense => "dense",
            MassFactorization::Tree => "tree",
        }
    }

    /// The factorization of that name ([`Self::name`]), if any.
    pub fn from_name(name: &str) -> Option<MassFactorization> {
        match name {
            "dense" => Some(MassFactorization::Dense),
            "tree" => Some(MassFactorization::Tree),
            _ => None,
        }
    }
}

impl Default for RapierOptions {
    /// 1 ms steps, 4 substeps, gravity `−9.81 ẑ`, friction 0.8, an unbreakable ground, no shapes.
    fn default() -> Self {
        RapierOptions {
            dt: DEFAULT_DT,
            gravity: saffron_multibody::model::GRAVITY,
            friction: DEFAULT_FRICTION,
            ground: Some(GroundSpec::default()),
            contact_shapes: Vec::new(),
            substeps: DEFAULT_SUBSTEPS,
            torque_mechanism: TorqueMechanism::default(),
            factorization: MassFactorization::default(),
        }
    }
}

impl RapierOptions {
    pub(super) fn validate(&self) -> Result<(), RapierError> {
        let bad = |name, value, why| Err(RapierError::BadOption { name, value, why });
        if !(self.dt.is_finite() && self.dt > 0.0) {
            return bad("dt", self.dt, "must be finite and positive");
        }
        for (name, value) in [
            ("gravity.x", self.gravity.x),
            ("gravity.y", self.gravity.y),
            ("gravity.z", self.gravity.z),
        ] {
            if !value.is_finite() {
                return bad(name, value, "must be finite");
            }
        }
        if !(self.friction.is_finite() && self.friction >= 0.0) {
            return bad("friction", self.friction, "must be finite and non-negative");
        }
        if self.substeps == 0 {
            return bad("substeps", 0.0, "must be at least 1");
        }
        if let Some(g) = &self.ground {
            if !(g.drop.is_finite() && g.drop >= 0.0) {
                return bad("ground.drop", g.drop, "must be finite and non-negative");
            }
            if let Some(t) = g.breaks_at {
                if !t.is_finite() {
                    return bad("ground.breaks_at", t, "must be finite");
                }
            }
        }
        Ok(())
    }
}
