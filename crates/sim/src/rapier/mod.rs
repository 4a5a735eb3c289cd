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

mod convert;
mod link_shapes;
mod meshes;
mod shapes;

pub use link_shapes::{
    fitted_capsules, link_shapes_from_urdf, simplified_hull, visual_shapes_from_urdf,
    LinkShapeOptions, LinkShapes, SkippedMesh, VisualShape, VisualShapes, CAPSULE_MIN_SEGMENT,
    CAPSULE_RADIUS_MAX, CAPSULE_RADIUS_MIN, DEFAULT_MAX_HULL_VERTICES,
};
pub use meshes::{
    parse_dae, parse_obj, parse_stl, read_mesh_vertices, resolve_mesh_path, ros_package_path,
    MeshError,
};
pub use shapes::{collision_shapes_from_urdf, collision_shapes_from_urdf_str, ContactShape, Shape};

use convert::{pose_to_se3, quat_to_glam, quat_to_na, se3_to_pose, to_glam, to_na};
use nalgebra::{DMatrix, DVector, Matrix3, Quaternion, Rotation3, Unit, UnitQuaternion, Vector3};
use rapier3d_f64::math::Pose;
use rapier3d_f64::prelude::{
    ColliderBuilder, ColliderHandle, GenericJointBuilder, Group, InteractionGroups,
    InteractionTestMode, JointAxesMask, MassProperties, MultibodyIndex, PhysicsWorld,
    RigidBodyBuilder, RigidBodyHandle, SharedShape,
};
use saffron_multibody::spatial::Se3;
use saffron_multibody::{JointKind, Model};
use thiserror::Error;

/// Default step, 1 ms.
pub const DEFAULT_DT: f64 = 1e-3;

/// Default number of rapier substeps per step: rapier's own default `num_solver_iterations`.
/// Each substep re-assembles the multibody's dense mass matrix and LU-factors it, so the cost is
/// close to linear in them (the biped standing, nv = 31: 12× real time with 1 substep, 5.2×
/// with 4; `vendor/rapier3d-f64/SAFFRON.md`); the integration error is first order in the
/// substep `dt / n` (`tests/rapier_free_fall.rs`), and contacts with the ground are soft
/// constraints (rapier's `static_contact_softness`, 60 Hz, ζ = 10) re-solved at every substep:
/// the biped's 0.3 m landing needs at least 3.
pub const DEFAULT_SUBSTEPS: usize = 4;

/// Default Coulomb friction coefficient of the ground and the robot's contact shapes.
pub const DEFAULT_FRICTION: f64 = 0.8;

/// Stiffness (N·m/rad or N/m) of the joint spring that carries the joint torque in
/// [`TorqueMechanism::JointSpring`]. Its side effects scale with it (see the module docs); its
/// rest offset `τ/k` is represented to f64 precision relative to `τ`, whatever `k`.
pub const TORQUE_SPRING_STIFFNESS: f64 = 1e-9;

/// How joint torques reach rapier's multibody.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum TorqueMechanism {
    /// An implicit joint spring of negligible stiffness whose rest position carries `τ/k`: an
    /// exact generalized force on the joint's DoF.
    #[default]
    JointSpring,
    /// Equal and opposite force/torque pairs on the child and parent rigid bodies.
    BodyPairs,
}

/// The ground: a half-space with its surface at height 0, optionally breaking away.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct GroundSpec {
    /// Time (s) at which the ground is removed; `None`: it never breaks.
    pub breaks_at: Option<f64>,
    /// Depth (m, ≥ 0) of the lower ground that replaces it, at height `−drop`.
    pub drop: f64,
}

/// Options of [`RapierSim::new`].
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
        }
    }
}

/// Why the rapier simulator could not be built or could not take a step.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum RapierError {
    #[error("option {name} {why}, got {value}")]
    BadOption {
        name: &'static str,
        value: f64,
        why: &'static str,
    },
    #[error("model joint '{joint}' {why}")]
    UnsupportedModel { joint: String, why: &'static str },
    #[error("contact shape #{index}: {why}")]
    BadContactShape { index: usize, why: String },
    #[error("rapier refused the multibody joint '{joint}'")]
    JointRejected { joint: String },
    #[error("{quantity} has length {got}, expected {expected}")]
    WrongLength {
        quantity: &'static str,
        expected: usize,
        got: usize,
    },
    #[error("{quantity} must be finite, got {value}")]
    NonFiniteInput { quantity: String, value: f64 },
    #[error("step {step}: joint torque {quantity} is {value:e}")]
    NonFiniteTorque {
        step: u64,
        quantity: String,
        value: f64,
    },
    #[error("step {step} (t = {t} s): {quantity} is {value:e}")]
    NonFiniteState {
        step: u64,
        t: f64,
        quantity: String,
        value: f64,
    },
    #[error(
        "step {step} (t = {t} s): rapier quarantined the rigid body of {body} \
         (its pose or velocity went non-finite)"
    )]
    Quarantined { step: u64, t: f64, body: String },
    #[error("URDF {path}: {message}")]
    Urdf { path: String, message: String },
}

