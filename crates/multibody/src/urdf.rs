//! URDF → [`Model`] through urdf-rs, with every input checked before it is used. The document
//! is first reduced to the elements the dynamics reads (what urdfdom ignores never fails a
//! load), and joints can be locked at an angle as Pinocchio's `buildReducedModel` does.
//!
//! Joint order follows Pinocchio's URDF parser (which follows urdfdom): depth-first from the
//! root, siblings in byte order of their joint names. Fixed joints are merged into the parent
//! body; their child links stay as frames.

mod checks;
mod lock;
mod sanitize;

pub use lock::glob_matches;

use checks::{check_joint, inertia_warnings};

use crate::error::{LoadWarning, ModelError};
use crate::joint::JointKind;
use crate::model::{Frame, Joint, JointLimits, Mimic, Model, Root};
use crate::spatial::{Inertia, Se3};
use nalgebra::{Matrix3, Unit, Vector3};
use sanitize::SanitizeError;
use std::collections::{BTreeMap, HashMap};
use std::path::{Path, PathBuf};

/// Name Pinocchio gives the joint that attaches the root link to the world.
pub const ROOT_JOINT_NAME: &str = "root_joint";

/// How a URDF is turned into a model.
#[derive(Clone, Debug, PartialEq)]
pub struct LoadOptions {
    pub root: Root,
    /// Refuse inertias that are not those of a physical rigid body instead of loading them
    /// as written with a [`LoadWarning`]: principal moments breaking the triangle inequality,
    /// or a slightly negative principal moment (see [`load_urdf_with`] for the tolerances).
    pub strict_inertia: bool,
    /// Joints to weld (Pinocchio's `buildReducedModel`): names or patterns in which `*`
    /// stands for any run of characters and `?` for one (see [`glob_matches`]). Each pattern
    /// must match at least one revolute, continuous or prismatic joint.
    pub locked_joints: Vec<String>,
    /// The angle (or displacement) each locked joint is welded at; 0 for those not listed.
    pub locked_angles: BTreeMap<String, f64>,
}

impl LoadOptions {
    /// Lenient inertia checks, no locked joint.
    pub fn new(root: Root) -> Self {
        Self {
            root,
            strict_inertia: false,
            locked_joints: Vec::new(),
            locked_angles: BTreeMap::new(),
        }
    }
}

/// Loads a URDF file; any [`LoadWarning`] is printed to stderr, one line per kind.
pub fn load_urdf(path: impl AsRef<Path>, root: Root) -> Result<Model, ModelError> {
    let (model, warnings) = load_urdf_with(path, &LoadOptions::new(root))?;
    print_warnings(&warnings);
    Ok(model)
}

