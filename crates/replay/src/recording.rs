//! The recording of a run: what a replay draws, frame by frame, at the display rate.

use crate::base64;
use nalgebra::{Matrix3, Rotation3, UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};

/// The `format` field of every recording.
pub const FORMAT: &str = "saffron-replay";
/// The recording format's version.
pub const VERSION: u32 = 1;
/// Default display rate of a recording, frames per second.
pub const DEFAULT_FPS: f64 = 60.0;
/// Finest unit of the positions in [`Recording::poses`], m: 1 mm while every position is within
/// ±32.767 m, coarser for runs that go farther (a diverging controller).
pub const POSITION_UNIT: f64 = 0.001;
/// Quaternion components in [`Recording::poses`] are integers in this unit.
pub const QUATERNION_UNIT: f64 = 1.0 / 32767.0;

/// A run as a replay draws it: the robot's bodies and their shapes, every body's pose at each
/// displayed frame, the CoM, the ground's contact forces, the ground and its break, and the
/// signals of the synchronized plot. Serialized as JSON ([`Recording::to_json`]); the body
/// poses are quantized and packed ([`Recording::poses`]) to keep the file small.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Recording {
    /// Always [`FORMAT`].
    pub format: String,
    /// Always [`VERSION`].
    pub version: u32,
    /// What was run (scenario file and controller).
    pub title: String,
    /// Simulation time of each frame, s, increasing.
    pub times: Vec<f64>,
    /// The bodies drawn, each with its shapes in its own frame.
    pub bodies: Vec<Body>,
    /// Shapes fixed in the world (e.g. SAFF's rail), drawn in grey.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub scenery: Vec<BodyShape>,
    /// Base64 of little-endian `i16`s: for each frame, for each body, its pose in the world
    /// `[x, y, z, qx, qy, qz, qw]`, positions in [`Recording::position_unit`], the unit
    /// quaternion's components in [`QUATERNION_UNIT`].
    pub poses: String,
    /// The unit of the positions in [`Recording::poses`], m: [`POSITION_UNIT`], or the
    /// largest |position| over 32767 when that is coarser.
    pub position_unit: f64,
    /// The robot's centre of mass at each frame, m.
    pub com: Vec<[f64; 3]>,
    /// The ground's forces on the robot at each frame: `[x, y, z, fx, fy, fz]` (point of
    /// application, m; force, N).
    pub contacts: Vec<Vec<[f64; 6]>>,
    pub ground: GroundInfo,
    /// When the robot first touched the ground again after the break, s.
    pub landing: Option<f64>,
    /// Signals plotted under the view, one value per frame each.
    pub plots: Vec<Series>,
    /// The robot's weight, N: the scale of the force arrows.
    pub weight: f64,
    /// The configuration at each frame, for tools outside the replay; not drawn.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub configuration: Option<Configuration>,
    /// Set when the run stopped early: its error.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub error: Option<String>,
}

/// A body and the shapes that draw it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Body {
    pub name: String,
    pub shapes: Vec<BodyShape>,
}

/// One shape of a body, placed in the body's frame.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct BodyShape {
    /// Placement in the body frame: `[x, y, z, qx, qy, qz, qw]`.
    pub pose: [f64; 7],
    pub geometry: Geometry,
    /// RGBA in 0..1 (the URDF material's), `None` for the default.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rgba: Option<[f64; 4]>,
}

/// A shape's geometry. Cylinders and capsules have their axis along z.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Geometry {
    Box {
        size: [f64; 3],
    },
    Sphere {
        radius: f64,
    },
    Cylinder {
        radius: f64,
        length: f64,
    },
    /// `length` is the cylindrical part's.
    Capsule {
        radius: f64,
        length: f64,
    },
    /// A triangle mesh: `vertices` flat `[x, y, z, …]` (m), `triangles` flat vertex indices.
    Mesh {
        vertices: Vec<f64>,
        triangles: Vec<u32>,
    },
}