/// Contact of one contact body with the current ground, after the last step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BodyContact {
    /// The Model body carrying the contact shapes.
    pub body: usize,
    /// The solver pushed this body off the ground during the last step (positive normal impulse).
    pub in_contact: bool,
    /// Ground normal force on the body (N, world frame): the normal impulses of the last step over
    /// `dt`. Friction forces are not included.
    pub normal_force: Vector3<f64>,
}

/// Wall-clock time spent in [`RapierSim::step`] since construction (or the last
/// [`RapierSim::reset_timings`]), split between rapier's `PhysicsPipeline::step` and this
/// backend's own work (ground break, torques into rapier, state and contact readout).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct StepTimings {
    pub steps: u64,
    pub rapier: std::time::Duration,
    pub backend: std::time::Duration,
}

#[derive(Clone, Copy, Debug)]
enum Articulation {
    /// Nothing moves (nv = 0).
    Static,
    /// A single free body, simulated as a plain rapier rigid body.
    Single { body: RigidBodyHandle },
    /// A rapier multibody; `root_free` when its root is the Model's free-flyer.
    Multibody {
        index: MultibodyIndex,
        root_free: bool,
    },
}

/// A 1-DoF Model joint as a multibody link.
#[derive(Clone, Copy, Debug)]
struct LinkDof {
    /// Model joint (= child body) index.
    joint: usize,
    /// Index of the multibody link.
    link: usize,
    /// Rapier generalized velocity index.
    gen: usize,
    /// Saffron q and v indices.
    iq: usize,
    iv: usize,
    /// Index in rapier's 6-vector of joint coordinates (0: linear x, 3: angular x).
    coord: usize,
    /// Joint axis in the child body frame.
    axis: Vector3<f64>,
    prismatic: bool,
    /// Model parent body, `None` for the world.
    parent: Option<usize>,
}

#[derive(Clone, Debug)]
struct ContactBody {
    body: usize,
    colliders: Vec<ColliderHandle>,
}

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

const ROBOT_GROUP: Group = Group::GROUP_1;
const ENVIRONMENT_GROUP: Group = Group::GROUP_2;

fn robot_groups() -> InteractionGroups {
    InteractionGroups::new(ROBOT_GROUP, ENVIRONMENT_GROUP, InteractionTestMode::And)
}

fn environment_groups() -> InteractionGroups {
    InteractionGroups::new(ENVIRONMENT_GROUP, ROBOT_GROUP, InteractionTestMode::And)
}

/// A rotation `A` with `A x̂ = axis`.
fn axis_frame(axis: &Unit<Vector3<f64>>) -> Matrix3<f64> {
    Rotation3::rotation_between(&Vector3::x(), axis)
        .unwrap_or_else(|| Rotation3::from_axis_angle(&Vector3::z_axis(), std::f64::consts::PI))
        .into_inner()
}

fn translation(t: Vector3<f64>) -> Se3 {
    Se3::new(Matrix3::identity(), t)
}

