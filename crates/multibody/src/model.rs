//! The immutable kinematic tree: what a URDF fixes, independent of any state.

use crate::joint::JointKind;
use crate::spatial::{Inertia, Se3};
use nalgebra::Vector3;

/// Standard gravity, z up.
pub const GRAVITY: Vector3<f64> = Vector3::new(0.0, 0.0, -9.81);

/// One movable joint and the (merged) body it carries. Joint `i` moves body `i`.
#[derive(Clone, Debug)]
pub struct Joint {
    pub name: String,
    pub kind: JointKind,
    /// Parent body, `None` for a joint attached to the world.
    pub parent: Option<usize>,
    /// Placement of the joint frame in the parent body frame (the URDF `<origin>`,
    /// composed with any fixed joints merged on the way).
    pub placement: Se3,
    pub idx_q: usize,
    pub idx_v: usize,
    /// The URDF `<mimic>` this joint carries; Saffron loads it as an independent joint.
    pub mimic: Option<Mimic>,
    pub limits: JointLimits,
}

impl Joint {
    pub fn nq(&self) -> usize {
        self.kind.nq()
    }

    pub fn nv(&self) -> usize {
        self.kind.nv()
    }
}

/// URDF `<mimic joint multiplier offset>`: `q = multiplier · q_joint + offset` on the robot.
#[derive(Clone, Debug, PartialEq)]
pub struct Mimic {
    pub joint: String,
    pub multiplier: f64,
    pub offset: f64,
}

/// URDF `<limit>`; absent values are 0 for effort/velocity and ±∞ for positions.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JointLimits {
    pub lower: f64,
    pub upper: f64,
    pub effort: f64,
    pub velocity: f64,
}

impl Default for JointLimits {
    fn default() -> Self {
        Self {
            lower: f64::NEG_INFINITY,
            upper: f64::INFINITY,
            effort: 0.0,
            velocity: 0.0,
        }
    }
}

/// A named frame rigidly attached to a body: every URDF link is one.
#[derive(Clone, Debug)]
pub struct Frame {
    pub name: String,
    /// The body carrying the frame, `None` for frames welded to the world.
    pub body: Option<usize>,
    /// Placement of the frame in the body's joint frame (or in the world).
    pub placement: Se3,
}

/// How the URDF's root link is attached to the world.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Root {
    /// Welded to the world.
    Fixed,
    /// Floating base (Pinocchio's `JointModelFreeFlyer`).
    FreeFlyer,
    /// One prismatic joint along a world axis.
    Prismatic(Vector3<f64>),
    /// One revolute joint about a world axis.
    Revolute(Vector3<f64>),
}

impl Root {
    /// Parses a root as written on a command line or in a script: `fixed`, `free-flyer`,
    /// `prismatic-x|y|z`, `revolute-x|y|z`, or `prismatic:X,Y,Z` / `revolute:X,Y,Z` for any
    /// axis. Errors are one line starting with `flag` (the option's name as the user wrote it).
    pub fn parse(text: &str, flag: &str) -> Result<Root, String> {
        let axis_of = |spec: &str| -> Result<Vector3<f64>, String> {
            match spec {
                "x" => Ok(Vector3::x()),
                "y" => Ok(Vector3::y()),
                "z" => Ok(Vector3::z()),
                _ => {
                    let values = spec
                        .split(',')
                        .enumerate()
                        .map(|(i, item)| {
                            let item = item.trim();
                            match item.parse::<f64>() {
                                Ok(v) if v.is_finite() => Ok(v),
                                Ok(_) => {
                                    Err(format!("{flag} axis: entry {i} '{item}' is not finite"))
                                }
                                Err(_) => {
                                    Err(format!("{flag} axis: entry {i} '{item}' is not a number"))
                                }
                            }
                        })
                        .collect::<Result<Vec<f64>, String>>()?;
                    match values.as_slice() {
                        [x, y, z] => Ok(Vector3::new(*x, *y, *z)),
                        _ => Err(format!("{flag}: axis '{spec}' needs three numbers")),
                    }
                }
            }
        };
        match text {
            "fixed" => Ok(Root::Fixed),
            "free-flyer" => Ok(Root::FreeFlyer),
            _ => {
                let axis = |prefix: &str| {
                    text.strip_prefix(&format!("{prefix}-"))
                        .or_else(|| text.strip_prefix(&format!("{prefix}:")))
                };
                if let Some(spec) = axis("prismatic") {
                    Ok(Root::Prismatic(axis_of(spec)?))
                } else if let Some(spec) = axis("revolute") {
                    Ok(Root::Revolute(axis_of(spec)?))
                } else {
                    Err(format!(
                        "{flag}: '{text}' is not one of fixed, free-flyer, prismatic-x|y|z, revolute-x|y|z, prismatic:X,Y,Z, revolute:X,Y,Z"
                    ))
                }
            }
        }
    }
}

