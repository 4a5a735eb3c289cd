//! A reduced-coordinate rapier backend (rapier3d-f64 0.36 `MultibodyJointSet`) built from any
//! [`saffron_multibody::Model`], with a ground that can break away.
//!
//! # Mapping
//! - One rapier rigid body per Model body, with the body's mass, centre of mass
//!   (`Inertia::lever`) and full rotational inertia about the centre of mass, given as principal
//!   moments and frame computed here ([`mass_properties`]: parry's own
//!   `MassProperties::with_inertia_matrix` loses the principal frame of small tensors). The
//!   body's rapier frame *is* its Saffron joint frame, except for a floating root (see below).
//!   Contact colliders add no mass (exactly: see `massless_collider`). Mass properties are computed at
//!   construction (rapier would otherwise only do it at the first step's user-change pass).
//! - `Revolute`/`Continuous{axis}` → a multibody joint with one free angular DoF, `Prismatic{axis}`
//!   → one free linear DoF. Rapier's joint DoF is the local x axis of the joint frames, so both
//!   joint frames get the rotation `A` with `A x̂ = axis`: `local_frame1 = placement · A`
//!   (in the parent's frame) and `local_frame2 = A` (in the child's), so that rapier's
//!   `local_frame1 · X(q) · local_frame2⁻¹ = placement · X_J(q)`, Saffron's joint transform.
//! - A free-flyer root is the multibody's dynamic root. A 1-DoF joint attached to the world
//!   (`parent: None`: a fixed-base model's first joints, `Root::Prismatic`, `Root::Revolute`)
//!   hangs from one fixed world body at the origin.
//!
//! # The floating root: frame at the centre of mass
//! A multibody root's six velocity coordinates are, for rapier's dynamics, the velocity *of its
//! rigid body's centre of mass* and its angular velocity (world axes); its mass matrix is right in
//! those coordinates. But rapier's position update adds them to the root's *frame origin*
//! (`coords += h v`; the root link has no `shift23`), so a root whose centre of mass is off its
//! frame drifts as it spins (DESIGN.md's pitfall; `tests/rapier_root_com.rs` measures both
//! halves on raw rapier: mass matrix right to 1e-15, the system's centre of mass 0.45 m off its
//! straight line after 2 s). So the root's rapier frame is its Saffron frame translated to its
//! centre of mass, `C = (I, c)`, with a zero local centre of mass; the children's
//! `local_frame1` get `C⁻¹` prepended. Rapier's root coordinates `[v_com, ω]` convert to
//! Pinocchio's free-flyer velocity by `v_base = Rᵀ (v_com − ω × R c)`, `ω_base = Rᵀ ω`.
//!
//! # Integration (read from the source)
//! One [`RapierSim::step`] of `dt` runs [`RapierOptions::substeps`] substeps of `h = dt / n`
//! (rapier's `num_solver_iterations`). Each substep rebuilds the dense mass matrix and LU-factors
//! `M + h C` (Saffron's vendored rapier assembles both from subtree terms and factors `M` itself
//! once per step, for the constraints: `vendor/rapier3d-f64/SAFFRON.md`), computes free
//! accelerations with the velocity-dependent terms linearly implicit
//! (`(M + h C) Δv = h f`, with a fallback to the explicit form when that injects energy), solves
//! contacts and joint constraints on velocities, then moves positions with the new velocities
//! (`q ← q + h v⁺`; the root rotates by `exp(h ω) R`): a semi-implicit Euler in generalized
//! coordinates. Collision detection runs once per step, at its start.
//!
//! # Joint torques
//! Rapier has no generalized-force input for multibodies. Two mechanisms are offered
//! ([`TorqueMechanism`]):
//! - [`TorqueMechanism::JointSpring`] (default): every 1-DoF joint carries rapier's implicit joint
//!   spring with a negligible stiffness `k` ([`TORQUE_SPRING_STIFFNESS`]) and a rest position
//!   `q + τ/k` set at each step: its generalized force `−k (q − rest) = τ` enters the joint's DoF
//!   exactly (`Sᵀτ`), at every substep, whatever the bodies' poses. The spring's own terms
//!   (`−k (q_sub − q)`, `−k h q̇`, `k h²` on the mass-matrix diagonal) are below `1e-12` of a
//!   joint torque of 1 N·m.
//! - [`TorqueMechanism::BodyPairs`]: DESIGN.md's equal and opposite pair (revolute: `τ a` on the
//!   child, `−τ a` on the parent; prismatic: `f a` on the child at its centre of mass, `−f a` on
//!   the parent at the same point), world vectors fixed over the step (so the joint axis is
//!   frozen at the step's start: a relative error of about `|ω| dt` in the substeps).
//!
//! Joint motors are no torque source: a velocity motor is a constraint solved by impulses.
//! Joint limits are not enforced (Saffron's dynamics has none either); rapier's default joint
//! damping (0.1 on every angular DoF, the free root's included) is zeroed.
//!
//! # Failures
//! Non-finite torques and states are refused on input. After a step, a state that became
//! non-finite, a velocity whose square overflows (rapier silently replaces non-finite free
//! accelerations with zero, so such a state would otherwise stay finite and meaningless), and a
//! body quarantined by rapier (which disables bodies whose pose or velocity went non-finite)
//! are [`RapierError`]s naming the step and the quantity.
//!
//! # Contacts
//! Colliders come from [`RapierOptions::contact_shapes`] ([`link_shapes_from_urdf`] gives every
//! link of a URDF one or more). Robot colliders only touch the environment (the ground), through
//! collision groups: no self-collision, between adjacent links or any others, so rapier's broad
//! phase never even pairs two robot colliders and the cost of a shape is its pairs with the
//! ground. (Adjacent links' hulls and fitted capsules overlap at their joints by construction,
//! and non-adjacent ones do too in the shipped robots' standing postures: 15 body pairs of the
//! biped's capsules — hips, shoulders, neck against pelvis and torso — and one of the G1's.) Shapes welded to the world are fixed colliders,
//! inert against the robot. The ground is a half-space with its surface at height 0; if it breaks
//! away ([`GroundSpec::breaks_at`]) its collider is removed at the first step starting at or after
//! that time, and a second half-space is added at height `−drop` in the same step (so the robot
//! can never have touched it before). Friction is [`RapierOptions::friction`] on both sides
//! (rapier averages the two), restitution 0.
//!
//! Contact forces come from the solver's normal impulses, which rapier accumulates over the
//! substeps of a step: force = impulse / dt.
//!
//! # Layout
//! `options` and `error` hold the option and error types; then one module per stage, in the
//! order [`RapierSim::new`] and [`RapierSim::step`] go through them: `multibody` (the bodies
//! and joints of the Model), `colliders` (the contact shapes, the collision groups, the contact
//! readout), `ground` (the ground and its break), `torques` (the joint torques into rapier),
//! `step` (a step and its checks) and `state` (Saffron's state to rapier's and back).

