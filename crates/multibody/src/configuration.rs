//! The free-flyer's coordinates in a configuration, in Pinocchio's layout
//! `q = [x, y, z, qx, qy, qz, qw, joints…]`: the one place that spells out where the base
//! quaternion's scalar part sits.

use nalgebra::{Quaternion, UnitQuaternion};

/// The base quaternion `q[3..7]` as written (`[qx, qy, qz, qw]`), not normalized.
#[inline]
pub fn free_flyer_quaternion(q: &[f64]) -> Quaternion<f64> {
    Quaternion::new(q[6], q[3], q[4], q[5])
}

/// The base orientation: [`free_flyer_quaternion`] normalized.
#[inline]
pub fn free_flyer_rotation(q: &[f64]) -> UnitQuaternion<f64> {
    UnitQuaternion::from_quaternion(free_flyer_quaternion(q))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_scalar_part_is_last() {
        let q = [0.1, 0.2, 0.3, 0.0, 0.0, 1.0, 0.0];
        let r = free_flyer_rotation(&q);
        let turned = r * nalgebra::Vector3::x();
        assert!((turned - nalgebra::Vector3::new(-1.0, 0.0, 0.0)).norm() < 1e-15);
        assert_eq!(
            free_flyer_quaternion(&[0.0, 0.0, 0.0, 1.0, 2.0, 3.0, 4.0]).w,
            4.0
        );
    }
}
