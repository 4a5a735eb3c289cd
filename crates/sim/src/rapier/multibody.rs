//! Rapier's multibody of a [`Model`]: one rigid body per Model body with its mass properties,
//! one multibody joint per 1-DoF Model joint, and the map from Saffron's joints to rapier's
//! links and generalized coordinates (see the module docs of [`super`]: *Mapping* and *The
//! floating root*).

use super::convert::{quat_to_glam, se3_to_pose, to_glam};
use super::{MassFactorization, RapierError};
use nalgebra::{Matrix3, Rotation3, Unit, UnitQuaternion, Vector3};
use rapier3d_f64::prelude::{
    GenericJointBuilder, JointAxesMask, MassProperties, Multibody, MultibodyIndex,
    MultibodyJointSet, PhysicsWorld, RigidBodyBuilder, RigidBodyHandle,
};
use saffron_multibody::spatial::Se3;
use saffron_multibody::{JointKind, Model};

/// How the Model's bodies move in rapier.
#[derive(Clone, Copy, Debug)]
pub(super) enum Articulation {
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
pub(super) struct LinkDof {
    /// Model joint (= child body) index.
    pub(super) joint: usize,
    /// Index of the multibody link.
    pub(super) link: usize,
    /// Rapier generalized velocity index.
    pub(super) gen: usize,
    /// Saffron q and v indices.
    pub(super) iq: usize,
    pub(super) iv: usize,
    /// Index in rapier's 6-vector of joint coordinates (0: linear x, 3: angular x).
    pub(super) coord: usize,
    /// Joint axis in the child body frame.
    pub(super) axis: Vector3<f64>,
    pub(super) prismatic: bool,
    /// Model parent body, `None` for the world.
    pub(super) parent: Option<usize>,
}

/// Where each body's rapier frame sits in its Saffron frame (`C_i`): at the centre of mass for a
/// floating root, on the Saffron frame for every other body.
#[derive(Clone, Copy, Debug)]
pub(super) struct FrameOffsets {
    /// The floating root's centre of mass in its Saffron frame; `None` without a floating root.
    root_com: Option<Vector3<f64>>,
}

impl FrameOffsets {
    /// The offsets of `model`'s bodies.
    pub(super) fn of(model: &Model) -> Self {
        FrameOffsets {
            root_com: model.is_floating().then(|| model.inertias()[0].lever),
        }
    }

    /// `C_i` of body `i`.
    pub(super) fn offset(&self, i: usize) -> Se3 {
        match self.root_com {
            Some(c) if i == 0 => translation(c),
            _ => Se3::identity(),
        }
    }

