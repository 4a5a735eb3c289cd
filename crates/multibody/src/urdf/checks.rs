//! The loader's checks of a URDF's values: finite poses, physical inertias (with the
//! warnings for the ones it repairs), joint axes and limits.

use super::{inertia_tensor, unit_axis};
use crate::error::{LoadWarning, ModelError};
use nalgebra::{SymmetricEigen, Vector3};
use std::path::Path;

pub(super) fn all_finite(values: &[f64]) -> bool {
    values.iter().all(|x| x.is_finite())
}

pub(super) fn check_pose(path: &Path, item: String, p: &urdf_rs::Pose) -> Result<(), ModelError> {
    let non_finite = |what| {
        Err(ModelError::NonFinite {
            path: path.to_path_buf(),
            item: item.clone(),
            what,
        })
    };
    if !all_finite(&p.xyz.0) {
        return non_finite("origin xyz");
    }
    if !all_finite(&p.rpy.0) {
        return non_finite("origin rpy");
    }
    Ok(())
}

/// How a link's inertia departs from a physical rigid body's, within what is loaded.
#[derive(Clone, Copy, PartialEq)]
pub(super) enum InertiaIssue {
    Indefinite,
    NegativeMoment,
    TriangleInequality,
}

/// The warnings for the links' inertias (see [`load_urdf_with`] for the rule), or with
/// `strict` the error naming the first link that has one; errors for what is never loaded.
pub(super) fn inertia_warnings(
    robot: &urdf_rs::Robot,
    path: &Path,
    strict: bool,
) -> Result<Vec<LoadWarning>, ModelError> {
    let mut indefinite = Vec::new();
    let mut negative = Vec::new();
    let mut triangle = Vec::new();
    for link in &robot.links {
        match check_inertial(path, link, strict)? {
            Some(InertiaIssue::Indefinite) => indefinite.push(link.name.clone()),
            Some(InertiaIssue::NegativeMoment) => negative.push(link.name.clone()),
            Some(InertiaIssue::TriangleInequality) => triangle.push(link.name.clone()),
            None => {}
        }
    }
    let path = path.to_path_buf();
    let mut warnings = Vec::new();
    if !indefinite.is_empty() {
        warnings.push(LoadWarning::Indefinite {
            path: path.clone(),
            links: indefinite,
        });
    }
    if !negative.is_empty() {
        warnings.push(LoadWarning::NegativeMoment {
            path: path.clone(),
            links: negative,
        });
    }
    if !triangle.is_empty() {
        warnings.push(LoadWarning::TriangleInequality {
            path,
            links: triangle,
        });
    }
    Ok(warnings)
}

/// Mass finite and non-negative, inertia finite and positive semidefinite within rounding;
/// returns what is loaded with a warning, or with `strict` refuses it.
pub(super) fn check_inertial(
    path: &Path,
    link: &urdf_rs::Link,
    strict: bool,
) -> Result<Option<InertiaIssue>, ModelError> {
    let inertial = &link.inertial;
    let mass = inertial.mass.value;
    if !mass.is_finite() || mass < 0.0 {
        return Err(ModelError::BadMass {
            path: path.to_path_buf(),
            link: link.name.clone(),
            mass,
        });
    }
    check_pose(
        path,
        format!("link '{}' inertial", link.name),
        &inertial.origin,
    )?;
    let tensor = inertia_tensor(&inertial.inertia);
    let bad = |reason: String| ModelError::BadInertia {
        path: path.to_path_buf(),
        link: link.name.clone(),
        reason,
    };
    if !tensor.iter().all(|x| x.is_finite()) {
        return Err(bad("has a non-finite entry".into()));
    }
    let mut m = SymmetricEigen::new(tensor).eigenvalues;
    m.as_mut_slice().sort_by(f64::total_cmp);
    let rounding = 1e-6 * m[2].max(1.0);
    let (issue, reason) = if m[0] < -rounding {
        let reason = format!(
            "is not positive semidefinite (principal moment {:.6e}, tolerance {rounding:.1e})",
            m[0]
        );
        (InertiaIssue::Indefinite, reason)
    } else if m[0] < 0.0 {
        let reason = format!("has a negative principal moment {:.6e}", m[0]);
        (InertiaIssue::NegativeMoment, reason)
    } else if m[0] + m[1] < m[2] - (1e-6 * m[2] + 1e-12) {
        let reason = format!(
            "breaks the triangle inequality (principal moments {:.6e} + {:.6e} < {:.6e})",
            m[0], m[1], m[2]
        );
        (InertiaIssue::TriangleInequality, reason)
    } else {
        return Ok(None);
    };
    if strict {
        return Err(bad(format!("{reason}; refused by strict inertia checks")));
    }
    Ok(Some(issue))
}

pub(super) fn check_joint(path: &Path, joint: &urdf_rs::Joint) -> Result<(), ModelError> {
    let unsupported = |why| ModelError::UnsupportedJoint {
        path: path.to_path_buf(),
        joint: joint.name.clone(),
        kind: format!("{:?}", joint.joint_type).to_lowercase(),
        why,
    };
    match joint.joint_type {
        urdf_rs::JointType::Floating => {
            return Err(unsupported(
                "is only supported at the root (load with --root free-flyer)",
            ))
        }
        urdf_rs::JointType::Planar | urdf_rs::JointType::Spherical => {
            return Err(unsupported("is not supported"))
        }
        _ => {}
    }
    check_pose(path, format!("joint '{}'", joint.name), &joint.origin)?;
    if joint.joint_type != urdf_rs::JointType::Fixed {
        let axis = joint.axis.xyz.0;
        if !all_finite(&axis) {
            return Err(ModelError::NonFinite {
                path: path.to_path_buf(),
                item: format!("joint '{}'", joint.name),
                what: "axis",
            });
        }
        if unit_axis(Vector3::from(axis)).is_none() {
            return Err(ModelError::ZeroAxis {
                path: path.to_path_buf(),
                joint: joint.name.clone(),
            });
        }
    }
    Ok(())
}