/// The ground the run stood on and the lower ground it fell to.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct GroundInfo {
    /// When the ground at height 0 breaks away, s (`None`: never).
    pub breaks_at: Option<f64>,
    /// Depth of the lower ground below it, m.
    pub drop: f64,
}

/// A plotted signal.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Series {
    pub name: String,
    pub unit: String,
    pub values: Vec<f64>,
}

/// The configuration `q` at each frame.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Configuration {
    /// The name of each entry of `q` (`root_joint.x`, …, `root_joint.qw`, then joint names).
    pub names: Vec<String>,
    pub q: Vec<Vec<f64>>,
}

/// Why a recording is not usable.
#[derive(Clone, Debug, PartialEq)]
pub struct RecordingError(pub String);

impl std::fmt::Display for RecordingError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for RecordingError {}

/// `x` rounded to a multiple of `unit` (a power of ten at most 1), as the nearest `f64` to the
/// decimal (so that JSON writes it short).
pub(crate) fn round(x: f64, unit: f64) -> f64 {
    let scale = (1.0 / unit).round();
    (x * scale).round() / scale
}

/// A pose `[x, y, z, qx, qy, qz, qw]` of a rotation and a translation.
pub fn pose(rotation: &Matrix3<f64>, translation: &Vector3<f64>) -> [f64; 7] {
    let q = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(*rotation));
    let t = translation;
    [t.x, t.y, t.z, q.i, q.j, q.k, q.w]
}

/// Poses packed as [`Recording::poses`], and their position unit.
pub(crate) fn pack_poses(poses: &[[f64; 7]]) -> (String, f64) {
    let farthest = poses
        .iter()
        .flat_map(|p| &p[..3])
        .map(|x| x.abs())
        .filter(|x| x.is_finite())
        .fold(0.0, f64::max);
    let unit = POSITION_UNIT.max(farthest / 32767.0);
    let quantize = |x: f64, unit: f64| (x / unit).round().clamp(-32767.0, 32767.0) as i16;
    let mut bytes = Vec::with_capacity(poses.len() * 14);
    for pose in poses {
        for (k, &x) in pose.iter().enumerate() {
            let q = quantize(x, if k < 3 { unit } else { QUATERNION_UNIT });
            bytes.extend_from_slice(&q.to_le_bytes());
        }
    }
    (base64::encode(&bytes), unit)
}

impl Recording {
    /// The recording as JSON.
    pub fn to_json(&self) -> String {
        serde_json::to_string(self).expect("a recording serializes")
    }

    /// A recording from its JSON, checked ([`Recording::check`]).
    ///
    /// # Errors
    /// Not JSON, not a recording of this format and version, or inconsistent.
    pub fn from_json(text: &str) -> Result<Recording, RecordingError> {
        let value: serde_json::Value =
            serde_json::from_str(text).map_err(|e| RecordingError(format!("not JSON: {e}")))?;
        if value.get("format").and_then(|f| f.as_str()) != Some(FORMAT) {
            return Err(RecordingError(format!(
                "not a recording (its \"format\" is not \"{FORMAT}\")"
            )));
        }
        if value.get("version").and_then(|v| v.as_u64()) != Some(u64::from(VERSION)) {
            return Err(RecordingError(format!(
                "recording version {} is not {VERSION}",
                value.get("version").unwrap_or(&serde_json::Value::Null)
            )));
        }
        let recording: Recording =
            serde_json::from_value(value).map_err(|e| RecordingError(e.to_string()))?;
        recording.check()?;
        Ok(recording)
    }