/// A multibody model. Joints are ordered depth-first, so `parent < child`.
///
/// The topology (joints, frames, the sizes `nq` and `nv` and the DoF tables derived from them) is
/// read through accessors, so that it cannot fall out of step with the tables built from it.
/// The parameters a user may change in place are public (`name`, `gravity`) or reached through
/// [`Model::inertias_mut`].
#[derive(Clone, Debug)]
pub struct Model {
    pub name: String,
    pub(crate) joints: Vec<Joint>,
    /// Spatial inertia of each body in its joint frame.
    pub(crate) inertias: Vec<Inertia>,
    pub(crate) frames: Vec<Frame>,
    pub(crate) nq: usize,
    pub(crate) nv: usize,
    /// Derived from the joints when the model is built, read through the accessors of the same
    /// name.
    ///
    /// Parent of each degree of freedom in the tree of DoFs (Featherstone's λ for the
    /// sparse factorization of M, *RBDA* §6.5).
    pub(crate) dof_parent: Vec<Option<usize>>,
    /// The strict ancestors of each degree of freedom, nearest first (the non-zero pattern
    /// of its column of `M` above the diagonal).
    pub(crate) dof_ancestors: Vec<Vec<usize>>,
    /// Number of descendants of each degree of freedom: with depth-first ordering they are the
    /// contiguous range `k + 1 ..= k + dof_descendants[k]`.
    pub(crate) dof_descendants: Vec<usize>,
    /// The joint owning each degree of freedom.
    pub(crate) dof_joint: Vec<usize>,
    pub gravity: Vector3<f64>,
}

impl Model {
    /// Builds the derived index tables from joints, inertias and frames.
    pub(crate) fn assemble(
        name: String,
        mut joints: Vec<Joint>,
        inertias: Vec<Inertia>,
        frames: Vec<Frame>,
    ) -> Model {
        let (mut nq, mut nv) = (0, 0);
        let mut dof_parent = Vec::new();
        let mut dof_joint = Vec::new();
        for i in 0..joints.len() {
            joints[i].idx_q = nq;
            joints[i].idx_v = nv;
            let parent_last_dof = joints[i]
                .parent
                .map(|p| joints[p].idx_v + joints[p].nv() - 1);
            for k in 0..joints[i].nv() {
                dof_parent.push(if k == 0 {
                    parent_last_dof
                } else {
                    Some(nv + k - 1)
                });
                dof_joint.push(i);
            }
            nq += joints[i].nq();
            nv += joints[i].nv();
        }
        let dof_ancestors = (0..nv)
            .map(|k| std::iter::successors(dof_parent[k], |&j| dof_parent[j]).collect())
            .collect();
        let mut subtree = vec![1; nv];
        for k in (0..nv).rev() {
            if let Some(p) = dof_parent[k] {
                subtree[p] += subtree[k];
            }
        }
        let dof_descendants = subtree.iter().map(|s| s - 1).collect();
        Model {
            name,
            joints,
            inertias,
            frames,
            nq,
            nv,
            dof_parent,
            dof_ancestors,
            dof_descendants,
            dof_joint,
            gravity: GRAVITY,
        }
    }

    /// Size of the configuration vector `q` (a free flyer takes 7: position and unit quaternion).
    pub fn nq(&self) -> usize {
        self.nq
    }

