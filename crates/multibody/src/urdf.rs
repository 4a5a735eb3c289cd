//! URDF → [`Model`] through urdf-rs, with every input checked before it is used.
//!
//! Joint order follows Pinocchio's URDF parser (which follows urdfdom): depth-first from the
//! root, siblings in byte order of their joint names. Fixed joints are merged into the parent
//! body; their child links stay as frames.

use crate::error::ModelError;
use crate::joint::JointKind;
use crate::model::{Frame, Joint, JointLimits, Mimic, Model, Root};
use crate::spatial::{Inertia, Se3};
use nalgebra::{Matrix3, SymmetricEigen, Unit, Vector3};
use std::collections::HashMap;
use std::path::{Path, PathBuf};

/// Name Pinocchio gives the joint that attaches the root link to the world.
pub const ROOT_JOINT_NAME: &str = "root_joint";

/// How a URDF is turned into a model.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LoadOptions {
    pub root: Root,
    /// Accept inertias that break the triangle inequality of principal moments (some real
    /// URDFs carry such placeholder values on sensor links). Positive semidefiniteness is
    /// always required.
    pub allow_unphysical_inertia: bool,
}

impl LoadOptions {
    pub fn new(root: Root) -> Self {
        Self {
            root,
            allow_unphysical_inertia: false,
        }
    }
}

/// Loads a URDF file with strict checks.
pub fn load_urdf(path: impl AsRef<Path>, root: Root) -> Result<Model, ModelError> {
    load_urdf_with(path, LoadOptions::new(root))
}

/// Loads a URDF file.
pub fn load_urdf_with(path: impl AsRef<Path>, options: LoadOptions) -> Result<Model, ModelError> {
    let path = path.as_ref();
    let text = std::fs::read_to_string(path).map_err(|source| ModelError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    load_urdf_str(&text, path, options)
}

/// Loads URDF text; `path` only names the source in error messages.
pub fn load_urdf_str(text: &str, path: &Path, options: LoadOptions) -> Result<Model, ModelError> {
    let robot = read_guarded(text, path)?;
    Builder::new(&robot, path, options.allow_unphysical_inertia)?.build(options.root)
}

thread_local! {
    static PARSING: std::cell::Cell<bool> = const { std::cell::Cell::new(false) };
}

/// True while this thread is inside urdf-rs. The XML layer under urdf-rs panics on some
/// malformed inputs (found by fuzzing: an element whose namespace prefix is unbound); a
/// program's panic hook can stay silent for those, as they come back as [`ModelError::Parse`].
pub fn is_parsing_urdf() -> bool {
    PARSING.with(|p| p.get())
}

/// `urdf_rs::read_from_string`, with a panic inside it turned into a parse error.
fn read_guarded(text: &str, path: &Path) -> Result<urdf_rs::Robot, ModelError> {
    PARSING.with(|p| p.set(true));
    let result = std::panic::catch_unwind(|| urdf_rs::read_from_string(text));
    PARSING.with(|p| p.set(false));
    match result {
        Ok(parsed) => parsed.map_err(|e| parse_error(text, path, e)),
        Err(payload) => {
            let reason = payload
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| payload.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "the XML parser failed".into());
            Err(ModelError::Parse {
                path: path.to_path_buf(),
                message: reason,
            })
        }
    }
}

fn parse_error(text: &str, path: &Path, err: urdf_rs::UrdfError) -> ModelError {
    const KNOWN: [&str; 7] = [
        "revolute",
        "continuous",
        "prismatic",
        "fixed",
        "floating",
        "planar",
        "spherical",
    ];
    for (joint, kind) in joint_types_in(text) {
        if !KNOWN.contains(&kind.as_str()) {
            return ModelError::UnsupportedJoint {
                path: path.to_path_buf(),
                joint,
                kind,
                why: "is not a URDF joint type",
            };
        }
    }
    let message = err.to_string().lines().next().unwrap_or("").to_string();
    ModelError::Parse {
        path: path.to_path_buf(),
        message,
    }
}

/// `(name, type)` of each `<joint …>` element, found by a plain text scan; only used to name
/// the joint in a parse error that urdf-rs reports without it.
fn joint_types_in(text: &str) -> Vec<(String, String)> {
    let attribute = |tag: &str, key: &str| -> Option<String> {
        let start = tag.find(&format!("{key}=\""))? + key.len() + 2;
        let len = tag[start..].find('"')?;
        Some(tag[start..start + len].to_string())
    };
    text.match_indices("<joint")
        .filter_map(|(i, _)| {
            let tag = &text[i..i + text[i..].find('>')?];
            Some((attribute(tag, "name")?, attribute(tag, "type")?))
        })
        .collect()
}

struct Builder<'a> {
    robot: &'a urdf_rs::Robot,
    path: PathBuf,
    link_index: HashMap<&'a str, usize>,
    /// Joints leaving each link, sorted by name.
    children: Vec<Vec<usize>>,
    root_link: usize,
}

