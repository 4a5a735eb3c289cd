//! Locked joints: which URDF joints [`super::LoadOptions::locked_joints`] welds, and at what
//! angle (Pinocchio's `buildReducedModel`).

use crate::error::ModelError;
use std::collections::BTreeMap;
use std::path::Path;

/// Whether `name` matches `pattern`, where `*` stands for any run of characters (also none)
/// and `?` for exactly one; every other character stands for itself.
pub fn glob_matches(pattern: &str, name: &str) -> bool {
    let pattern: Vec<char> = pattern.chars().collect();
    let name: Vec<char> = name.chars().collect();
    let (mut p, mut n) = (0, 0);
    // The last `*` seen and the name position it is currently taken to end at.
    let mut star: Option<(usize, usize)> = None;
    while n < name.len() {
        if p < pattern.len() && (pattern[p] == '?' || pattern[p] == name[n]) {
            p += 1;
            n += 1;
        } else if p < pattern.len() && pattern[p] == '*' {
            star = Some((p, n));
            p += 1;
        } else if let Some((star_p, star_n)) = star {
            // Let the `*` swallow one more character and retry from there.
            star = Some((star_p, star_n + 1));
            p = star_p + 1;
            n = star_n + 1;
        } else {
            return false;
        }
    }
    pattern[p..].iter().all(|&c| c == '*')
}

fn is_movable(joint: &urdf_rs::Joint) -> bool {
    matches!(
        joint.joint_type,
        urdf_rs::JointType::Revolute
            | urdf_rs::JointType::Continuous
            | urdf_rs::JointType::Prismatic
    )
}

/// For each joint of `robot`, the angle (or displacement) it is locked at, `None` when free.
/// Every pattern must match a movable joint, every angle must be finite and name a locked
/// joint; locked joints without an angle are locked at 0.
pub(crate) fn resolve_locks(
    robot: &urdf_rs::Robot,
    path: &Path,
    patterns: &[String],
    angles: &BTreeMap<String, f64>,
) -> Result<Vec<Option<f64>>, ModelError> {
    let mut locked = vec![false; robot.joints.len()];
    for pattern in patterns {
        let mut matched = false;
        for (j, joint) in robot.joints.iter().enumerate() {
            if is_movable(joint) && glob_matches(pattern, &joint.name) {
                locked[j] = true;
                matched = true;
            }
        }
        if !matched {
            return Err(ModelError::LockMatchesNothing {
                path: path.to_path_buf(),
                pattern: pattern.clone(),
            });
        }
    }
    for (joint, &angle) in angles {
        let index = robot.joints.iter().position(|j| &j.name == joint);
        if !index.is_some_and(|j| locked[j]) {
            return Err(ModelError::LockAngleUnused {
                path: path.to_path_buf(),
                joint: joint.clone(),
            });
        }
        if !angle.is_finite() {
            return Err(ModelError::BadLockAngle {
                path: path.to_path_buf(),
                joint: joint.clone(),
                angle,
            });
        }
    }
    Ok(robot
        .joints
        .iter()
        .zip(locked)
        .map(|(joint, locked)| locked.then(|| angles.get(&joint.name).copied().unwrap_or(0.0)))
        .collect())
}

#[cfg(test)]
mod tests {
    use super::glob_matches;

    #[test]
    fn literal_patterns_match_only_themselves() {
        assert!(glob_matches("elbow", "elbow"));
        assert!(!glob_matches("elbow", "elbow2"));
        assert!(!glob_matches("elbow", "elbo"));
        assert!(glob_matches("", ""));
        assert!(!glob_matches("", "a"));
    }

    #[test]
    fn star_matches_any_run_including_none() {
        assert!(glob_matches("*finger*", "l_finger_1"));
        assert!(glob_matches("*finger*", "finger"));
        assert!(!glob_matches("*finger*", "l_fingr_1"));
        assert!(glob_matches("l_*_joint", "l_hip_pitch_joint"));
        assert!(!glob_matches("l_*_joint", "r_hip_pitch_joint"));
        assert!(glob_matches("*", ""));
        // Backtracking: the first `_j` is not the one that ends the name.
        assert!(glob_matches("*_joint", "a_joint_b_joint"));
        assert!(!glob_matches("*_joint", "a_joint_b"));
    }

    #[test]
    fn question_mark_matches_exactly_one_character() {
        assert!(glob_matches("j?", "j1"));
        assert!(!glob_matches("j?", "j"));
        assert!(!glob_matches("j?", "j12"));
        assert!(glob_matches("?*", "x"));
        assert!(glob_matches("wrist_?_é", "wrist_1_é"));
    }
}
