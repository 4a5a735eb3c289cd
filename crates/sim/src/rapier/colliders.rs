//! Collision geometry and contact: the robot's contact shapes as rapier colliders (which add no
//! mass), the collision groups that let them touch only the environment, and the ground
//! contact forces read after a step.

use super::convert::{se3_to_pose, to_glam, to_na};
use super::multibody::FrameOffsets;
use super::{ContactShape, RapierError, RapierSim, Shape};
use nalgebra::{Rotation3, Vector3};
use rapier3d_f64::prelude::{
    ColliderBuilder, ColliderHandle, Group, InteractionGroups, InteractionTestMode, MassProperties,
    PhysicsWorld, RigidBodyHandle, SharedShape,
};
use saffron_multibody::spatial::Se3;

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

/// A Model body that carries contact shapes, and their colliders.
#[derive(Clone, Debug)]
pub(super) struct ContactBody {
    body: usize,
    colliders: Vec<ColliderHandle>,
}

const ROBOT_GROUP: Group = Group::GROUP_1;
const ENVIRONMENT_GROUP: Group = Group::GROUP_2;

fn robot_groups() -> InteractionGroups {
    InteractionGroups::new(ROBOT_GROUP, ENVIRONMENT_GROUP, InteractionTestMode::And)
}

pub(super) fn environment_groups() -> InteractionGroups {
    InteractionGroups::new(ENVIRONMENT_GROUP, ROBOT_GROUP, InteractionTestMode::And)
}

/// Refuses a contact shape on a body the model does not have, an invalid shape, or a
/// non-finite placement.
pub(super) fn check_contact_shapes(shapes: &[ContactShape], nb: usize) -> Result<(), RapierError> {
    for (index, shape) in shapes.iter().enumerate() {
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
    Ok(())
}

/// Inserts a collider for each contact shape: on its body (see [`massless_collider`]), or fixed
/// in the world for a shape welded to it. Returns the bodies that carry shapes, in order of
/// first appearance.
///
/// # Errors
/// A convex hull of coplanar points.
pub(super) fn insert_contact_shapes(
    world: &mut PhysicsWorld,
    shapes: &[ContactShape],
    friction: f64,
    bodies: &[RigidBodyHandle],
    offsets: &FrameOffsets,
) -> Result<Vec<ContactBody>, RapierError> {
    let mut contact_bodies: Vec<ContactBody> = Vec::new();
    for (index, shape) in shapes.iter().enumerate() {
        let (rapier_shape, in_shape) =
            rapier_shape(&shape.shape).ok_or_else(|| RapierError::BadContactShape {
                index,
                why: "its points have no convex hull (all in a plane)".into(),
            })?;
        let collider = |shape: SharedShape| {
            ColliderBuilder::new(shape)
                .friction(friction)
                .restitution(0.0)
                .collision_groups(robot_groups())
        };
        match shape.body {
            Some(b) => {
                let local = offsets
                    .offset(b)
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
    Ok(contact_bodies)
}

/// No contact yet, for each contact body.
pub(super) fn no_contacts(contact_bodies: &[ContactBody]) -> Vec<BodyContact> {
    contact_bodies
        .iter()
        .map(|c| BodyContact {
            body: c.body,
            in_contact: false,
            normal_force: Vector3::zeros(),
        })
        .collect()
}

impl RapierSim {
    /// Contact of each contact body with the current ground during the last step, one entry per
    /// distinct body of [`RapierOptions::contact_shapes`](super::RapierOptions::contact_shapes)
    /// in order of first appearance.
    pub fn contacts(&self) -> &[BodyContact] {
        &self.contacts
    }

    pub(super) fn read_contacts(&mut self) {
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

/// A collider that adds exactly nothing to its body's mass properties, its shape placed at
/// `local` in the body's rapier frame.
///
/// Rapier sums a body's collider mass properties with its own (`additional`) ones, and any
/// collider that is not exactly `MassProperties::zero()` in the body frame — a zero-density
/// shape off the body's origin has a centre of mass there — sends the sum through
/// `MassProperties::with_inertia_matrix`, whose eigen-decomposition corrupts small tensors
/// (54 % of the largest entry on the G1 with every link's shapes; see [`mass_properties`](super::mass_properties)). So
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
