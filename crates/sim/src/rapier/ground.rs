//! The ground: a half-space at height 0 that can break away, replaced in the same step by a
//! lower one at `−drop` ([`GroundSpec`](super::GroundSpec)).

use super::colliders::environment_groups;
use super::RapierSim;
use rapier3d_f64::prelude::{ColliderBuilder, ColliderHandle, PhysicsWorld, SharedShape};

impl RapierSim {
    /// True once the ground has broken away.
    pub fn ground_broken(&self) -> bool {
        self.ground_broken
    }

    /// Height of the current ground surface, `None` without a ground.
    pub fn ground_height(&self) -> Option<f64> {
        self.ground_spec
            .map(|g| if self.ground_broken { -g.drop } else { 0.0 })
    }

    /// Replaces the ground by the lower one at the first step starting at or after its break time.
    pub(super) fn maybe_break_ground(&mut self) {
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
}

/// Inserts a ground half-space with its surface at `height`.
pub(super) fn insert_ground(
    world: &mut PhysicsWorld,
    height: f64,
    friction: f64,
) -> ColliderHandle {
    let ground = ColliderBuilder::new(SharedShape::halfspace(rapier3d_f64::math::Vector::Z))
        .translation(rapier3d_f64::math::Vector::new(0.0, 0.0, height))
        .friction(friction)
        .restitution(0.0)
        .collision_groups(environment_groups())
        .build();
    world.insert_collider(ground, None)
}
