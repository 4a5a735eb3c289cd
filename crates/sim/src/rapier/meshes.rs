//! Mesh files of URDF `<collision>` elements: where they are and what their vertices are.
//!
//! Only vertices are read (the simulator takes the convex hull of each mesh): STL (binary and
//! ASCII), Wavefront OBJ (`v` lines), and COLLADA (the `<float_array>` whose id names
//! positions, placed by the scene's node transforms and scaled by `<unit meter>`).

use nalgebra::Vector3;
use std::path::{Path, PathBuf};
use thiserror::Error;

/// Why a mesh gave no vertices.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum MeshError {
    #[error("mesh '{filename}' not found (searched {searched})")]
    NotFound { filename: String, searched: String },
    #[error("mesh {path}: cannot read: {message}")]
    Read { path: String, message: String },
    #[error("mesh {path}: {why}")]
    Parse { path: String, why: String },
    #[error("mesh {path}: unsupported format (STL, OBJ and DAE are read)")]
    Unsupported { path: String },
}

/// The file a URDF mesh `filename` names, if it exists.
///
/// - `package://pkg/rest`: `root/rest` for each root of `package_path` whose last component is
///   `pkg`, else `root/pkg/rest` (in the order given, no recursive search); then, relative to the
///   URDF's directory and to its parent, `rest` and each of its tails (`meshes/a.stl`, `a.stl`
///   for `rest = robot/meshes/a.stl`).
/// - `file://path` and plain paths: absolute as given, relative ones against the URDF's
///   directory.
pub fn resolve_mesh_path(
    filename: &str,
    urdf_dir: &Path,
    package_path: &[PathBuf],
) -> Option<PathBuf> {
    if let Some(rest) = filename.strip_prefix("package://") {
        let (package, relative) = rest.split_once('/')?;
        return package_candidates(package, relative, urdf_dir, package_path).find(|p| p.is_file());
    }
    let plain = filename.strip_prefix("file://").unwrap_or(filename);
    let path = Path::new(plain);
    let path = if path.is_absolute() {
        path.to_path_buf()
    } else {
        urdf_dir.join(path)
    };
    path.is_file().then_some(path)
}

/// The paths tried for `package://package/relative`, in order.
fn package_candidates<'a>(
    package: &'a str,
    relative: &'a str,
    urdf_dir: &'a Path,
    package_path: &'a [PathBuf],
) -> impl Iterator<Item = PathBuf> + 'a {
    let in_packages = package_path.iter().map(move |root| {
        if root.file_name().is_some_and(|n| n == package) {
            root.join(relative)
        } else {
            root.join(package).join(relative)
        }
    });
    let components: Vec<&str> = relative.split('/').filter(|c| !c.is_empty()).collect();
    let bases = [Some(urdf_dir), urdf_dir.parent()];
    let near_urdf = bases.into_iter().flatten().flat_map(move |base| {
        let components = components.clone();
        (0..components.len()).map(move |k| base.join(components[k..].join("/")))
    });
    in_packages.chain(near_urdf)
}

/// The directories of the `ROS_PACKAGE_PATH` environment variable (empty when unset).
pub fn ros_package_path() -> Vec<PathBuf> {
    std::env::var_os("ROS_PACKAGE_PATH")
        .map(|v| std::env::split_paths(&v).collect())
        .unwrap_or_default()
}

/// A mesh format's reader: the file's bytes to its vertices, or why not.
type Parser = fn(&[u8]) -> Result<Vec<Vector3<f64>>, String>;

/// The vertices of a mesh file, chosen by its extension (case-insensitive: `.stl`, `.obj`,
/// `.dae`).
///
/// # Errors
/// The file cannot be read, is not of a supported format, or does not parse; the error names
/// the file.
pub fn read_mesh_vertices(path: &Path) -> Result<Vec<Vector3<f64>>, MeshError> {
    let name = path.display().to_string();
    let extension = path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    let parse: Parser = match extension.as_deref() {
        Some("stl") => parse_stl,
        Some("obj") => |bytes| parse_obj(&String::from_utf8_lossy(bytes)),
        Some("dae") => |bytes| parse_dae(&String::from_utf8_lossy(bytes)),
        _ => return Err(MeshError::Unsupported { path: name }),
    };
    let bytes = std::fs::read(path).map_err(|e| MeshError::Read {
        path: name.clone(),
        message: e.to_string(),
    })?;
    let vertices = parse(&bytes).map_err(|why| MeshError::Parse {
        path: name.clone(),
        why,
    })?;
    if let Some(v) = vertices.iter().find(|v| !v.iter().all(|x| x.is_finite())) {
        return Err(MeshError::Parse {
            path: name,
            why: format!("non-finite vertex {:?}", v.as_slice()),
        });
    }
    Ok(vertices)
}

