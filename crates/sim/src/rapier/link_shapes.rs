//! Collision geometry for every link of a URDF: its `<collision>` primitives, its collision
//! meshes as convex hulls, and a capsule fitted to each body that has mass but no geometry.
//!
//! # Fitted capsules
//! A body with mass `m > 0` and no shape gets capsules sized from its rotational inertia `I`
//! about its centre of mass, the radius of each being that of a solid cylinder of the same mass
//! and moment about its axis, `r = √(2 aᵀ I a / m)`, clamped to
//! [[`CAPSULE_RADIUS_MIN`], [`CAPSULE_RADIUS_MAX`]]:
//! - one capsule from the body's frame origin (its joint) to each child joint's origin at least
//!   [`CAPSULE_MIN_SEGMENT`] away, along that segment `a`;
//! - a body without such a child (a leaf, or children at its own origin) gets one capsule
//!   centred at its centre of mass, along the principal axis `a` of least moment `I₁`, with the
//!   length `L` of the solid cylinder of moments `I₁` and `I₂ = (I₂' + I₃')/2` (the mean of the
//!   two others): `L² = 12 I₂/m − 3 r²`; the capsule's overall length is `max(L, 2r)`.
//!
//! On a body made of cylinders and boxes (the project's biped) this reproduces the links'
//! visual cylinders (radius and length) where the body is one.

use super::convert::{to_glam, to_na};
use super::meshes::{read_mesh_vertices, resolve_mesh_path, ros_package_path, MeshError};
use super::shapes::{parse_urdf, urdf_collisions, urdf_elements, MeshRef, MeshShape};
use super::{ContactShape, RapierError, Shape};
use nalgebra::{Matrix3, Rotation3, Vector3};
use rapier3d_f64::parry::transformation::try_convex_hull;
use saffron_multibody::spatial::Se3;
use saffron_multibody::Model;
use std::path::{Path, PathBuf};

/// Smallest radius of a fitted capsule (m).
pub const CAPSULE_RADIUS_MIN: f64 = 0.01;
/// Largest radius of a fitted capsule (m).
pub const CAPSULE_RADIUS_MAX: f64 = 0.1;
/// Child joints closer than this to a body's origin (m) give it no capsule segment.
pub const CAPSULE_MIN_SEGMENT: f64 = 0.01;
/// Default [`LinkShapeOptions::max_hull_vertices`].
pub const DEFAULT_MAX_HULL_VERTICES: usize = 64;

/// Options of [`link_shapes_from_urdf`].
#[derive(Clone, Debug, PartialEq)]
pub struct LinkShapeOptions {
    /// Directories searched for `package://` meshes, before those of `ROS_PACKAGE_PATH`.
    pub package_path: Vec<PathBuf>,
    /// Search the directories of the `ROS_PACKAGE_PATH` environment variable too.
    pub ros_package_path: bool,
    /// Fit capsules to the bodies with mass and no usable geometry.
    pub fit_capsules: bool,
    /// Hulls with more vertices are simplified to at most this many ([`simplified_hull`]).
    pub max_hull_vertices: usize,
}

impl Default for LinkShapeOptions {
    /// No extra package directories, `ROS_PACKAGE_PATH` searched, capsules fitted, hulls of at
    /// most [`DEFAULT_MAX_HULL_VERTICES`] vertices.
    fn default() -> Self {
        LinkShapeOptions {
            package_path: Vec::new(),
            ros_package_path: true,
            fit_capsules: true,
            max_hull_vertices: DEFAULT_MAX_HULL_VERTICES,
        }
    }
}

/// A collision mesh that gave no shape (its link then counts as having no geometry).
#[derive(Clone, Debug, PartialEq)]
pub struct SkippedMesh {
    pub link: String,
    /// The file name as the URDF writes it.
    pub filename: String,
    pub why: MeshError,
}

/// The shapes of [`link_shapes_from_urdf`] and what it could not use.
#[derive(Clone, Debug, PartialEq)]
pub struct LinkShapes {
    pub shapes: Vec<ContactShape>,
    /// How many of `shapes` are convex hulls of meshes.
    pub hulls: usize,
    /// How many of `shapes` are fitted capsules.
    pub capsules: usize,
    pub skipped_meshes: Vec<SkippedMesh>,
    /// Other skipped elements (links missing from the model, unusable dimensions), one line each.
    pub warnings: Vec<String>,
}

