//! Typed errors of model loading and state checking. Each message names the file and the
//! offending link or joint, on one line.

use std::fmt;
use std::path::PathBuf;
use thiserror::Error;

/// Why a URDF could not become a [`crate::Model`].
#[derive(Debug, Error)]
pub enum ModelError {
    #[error("{path}: cannot read file: {source}")]
    Io {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("{path}: not a valid URDF: {message}")]
    Parse { path: PathBuf, message: String },
    #[error("{path}:{line}: not a valid URDF: {message}")]
    Malformed {
        path: PathBuf,
        line: usize,
        message: String,
    },
    #[error("{path}: the robot has no links")]
    NoLinks { path: PathBuf },
    #[error("{path}: several root links (links without a parent joint): {roots}")]
    SeveralRoots { path: PathBuf, roots: String },
    #[error("{path}: the joints form a cycle through link '{link}'")]
    Cycle { path: PathBuf, link: String },
    #[error("{path}: link '{link}' is the child of two joints, '{first}' and '{second}'")]
    TwoParents {
        path: PathBuf,
        link: String,
        first: String,
        second: String,
    },
    #[error("{path}: joint '{joint}' names link '{link}', which does not exist")]
    MissingLink {
        path: PathBuf,
        joint: String,
        link: String,
    },
    #[error("{path}: duplicate link name '{name}'")]
    DuplicateLink { path: PathBuf, name: String },
    #[error("{path}: duplicate joint name '{name}'")]
    DuplicateJoint { path: PathBuf, name: String },
    #[error("{path}: link '{link}': mass {mass} must be finite and non-negative")]
    BadMass {
        path: PathBuf,
        link: String,
        mass: f64,
    },
    #[error("{path}: link '{link}': inertia {reason}")]
    BadInertia {
        path: PathBuf,
        link: String,
        reason: String,
    },
    #[error("{path}: {item}: {what} is not finite")]
    NonFinite {
        path: PathBuf,
        item: String,
        what: &'static str,
    },
    #[error("{path}: joint '{joint}': axis is zero")]
    ZeroAxis { path: PathBuf, joint: String },
    #[error("{path}: joint '{joint}': type '{kind}' {why}")]
    UnsupportedJoint {
        path: PathBuf,
        joint: String,
        kind: String,
        why: &'static str,
    },
    #[error("{path}: root axis {axis:?} must be finite and non-zero")]
    BadRootAxis { path: PathBuf, axis: [f64; 3] },
    #[error("{path}: locked joint pattern '{pattern}' matches no movable joint")]
    LockMatchesNothing { path: PathBuf, pattern: String },
    #[error("{path}: lock angle given for joint '{joint}', which is not locked")]
    LockAngleUnused { path: PathBuf, joint: String },
    #[error("{path}: joint '{joint}': lock angle {angle} is not finite")]
    BadLockAngle {
        path: PathBuf,
        joint: String,
        angle: f64,
    },
}

/// Something a URDF carries that Saffron loads as written although it is not physical.
/// Each warning covers every link of its kind, so it prints as one line.
#[derive(Clone, Debug, Error, PartialEq)]
pub enum LoadWarning {
    #[error(
        "{path}: inertia breaks the triangle inequality of principal moments \
         (loaded as written) on {} link(s): {}",
        links.len(),
        links.join(", ")
    )]
    TriangleInequality { path: PathBuf, links: Vec<String> },
    #[error(
        "{path}: inertia has a negative principal moment within rounding \
         (loaded as written) on {} link(s): {}",
        links.len(),
        links.join(", ")
    )]
    NegativeMoment { path: PathBuf, links: Vec<String> },
    #[error(
        "{path}: inertia is not positive semidefinite beyond rounding (loaded as written, as \
         Pinocchio does; the mass matrix may not be positive definite) on {} link(s): {}",
        links.len(),
        links.join(", ")
    )]
    Indefinite { path: PathBuf, links: Vec<String> },
}

impl LoadWarning {
    /// The links the warning is about.
    pub fn links(&self) -> &[String] {
        match self {
            LoadWarning::TriangleInequality { links, .. }
            | LoadWarning::NegativeMoment { links, .. }
            | LoadWarning::Indefinite { links, .. } => links,
        }
    }
}

/// Why a state vector does not fit a model.
#[derive(Debug, Error, PartialEq)]
pub enum StateError {
    #[error("{name} has {got} entries, the model needs {expected}")]
    WrongLength {
        name: &'static str,
        got: usize,
        expected: usize,
    },
    #[error("{name}[{index}] is not finite")]
    NonFinite { name: &'static str, index: usize },
    #[error("{name}: quaternion of joint '{joint}' has norm {norm}, expected 1")]
    NotUnitQuaternion {
        name: &'static str,
        joint: String,
        norm: f64,
    },
}

/// The name [`ShapeMismatch::what`] gives the number of frames.
pub(crate) const FRAMES: &str = "frames.len()";

/// A [`crate::Data`] used with a model of other sizes than the one it was built for (another
/// model, or the same one after [`crate::Model::add_frame`]).
#[derive(Clone, Copy, Debug, Error, PartialEq, Eq)]
pub struct ShapeMismatch {
    /// The size that differs: `nv`, `nq`, `njoints` or `frames.len()`.
    pub what: &'static str,
    /// Its value in the model the `Data` was built for.
    pub data: usize,
    /// Its value in the model it is used with.
    pub model: usize,
}

impl fmt::Display for ShapeMismatch {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let ShapeMismatch { what, data, model } = self;
        write!(
            f,
            "data was built for a model with {what} = {data}, this model has {what} = {model} \
             (build it with Data::new(&model)"
        )?;
        if *what == FRAMES {
            write!(f, " after the last add_frame")?;
        }
        write!(f, ")")
    }
}
