//! Contact geometry for the rapier backend.
//!
//! A [`Model`] carries no geometry, so the shapes that touch the ground are an input of the
//! simulator: [`ContactShape`]s, each a primitive placed in a body's frame. They can be written by
//! hand (e.g. a sole box under each ankle), read from a URDF's `<collision>` primitives with
//! [`collision_shapes_from_urdf`], or given to every link with
//! [`link_shapes_from_urdf`](super::link_shapes_from_urdf) (meshes as convex hulls, capsules
//! where a link has no geometry).

use super::RapierError;
use nalgebra::{Matrix3, Vector3};
use saffron_multibody::spatial::Se3;
use saffron_multibody::Model;
use std::path::Path;

/// A primitive shape in its own frame. Cylinders and capsules have their axis along the frame's
/// z axis (the URDF convention; rapier's own are along y, the conversion is done inside).
#[derive(Clone, Debug, PartialEq)]
pub enum Shape {
    /// A box of the given half extents along x, y, z.
    Box {
        half_extents: Vector3<f64>,
    },
    Sphere {
        radius: f64,
    },
    /// A cylinder of total length `2 · half_height` along z.
    Cylinder {
        radius: f64,
        half_height: f64,
    },
    /// A capsule whose cylindrical part is `2 · half_height` long, along z.
    Capsule {
        radius: f64,
        half_height: f64,
    },
    /// The convex hull of these points (at least four, not all in a plane).
    ConvexHull {
        points: Vec<Vector3<f64>>,
    },
}

impl Shape {
    /// Why the shape's dimensions are unusable, if they are.
    pub(crate) fn check(&self) -> Result<(), String> {
        let positive = |name: &str, x: f64| {
            if x.is_finite() && x > 0.0 {
                Ok(())
            } else {
                Err(format!("{name} must be finite and positive, got {x}"))
            }
        };
        match self {
            Shape::ConvexHull { points } => {
                if points.len() < 4 {
                    return Err(format!(
                        "a convex hull needs 4 points, got {}",
                        points.len()
                    ));
                }
                match points.iter().find(|p| !p.iter().all(|x| x.is_finite())) {
                    Some(p) => Err(format!("non-finite hull point {:?}", p.as_slice())),
                    None => Ok(()),
                }
            }
            Shape::Box { half_extents } => {
                positive("half_extents.x", half_extents.x)?;
                positive("half_extents.y", half_extents.y)?;
                positive("half_extents.z", half_extents.z)
            }
            Shape::Sphere { radius } => positive("radius", *radius),
            Shape::Cylinder {
                radius,
                half_height,
            } => {
                positive("radius", *radius)?;
                positive("half_height", *half_height)
            }
            &Shape::Capsule {
                radius,
                half_height,
            } => {
                positive("radius", radius)?;
                // A capsule with a zero-length cylinder is a sphere: allowed.
                if half_height.is_finite() && half_height >= 0.0 {
                    Ok(())
                } else {
                    Err(format!(
                        "half_height must be finite and non-negative, got {half_height}"
                    ))
                }
            }
        }
    }
}

/// A contact primitive rigidly attached to a body of the [`Model`].
#[derive(Clone, Debug, PartialEq)]
pub struct ContactShape {
    /// The [`Model`] body carrying the shape (joint `i` moves body `i`), `None` for a shape welded
    /// to the world (the same convention as [`saffron_multibody::Frame::body`]).
    pub body: Option<usize>,
    /// Placement of the shape's frame in the body's frame (in the world for `body: None`).
    pub placement: Se3,
    pub shape: Shape,
}

impl ContactShape {
    /// A box of half extents `half_extents` centred at `center` of the body's frame, axes aligned
    /// with it.
    pub fn aligned_box(body: usize, center: Vector3<f64>, half_extents: Vector3<f64>) -> Self {
        ContactShape {
            body: Some(body),
            placement: Se3::new(Matrix3::identity(), center),
            shape: Shape::Box { half_extents },
        }
    }
}

/// Reads the `<collision>` elements of a URDF and places them on the bodies of `model` (which
/// must have been loaded from the same URDF): each link is looked up as a frame of the model, and
/// the shape's placement is the frame's placement in its body composed with the collision origin.
///
/// Boxes, spheres, cylinders and capsules are kept. Meshes, links missing from the model and
/// shapes with unusable dimensions are skipped with one warning each; nothing about the geometry
/// is fatal. Shapes of links welded to the world come back with `body: None`.
///
/// # Errors
/// The file cannot be read or is not URDF.
pub fn collision_shapes_from_urdf(
    path: impl AsRef<Path>,
    model: &Model,
) -> Result<(Vec<ContactShape>, Vec<String>), RapierError> {
    let path = path.as_ref();
    let text = std::fs::read_to_string(path).map_err(|e| RapierError::Urdf {
        path: path.display().to_string(),
        message: e.to_string(),
    })?;
    collision_shapes_from_urdf_str(&text, model).map_err(|message| RapierError::Urdf {
        path: path.display().to_string(),
        message,
    })
}

/// [`collision_shapes_from_urdf`] on URDF text; the error is urdf-rs's parse message.
pub fn collision_shapes_from_urdf_str(
    text: &str,
    model: &Model,
) -> Result<(Vec<ContactShape>, Vec<String>), String> {
    let robot = parse_urdf(text)?;
    Ok(urdf_collisions(&robot, model, &mut |mesh| {
        MeshShape::Skipped(format!("mesh '{}' skipped", mesh.filename))
    }))
}