impl LinkShapes {
    /// One line naming how many meshes were skipped and the first of them, `None` if none was.
    pub fn skipped_meshes_summary(&self) -> Option<String> {
        let first = self.skipped_meshes.first()?;
        Some(format!(
            "{} collision mesh(es) skipped (their links count as having no geometry); first: link '{}': {}",
            self.skipped_meshes.len(),
            first.link,
            first.why
        ))
    }
}

/// Collision shapes for every link of a URDF, on the bodies of `model` (loaded from the same
/// file): the `<collision>` primitives as [`collision_shapes_from_urdf`](super::collision_shapes_from_urdf)
/// reads them, each collision mesh found (see [`resolve_mesh_path`]) as the convex hull of its
/// vertices (scaled by the URDF's `scale`), and, with [`LinkShapeOptions::fit_capsules`], capsules
/// fitted to each body with mass and no shape (the module docs give the rule). Meshes that are
/// not found or do not read are listed in [`LinkShapes::skipped_meshes`], never fatal.
///
/// # Errors
/// The file cannot be read or is not URDF.
pub fn link_shapes_from_urdf(
    path: impl AsRef<Path>,
    model: &Model,
    options: &LinkShapeOptions,
) -> Result<LinkShapes, RapierError> {
    let source = UrdfSource::read(path.as_ref(), options)?;
    Ok(link_shapes_of(&source, model, options))
}

/// A parsed URDF with where its meshes are looked for: its directory, then the package path.
struct UrdfSource<'a> {
    robot: urdf_rs::Robot,
    dir: &'a Path,
    package_path: Vec<PathBuf>,
}

impl<'a> UrdfSource<'a> {
    fn read(path: &'a Path, options: &LinkShapeOptions) -> Result<Self, RapierError> {
        let urdf_error = |message: String| RapierError::Urdf {
            path: path.display().to_string(),
            message,
        };
        let text = std::fs::read_to_string(path).map_err(|e| urdf_error(e.to_string()))?;
        let robot = parse_urdf(&text).map_err(urdf_error)?;
        let mut package_path = options.package_path.clone();
        if options.ros_package_path {
            package_path.extend(ros_package_path());
        }
        Ok(UrdfSource {
            robot,
            dir: path.parent().unwrap_or(Path::new(".")),
            package_path,
        })
    }

    /// The convex hull of `mesh` (at most `max_vertices`), or the mesh recorded in `skipped`
    /// with why it cannot be used.
    fn hull_or_skip(
        &self,
        mesh: &MeshRef,
        max_vertices: usize,
        skipped: &mut Vec<SkippedMesh>,
    ) -> MeshShape {
        match mesh_hull(mesh, self.dir, &self.package_path, max_vertices) {
            Ok(shape) => MeshShape::Built(shape),
            Err(why) => {
                skipped.push(SkippedMesh {
                    link: mesh.link.to_string(),
                    filename: mesh.filename.to_string(),
                    why,
                });
                MeshShape::Recorded
            }
        }
    }
}

/// [`link_shapes_from_urdf`] of an already parsed URDF.
fn link_shapes_of(source: &UrdfSource, model: &Model, options: &LinkShapeOptions) -> LinkShapes {
    let mut skipped_meshes = Vec::new();
    let mut hulls = 0;
    let (mut shapes, warnings) = urdf_collisions(&source.robot, model, &mut |mesh| {
        let shape = source.hull_or_skip(&mesh, options.max_hull_vertices, &mut skipped_meshes);
        hulls += usize::from(matches!(shape, MeshShape::Built(_)));
        shape
    });
    let mut capsules = 0;
    if options.fit_capsules {
        for body in 0..model.njoints() {
            if shapes.iter().all(|s| s.body != Some(body)) {
                let fitted = fitted_capsules(model, body);
                capsules += fitted.len();
                shapes.extend(fitted);
            }
        }
    }
    LinkShapes {
        shapes,
        hulls,
        capsules,
        skipped_meshes,
        warnings,
    }
}

/// A shape that draws a link: one of its URDF `<visual>` elements, or one of its body's
/// collision shapes when the body has no usable visual.
#[derive(Clone, Debug, PartialEq)]
pub struct VisualShape {
    pub shape: ContactShape,
    /// The visual's material colour (its own `<color>`, else the robot-level material of the
    /// same name); `None` when it has none or the shape is a collision shape.
    pub rgba: Option<[f64; 4]>,
    /// `true` for a `<visual>` element, `false` for a collision shape standing in for one.
    pub from_visual: bool,
}

/// The shapes of [`visual_shapes_from_urdf`] and what it could not use.
#[derive(Clone, Debug, PartialEq)]
pub struct VisualShapes {
    pub shapes: Vec<VisualShape>,
    /// Visual meshes that were not found or did not read.
    pub skipped_meshes: Vec<SkippedMesh>,
    /// Other skipped elements, one line each.
    pub warnings: Vec<String>,
}

