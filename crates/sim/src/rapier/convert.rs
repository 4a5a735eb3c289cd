//! Conversions between Saffron's nalgebra types and rapier's glam types.

use nalgebra::{Matrix3, Quaternion, UnitQuaternion, Vector3};
use rapier3d_f64::math::{Pose, Rotation, Vector};
use saffron_multibody::spatial::Se3;

#[inline]
pub(crate) fn to_glam(v: &Vector3<f64>) -> Vector {
    Vector::new(v.x, v.y, v.z)
}

#[inline]
pub(crate) fn to_na(v: Vector) -> Vector3<f64> {
    Vector3::new(v.x, v.y, v.z)
}

/// `(x, y, z, w)` unit quaternion of a rotation matrix.
pub(crate) fn rotation_to_glam(r: &Matrix3<f64>) -> Rotation {
    let q = UnitQuaternion::from_matrix(r);
    quat_to_glam(&q)
}

#[inline]
pub(crate) fn quat_to_glam(q: &UnitQuaternion<f64>) -> Rotation {
    let c = q.as_ref().coords; // (x, y, z, w)
    Rotation::from_xyzw(c.x, c.y, c.z, c.w)
}

#[inline]
pub(crate) fn quat_to_na(r: Rotation) -> UnitQuaternion<f64> {
    UnitQuaternion::new_normalize(Quaternion::new(r.w, r.x, r.y, r.z))
}

pub(crate) fn se3_to_pose(x: &Se3) -> Pose {
    Pose::from_parts(to_glam(&x.translation), rotation_to_glam(&x.rotation))
}

pub(crate) fn pose_to_se3(p: &Pose) -> Se3 {
    Se3::from_quaternion(&quat_to_na(p.rotation), to_na(p.translation))
}