mod colliders;
mod convert;
mod error;
mod ground;
mod link_shapes;
mod meshes;
mod multibody;
mod options;
mod shapes;
mod state;
mod step;
mod torques;

pub use colliders::BodyContact;
pub use error::RapierError;
pub use link_shapes::{
    fitted_capsules, link_shapes_from_urdf, simplified_hull, visual_shapes_from_urdf,
    LinkShapeOptions, LinkShapes, SkippedMesh, VisualShape, VisualShapes, CAPSULE_MIN_SEGMENT,
    CAPSULE_RADIUS_MAX, CAPSULE_RADIUS_MIN, DEFAULT_MAX_HULL_VERTICES,
};
pub use meshes::{
    parse_dae, parse_obj, parse_stl, read_mesh_vertices, resolve_mesh_path, ros_package_path,
    MeshError,
};
pub use multibody::mass_properties;
pub use options::{
    GroundSpec, MassFactorization, RapierOptions, DEFAULT_DT, DEFAULT_FRICTION, DEFAULT_SUBSTEPS,
};
pub use shapes::{collision_shapes_from_urdf, collision_shapes_from_urdf_str, ContactShape, Shape};
pub use step::StepTimings;
pub use torques::{TorqueMechanism, TORQUE_SPRING_STIFFNESS};

use colliders::{check_contact_shapes, insert_contact_shapes, no_contacts, ContactBody};
use convert::to_glam;
use ground::insert_ground;
use multibody::{
    check_model, compute_mass_properties, Articulated, Articulation, FrameOffsets, LinkDof,
};
use nalgebra::{DVector, Vector3};
use rapier3d_f64::prelude::{ColliderHandle, PhysicsWorld, RigidBodyHandle};
use saffron_multibody::Model;
use state::coordinate_names;