    /// The decoded pose of every body at every frame: `poses[frame][body]`.
    ///
    /// # Errors
    /// [`Recording::poses`] is not base64 of one pose per body and frame.
    pub fn decoded_poses(&self) -> Result<Vec<Vec<[f64; 7]>>, RecordingError> {
        let bytes = base64::decode(&self.poses)
            .ok_or_else(|| RecordingError("poses: not base64".into()))?;
        let per_frame = self.bodies.len() * 14;
        if bytes.len() != per_frame * self.times.len() {
            return Err(RecordingError(format!(
                "poses: {} bytes for {} frames of {} bodies (14 bytes each)",
                bytes.len(),
                self.times.len(),
                self.bodies.len()
            )));
        }
        let value = |k: usize| f64::from(i16::from_le_bytes([bytes[2 * k], bytes[2 * k + 1]]));
        Ok((0..self.times.len())
            .map(|f| {
                (0..self.bodies.len())
                    .map(|b| {
                        let first = (f * self.bodies.len() + b) * 7;
                        std::array::from_fn(|k| {
                            let unit = if k < 3 {
                                self.position_unit
                            } else {
                                QUATERNION_UNIT
                            };
                            value(first + k) * unit
                        })
                    })
                    .collect()
            })
            .collect())
    }

    /// Checks that every per-frame track has one entry per frame, times increase and every
    /// number is finite.
    ///
    /// # Errors
    /// The first inconsistency, named.
    pub fn check(&self) -> Result<(), RecordingError> {
        let frames = self.times.len();
        let bad = |what: String| Err(RecordingError(what));
        if frames == 0 {
            return bad("no frames".into());
        }
        if let Some(w) = self
            .times
            .windows(2)
            .find(|w| w[1].partial_cmp(&w[0]) != Some(std::cmp::Ordering::Greater))
        {
            return bad(format!("times: {} then {}, not increasing", w[0], w[1]));
        }
        if self.com.len() != frames || self.contacts.len() != frames {
            return bad(format!(
                "{frames} frames but {} CoM positions and {} contact lists",
                self.com.len(),
                self.contacts.len()
            ));
        }
        if let Some(s) = self.plots.iter().find(|s| s.values.len() != frames) {
            return bad(format!(
                "plot '{}': {} values for {frames} frames",
                s.name,
                s.values.len()
            ));
        }
        self.decoded_poses()?;
        let scalars = [self.weight, self.ground.drop, self.position_unit];
        let numbers = self
            .times
            .iter()
            .chain(self.com.iter().flatten())
            .chain(self.contacts.iter().flatten().flatten())
            .chain(self.plots.iter().flat_map(|s| &s.values))
            .chain(scalars.iter())
            .chain(self.ground.breaks_at.iter());
        if numbers.into_iter().any(|x| !x.is_finite()) {
            return bad("a non-finite number in times, CoM, contacts, plots or ground".into());
        }
        for body in &self.bodies {
            for shape in &body.shapes {
                let finite = shape.pose.iter().all(|x| x.is_finite());
                let ok = match &shape.geometry {
                    Geometry::Mesh {
                        vertices,
                        triangles,
                    } => {
                        vertices.len() % 3 == 0
                            && triangles.len() % 3 == 0
                            && triangles.iter().all(|&i| (i as usize) < vertices.len() / 3)
                    }
                    _ => true,
                };
                if !finite || !ok {
                    return bad(format!("body '{}': a malformed shape", body.name));
                }
            }
        }
        Ok(())
    }
}

/// Which steps of a run of step `dt` become frames at `fps`: every `stride`-th step, and the
/// last one.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FrameRate {
    pub stride: usize,
}

impl FrameRate {
    /// The stride closest to `fps` frames per second (at least one step).
    pub fn new(dt: f64, fps: f64) -> FrameRate {
        let stride = (1.0 / (fps * dt)).round();
        FrameRate {
            stride: if stride.is_finite() && stride >= 1.0 {
                stride as usize
            } else {
                1
            },
        }
    }

    /// The frames' step indices of a run of `steps` steps (`0..steps`).
    pub fn frames(&self, steps: usize) -> Vec<usize> {
        let mut frames: Vec<usize> = (0..steps).step_by(self.stride).collect();
        if steps > 0 && frames.last() != Some(&(steps - 1)) {
            frames.push(steps - 1);
        }
        frames
    }
}