/// Vertices of an STL file: binary when its size is `84 + 50 n` for the `n` triangles its
/// header announces, ASCII (`vertex x y z` lines) when it starts with `solid`. Shared vertices
/// are repeated, once per triangle.
pub fn parse_stl(bytes: &[u8]) -> Result<Vec<Vector3<f64>>, String> {
    if let Some(count) = binary_stl_triangles(bytes) {
        return Ok(binary_stl_vertices(&bytes[84..], count));
    }
    let text = String::from_utf8_lossy(bytes);
    if !text.trim_start().starts_with("solid") {
        return Err(format!(
            "neither binary STL (its size, {} bytes, is not 84 + 50 × the triangle count of \
             its header) nor ASCII STL (no leading 'solid')",
            bytes.len()
        ));
    }
    let mut vertices = Vec::new();
    for (number, line) in text.lines().enumerate() {
        let mut words = line.split_whitespace();
        if words.next() == Some("vertex") {
            vertices.push(
                three_numbers(words)
                    .ok_or_else(|| format!("line {}: 'vertex' needs three numbers", number + 1))?,
            );
        }
    }
    if vertices.is_empty() {
        return Err("ASCII STL without a vertex".into());
    }
    Ok(vertices)
}

/// The triangle count of a binary STL whose size matches it.
fn binary_stl_triangles(bytes: &[u8]) -> Option<usize> {
    let header: [u8; 4] = bytes.get(80..84)?.try_into().ok()?;
    let count = u32::from_le_bytes(header) as usize;
    (count > 0 && bytes.len() == 84 + 50 * count).then_some(count)
}

/// The vertices of `count` 50-byte binary STL triangle records (normal, three vertices, a
/// two-byte attribute; little-endian f32).
fn binary_stl_vertices(records: &[u8], count: usize) -> Vec<Vector3<f64>> {
    let float = |b: &[u8], k: usize| {
        f64::from(f32::from_le_bytes([
            b[4 * k],
            b[4 * k + 1],
            b[4 * k + 2],
            b[4 * k + 3],
        ]))
    };
    let mut vertices = Vec::with_capacity(3 * count);
    for record in records.chunks_exact(50).take(count) {
        for corner in 0..3 {
            let k = 3 + 3 * corner;
            vertices.push(Vector3::new(
                float(record, k),
                float(record, k + 1),
                float(record, k + 2),
            ));
        }
    }
    vertices
}

/// Vertices of a Wavefront OBJ text: its `v x y z [w]` lines.
pub fn parse_obj(text: &str) -> Result<Vec<Vector3<f64>>, String> {
    let mut vertices = Vec::new();
    for (number, line) in text.lines().enumerate() {
        let mut words = line.split_whitespace();
        if words.next() == Some("v") {
            vertices.push(
                three_numbers(words)
                    .ok_or_else(|| format!("line {}: 'v' needs three numbers", number + 1))?,
            );
        }
    }
    if vertices.is_empty() {
        return Err("OBJ without a 'v' line".into());
    }
    Ok(vertices)
}

/// Vertices of a COLLADA text: the `<float_array>` of positions of every geometry (ids
/// containing "position", case-insensitive), placed by the visual scene's nodes that
/// instantiate it (`<translate>`, `<rotate>`, `<scale>`, `<matrix>`, composed from the root
/// node down) and scaled by the file's `<unit meter="…">`. A file whose scene instantiates no
/// geometry gives its positions as written.
pub fn parse_dae(text: &str) -> Result<Vec<Vector3<f64>>, String> {
    let document = collada::read(text)?;
    let scale = document.unit;
    let placed: Vec<Vector3<f64>> = document
        .instances
        .iter()
        .filter_map(|(id, transform)| Some((document.positions.get(id)?, transform)))
        .flat_map(|(points, transform)| {
            points
                .iter()
                .map(move |p| transform.transform_point(&(*p).into()).coords * scale)
        })
        .collect();
    let vertices = if placed.is_empty() {
        document
            .positions
            .values()
            .flatten()
            .map(|p| p * scale)
            .collect()
    } else {
        placed
    };
    if vertices.is_empty() {
        return Err("no <float_array> of positions".into());
    }
    Ok(vertices)
}

/// The parts of a COLLADA document that place its vertices.
mod collada {
    use nalgebra::{Matrix4, Rotation3, Unit, Vector3};
    use std::collections::BTreeMap;
    use xml::reader::{EventReader, XmlEvent};

    pub struct Document {
        /// `<unit meter="…">` (1 when absent).
        pub unit: f64,
        /// The position arrays of each `<geometry id>`.
        pub positions: BTreeMap<String, Vec<Vector3<f64>>>,
        /// Each `<instance_geometry url="#id">` of the scene and its nodes' composed transform.
        pub instances: Vec<(String, Matrix4<f64>)>,
    }