/// The URDF's links, joints and geometries as the loader reads them
/// ([`saffron_multibody::urdf::read_urdf_geometry`]: what urdfdom ignores never fails it); the
/// error is one line.
pub(crate) fn parse_urdf(text: &str) -> Result<urdf_rs::Robot, String> {
    saffron_multibody::urdf::read_urdf_geometry(text, Path::new("URDF"))
        .map_err(|e| e.to_string().lines().next().unwrap_or("").to_string())
}

/// A `<collision>` mesh as the URDF names it.
pub(crate) struct MeshRef<'a> {
    pub link: &'a str,
    pub filename: &'a str,
    pub scale: Option<[f64; 3]>,
}

/// What became of a mesh.
pub(crate) enum MeshShape {
    Built(Shape),
    /// Skipped, with the warning to keep.
    Skipped(String),
    /// Skipped, the mesh handler keeping the record itself.
    Recorded,
}

/// The shapes of every `<collision>` element of `robot` on the bodies of `model`, and a warning
/// for each one skipped; `mesh` turns each mesh into a shape (or says why not).
pub(crate) fn urdf_collisions(
    robot: &urdf_rs::Robot,
    model: &Model,
    mesh: &mut dyn FnMut(MeshRef) -> MeshShape,
) -> (Vec<ContactShape>, Vec<String>) {
    let collisions =
        |link: &urdf_rs::Link| -> Vec<(Option<String>, urdf_rs::Pose, urdf_rs::Geometry)> {
            link.collision
                .iter()
                .map(|c| (c.name.clone(), c.origin.clone(), c.geometry.clone()))
                .collect()
        };
    let (placed, warnings) = urdf_elements(robot, model, "collision", &collisions, mesh);
    (placed.into_iter().map(|p| p.shape).collect(), warnings)
}

/// A shape of a `<collision>` or `<visual>` element, placed on its body, and where it came from.
pub(crate) struct PlacedElement {
    pub shape: ContactShape,
    /// Index of its link in `robot.links`.
    pub link: usize,
    /// Index of the element among the link's elements of its kind.
    pub element: usize,
}

/// The `(name, origin, geometry)` of a link's elements of one kind.
pub(crate) type Elements<'f> =
    dyn Fn(&urdf_rs::Link) -> Vec<(Option<String>, urdf_rs::Pose, urdf_rs::Geometry)> + 'f;

/// The shapes of the elements `elements` picks from every link of `robot` (`kind` names them in
/// warnings: "collision", "visual"), on the bodies of `model`, and a warning for each one
/// skipped; `mesh` turns each mesh into a shape (or says why not).
pub(crate) fn urdf_elements(
    robot: &urdf_rs::Robot,
    model: &Model,
    kind: &str,
    elements: &Elements,
    mesh: &mut dyn FnMut(MeshRef) -> MeshShape,
) -> (Vec<PlacedElement>, Vec<String>) {
    let mut shapes = Vec::new();
    let mut warnings = Vec::new();
    for (link_index, link) in robot.links.iter().enumerate() {
        let elements = elements(link);
        if elements.is_empty() {
            continue;
        }
        let Some(frame) = model.frame_id(&link.name).map(|f| &model.frames()[f]) else {
            warnings.push(format!(
                "link '{}': not a frame of model '{}', its {} {kind} shape(s) skipped",
                link.name,
                model.name,
                elements.len()
            ));
            continue;
        };
        for (k, (name, origin, geometry)) in elements.iter().enumerate() {
            let label = match name {
                Some(name) => format!("link '{}' {kind} '{name}'", link.name),
                None => format!("link '{}' {kind} #{k}", link.name),
            };
            if !origin
                .xyz
                .0
                .iter()
                .chain(origin.rpy.0.iter())
                .all(|x| x.is_finite())
            {
                warnings.push(format!("{label}: non-finite origin, skipped"));
                continue;
            }
            let shape = match primitive(geometry) {
                Ok(shape) => shape,
                Err((filename, scale)) => {
                    let reference = MeshRef {
                        link: &link.name,
                        filename,
                        scale,
                    };
                    match mesh(reference) {
                        MeshShape::Built(shape) => shape,
                        MeshShape::Skipped(why) => {
                            warnings.push(format!("{label}: {why}"));
                            continue;
                        }
                        MeshShape::Recorded => continue,
                    }
                }
            };
            if let Err(why) = shape.check() {
                warnings.push(format!("{label}: {why}, skipped"));
                continue;
            }
            let placement = frame
                .placement
                .compose(&Se3::from_xyz_rpy(origin.xyz.0, origin.rpy.0));
            shapes.push(PlacedElement {
                shape: ContactShape {
                    body: frame.body,
                    placement,
                    shape,
                },
                link: link_index,
                element: k,
            });
        }
    }
    (shapes, warnings)
}

/// The shape of a primitive geometry; a mesh's file name and scale otherwise.
fn primitive(geometry: &urdf_rs::Geometry) -> Result<Shape, (&str, Option<[f64; 3]>)> {
    Ok(match geometry {
        urdf_rs::Geometry::Box { size } => Shape::Box {
            half_extents: Vector3::from(size.0) * 0.5,
        },
        urdf_rs::Geometry::Sphere { radius } => Shape::Sphere { radius: *radius },
        urdf_rs::Geometry::Cylinder { radius, length } => Shape::Cylinder {
            radius: *radius,
            half_height: 0.5 * length,
        },
        urdf_rs::Geometry::Capsule { radius, length } => Shape::Capsule {
            radius: *radius,
            half_height: 0.5 * length,
        },
        urdf_rs::Geometry::Mesh { filename, scale } => {
            return Err((filename, scale.as_ref().map(|s| s.0)))
        }
    })
}