/// Shapes that draw every link of a URDF, on the bodies of `model` (loaded from the same
/// file): its `<visual>` primitives and, for each visual mesh found (see
/// [`resolve_mesh_path`]), the convex hull of its vertices (at most
/// [`LinkShapeOptions::max_hull_vertices`]); a body with no usable visual is drawn with the
/// shapes [`link_shapes_from_urdf`] gives it (collision primitives, hulls of collision meshes,
/// fitted capsules). Missing or unreadable meshes are listed, never fatal.
///
/// # Errors
/// The file cannot be read or is not URDF.
pub fn visual_shapes_from_urdf(
    path: impl AsRef<Path>,
    model: &Model,
    options: &LinkShapeOptions,
) -> Result<VisualShapes, RapierError> {
    let source = UrdfSource::read(path.as_ref(), options)?;
    let robot = &source.robot;
    let mut skipped_meshes = Vec::new();
    let visuals = |link: &urdf_rs::Link| {
        link.visual
            .iter()
            .map(|v| (v.name.clone(), v.origin.clone(), v.geometry.clone()))
            .collect()
    };
    let mut mesh =
        |mesh: MeshRef| source.hull_or_skip(&mesh, options.max_hull_vertices, &mut skipped_meshes);
    let (placed, warnings) = urdf_elements(robot, model, "visual", &visuals, &mut mesh);
    let named: std::collections::HashMap<&str, [f64; 4]> = robot
        .materials
        .iter()
        .filter_map(|m| Some((m.name.as_str(), m.color.as_ref()?.rgba.0)))
        .collect();
    let mut shapes: Vec<VisualShape> = placed
        .into_iter()
        .map(|p| {
            let material = robot.links[p.link].visual[p.element].material.as_ref();
            let rgba = material.and_then(|m| {
                m.color
                    .as_ref()
                    .map(|c| c.rgba.0)
                    .or_else(|| named.get(m.name.as_str()).copied())
            });
            VisualShape {
                shape: p.shape,
                rgba,
                from_visual: true,
            }
        })
        .collect();
    let drawn: Vec<Option<usize>> = shapes.iter().map(|s| s.shape.body).collect();
    let stand_ins = link_shapes_of(&source, model, options);
    shapes.extend(
        stand_ins
            .shapes
            .into_iter()
            .filter(|s| !drawn.contains(&s.body))
            .map(|shape| VisualShape {
                shape,
                rgba: None,
                from_visual: false,
            }),
    );
    Ok(VisualShapes {
        shapes,
        skipped_meshes,
        warnings,
    })
}

/// The convex hull of a URDF mesh, in its collision frame.
fn mesh_hull(
    mesh: &MeshRef,
    urdf_dir: &Path,
    package_path: &[PathBuf],
    max_vertices: usize,
) -> Result<Shape, MeshError> {
    let file = resolve_mesh_path(mesh.filename, urdf_dir, package_path).ok_or_else(|| {
        MeshError::NotFound {
            filename: mesh.filename.to_string(),
            searched: searched(urdf_dir, package_path),
        }
    })?;
    let scale = Vector3::from(mesh.scale.unwrap_or([1.0; 3]));
    let points: Vec<_> = read_mesh_vertices(&file)?
        .iter()
        .map(|v| v.component_mul(&scale))
        .collect();
    let degenerate = |why: String| MeshError::Parse {
        path: file.display().to_string(),
        why,
    };
    let shape = Shape::ConvexHull {
        points: simplified_hull(&points, max_vertices).map_err(degenerate)?,
    };
    shape.check().map_err(degenerate)?;
    Ok(shape)
}