    pub fn read(text: &str) -> Result<Document, String> {
        let mut document = Document {
            unit: 1.0,
            positions: BTreeMap::new(),
            instances: Vec::new(),
        };
        let mut geometry: Option<String> = None;
        // The transform of each open node, and whether each open element is a node.
        let mut nodes: Vec<Matrix4<f64>> = Vec::new();
        let mut open: Vec<String> = Vec::new();
        let mut collecting: Option<String> = None;
        let mut content = String::new();
        for event in EventReader::from_str(text) {
            match event.map_err(|e| e.to_string())? {
                XmlEvent::StartElement {
                    name, attributes, ..
                } => {
                    let attr = |key: &str| {
                        attributes
                            .iter()
                            .find(|a| a.name.local_name == key)
                            .map(|a| a.value.clone())
                    };
                    let tag = name.local_name;
                    match tag.as_str() {
                        "unit" => {
                            if let Some(m) = attr("meter") {
                                document.unit = m
                                    .trim()
                                    .parse()
                                    .map_err(|_| format!("<unit meter=\"{m}\">"))?;
                            }
                        }
                        "geometry" => geometry = attr("id"),
                        "float_array" => {
                            let id = attr("id").unwrap_or_default();
                            if geometry.is_some() && id.to_ascii_lowercase().contains("position") {
                                collecting = Some(id);
                                content.clear();
                            }
                        }
                        "node" => {
                            let parent = nodes.last().copied().unwrap_or_else(Matrix4::identity);
                            nodes.push(parent);
                        }
                        "translate" | "rotate" | "scale" | "matrix" if !nodes.is_empty() => {
                            collecting = Some(tag.clone());
                            content.clear();
                        }
                        "instance_geometry" if !nodes.is_empty() => {
                            if let Some(url) = attr("url") {
                                let transform = *nodes.last().expect("inside a node");
                                let id = url.trim_start_matches('#').to_string();
                                document.instances.push((id, transform));
                            }
                        }
                        _ => {}
                    }
                    open.push(tag);
                }
                XmlEvent::Characters(text) if collecting.is_some() => content.push_str(&text),
                XmlEvent::EndElement { .. } => {
                    let tag = open.pop().unwrap_or_default();
                    match tag.as_str() {
                        "geometry" => geometry = None,
                        "node" => {
                            nodes.pop();
                        }
                        "float_array" => {
                            if let (Some(id), Some(geometry)) = (collecting.take(), &geometry) {
                                let numbers = numbers(&content, &id)?;
                                let points = numbers
                                    .chunks_exact(3)
                                    .map(|c| Vector3::new(c[0], c[1], c[2]));
                                document
                                    .positions
                                    .entry(geometry.clone())
                                    .or_default()
                                    .extend(points);
                            }
                        }
                        "translate" | "rotate" | "scale" | "matrix" if collecting.is_some() => {
                            collecting = None;
                            let step = transform(&tag, &numbers(&content, &tag)?)?;
                            if let Some(node) = nodes.last_mut() {
                                *node *= step;
                            }
                        }
                        _ => {}
                    }
                }
                _ => {}
            }
        }
        Ok(document)
    }

    fn numbers(text: &str, what: &str) -> Result<Vec<f64>, String> {
        text.split_whitespace()
            .map(|w| w.parse::<f64>().map_err(|_| format!("'{w}' in <{what}>")))
            .collect()
    }

    /// The homogeneous transform of one COLLADA transform element.
    fn transform(tag: &str, n: &[f64]) -> Result<Matrix4<f64>, String> {
        let bad = || format!("<{tag}> with {} numbers", n.len());
        match (tag, n) {
            ("translate", [x, y, z]) => Ok(Matrix4::new_translation(&Vector3::new(*x, *y, *z))),
            ("scale", [x, y, z]) => Ok(Matrix4::new_nonuniform_scaling(&Vector3::new(*x, *y, *z))),
            ("rotate", [x, y, z, degrees]) => {
                let axis = Vector3::new(*x, *y, *z);
                match Unit::try_new(axis, 1e-12) {
                    Some(axis) => Ok(
                        Rotation3::from_axis_angle(&axis, degrees.to_radians()).to_homogeneous()
                    ),
                    None if *degrees == 0.0 => Ok(Matrix4::identity()),
                    None => Err(bad()),
                }
            }
            // Row-major, as COLLADA writes it.
            ("matrix", m) if m.len() == 16 => Ok(Matrix4::from_row_slice(m)),
            _ => Err(bad()),
        }
    }
}

fn three_numbers<'a>(mut words: impl Iterator<Item = &'a str>) -> Option<Vector3<f64>> {
    let mut next = || words.next()?.parse::<f64>().ok();
    Some(Vector3::new(next()?, next()?, next()?))
}