impl<'a> Builder<'a> {
    fn new(
        robot: &'a urdf_rs::Robot,
        path: &Path,
        allow_unphysical_inertia: bool,
    ) -> Result<Self, ModelError> {
        let path = path.to_path_buf();
        if robot.links.is_empty() {
            return Err(ModelError::NoLinks { path });
        }
        let mut link_index = HashMap::new();
        for (i, link) in robot.links.iter().enumerate() {
            if link_index.insert(link.name.as_str(), i).is_some() {
                return Err(ModelError::DuplicateLink {
                    path,
                    name: link.name.clone(),
                });
            }
            check_inertial(&path, link, allow_unphysical_inertia)?;
        }
        let mut joint_names = HashMap::new();
        let mut parent_joint: Vec<Option<usize>> = vec![None; robot.links.len()];
        let mut children = vec![Vec::new(); robot.links.len()];
        for (j, joint) in robot.joints.iter().enumerate() {
            if joint_names.insert(joint.name.as_str(), j).is_some() {
                return Err(ModelError::DuplicateJoint {
                    path,
                    name: joint.name.clone(),
                });
            }
            check_joint(&path, joint)?;
            let find = |link: &str| {
                link_index
                    .get(link)
                    .copied()
                    .ok_or_else(|| ModelError::MissingLink {
                        path: path.clone(),
                        joint: joint.name.clone(),
                        link: link.to_string(),
                    })
            };
            let parent = find(&joint.parent.link)?;
            let child = find(&joint.child.link)?;
            if let Some(first) = parent_joint[child].replace(j) {
                return Err(ModelError::TwoParents {
                    path,
                    link: joint.child.link.clone(),
                    first: robot.joints[first].name.clone(),
                    second: joint.name.clone(),
                });
            }
            children[parent].push(j);
        }
        for list in &mut children {
            list.sort_by(|&a, &b| {
                robot.joints[a]
                    .name
                    .as_bytes()
                    .cmp(robot.joints[b].name.as_bytes())
            });
        }
        let roots: Vec<usize> = (0..robot.links.len())
            .filter(|&l| parent_joint[l].is_none())
            .collect();
        let root_link = match roots.as_slice() {
            [] => {
                return Err(ModelError::Cycle {
                    path,
                    link: robot.links[0].name.clone(),
                })
            }
            [one] => *one,
            many => {
                let names: Vec<&str> = many.iter().map(|&l| robot.links[l].name.as_str()).collect();
                return Err(ModelError::SeveralRoots {
                    path,
                    roots: names.join(", "),
                });
            }
        };
        Ok(Builder {
            robot,
            path,
            link_index,
            children,
            root_link,
        })
    }

    fn build(&self, root: Root) -> Result<Model, ModelError> {
        let root_kind = match root {
            Root::Fixed => None,
            Root::FreeFlyer => Some(JointKind::FreeFlyer),
            Root::Prismatic(axis) => Some(JointKind::Prismatic {
                axis: self.root_axis(axis)?,
            }),
            Root::Revolute(axis) => Some(JointKind::Revolute {
                axis: self.root_axis(axis)?,
            }),
        };
        let mut joints = Vec::new();
        let mut inertias = Vec::new();
        let mut frames = Vec::new();
        let root_body = root_kind.map(|kind| {
            joints.push(Joint {
                name: ROOT_JOINT_NAME.to_string(),
                kind,
                parent: None,
                placement: Se3::identity(),
                idx_q: 0,
                idx_v: 0,
                mimic: None,
                limits: JointLimits::default(),
            });
            inertias.push(link_inertia(&self.robot.links[self.root_link]));
            0
        });
        frames.push(Frame {
            name: self.robot.links[self.root_link].name.clone(),
            body: root_body,
            placement: Se3::identity(),
        });
        // Depth-first, pre-order, with an explicit stack (no recursion on user input).
        let mut stack: Vec<(usize, Option<usize>, Se3)> = Vec::new();
        let mut visited = 1;
        self.push_children(&mut stack, self.root_link, root_body, Se3::identity());
        while let Some((j, body, placement_in_body)) = stack.pop() {
            let joint = &self.robot.joints[j];
            let child = self.link_index[joint.child.link.as_str()];
            visited += 1;
            let placement = placement_in_body.compose(&pose(&joint.origin));
            let kind = match joint_kind(joint) {
                Some(kind) => kind,
                None => {
                    // Fixed joint: merge the child link into the parent body.
                    if let Some(b) = body {
                        let merged = link_inertia(&self.robot.links[child]).transformed(&placement);
                        inertias[b] = inertias[b].merged(&merged);
                    }
                    frames.push(Frame {
                        name: joint.child.link.clone(),
                        body,
                        placement,
                    });
                    self.push_children(&mut stack, child, body, placement);
                    continue;
                }
            };
            let index = joints.len();
            joints.push(Joint {
                name: joint.name.clone(),
                kind,
                parent: body,
                placement,
                idx_q: 0,
                idx_v: 0,
                mimic: joint.mimic.as_ref().map(|m| Mimic {
                    joint: m.joint.clone(),
                    multiplier: m.multiplier.unwrap_or(1.0),
                    offset: m.offset.unwrap_or(0.0),
                }),
                limits: limits(joint),
            });
            inertias.push(link_inertia(&self.robot.links[child]));
            frames.push(Frame {
                name: joint.child.link.clone(),
                body: Some(index),
                placement: Se3::identity(),
            });
            self.push_children(&mut stack, child, Some(index), Se3::identity());
        }
        if visited < self.robot.links.len() {
            let reached: std::collections::HashSet<&str> =
                frames.iter().map(|f| f.name.as_str()).collect();
            let orphan = self
                .robot
                .links
                .iter()
                .find(|l| !reached.contains(l.name.as_str()));
            let link = orphan.map(|l| l.name.clone()).unwrap_or_default();
            return Err(ModelError::Cycle {
                path: self.path.clone(),
                link,
            });
        }
        Ok(Model::assemble(
            self.robot.name.clone(),
            joints,
            inertias,
            frames,
        ))
    }