/// The vertices of the convex hull of `points`, at most `max_vertices` of them (at least 4).
///
/// A larger hull is replaced by the hull of its support points in `max_vertices` directions
/// spread evenly over the sphere (a Fibonacci lattice): an inner approximation whose faces
/// are within about `R (1 − cos(θ/2))` of the true hull, `R` its size and `θ ≈ √(4π/n)` the
/// directions' spacing (2.4 % of `R` for 64 directions). Collision cost grows with the vertex
/// count (parry's support and contact queries scan them), and curved CAD meshes give hulls of
/// hundreds of vertices.
///
/// # Errors
/// The points have no hull (fewer than four, or all in a plane).
pub fn simplified_hull(
    points: &[Vector3<f64>],
    max_vertices: usize,
) -> Result<Vec<Vector3<f64>>, String> {
    let hull = |points: &[Vector3<f64>]| {
        let glam: Vec<_> = points.iter().map(to_glam).collect();
        try_convex_hull(&glam)
            .map(|(vertices, _)| vertices.into_iter().map(to_na).collect::<Vec<_>>())
            .map_err(|e| format!("no convex hull of its {} vertices ({e:?})", points.len()))
    };
    let vertices = hull(points)?;
    let n = max_vertices.max(4);
    if vertices.len() <= n {
        return Ok(vertices);
    }
    let golden = std::f64::consts::PI * (3.0 - 5f64.sqrt());
    let mut support: Vec<usize> = (0..n)
        .map(|k| {
            let z = 1.0 - (2 * k + 1) as f64 / n as f64;
            let r = (1.0 - z * z).sqrt();
            let (s, c) = (golden * k as f64).sin_cos();
            let direction = Vector3::new(r * c, r * s, z);
            (0..vertices.len())
                .max_by(|&a, &b| {
                    direction
                        .dot(&vertices[a])
                        .total_cmp(&direction.dot(&vertices[b]))
                })
                .expect("a hull has vertices")
        })
        .collect();
    support.sort_unstable();
    support.dedup();
    let kept: Vec<_> = support.iter().map(|&i| vertices[i]).collect();
    hull(&kept)
}

/// The places searched for meshes, for the not-found message.
fn searched(urdf_dir: &Path, package_path: &[PathBuf]) -> String {
    let mut places = vec![format!("near {}", urdf_dir.display())];
    places.extend(package_path.iter().map(|p| p.display().to_string()));
    places.join(", ")
}

/// Capsules fitted to `body` from its inertia and its child joints (the module docs give the
/// rule); none for a massless body.
pub fn fitted_capsules(model: &Model, body: usize) -> Vec<ContactShape> {
    let inertia = &model.inertias()[body];
    let mass = inertia.mass;
    if mass.is_nan() || mass <= 0.0 {
        return Vec::new();
    }
    let rotational = (inertia.rotational + inertia.rotational.transpose()) * 0.5;
    let radius_about = |axis: &Vector3<f64>| {
        (2.0 * axis.dot(&(rotational * axis)).max(0.0) / mass)
            .sqrt()
            .clamp(CAPSULE_RADIUS_MIN, CAPSULE_RADIUS_MAX)
    };
    let segments: Vec<Vector3<f64>> = model
        .joints()
        .iter()
        .filter(|j| j.parent == Some(body))
        .map(|j| j.placement.translation)
        .filter(|p| p.norm() >= CAPSULE_MIN_SEGMENT)
        .collect();
    if segments.is_empty() {
        return vec![leaf_capsule(body, mass, &inertia.lever, &rotational)];
    }
    segments
        .iter()
        .map(|p| {
            let length = p.norm();
            let axis = p / length;
            capsule(body, p * 0.5, &axis, radius_about(&axis), 0.5 * length)
        })
        .collect()
}

/// The capsule of a body without child segments: the solid cylinder of its principal moments
/// (least moment about the axis), at its centre of mass.
fn leaf_capsule(
    body: usize,
    mass: f64,
    com: &Vector3<f64>,
    rotational: &Matrix3<f64>,
) -> ContactShape {
    let eigen = nalgebra::SymmetricEigen::new(*rotational);
    let least = eigen.eigenvalues.imin();
    let axis = eigen.eigenvectors.column(least).into_owned();
    let moments = eigen.eigenvalues.map(|x| x.max(0.0));
    let transverse = (moments.sum() - moments[least]) * 0.5;
    let radius = (2.0 * moments[least] / mass)
        .sqrt()
        .clamp(CAPSULE_RADIUS_MIN, CAPSULE_RADIUS_MAX);
    let length = (12.0 * transverse / mass - 3.0 * radius * radius)
        .max(0.0)
        .sqrt();
    capsule(body, *com, &axis, radius, (0.5 * length - radius).max(0.0))
}

/// A capsule on `body` centred at `centre`, its axis along the unit vector `axis`.
fn capsule(
    body: usize,
    centre: Vector3<f64>,
    axis: &Vector3<f64>,
    radius: f64,
    half_height: f64,
) -> ContactShape {
    let rotation = Rotation3::rotation_between(&Vector3::z(), axis)
        .unwrap_or_else(|| Rotation3::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI));
    ContactShape {
        body: Some(body),
        placement: Se3::new(rotation.into_inner(), centre),
        shape: Shape::Capsule {
            radius,
            half_height,
        },
    }
}