impl RapierOptions {
    fn validate(&self) -> Result<(), RapierError> {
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

fn check_model(model: &Model) -> Result<(), RapierError> {
    for (i, joint) in model.joints.iter().enumerate() {
        let unsupported = |why| {
            Err(RapierError::UnsupportedModel {
                joint: joint.name.clone(),
                why,
            })
        };
        if joint.kind == JointKind::FreeFlyer && (i != 0 || joint.parent.is_some()) {
            return unsupported("is a free-flyer that is not the root (joint 0, no parent)");
        }
        if joint.parent.is_some_and(|p| p >= i) {
            return unsupported("has a parent that does not come before it");
        }
        let inertia = &model.inertias[i];
        let physical = inertia.mass.is_finite()
            && inertia.mass >= 0.0
            && inertia.lever.iter().all(|x| x.is_finite())
            && inertia.rotational.iter().all(|x| x.is_finite());
        if !physical {
            return unsupported("carries a body with a negative or non-finite inertia");
        }
        let placement = &joint.placement;
        if !placement.rotation.iter().all(|x| x.is_finite())
            || !placement.translation.iter().all(|x| x.is_finite())
        {
            return unsupported("has a non-finite placement");
        }
    }
    Ok(())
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
        let nb = model.njoints();
        for (index, shape) in options.contact_shapes.iter().enumerate() {
            let bad = |why: String| RapierError::BadContactShape { index, why };
            if let Some(b) = shape.body {
                if b >= nb {
                    return Err(bad(format!(
                        "body {b} is not a body of the model ({nb} bodies)"
                    )));
                }
            }
            shape.shape.check().map_err(bad)?;
            let p = &shape.placement;
            if !p
                .rotation
                .iter()
                .chain(p.translation.iter())
                .all(|x| x.is_finite())
            {
                return Err(bad("non-finite placement".into()));
            }
        }

        let mut world = PhysicsWorld::new();
        world.gravity = to_glam(&options.gravity);
        world.integration_parameters.dt = options.dt;
        world.integration_parameters.num_solver_iterations = options.substeps;

        let root_free = model.is_floating();
        let root_com = if root_free {
            model.inertias[0].lever
        } else {
            Vector3::zeros()
        };
        // Frame offset C_i of each body's rapier frame in its Saffron frame.
        let offset = |i: usize| {
            if root_free && i == 0 {
                translation(root_com)
            } else {
                Se3::identity()
            }
        };

        // Bodies, placed at the neutral configuration (X_J(0) = I for 1-DoF joints).
        let mut saffron_pose: Vec<Se3> = Vec::with_capacity(nb);
        let mut bodies = Vec::with_capacity(nb);
        let mut local_com = Vec::with_capacity(nb);
        for (i, joint) in model.joints.iter().enumerate() {
            let parent_pose = joint.parent.map_or(Se3::identity(), |p| saffron_pose[p]);
            let pose = parent_pose.compose(&joint.placement);
            saffron_pose.push(pose);
            let inertia = &model.inertias[i];
            let com = offset(i).inverse().act_point(&inertia.lever);
            let mprops = mass_properties(inertia.mass, &com, &inertia.rotational);
            let rb = RigidBodyBuilder::dynamic()
                .pose(se3_to_pose(&pose.compose(&offset(i))))
                .additional_mass_properties(mprops)
                .can_sleep(false)
                .build();
            bodies.push(world.insert_body(rb));
            local_com.push(com);
        }

        // The fixed world body, if anything hangs from it.
        let needs_world_body = model
            .joints
            .iter()
            .any(|j| j.parent.is_none() && j.kind != JointKind::FreeFlyer);
        let world_body = needs_world_body.then(|| world.insert_body(RigidBodyBuilder::fixed()));

        // Multibody joints, in Model order: link k+… follow the depth-first joint order.
        for (i, joint) in model.joints.iter().enumerate() {
            let (axis, locked) = match joint.kind {
                JointKind::FreeFlyer => continue,
                JointKind::Revolute { axis } | JointKind::Continuous { axis } => {
                    (axis, JointAxesMask::LOCKED_REVOLUTE_AXES)
                }
                JointKind::Prismatic { axis } => (axis, JointAxesMask::LOCKED_PRISMATIC_AXES),
            };
            let a = Se3::new(axis_frame(&axis), Vector3::zeros());
            let (parent_handle, parent_offset) = match joint.parent {
                Some(p) => (bodies[p], offset(p)),
                None => (world_body.expect("created above"), Se3::identity()),
            };
            let frame1 = parent_offset
                .inverse()
                .compose(&joint.placement)
                .compose(&a);
            let frame2 = offset(i).inverse().compose(&a);
            let data = GenericJointBuilder::new(locked)
                .local_frame1(se3_to_pose(&frame1))
                .local_frame2(se3_to_pose(&frame2))
                .contacts_enabled(false)
                .build();
            world
                .multibody_joints
                .insert(parent_handle, bodies[i], data, true)
                .ok_or_else(|| RapierError::JointRejected {
                    joint: joint.name.clone(),
                })?;
        }

        let one_dof_joints = model
            .joints
            .iter()
            .filter(|j| j.kind != JointKind::FreeFlyer)
            .count();
        let articulation = if nb == 0 {
            Articulation::Static
        } else if one_dof_joints == 0 {
            Articulation::Single { body: bodies[0] }
        } else {
            let last = *bodies.last().expect("nb > 0");
            let index = world
                .multibody_joints
                .rigid_body_link(last)
                .expect("every body joined the multibody")
                .multibody;
            Articulation::Multibody { index, root_free }
        };

        let mut dofs = Vec::with_capacity(one_dof_joints);
        if let Articulation::Multibody { index, .. } = articulation {
            // Settle the root type (a fixed root drops the six DoFs rapier gives every new root),
            // then zero the default damping (0.1 on every angular DoF, the root's included).
            let link_ids: Vec<usize> = bodies
                .iter()
                .map(|&h| world.multibody_joints.rigid_body_link(h).map(|l| l.id))
                .collect::<Option<_>>()
                .expect("every body joined the multibody");
            let mb = world
                .multibody_joints
                .get_multibody_mut(index)
                .expect("multibody exists");
            mb.forward_kinematics(&world.bodies, true);
            mb.damping_mut().fill(0.0);
            mb.set_self_contacts_enabled(false);
            if mb.ndofs() != model.nv {
                return Err(RapierError::UnsupportedModel {
                    joint: model.name.clone(),
                    why: "gave a rapier multibody with a different number of DoFs",
                });
            }
            for (i, joint) in model.joints.iter().enumerate() {
                let (axis, prismatic) = match joint.kind {
                    JointKind::FreeFlyer => continue,
                    JointKind::Revolute { axis } | JointKind::Continuous { axis } => (axis, false),
                    JointKind::Prismatic { axis } => (axis, true),
                };
                let link = link_ids[i];
                let gen = mb.link(link).expect("link exists").assembly_id();
                dofs.push(LinkDof {
                    joint: i,
                    link,
                    gen,
                    iq: joint.idx_q,
                    iv: joint.idx_v,
                    coord: if prismatic { 0 } else { 3 },
                    axis: axis.into_inner(),
                    prismatic,
                    parent: joint.parent,
                });
            }
        }

        // Contact shapes.
        let mut contact_bodies: Vec<ContactBody> = Vec::new();
        for (index, shape) in options.contact_shapes.iter().enumerate() {
            let (rapier_shape, in_shape) =
                rapier_shape(&shape.shape).ok_or_else(|| RapierError::BadContactShape {
                    index,
                    why: "its points have no convex hull (all in a plane)".into(),
                })?;
            let collider = |shape: SharedShape| {
                ColliderBuilder::new(shape)
                    .friction(options.friction)
                    .restitution(0.0)
                    .collision_groups(robot_groups())
            };
            match shape.body {
                Some(b) => {
                    let local = offset(b)
                        .inverse()
                        .compose(&shape.placement)
                        .compose(&in_shape);
                    let handle = world.insert_collider(
                        massless_collider(collider, rapier_shape, &local),
                        Some(bodies[b]),
                    );
                    match contact_bodies.iter_mut().find(|c| c.body == b) {
                        Some(c) => c.colliders.push(handle),
                        None => contact_bodies.push(ContactBody {
                            body: b,
                            colliders: vec![handle],
                        }),
                    }
                }
                None => {
                    let pose = shape.placement.compose(&in_shape);
                    let fixed = collider(rapier_shape).position(se3_to_pose(&pose)).build();
                    world.insert_collider(fixed, None);
                }
            }
        }

        // Rapier computes a body's mass properties (colliders + the additional ones) at the next
        // step's user-change pass: do it now, so that the state set below and any query before
        // the first step see the masses.
        for &h in &bodies {
            let rb = &mut world.bodies[h];
            rb.recompute_mass_properties_from_colliders(&world.colliders);
        }

        let ground = options
            .ground
            .map(|_| insert_ground(&mut world, 0.0, options.friction));

        let contacts = contact_bodies
            .iter()
            .map(|c| BodyContact {
                body: c.body,
                in_contact: false,
                normal_force: Vector3::zeros(),
            })
            .collect();
        let (q_names, v_names) = coordinate_names(model);
        let body_names = model.joints.iter().map(|j| j.name.clone()).collect();
        let ngen = match articulation {
            Articulation::Multibody { .. } => model.nv,
            _ => 0,
        };
        let mut sim = RapierSim {
            world,
            dt: options.dt,
            nq: model.nq,
            nv: model.nv,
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
            tau: vec![0.0; model.nv],
            q: model.neutral(),
            v: DVector::zeros(model.nv),
            gen_scratch: vec![0.0; ngen],
            q_names,
            v_names,
            body_names,
            steps: 0,
            timings: StepTimings::default(),
        };
        let (q0, v0) = (sim.q.clone(), sim.v.clone());
        sim.set_state(q0.as_slice(), v0.as_slice())?;
        Ok(sim)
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

    /// True once the ground has broken away.
    pub fn ground_broken(&self) -> bool {
        self.ground_broken
    }

    /// Height of the current ground surface, `None` without a ground.
    pub fn ground_height(&self) -> Option<f64> {
        self.ground_spec
            .map(|g| if self.ground_broken { -g.drop } else { 0.0 })
    }

    /// The current state `(q, v)` in Saffron's conventions (Pinocchio's free-flyer).
    pub fn state(&self) -> (&DVector<f64>, &DVector<f64>) {
        (&self.q, &self.v)
    }

    /// Sets the state `(q, v)` in Saffron's conventions. The base quaternion is normalized.
    ///
    /// # Errors
    /// Wrong lengths, non-finite entries or a zero quaternion; the state is then unchanged.
    pub fn set_state(&mut self, q: &[f64], v: &[f64]) -> Result<(), RapierError> {
        check_input("q", q, self.nq, &self.q_names)?;
        check_input("v", v, self.nv, &self.v_names)?;
        match self.articulation {
            Articulation::Static => {}
            Articulation::Single { body } => {
                let (pose, lin, ang) = self.root_to_rapier(q, v)?;
                let rb = &mut self.world.bodies[body];
                rb.set_position(pose, true);
                rb.set_linvel(lin, true);
                rb.set_angvel(ang, true);
            }
            Articulation::Multibody { index, root_free } => {
                self.gen_scratch.fill(0.0);
                let root = if root_free {
                    let (pose, lin, ang) = self.root_to_rapier(q, v)?;
                    self.world.bodies[self.bodies[0]].set_position(pose, true);
                    Some((lin, ang))
                } else {
                    None
                };
                let mb = self
                    .world
                    .multibody_joints
                    .get_multibody_mut(index)
                    .expect("multibody exists");
                for d in &self.dofs {
                    let current = mb.link(d.link).expect("link exists").joint().coords()[d.coord];
                    self.gen_scratch[d.gen] = q[d.iq] - current;
                }
                mb.apply_displacements(&self.gen_scratch);
                let mut vel = mb.generalized_velocity_mut();
                if let Some((lin, ang)) = root {
                    for k in 0..3 {
                        vel[k] = lin[k];
                        vel[3 + k] = ang[k];
                    }
                }
                for d in &self.dofs {
                    vel[d.gen] = v[d.iv];
                }
                mb.forward_kinematics(&self.world.bodies, true);
                mb.update_rigid_bodies(&mut self.world.bodies, true);
            }
        }
        self.read_state();
        for c in &mut self.contacts {
            c.in_contact = false;
            c.normal_force = Vector3::zeros();
        }
        Ok(())
    }

    /// Sets the joint torques (length nv) applied during the following steps, until changed.
    /// Entries of the free-flyer's six DoFs are ignored (the base is not actuated).
    ///
    /// # Errors
    /// Wrong length, or a non-finite entry: [`RapierError::NonFiniteTorque`] names the joint and
    /// the step it was meant for. The torques are then unchanged.
    pub fn apply_joint_torques(&mut self, tau: &[f64]) -> Result<(), RapierError> {
        if let Err(e) = check_input("tau", tau, self.nv, &self.v_names) {
            return Err(match e {
                RapierError::NonFiniteInput { quantity, value } => RapierError::NonFiniteTorque {
                    step: self.steps + 1,
                    quantity,
                    value,
                },
                other => other,
            });
        }
        self.tau.copy_from_slice(tau);
        Ok(())
    }

    /// The joint torques in use.
    pub fn joint_torques(&self) -> &[f64] {
        &self.tau
    }

    /// Contact of each contact body with the current ground during the last step, one entry per
    /// distinct body of [`RapierOptions::contact_shapes`] in order of first appearance.
    pub fn contacts(&self) -> &[BodyContact] {
        &self.contacts
    }

    /// Takes one step of `dt`.
    ///
    /// # Errors
    /// The state became non-finite (named: `q[7] (joint 'left_knee')`) or holds a velocity whose
    /// square overflows, or rapier quarantined a body for non-finite values. The simulator is then
    /// unusable.
    pub fn step(&mut self) -> Result<(), RapierError> {
        let start = std::time::Instant::now();
        self.maybe_break_ground();
        self.push_torques();
        let before_rapier = std::time::Instant::now();
        self.world.step();
        let after_rapier = std::time::Instant::now();
        self.timings.steps += 1;
        self.timings.rapier += after_rapier - before_rapier;
        self.timings.backend += before_rapier - start;
        let result = self.finish_step();
        self.timings.backend += after_rapier.elapsed();
        result
    }

    /// Where the time of [`RapierSim::step`] went.
    pub fn step_timings(&self) -> StepTimings {
        self.timings
    }

    pub fn reset_timings(&mut self) {
        self.timings = StepTimings::default();
    }

    fn finish_step(&mut self) -> Result<(), RapierError> {
        self.steps += 1;
        let t = self.time();
        if let Some(&h) = self.world.quarantine().bodies().first() {
            let body = match self.bodies.iter().position(|&b| b == h) {
                Some(i) => format!("body {i} (joint '{}')", self.body_names[i]),
                None => "the world".to_string(),
            };
            return Err(RapierError::Quarantined {
                step: self.steps,
                t,
                body,
            });
        }
        self.read_state();
        let non_finite = |names: &[String], x: &DVector<f64>| {
            x.iter()
                .position(|x| !x.is_finite())
                .map(|k| (names[k].clone(), x[k]))
        };
        // Rapier squares velocities (Coriolis, gyroscopic terms) and, when its free accelerations
        // come out non-finite, silently replaces them with zero: a velocity whose square
        // overflows is as broken as a NaN, so it is reported the same way.
        let overflowing = |names: &[String], x: &DVector<f64>| {
            x.iter()
                .position(|x| !(x * x).is_finite())
                .map(|k| (format!("{} (its square overflows)", names[k]), x[k]))
        };
        if let Some((quantity, value)) = non_finite(&self.q_names, &self.q)
            .or_else(|| non_finite(&self.v_names, &self.v))
            .or_else(|| overflowing(&self.v_names, &self.v))
        {
            return Err(RapierError::NonFiniteState {
                step: self.steps,
                t,
                quantity,
                value,
            });
        }
        self.read_contacts();
        Ok(())
    }

    /// Rapier's generalized velocity in Saffron's DoF order: `[v_com, ω]` of a floating root
    /// (world axes, centre-of-mass velocity of the root body), then the joint rates.
    /// `None` unless the model is a rapier multibody.
    pub fn rapier_velocity(&self) -> Option<DVector<f64>> {
        let mb = self.multibody()?;
        Some(self.to_saffron_order(&mb.generalized_velocity().into_owned()))
    }

    /// Rapier's generalized accelerations of the last substep (free of constraints: gravity,
    /// Coriolis, applied forces), same coordinates as [`RapierSim::rapier_velocity`].
    pub fn rapier_free_acceleration(&self) -> Option<DVector<f64>> {
        let mb = self.multibody()?;
        Some(self.to_saffron_order(&mb.generalized_acceleration().into_owned()))
    }

    /// Rapier's joint-space mass matrix at the current configuration, in the coordinates of
    /// [`RapierSim::rapier_velocity`] (so `M_rapier = Xᵀ M_saffron X` with `v_saffron = X v_rapier`).
    /// Assembled by rapier (`Multibody::dof_inverse_inertia`, which refactors `M` with `dt = 0`),
    /// then rebuilt from its LU factors. Allocates; for diagnostics.
    pub fn rapier_mass_matrix(&mut self) -> Option<DMatrix<f64>> {
        let Articulation::Multibody { index, .. } = self.articulation else {
            return None;
        };
        let mb = self.world.multibody_joints.get_multibody_mut(index)?;
        mb.dof_inverse_inertia(&self.world.bodies);
        let (p, l, u) = mb.inv_augmented_mass().clone().unpack();
        let mut m = l * u;
        p.inv_permute_rows(&mut m);
        let n = m.nrows();
        let mut out = DMatrix::zeros(n, n);
        let order = self.gen_order();
        for (i, &gi) in order.iter().enumerate() {
            for (j, &gj) in order.iter().enumerate() {
                out[(i, j)] = m[(gi, gj)];
            }
        }
        Some(out)
    }

    /// Centre of mass of the floating root in its frame (the offset of its rapier frame); zero
    /// without a floating root.
    pub fn root_com_offset(&self) -> Vector3<f64> {
        self.root_com
    }

    /// World pose of a Model body's Saffron frame, as rapier holds it.
    pub fn body_pose(&self, body: usize) -> Se3 {
        let rb = &self.world.bodies[self.bodies[body]];
        let offset = if body == 0 {
            self.root_com
        } else {
            Vector3::zeros()
        };
        pose_to_se3(rb.position()).compose(&translation(-offset))
    }

    /// The rapier world, for inspection (counters, contact pairs).
    pub fn world(&self) -> &PhysicsWorld {
        &self.world
    }

    // ---------------------------------------------------------------------------------------

    fn multibody(&self) -> Option<&rapier3d_f64::prelude::Multibody> {
        match self.articulation {
            Articulation::Multibody { index, .. } => {
                self.world.multibody_joints.get_multibody(index)
            }
            _ => None,
        }
    }

    /// Rapier generalized index of each Saffron DoF.
    fn gen_order(&self) -> Vec<usize> {
        let mut order = vec![0; self.nv];
        if matches!(
            self.articulation,
            Articulation::Multibody {
                root_free: true,
                ..
            }
        ) {
            for (k, o) in order.iter_mut().enumerate().take(6) {
                *o = k;
            }
        }
        for d in &self.dofs {
            order[d.iv] = d.gen;
        }
        order
    }

    fn to_saffron_order(&self, x: &DVector<f64>) -> DVector<f64> {
        let order = self.gen_order();
        DVector::from_iterator(self.nv, order.iter().map(|&g| x[g]))
    }

    /// Rapier pose, centre-of-mass velocity and angular velocity (world) of the floating root.
    fn root_to_rapier(
        &self,
        q: &[f64],
        v: &[f64],
    ) -> Result<(Pose, rapier3d_f64::math::Vector, rapier3d_f64::math::Vector), RapierError> {
        let quat = Quaternion::new(q[6], q[3], q[4], q[5]);
        if quat.norm() < 1e-12 {
            return Err(RapierError::NonFiniteInput {
                quantity: "q[3..7] (base quaternion, zero)".into(),
                value: quat.norm(),
            });
        }
        let r = UnitQuaternion::from_quaternion(quat);
        let c_world = r * self.root_com;
        let com = Vector3::new(q[0], q[1], q[2]) + c_world;
        let omega = r * Vector3::new(v[3], v[4], v[5]);
        let v_com = r * Vector3::new(v[0], v[1], v[2]) + omega.cross(&c_world);
        Ok((
            Pose::from_parts(to_glam(&com), quat_to_glam(&r)),
            to_glam(&v_com),
            to_glam(&omega),
        ))
    }

    /// Writes the floating root's Saffron `q[0..7]`, `v[0..6]` from its rapier pose and velocity.
    fn write_root(&mut self, pose: &Pose, v_com: Vector3<f64>, omega: Vector3<f64>) {
        let r = quat_to_na(pose.rotation);
        let c_world = r * self.root_com;
        let origin = to_na(pose.translation) - c_world;
        let v_origin = v_com - omega.cross(&c_world);
        let v_lin = r.inverse_transform_vector(&v_origin);
        let v_ang = r.inverse_transform_vector(&omega);
        // Keep rapier's quaternion as is (its sign is continuous along the trajectory).
        let rot = pose.rotation;
        let n = (rot.x * rot.x + rot.y * rot.y + rot.z * rot.z + rot.w * rot.w).sqrt();
        self.q.as_mut_slice()[..7].copy_from_slice(&[
            origin.x,
            origin.y,
            origin.z,
            rot.x / n,
            rot.y / n,
            rot.z / n,
            rot.w / n,
        ]);
        self.v.as_mut_slice()[..6]
            .copy_from_slice(&[v_lin.x, v_lin.y, v_lin.z, v_ang.x, v_ang.y, v_ang.z]);
    }

    fn read_state(&mut self) {
        match self.articulation {
            Articulation::Static => {}
            Articulation::Single { body } => {
                let rb = &self.world.bodies[body];
                let (pose, lin, ang) = (*rb.position(), to_na(rb.linvel()), to_na(rb.angvel()));
                self.write_root(&pose, lin, ang);
            }
            Articulation::Multibody { index, root_free } => {
                let mb = self
                    .world
                    .multibody_joints
                    .get_multibody(index)
                    .expect("multibody exists");
                let vel = mb.generalized_velocity();
                for d in &self.dofs {
                    self.q[d.iq] = mb.link(d.link).expect("link exists").joint().coords()[d.coord];
                    self.v[d.iv] = vel[d.gen];
                }
                if root_free {
                    let pose = *mb.link(0).expect("root link").local_to_world();
                    let lin = Vector3::new(vel[0], vel[1], vel[2]);
                    let ang = Vector3::new(vel[3], vel[4], vel[5]);
                    self.write_root(&pose, lin, ang);
                }
            }
        }
    }

    fn maybe_break_ground(&mut self) {
        let Some(spec) = self.ground_spec else {
            return;
        };
        let Some(breaks_at) = spec.breaks_at else {
            return;
        };
        // Steps start at k·dt: break at the first one at or after `breaks_at` (up to rounding).
        if self.ground_broken || self.time() < breaks_at - 1e-9 * self.dt {
            return;
        }
        if let Some(g) = self.ground.take() {
            self.world.remove_collider(g);
        }
        self.ground = Some(insert_ground(&mut self.world, -spec.drop, self.friction));
        self.ground_broken = true;
    }

    fn push_torques(&mut self) {
        let Articulation::Multibody { index, .. } = self.articulation else {
            return;
        };
        match self.torque_mechanism {
            TorqueMechanism::JointSpring => {
                let mb = self
                    .world
                    .multibody_joints
                    .get_multibody_mut(index)
                    .expect("multibody exists");
                for d in &self.dofs {
                    let link = mb.link_mut(d.link).expect("link exists");
                    let q = link.joint.coords()[d.coord];
                    let k = TORQUE_SPRING_STIFFNESS;
                    link.joint.set_spring(d.coord, k, q + self.tau[d.iv] / k);
                }
            }
            TorqueMechanism::BodyPairs => {
                for &h in &self.bodies {
                    self.world.bodies[h].reset_forces(false);
                    self.world.bodies[h].reset_torques(false);
                }
                let mb = self
                    .world
                    .multibody_joints
                    .get_multibody(index)
                    .expect("multibody exists");
                for d in &self.dofs {
                    let tau = self.tau[d.iv];
                    if tau == 0.0 {
                        continue;
                    }
                    let child_pose = *mb.link(d.link).expect("link exists").local_to_world();
                    let axis = quat_to_na(child_pose.rotation) * d.axis * tau;
                    let child_com = to_na(child_pose * to_glam(&self.local_com[d.joint]));
                    let child = self.bodies[d.joint];
                    if d.prismatic {
                        self.world.bodies[child].add_force(to_glam(&axis), false);
                    } else {
                        self.world.bodies[child].add_torque(to_glam(&axis), false);
                    }
                    let Some(p) = d.parent else {
                        continue; // The world takes the reaction.
                    };
                    let parent = self.bodies[p];
                    if d.prismatic {
                        let parent_pose = *self.world.bodies[parent].position();
                        let parent_com = to_na(parent_pose * to_glam(&self.local_com[p]));
                        let moment = (child_com - parent_com).cross(&(-axis));
                        self.world.bodies[parent].add_force(to_glam(&(-axis)), false);
                        self.world.bodies[parent].add_torque(to_glam(&moment), false);
                    } else {
                        self.world.bodies[parent].add_torque(to_glam(&(-axis)), false);
                    }
                }
            }
        }
    }

    fn read_contacts(&mut self) {
        let Some(ground) = self.ground else {
            return;
        };
        for (cb, out) in self.contact_bodies.iter().zip(self.contacts.iter_mut()) {
            let mut force = Vector3::zeros();
            let mut magnitude = 0.0;
            for &c in &cb.colliders {
                if let Some(pair) = self.world.narrow_phase.contact_pair(c, ground) {
                    // `total_impulse` pushes collider2 away from collider1.
                    let sign = if pair.collider1 == c { -1.0 } else { 1.0 };
                    force += to_na(pair.total_impulse()) * (sign / self.dt);
                    magnitude += pair.total_impulse_magnitude();
                }
            }
            out.in_contact = magnitude > 0.0;
            out.normal_force = force;
        }
    }
}

/// Rapier mass properties from a mass, a centre of mass and a rotational inertia about it.
///
/// `MassProperties::with_inertia_matrix` (parry 0.31) loses the principal frame of small
/// tensors: glamx 0.3's 3×3 symmetric eigen-decomposition returns wrong eigenvectors for entries
/// of order 1e-5 kg·m² (the same tensor scaled by 1e6 decomposes correctly), so the tensor rapier
/// reconstructs is off by up to 67 % of its largest entry on the G1 humanoid's ankle, waist and
/// hand links (a diagonal tensor comes back with two moments swapped). So the tensor is
/// diagonalized here (nalgebra's symmetric eigen-decomposition, eigenvectors made a proper
/// rotation) and given to rapier as principal moments and frame; rapier's reconstruction then
/// matches the input to 3e-15 (`tests/rapier_free_fall.rs`).
pub fn mass_properties(mass: f64, com: &Vector3<f64>, rotational: &Matrix3<f64>) -> MassProperties {
    let sym = (rotational + rotational.transpose()) * 0.5;
    let eigen = nalgebra::SymmetricEigen::new(sym);
    let mut vectors = eigen.eigenvectors;
    let mut values = eigen.eigenvalues;
    if vectors.determinant() < 0.0 {
        vectors.swap_columns(1, 2);
        values.swap_rows(1, 2);
    }
    let frame = UnitQuaternion::from_matrix(&vectors);
    MassProperties::with_principal_inertia_frame(
        to_glam(com),
        mass,
        to_glam(&values.map(|x| x.max(0.0))),
        quat_to_glam(&frame),
    )
}

/// A collider that adds exactly nothing to its body's mass properties, its shape placed at
/// `local` in the body's rapier frame.
///
/// Rapier sums a body's collider mass properties with its own (`additional`) ones, and any
/// collider that is not exactly `MassProperties::zero()` in the body frame — a zero-density
/// shape off the body's origin has a centre of mass there — sends the sum through
/// `MassProperties::with_inertia_matrix`, whose eigen-decomposition corrupts small tensors
/// (54 % of the largest entry on the G1 with every link's shapes; see [`mass_properties`]). So
/// the shape is wrapped in a one-part compound carrying the placement, the collider sits at the
/// body's origin, and its mass properties are set to zero.
fn massless_collider(
    collider: impl Fn(SharedShape) -> ColliderBuilder,
    shape: SharedShape,
    local: &Se3,
) -> rapier3d_f64::prelude::Collider {
    let placed = SharedShape::compound(vec![(se3_to_pose(local), shape)]);
    collider(placed)
        .mass_properties(MassProperties::default())
        .build()
}

/// Rapier's shape for `shape` and its placement in the shape's frame (rapier's cylinder is along
/// y: turned into z); `None` for a convex hull of coplanar points.
fn rapier_shape(shape: &Shape) -> Option<(SharedShape, Se3)> {
    Some(match shape {
        Shape::Box { half_extents } => (
            SharedShape::cuboid(half_extents.x, half_extents.y, half_extents.z),
            Se3::identity(),
        ),
        Shape::Sphere { radius } => (SharedShape::ball(*radius), Se3::identity()),
        Shape::Cylinder {
            radius,
            half_height,
        } => (
            SharedShape::cylinder(*half_height, *radius),
            Se3::new(
                Rotation3::from_axis_angle(&Vector3::x_axis(), std::f64::consts::FRAC_PI_2)
                    .into_inner(),
                Vector3::zeros(),
            ),
        ),
        Shape::Capsule {
            radius,
            half_height,
        } => (
            SharedShape::capsule_z(*half_height, *radius),
            Se3::identity(),
        ),
        Shape::ConvexHull { points } => {
            let points: Vec<_> = points.iter().map(to_glam).collect();
            (SharedShape::convex_hull(&points)?, Se3::identity())
        }
    })
}

fn insert_ground(world: &mut PhysicsWorld, height: f64, friction: f64) -> ColliderHandle {
    let ground = ColliderBuilder::new(SharedShape::halfspace(rapier3d_f64::math::Vector::Z))
        .translation(rapier3d_f64::math::Vector::new(0.0, 0.0, height))
        .friction(friction)
        .restitution(0.0)
        .collision_groups(environment_groups())
        .build();
    world.insert_collider(ground, None)
}

fn check_input(
    quantity: &'static str,
    x: &[f64],
    expected: usize,
    names: &[String],
) -> Result<(), RapierError> {
    if x.len() != expected {
        return Err(RapierError::WrongLength {
            quantity,
            expected,
            got: x.len(),
        });
    }
    if let Some(k) = x.iter().position(|x| !x.is_finite()) {
        let name = &names[k];
        let quantity = match quantity {
            "tau" => format!("tau{}", &name[1..]),
            _ => name.clone(),
        };
        return Err(RapierError::NonFiniteInput {
            quantity,
            value: x[k],
        });
    }
    Ok(())
}

/// `q[k] (…)`, `v[k] (…)` names for error messages.
fn coordinate_names(model: &Model) -> (Vec<String>, Vec<String>) {
    let mut q = Vec::with_capacity(model.nq);
    let mut v = Vec::with_capacity(model.nv);
    for joint in &model.joints {
        match joint.kind {
            JointKind::FreeFlyer => {
                for (k, what) in ["x", "y", "z", "qx", "qy", "qz", "qw"].iter().enumerate() {
                    q.push(format!("q[{}] (base {what})", joint.idx_q + k));
                }
                for (k, what) in ["vx", "vy", "vz", "wx", "wy", "wz"].iter().enumerate() {
                    v.push(format!("v[{}] (base {what})", joint.idx_v + k));
                }
            }
            _ => {
                q.push(format!("q[{}] (joint '{}')", joint.idx_q, joint.name));
                v.push(format!("v[{}] (joint '{}')", joint.idx_v, joint.name));
            }
        }
    }
    (q, v)
}