    fn push_children(
        &self,
        stack: &mut Vec<(usize, Option<usize>, Se3)>,
        link: usize,
        body: Option<usize>,
        placement: Se3,
    ) {
        stack.extend(
            self.children[link]
                .iter()
                .rev()
                .map(|&j| (j, body, placement)),
        );
    }

    fn root_axis(&self, axis: Vector3<f64>) -> Result<Unit<Vector3<f64>>, ModelError> {
        let bad = || ModelError::BadRootAxis {
            path: self.path.clone(),
            axis: axis.into(),
        };
        if !axis.iter().all(|x| x.is_finite()) {
            return Err(bad());
        }
        Unit::try_new(axis, 1e-12).ok_or_else(bad)
    }
}

fn pose(p: &urdf_rs::Pose) -> Se3 {
    Se3::from_xyz_rpy(p.xyz.0, p.rpy.0)
}

fn joint_kind(joint: &urdf_rs::Joint) -> Option<JointKind> {
    // Checked non-zero and finite by `check_joint`.
    let axis = Unit::new_normalize(Vector3::from(joint.axis.xyz.0));
    match joint.joint_type {
        urdf_rs::JointType::Revolute => Some(JointKind::Revolute { axis }),
        urdf_rs::JointType::Continuous => Some(JointKind::Continuous { axis }),
        urdf_rs::JointType::Prismatic => Some(JointKind::Prismatic { axis }),
        _ => None,
    }
}

fn limits(joint: &urdf_rs::Joint) -> JointLimits {
    let l = &joint.limit;
    match joint.joint_type {
        urdf_rs::JointType::Continuous => JointLimits {
            effort: l.effort,
            velocity: l.velocity,
            ..JointLimits::default()
        },
        _ => JointLimits {
            lower: l.lower,
            upper: l.upper,
            effort: l.effort,
            velocity: l.velocity,
        },
    }
}

/// Spatial inertia of a link in the link frame.
fn link_inertia(link: &urdf_rs::Link) -> Inertia {
    let inertial = &link.inertial;
    let frame = pose(&inertial.origin);
    Inertia::new(
        inertial.mass.value,
        Vector3::zeros(),
        inertia_tensor(&inertial.inertia),
    )
    .transformed(&frame)
}

fn inertia_tensor(i: &urdf_rs::Inertia) -> Matrix3<f64> {
    Matrix3::new(
        i.ixx, i.ixy, i.ixz, i.ixy, i.iyy, i.iyz, i.ixz, i.iyz, i.izz,
    )
}

fn all_finite(values: &[f64]) -> bool {
    values.iter().all(|x| x.is_finite())
}

fn check_pose(path: &Path, item: String, p: &urdf_rs::Pose) -> Result<(), ModelError> {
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

/// Mass finite and non-negative; inertia finite, positive semidefinite and satisfying the
/// triangle inequality of principal moments (a physical rigid body) unless allowed otherwise.
fn check_inertial(
    path: &Path,
    link: &urdf_rs::Link,
    allow_unphysical: bool,
) -> Result<(), ModelError> {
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
    let mut moments = SymmetricEigen::new(tensor).eigenvalues;
    moments.as_mut_slice().sort_by(f64::total_cmp);
    let tolerance = 1e-6 * moments.iter().map(|m| m.abs()).fold(0.0, f64::max) + 1e-12;
    if moments[0] < -tolerance {
        return Err(bad(format!(
            "is not positive semidefinite (principal moment {:.6e})",
            moments[0]
        )));
    }
    if !allow_unphysical && moments[0] + moments[1] < moments[2] - tolerance {
        return Err(bad(format!(
            "breaks the triangle inequality (principal moments {:.6e} + {:.6e} < {:.6e}; \
             accept with --allow-unphysical-inertia)",
            moments[0], moments[1], moments[2]
        )));
    }
    Ok(())
}

fn check_joint(path: &Path, joint: &urdf_rs::Joint) -> Result<(), ModelError> {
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
        if Vector3::from(axis).norm() < 1e-12 {
            return Err(ModelError::ZeroAxis {
                path: path.to_path_buf(),
                joint: joint.name.clone(),
            });
        }
    }
    Ok(())
}