    /// Size of the velocity vector `v` (a free flyer takes 6: linear and angular, local frame).
    pub fn nv(&self) -> usize {
        self.nv
    }

    /// The joints, depth-first (`parent < child`); joint `i` moves body `i`.
    pub fn joints(&self) -> &[Joint] {
        &self.joints
    }

    /// The operational frames, each fixed to a body or to the world.
    pub fn frames(&self) -> &[Frame] {
        &self.frames
    }

    /// Spatial inertia of each body in its joint frame.
    pub fn inertias(&self) -> &[Inertia] {
        &self.inertias
    }

    /// The bodies' inertias, to change masses in place: no table of the model depends on them.
    pub fn inertias_mut(&mut self) -> &mut [Inertia] {
        &mut self.inertias
    }

    pub fn njoints(&self) -> usize {
        self.joints.len()
    }

    /// Total mass of the moving bodies (bodies welded to the world do not count).
    pub fn total_mass(&self) -> f64 {
        self.inertias.iter().map(|i| i.mass).sum()
    }

    pub fn joint_id(&self, name: &str) -> Option<usize> {
        self.joints.iter().position(|j| j.name == name)
    }

    /// Adds a frame rigidly attached to frame `parent` at `offset` (in `parent`'s axes), e.g. a
    /// sole centre below an ankle link; returns its index. Frames are part of the model: add
    /// them before creating a [`crate::Data`]. A `Data` built before no longer fits the model;
    /// the algorithms refuse it ([`crate::Data::check_shape`]) instead of reading a frame table
    /// that is one entry short.
    ///
    /// # Panics
    /// If `parent` is not below `self.frames.len()`.
    #[track_caller]
    pub fn add_frame(&mut self, name: &str, parent: usize, offset: &Se3) -> usize {
        assert!(
            parent < self.frames.len(),
            "add_frame: parent frame {parent} is out of range, the model has {} frames",
            self.frames.len()
        );
        let parent = &self.frames[parent];
        let frame = Frame {
            name: name.to_string(),
            body: parent.body,
            placement: parent.placement.compose(offset),
        };
        self.frames.push(frame);
        self.frames.len() - 1
    }

    pub fn frame_id(&self, name: &str) -> Option<usize> {
        self.frames.iter().position(|f| f.name == name)
    }

    /// True when the root is a free-flyer (the first joint floats).
    pub fn is_floating(&self) -> bool {
        self.joints
            .first()
            .is_some_and(|j| j.kind == JointKind::FreeFlyer)
    }

    /// The neutral configuration: zeros, identity quaternion for a free-flyer.
    pub fn neutral(&self) -> nalgebra::DVector<f64> {
        let mut q = nalgebra::DVector::zeros(self.nq);
        for j in &self.joints {
            if j.kind == JointKind::FreeFlyer {
                q[j.idx_q + 6] = 1.0;
            }
        }
        q
    }

    /// The parent of degree of freedom `k` in the tree of DoFs (`None` for the first).
    ///
    /// # Panics
    /// If `k ≥ nv`, as for every per-DoF accessor below.
    pub fn dof_parent(&self, k: usize) -> Option<usize> {
        self.dof_parent[k]
    }

    /// The strict ancestors of degree of freedom `k`, nearest first.
    pub fn dof_ancestors(&self, k: usize) -> &[usize] {
        &self.dof_ancestors[k]
    }

    /// The number of descendants of degree of freedom `k`: with depth-first ordering they are
    /// `k + 1 ..= k + dof_descendants(k)`.
    pub fn dof_descendants(&self, k: usize) -> usize {
        self.dof_descendants[k]
    }

    /// The joint that owns degree of freedom `k`.
    pub fn dof_joint(&self, k: usize) -> usize {
        self.dof_joint[k]
    }

    /// The degrees of freedom from `dof` up to the root, `dof` first.
    pub fn dof_support(&self, dof: usize) -> impl Iterator<Item = usize> + '_ {
        std::iter::successors(Some(dof), move |&k| self.dof_parent[k])
    }
}