/// Loads a URDF file and returns the model with what it carries that is not physical.
///
/// Inertias (principal moments `λ₀ ≤ λ₁ ≤ λ₂`) are used as written, as Pinocchio does.
/// With `τ = 10⁻⁶ · max(λ₂, 1 kg·m²)`:
/// - `λ₀ < −τ` (not positive semidefinite beyond rounding) is a [`LoadWarning::Indefinite`]:
///   loaded as written, as Pinocchio does, so the mass matrix may not be positive definite;
/// - `−τ ≤ λ₀ < 0` is a [`LoadWarning::NegativeMoment`] (the moment counts as zero);
/// - `λ₀ + λ₁ < λ₂ − (10⁻⁶ · λ₂ + 10⁻¹²)` is a [`LoadWarning::TriangleInequality`];
///
/// and with [`LoadOptions::strict_inertia`] these warnings are errors naming the first link.
/// Elements the dynamics does not read (visuals, collisions, materials, `<gazebo>`,
/// `<transmission>`, namespaced elements) are ignored, as by urdfdom; a document that is not
/// well formed is an error naming the line.
pub fn load_urdf_with(
    path: impl AsRef<Path>,
    options: &LoadOptions,
) -> Result<(Model, Vec<LoadWarning>), ModelError> {
    let path = path.as_ref();
    let text = std::fs::read_to_string(path).map_err(|source| ModelError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    load_urdf_str_with(&text, path, options)
}

/// Loads URDF text; `path` only names the source in messages. Any [`LoadWarning`] is
/// printed to stderr, one line per kind.
pub fn load_urdf_str(text: &str, path: &Path, options: LoadOptions) -> Result<Model, ModelError> {
    let (model, warnings) = load_urdf_str_with(text, path, &options)?;
    print_warnings(&warnings);
    Ok(model)
}

/// [`load_urdf_with`] on URDF text; `path` only names the source in messages.
pub fn load_urdf_str_with(
    text: &str,
    path: &Path,
    options: &LoadOptions,
) -> Result<(Model, Vec<LoadWarning>), ModelError> {
    let robot = read_guarded(text, path)?;
    let warnings = inertia_warnings(&robot, path, options.strict_inertia)?;
    let builder = Builder::new(&robot, path)?;
    let locks = lock::resolve_locks(&robot, path, &options.locked_joints, &options.locked_angles)?;
    Ok((builder.build(options.root, &locks)?, warnings))
}

/// Prints each warning on one line of stderr.
pub fn print_warnings(warnings: &[LoadWarning]) {
    for warning in warnings {
        eprintln!("warning: {warning}");
    }
}

thread_local! {
    static PARSING: std::cell::Cell<bool> = const { std::cell::Cell::new(false) };
}

/// True while this thread is inside urdf-rs. The loader hands urdf-rs only documents it has
/// checked, but the XML layer under urdf-rs panics on some malformed inputs; a program's panic
/// hook can stay silent for those, as they come back as [`ModelError::Parse`].
pub fn is_parsing_urdf() -> bool {
    PARSING.with(|p| p.get())
}

/// The document reduced to what the dynamics reads, then `urdf_rs::read_from_string`, with a
/// panic inside it turned into a parse error.
fn read_guarded(text: &str, path: &Path) -> Result<urdf_rs::Robot, ModelError> {
    read_reduced(text, path, sanitize::Keep::Dynamics)
}

/// The URDF `text` (named `path` in errors) as urdf-rs reads it, reduced to its links, joints,
/// their `<visual>` and `<collision>` geometries and the materials' colours: what a simulator
/// or a viewer reads of it. Elements urdfdom ignores (textures without a filename, `<gazebo>`,
/// `<transmission>`, namespaced ones) never fail it, as with [`load_urdf_with`]; a malformed
/// document is an error naming the line.
pub fn read_urdf_geometry(text: &str, path: &Path) -> Result<urdf_rs::Robot, ModelError> {
    read_reduced(text, path, sanitize::Keep::Geometry)
}

fn read_reduced(
    text: &str,
    path: &Path,
    keep: sanitize::Keep,
) -> Result<urdf_rs::Robot, ModelError> {
    let reduced = sanitize::sanitize(text, keep).map_err(|e| sanitize_error(path, e))?;
    PARSING.with(|p| p.set(true));
    let result = std::panic::catch_unwind(|| urdf_rs::read_from_string(&reduced));
    PARSING.with(|p| p.set(false));
    let message = match result {
        Ok(Ok(robot)) => return Ok(robot),
        Ok(Err(e)) => e.to_string().lines().next().unwrap_or("").to_string(),
        Err(payload) => payload
            .downcast_ref::<&str>()
            .map(|s| s.to_string())
            .or_else(|| payload.downcast_ref::<String>().cloned())
            .unwrap_or_else(|| "the XML parser failed".into()),
    };
    Err(ModelError::Parse {
        path: path.to_path_buf(),
        message,
    })
}

fn sanitize_error(path: &Path, error: SanitizeError) -> ModelError {
    let path = path.to_path_buf();
    match error {
        SanitizeError::Malformed { line, message } => ModelError::Malformed {
            path,
            line,
            message,
        },
        SanitizeError::UnknownJointType { joint, kind } => ModelError::UnsupportedJoint {
            path,
            joint,
            kind,
            why: "is not a URDF joint type",
        },
    }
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
    fn new(robot: &'a urdf_rs::Robot, path: &Path) -> Result<Self, ModelError> {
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

    /// The model, with joint `j` of the URDF welded at `locks[j]` where that is `Some`.
    fn build(&self, root: Root, locks: &[Option<f64>]) -> Result<Model, ModelError> {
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
            // A locked joint is a fixed one whose origin includes the joint transform.
            let (kind, placement) = match (joint_kind(joint), locks[j]) {
                (Some(kind), Some(angle)) => (None, placement.compose(&kind.transform(&[angle]))),
                (kind, _) => (kind, placement),
            };
            let kind = match kind {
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
        unit_axis(axis).ok_or_else(bad)
    }
}

/// The direction of a joint axis: `None` when an entry is not finite or the axis is shorter
/// than 1e-12. An axis whose norm overflows (e.g. `(1e300, 1e300, 0)`) is scaled by its
/// largest entry before it is normalized.
fn unit_axis(axis: Vector3<f64>) -> Option<Unit<Vector3<f64>>> {
    if !axis.iter().all(|x| x.is_finite()) {
        return None;
    }
    let norm = axis.norm();
    if norm.is_finite() {
        return (norm >= 1e-12).then(|| Unit::new_normalize(axis));
    }
    Some(Unit::new_normalize(axis / axis.amax()))
}

fn pose(p: &urdf_rs::Pose) -> Se3 {
    Se3::from_xyz_rpy(p.xyz.0, p.rpy.0)
}

fn joint_kind(joint: &urdf_rs::Joint) -> Option<JointKind> {
    // Checked non-zero and finite by `check_joint`.
    let axis = unit_axis(Vector3::from(joint.axis.xyz.0))?;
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
