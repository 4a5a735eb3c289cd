//! Writes the convex hull of every collision mesh of a URDF, simplified as the simulator
//! simplifies it ([`simplified_hull`], [`DEFAULT_MAX_HULL_VERTICES`]), as a binary STL of the
//! same file name: the simulator then builds the same shapes from these small files as from the
//! meshes.
//!
//! ```text
//! cargo run -p saffron-sim --release --example collision_hulls -- <urdf> <package root> <out dir>
//! ```
//!
//! `package://` names resolve against `<package root>` as [`resolve_mesh_path`] does.

use rapier3d_f64::math::Vector;
use rapier3d_f64::parry::transformation::try_convex_hull;
use saffron_sim::rapier::{
    read_mesh_vertices, resolve_mesh_path, simplified_hull, DEFAULT_MAX_HULL_VERTICES,
};
use std::path::{Path, PathBuf};

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let [_, urdf, root, out] = args.as_slice() else {
        eprintln!("usage: collision_hulls <urdf> <package root> <out dir>");
        std::process::exit(2);
    };
    let robot = urdf_rs::read_file(urdf).unwrap_or_else(|e| fail(&format!("{urdf}: {e}")));
    let urdf_dir = Path::new(urdf).parent().unwrap_or(Path::new("."));
    let roots = [PathBuf::from(root)];
    std::fs::create_dir_all(out).unwrap_or_else(|e| fail(&format!("{out}: {e}")));
    let (mut written, mut vertices_in, mut vertices_out) = (0, 0, 0);
    for collision in robot.links.iter().flat_map(|l| &l.collision) {
        let urdf_rs::Geometry::Mesh { filename, .. } = &collision.geometry else {
            continue;
        };
        let Some(path) = resolve_mesh_path(filename, urdf_dir, &roots) else {
            fail(&format!("{filename}: not found"))
        };
        let points = read_mesh_vertices(&path).unwrap_or_else(|e| fail(&e.to_string()));
        let simplified: Vec<Vector> = simplified_hull(&points, DEFAULT_MAX_HULL_VERTICES)
            .unwrap_or_else(|e| fail(&format!("{filename}: {e}")))
            .iter()
            .map(|v| Vector::new(v.x, v.y, v.z))
            .collect();
        let (hull, triangles) =
            try_convex_hull(&simplified).unwrap_or_else(|e| fail(&format!("{filename}: {e:?}")));
        let name = path.file_name().expect("a file");
        let target = Path::new(out).join(name);
        std::fs::write(&target, binary_stl(&hull, &triangles))
            .unwrap_or_else(|e| fail(&format!("{}: {e}", target.display())));
        written += 1;
        vertices_in += points.len();
        vertices_out += hull.len();
    }
    println!("{written} hulls written to {out}: {vertices_in} mesh vertices, {vertices_out} hull vertices");
}

fn fail(message: &str) -> ! {
    eprintln!("error: {message}");
    std::process::exit(1)
}

/// A binary STL of the triangles (zero normals: readers recompute them from the winding).
fn binary_stl(vertices: &[Vector], triangles: &[[u32; 3]]) -> Vec<u8> {
    let mut bytes = Vec::with_capacity(84 + 50 * triangles.len());
    let mut header = b"convex hull of a collision mesh".to_vec();
    header.resize(80, b' ');
    bytes.extend(header);
    bytes.extend((triangles.len() as u32).to_le_bytes());
    for triangle in triangles {
        bytes.extend([0u8; 12]);
        for &i in triangle {
            let v = vertices[i as usize];
            for x in [v.x, v.y, v.z] {
                bytes.extend((x as f32).to_le_bytes());
            }
        }
        bytes.extend([0u8; 2]);
    }
    bytes
}