/// Rapier's multibody simulation of a [`Model`], in Saffron's state conventions.
pub struct RapierSim {
    world: PhysicsWorld,
    dt: f64,
    nq: usize,
    nv: usize,
    articulation: Articulation,
    /// Rapier rigid body of each Model body.
    bodies: Vec<RigidBodyHandle>,
    /// Local centre of mass of each body in its rapier frame (zero for a floating root).
    local_com: Vec<Vector3<f64>>,
    /// Centre of mass of the floating root in its Saffron frame (zero without one).
    root_com: Vector3<f64>,
    dofs: Vec<LinkDof>,
    friction: f64,
    ground_spec: Option<GroundSpec>,
    ground: Option<ColliderHandle>,
    ground_broken: bool,
    contact_bodies: Vec<ContactBody>,
    contacts: Vec<BodyContact>,
    torque_mechanism: TorqueMechanism,
    tau: Vec<f64>,
    q: DVector<f64>,
    v: DVector<f64>,
    /// Scratch: rapier displacements and velocities.
    gen_scratch: Vec<f64>,
    q_names: Vec<String>,
    v_names: Vec<String>,
    body_names: Vec<String>,
    steps: u64,
    timings: StepTimings,
}

impl RapierSim {
    /// Builds rapier's multibody for `model`, in the neutral configuration at rest.
    ///
    /// # Errors
    /// Invalid options or contact shapes, or a model rapier cannot represent (a free-flyer that
    /// is not the root).
    pub fn new(model: &Model, options: &RapierOptions) -> Result<RapierSim, RapierError> {
        options.validate()?;
        check_model(model)?;
        check_contact_shapes(&options.contact_shapes, model.njoints())?;
        let mut world = empty_world(options);
        let offsets = FrameOffsets::of(model);
        let articulated = multibody::build(&mut world, model, &offsets, options.factorization)?;
        let contact_bodies = insert_contact_shapes(
            &mut world,
            &options.contact_shapes,
            options.friction,
            &articulated.bodies,
            &offsets,
        )?;
        compute_mass_properties(&mut world, &articulated.bodies);
        let ground = options
            .ground
            .map(|_| insert_ground(&mut world, 0.0, options.friction));
        let mut sim =
            RapierSim::assemble(world, model, options, articulated, contact_bodies, ground);
        let (q0, v0) = (sim.q.clone(), sim.v.clone());
        sim.set_state(q0.as_slice(), v0.as_slice())?;
        Ok(sim)
    }

    /// The simulator over a built world, at `model`'s neutral configuration (not yet written
    /// into rapier), with no torques and no contacts.
    fn assemble(
        world: PhysicsWorld,
        model: &Model,
        options: &RapierOptions,
        articulated: Articulated,
        contact_bodies: Vec<ContactBody>,
        ground: Option<ColliderHandle>,
    ) -> RapierSim {
        let Articulated {
            bodies,
            local_com,
            root_com,
            articulation,
            dofs,
        } = articulated;
        let contacts = no_contacts(&contact_bodies);
        let (q_names, v_names) = coordinate_names(model);
        let body_names = model.joints().iter().map(|j| j.name.clone()).collect();
        let ngen = match articulation {
            Articulation::Multibody { .. } => model.nv(),
            _ => 0,
        };
        RapierSim {
            world,
            dt: options.dt,
            nq: model.nq(),
            nv: model.nv(),
            articulation,
            bodies,
            local_com,
            root_com,
            dofs,
            friction: options.friction,
            ground_spec: options.ground,
            ground,
            ground_broken: false,
            contact_bodies,
            contacts,
            torque_mechanism: options.torque_mechanism,
            tau: vec![0.0; model.nv()],
            q: model.neutral(),
            v: DVector::zeros(model.nv()),
            gen_scratch: vec![0.0; ngen],
            q_names,
            v_names,
            body_names,
            steps: 0,
            timings: StepTimings::default(),
        }
    }

    pub fn nq(&self) -> usize {
        self.nq
    }

    pub fn nv(&self) -> usize {
        self.nv
    }

    pub fn dt(&self) -> f64 {
        self.dt
    }

    /// Simulated time (s): steps taken × dt.
    pub fn time(&self) -> f64 {
        self.steps as f64 * self.dt
    }

    /// Steps taken since construction.
    pub fn steps(&self) -> u64 {
        self.steps
    }

    /// Centre of mass of the floating root in its frame (the offset of its rapier frame); zero
    /// without a floating root.
    pub fn root_com_offset(&self) -> Vector3<f64> {
        self.root_com
    }

    /// The rapier world, for inspection (counters, contact pairs).
    pub fn world(&self) -> &PhysicsWorld {
        &self.world
    }
}

/// An empty rapier world with the options' gravity, step and substeps.
fn empty_world(options: &RapierOptions) -> PhysicsWorld {
    let mut world = PhysicsWorld::new();
    world.gravity = to_glam(&options.gravity);
    world.integration_parameters.dt = options.dt;
    world.integration_parameters.num_solver_iterations = options.substeps;
    world
}