    /// The floating root's centre of mass in its Saffron frame, zero without a floating root.
    pub(super) fn root_com(&self) -> Vector3<f64> {
        self.root_com.unwrap_or_else(Vector3::zeros)
    }
}

/// What [`build`] put into the world for a Model.
pub(super) struct Articulated {
    /// Rapier rigid body of each Model body.
    pub(super) bodies: Vec<RigidBodyHandle>,
    /// Local centre of mass of each body in its rapier frame (zero for a floating root).
    pub(super) local_com: Vec<Vector3<f64>>,
    /// Centre of mass of the floating root in its Saffron frame (zero without one).
    pub(super) root_com: Vector3<f64>,
    pub(super) articulation: Articulation,
    /// The 1-DoF joints, in Model order (empty unless the model is a rapier multibody).
    pub(super) dofs: Vec<LinkDof>,
}

/// Inserts the bodies and joints of `model` into `world`, at the neutral configuration.
///
/// # Errors
/// Rapier refuses a joint, or the multibody does not have the model's number of DoFs.
pub(super) fn build(
    world: &mut PhysicsWorld,
    model: &Model,
    offsets: &FrameOffsets,
    factorization: MassFactorization,
) -> Result<Articulated, RapierError> {
    let (bodies, local_com) = insert_bodies(world, model, offsets);
    insert_joints(world, model, &bodies, offsets)?;
    let articulation = articulation(world, model, &bodies);
    let dofs = match articulation {
        Articulation::Multibody { index, .. } => {
            let dofs = settle_multibody(world, model, &bodies, index)?;
            multibody_mut(&mut world.multibody_joints, index)
                .set_tree_factorization(factorization == MassFactorization::Tree);
            dofs
        }
        _ => Vec::new(),
    };
    Ok(Articulated {
        bodies,
        local_com,
        root_com: offsets.root_com(),
        articulation,
        dofs,
    })
}

/// One dynamic rigid body per Model body, placed at the neutral configuration (`X_J(0) = I`
/// for 1-DoF joints), carrying the body's mass properties; with each body's centre of mass in
/// its rapier frame.
fn insert_bodies(
    world: &mut PhysicsWorld,
    model: &Model,
    offsets: &FrameOffsets,
) -> (Vec<RigidBodyHandle>, Vec<Vector3<f64>>) {
    let nb = model.njoints();
    let mut saffron_pose: Vec<Se3> = Vec::with_capacity(nb);
    let mut bodies = Vec::with_capacity(nb);
    let mut local_com = Vec::with_capacity(nb);
    for (i, joint) in model.joints().iter().enumerate() {
        let parent_pose = joint.parent.map_or(Se3::identity(), |p| saffron_pose[p]);
        let pose = parent_pose.compose(&joint.placement);
        saffron_pose.push(pose);
        let inertia = &model.inertias()[i];
        let com = offsets.offset(i).inverse().act_point(&inertia.lever);
        let mprops = mass_properties(inertia.mass, &com, &inertia.rotational);
        let rb = RigidBodyBuilder::dynamic()
            .pose(se3_to_pose(&pose.compose(&offsets.offset(i))))
            .additional_mass_properties(mprops)
            .can_sleep(false)
            .build();
        bodies.push(world.insert_body(rb));
        local_com.push(com);
    }
    (bodies, local_com)
}

/// The multibody joints, in Model order (multibody links follow the depth-first joint order),
/// after the fixed world body if any 1-DoF joint hangs from the world.
fn insert_joints(
    world: &mut PhysicsWorld,
    model: &Model,
    bodies: &[RigidBodyHandle],
    offsets: &FrameOffsets,
) -> Result<(), RapierError> {
    // The fixed world body, if anything hangs from it.
    let needs_world_body = model
        .joints()
        .iter()
        .any(|j| j.parent.is_none() && j.kind != JointKind::FreeFlyer);
    let world_body = needs_world_body.then(|| world.insert_body(RigidBodyBuilder::fixed()));

    // Multibody joints, in Model order: link k+… follow the depth-first joint order.
    for (i, joint) in model.joints().iter().enumerate() {
        let (axis, locked) = match joint.kind {
            JointKind::FreeFlyer => continue,
            JointKind::Revolute { axis } | JointKind::Continuous { axis } => {
                (axis, JointAxesMask::LOCKED_REVOLUTE_AXES)
            }
            JointKind::Prismatic { axis } => (axis, JointAxesMask::LOCKED_PRISMATIC_AXES),
        };
        let a = Se3::new(axis_frame(&axis), Vector3::zeros());
        let (parent_handle, parent_offset) = match joint.parent {
            Some(p) => (bodies[p], offsets.offset(p)),
            None => (world_body.expect("created above"), Se3::identity()),
        };
        let frame1 = parent_offset
            .inverse()
            .compose(&joint.placement)
            .compose(&a);
        let frame2 = offsets.offset(i).inverse().compose(&a);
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
    Ok(())
}

/// How the bodies move: not at all, as one free rigid body, or as a rapier multibody.
fn articulation(world: &PhysicsWorld, model: &Model, bodies: &[RigidBodyHandle]) -> Articulation {
    let one_dof_joints = model
        .joints()
        .iter()
        .filter(|j| j.kind != JointKind::FreeFlyer)
        .count();
    if bodies.is_empty() {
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
        Articulation::Multibody {
            index,
            root_free: model.is_floating(),
        }
    }
}

/// Settles the multibody's root type (a fixed root drops the six DoFs rapier gives every new
/// root), zeroes rapier's default damping (0.1 on every angular DoF, the root's included) and
/// its self-contacts, and maps each 1-DoF joint to its link and generalized coordinate.
fn settle_multibody(
    world: &mut PhysicsWorld,
    model: &Model,
    bodies: &[RigidBodyHandle],
    index: MultibodyIndex,
) -> Result<Vec<LinkDof>, RapierError> {
    let mut dofs = Vec::new();
    let link_ids: Vec<usize> = bodies
        .iter()
        .map(|&h| world.multibody_joints.rigid_body_link(h).map(|l| l.id))
        .collect::<Option<_>>()
        .expect("every body joined the multibody");
    let mb = multibody_mut(&mut world.multibody_joints, index);
    mb.forward_kinematics(&world.bodies, true);
    mb.damping_mut().fill(0.0);
    mb.set_self_contacts_enabled(false);
    if mb.ndofs() != model.nv() {
        return Err(RapierError::UnsupportedModel {
            joint: model.name.clone(),
            why: "gave a rapier multibody with a different number of DoFs",
        });
    }
    for (i, joint) in model.joints().iter().enumerate() {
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
    Ok(dofs)
}

/// The multibody at `index` of an [`Articulation::Multibody`] (which exists by construction).
pub(super) fn multibody(joints: &MultibodyJointSet, index: MultibodyIndex) -> &Multibody {
    joints.get_multibody(index).expect("multibody exists")
}

/// [`multibody`], mutable.
pub(super) fn multibody_mut(
    joints: &mut MultibodyJointSet,
    index: MultibodyIndex,
) -> &mut Multibody {
    joints.get_multibody_mut(index).expect("multibody exists")
}

/// Rapier computes a body's mass properties (colliders + the additional ones) at the next step's
/// user-change pass: this does it now, so that the state set at construction and any query
/// before the first step see the masses.
pub(super) fn compute_mass_properties(world: &mut PhysicsWorld, bodies: &[RigidBodyHandle]) {
    for &h in bodies {
        let rb = &mut world.bodies[h];
        rb.recompute_mass_properties_from_colliders(&world.colliders);
    }
}

/// A rotation `A` with `A x̂ = axis`.
fn axis_frame(axis: &Unit<Vector3<f64>>) -> Matrix3<f64> {
    Rotation3::rotation_between(&Vector3::x(), axis)
        .unwrap_or_else(|| Rotation3::from_axis_angle(&Vector3::z_axis(), std::f64::consts::PI))
        .into_inner()
}

pub(super) fn translation(t: Vector3<f64>) -> Se3 {
    Se3::new(Matrix3::identity(), t)
}

pub(super) fn check_model(model: &Model) -> Result<(), RapierError> {
    for (i, joint) in model.joints().iter().enumerate() {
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
        let inertia = &model.inertias()[i];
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
