//! Collision meshes: the STL, OBJ and DAE readers on a small cube, `package://` resolution, and
//! URDF meshes becoming convex hulls (or counted warnings when they cannot be read).

use nalgebra::Vector3;
use saffron_multibody::{load_urdf, Root};
use saffron_sim::rapier::{
    link_shapes_from_urdf, parse_dae, parse_stl, read_mesh_vertices, resolve_mesh_path,
    visual_shapes_from_urdf, LinkShapeOptions, MeshError, RapierOptions, RapierSim, Shape,
};
use std::path::{Path, PathBuf};

const MESHES: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../tests/fixtures/meshes");
const G1: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../../tests/fixtures/robots/humanoid/g1_29dof_with_hand_rev_1_0.urdf"
);

/// The fixture cube's corners: x ∈ [0, 0.2], y ∈ [−0.1, 0.1], z ∈ [−0.05, 0.15].
fn cube_bounds() -> (Vector3<f64>, Vector3<f64>) {
    (Vector3::new(0.0, -0.1, -0.05), Vector3::new(0.2, 0.1, 0.15))
}

/// Distinct points (to f32 precision, the files' own) and their bounding box.
fn summary(vertices: &[Vector3<f64>]) -> (usize, Vector3<f64>, Vector3<f64>) {
    let mut distinct: Vec<Vector3<f64>> = Vec::new();
    for v in vertices {
        if distinct.iter().all(|d| (d - v).amax() > 1e-6) {
            distinct.push(*v);
        }
    }
    let lo = vertices
        .iter()
        .fold(Vector3::repeat(f64::INFINITY), |a, v| a.inf(v));
    let hi = vertices
        .iter()
        .fold(Vector3::repeat(f64::NEG_INFINITY), |a, v| a.sup(v));
    (distinct.len(), lo, hi)
}

/// Binary STL (12 triangles: 36 vertices), ASCII STL (the same) and OBJ (its 8 `v` lines) all
/// give the cube's 8 corners and its bounds to f32 precision.
#[test]
fn stl_and_obj_readers_give_the_cube() {
    let (lo, hi) = cube_bounds();
    for (file, count) in [
        ("cube_binary.stl", 36),
        ("cube_ascii.stl", 36),
        ("cube.obj", 8),
    ] {
        let vertices = read_mesh_vertices(&Path::new(MESHES).join(file)).unwrap();
        let (distinct, min, max) = summary(&vertices);
        println!("{file}: {} vertices, {distinct} distinct", vertices.len());
        assert_eq!(vertices.len(), count, "{file}");
        assert_eq!(distinct, 8, "{file}");
        assert!(
            (min - lo).amax() < 1e-7 && (max - hi).amax() < 1e-7,
            "{file}"
        );
    }
}

/// A binary STL whose header starts with "solid" (as many exporters write) is still read as
/// binary; truncated or garbage files are errors naming the file, not panics.
#[test]
fn stl_edge_cases_are_handled() {
    let mut bytes = std::fs::read(Path::new(MESHES).join("cube_binary.stl")).unwrap();
    bytes[..5].copy_from_slice(b"solid");
    assert_eq!(parse_stl(&bytes).unwrap().len(), 36);
    assert!(parse_stl(&bytes[..bytes.len() - 1]).is_err());
    assert!(parse_stl(b"").is_err());
    assert!(parse_stl(b"solid x\n vertex 1 2\nendsolid").is_err());

    let dir = scratch_dir("stl_edge_cases");
    let garbage = dir.join("garbage.stl");
    std::fs::write(&garbage, [0xffu8; 100]).unwrap();
    let error = read_mesh_vertices(&garbage).unwrap_err();
    println!("{error}");
    assert!(matches!(&error, MeshError::Parse { path, .. } if path.contains("garbage.stl")));
    let other = dir.join("mesh.ply");
    std::fs::write(&other, "ply").unwrap();
    assert!(matches!(
        read_mesh_vertices(&other),
        Err(MeshError::Unsupported { .. })
    ));
}

/// A COLLADA document: one geometry's positions array (other arrays ignored), placed by the
/// nodes instantiating it.
fn collada(unit: f64, nodes: &str) -> String {
    format!(
        r#"<?xml version="1.0"?><COLLADA><asset><unit name="u" meter="{unit}"/></asset>
      <library_geometries><geometry id="Cube-mesh"><mesh>
        <source id="Cube-mesh-positions"><float_array id="Cube-mesh-positions-array" count="12">0 0 0 100 0 0 0 100 0 0 0 100</float_array></source>
        <source id="Cube-mesh-normals"><float_array id="Cube-mesh-normals-array" count="3">0 0 1</float_array></source>
      </mesh></geometry></library_geometries>
      <library_visual_scenes><visual_scene id="Scene">{nodes}</visual_scene></library_visual_scenes></COLLADA>"#
    )
}

/// The positions array scaled by `<unit meter>`, as written when no node instantiates it.
#[test]
fn dae_positions_are_read() {
    let vertices = parse_dae(&collada(0.01, "")).unwrap();
    assert_eq!(vertices.len(), 4);
    assert!((vertices[1] - Vector3::new(1.0, 0.0, 0.0)).norm() < 1e-12);
    assert!(parse_dae("<COLLADA/>").is_err());
    assert!(parse_dae("<COLLADA><unclosed></COLLADA>").is_err());
}

/// Node transforms (nested, composed from the root down: translate, rotate in degrees, scale,
/// matrix) place the instantiated geometry, as exporters write meshes in centimetres with a
/// `<scale>0.01 …</scale>` node.
#[test]
fn dae_node_transforms_place_the_vertices() {
    let scaled = collada(
        1.0,
        r##"<node id="n"><translate>0 0 1</translate><rotate>0 0 1 90</rotate><scale>0.01 0.01 0.01</scale>
             <instance_geometry url="#Cube-mesh"/></node>"##,
    );
    let vertices = parse_dae(&scaled).unwrap();
    assert_eq!(vertices.len(), 4);
    // (100, 0, 0) scaled to (1, 0, 0), turned 90° about z to (0, 1, 0), lifted by 1.
    for (got, expected) in vertices.iter().zip([
        Vector3::new(0.0, 0.0, 1.0),
        Vector3::new(0.0, 1.0, 1.0),
        Vector3::new(-1.0, 0.0, 1.0),
        Vector3::new(0.0, 0.0, 2.0),
    ]) {
        assert!((got - expected).norm() < 1e-12, "{got} vs {expected}");
    }
    let nested = collada(
        0.5,
        r##"<node id="outer"><matrix>1 0 0 2  0 1 0 0  0 0 1 0  0 0 0 1</matrix>
             <node id="inner"><scale>0.01 0.01 0.01</scale><instance_geometry url="#Cube-mesh"/></node>
           </node>"##,
    );
    let vertices = parse_dae(&nested).unwrap();
    // (100, 0, 0) → (1, 0, 0) → (3, 0, 0), then half a metre per unit.
    assert!((vertices[1] - Vector3::new(1.5, 0.0, 0.0)).norm() < 1e-12);
    let bad = collada(
        1.0,
        r##"<node><rotate>0 0 1</rotate><instance_geometry url="#Cube-mesh"/></node>"##,
    );
    assert!(parse_dae(&bad).unwrap_err().contains("rotate"));
}

/// `package://pkg/rest` resolves against a package directory list (a root holding `pkg`, or
/// `pkg` itself), then near the URDF; unknown packages and missing files resolve to nothing.
#[test]
fn package_urls_resolve() {
    let dir = scratch_dir("package_urls");
    let share = dir.join("share");
    let meshes = share.join("my_robot").join("meshes");
    std::fs::create_dir_all(&meshes).unwrap();
    std::fs::copy(Path::new(MESHES).join("cube.obj"), meshes.join("cube.obj")).unwrap();
    let url = "package://my_robot/meshes/cube.obj";
    let elsewhere = dir.join("urdf");
    std::fs::create_dir_all(&elsewhere).unwrap();
    let expected = Some(meshes.join("cube.obj"));
    assert_eq!(
        resolve_mesh_path(url, &elsewhere, std::slice::from_ref(&share)),
        expected
    );
    assert_eq!(
        resolve_mesh_path(
            url,
            &elsewhere,
            &[dir.join("nothing"), share.join("my_robot")]
        ),
        expected
    );
    assert_eq!(resolve_mesh_path(url, &elsewhere, &[]), None);
    // A URDF in my_robot/urdf finds ../meshes/cube.obj without any package directory.
    let urdf_dir = share.join("my_robot").join("urdf");
    std::fs::create_dir_all(&urdf_dir).unwrap();
    assert_eq!(resolve_mesh_path(url, &urdf_dir, &[]), expected);
    assert_eq!(
        resolve_mesh_path(
            "package://my_robot",
            &urdf_dir,
            std::slice::from_ref(&share)
        ),
        None
    );
    assert_eq!(
        resolve_mesh_path("meshes/cube.obj", &share.join("my_robot"), &[]),
        expected
    );
}

/// A two-link URDF whose links carry the cube as a `package://` mesh, one scaled by 2, and a
/// mesh that does not exist: two hulls built (the scaled one twice the size), the missing mesh
/// counted in one summary line naming it, and its link given a fitted capsule instead; the
/// shapes build a simulator.
#[test]
fn urdf_meshes_become_hulls_and_missing_ones_are_counted() {
    let dir = scratch_dir("urdf_meshes");
    let package = dir.join("cube_robot");
    std::fs::create_dir_all(package.join("meshes")).unwrap();
    std::fs::copy(
        Path::new(MESHES).join("cube_binary.stl"),
        package.join("meshes").join("cube.STL"),
    )
    .unwrap();
    let link = |name: &str, mesh: &str, scale: &str| {
        format!(
            r#"<link name="{name}"><inertial><mass value="1"/>
              <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.002"/></inertial>
              <collision><geometry><mesh filename="{mesh}" {scale}/></geometry></collision></link>"#
        )
    };
    let urdf = format!(
        r#"<robot name="cubes">{}{}{}
          <joint name="j1" type="revolute"><parent link="a"/><child link="b"/>
            <origin xyz="0 0 -0.3"/><axis xyz="0 1 0"/><limit effort="1" velocity="1"/></joint>
          <joint name="j2" type="revolute"><parent link="b"/><child link="c"/>
            <origin xyz="0 0 -0.3"/><axis xyz="0 1 0"/><limit effort="1" velocity="1"/></joint>
        </robot>"#,
        link("a", "package://cube_robot/meshes/cube.STL", ""),
        link(
            "b",
            "package://cube_robot/meshes/cube.STL",
            r#"scale="2 2 2""#
        ),
        link("c", "package://cube_robot/meshes/missing.stl", ""),
    );
    let path = dir.join("urdf").join("cubes.urdf");
    std::fs::create_dir_all(path.parent().unwrap()).unwrap();
    std::fs::write(&path, urdf).unwrap();
    let model = load_urdf(&path, Root::FreeFlyer).unwrap();
    let options = LinkShapeOptions {
        package_path: vec![dir.clone()],
        ros_package_path: false,
        ..LinkShapeOptions::default()
    };
    let shapes = link_shapes_from_urdf(&path, &model, &options).unwrap();
    let summary_line = shapes.skipped_meshes_summary().unwrap();
    println!(
        "{} hulls, {} capsules; {summary_line}",
        shapes.hulls, shapes.capsules
    );
    assert_eq!((shapes.hulls, shapes.capsules), (2, 1));
    assert_eq!(shapes.skipped_meshes.len(), 1);
    assert!(summary_line.starts_with("1 collision mesh(es) skipped"));
    assert!(summary_line.contains("missing.stl"));
    assert!(shapes.warnings.is_empty(), "{:?}", shapes.warnings);
    let extent = |body: usize| {
        let s = shapes.shapes.iter().find(|s| s.body == Some(body)).unwrap();
        let Shape::ConvexHull { points } = &s.shape else {
            panic!("body {body}: {:?}", s.shape)
        };
        let (distinct, lo, hi) = summary(points);
        assert_eq!(distinct, 8, "a cube's hull has its 8 corners");
        hi - lo
    };
    let b = model.joint_id("j1").unwrap();
    assert!((extent(0) - Vector3::new(0.2, 0.2, 0.2)).amax() < 1e-6);
    assert!((extent(b) - Vector3::new(0.4, 0.4, 0.4)).amax() < 1e-6);
    let c = model.joint_id("j2").unwrap();
    assert!(matches!(
        shapes
            .shapes
            .iter()
            .find(|s| s.body == Some(c))
            .unwrap()
            .shape,
        Shape::Capsule { .. }
    ));
    // Without the package directory nothing is found; the load still succeeds.
    let alone = link_shapes_from_urdf(
        &path,
        &model,
        &LinkShapeOptions {
            ros_package_path: false,
            ..LinkShapeOptions::default()
        },
    )
    .unwrap();
    assert_eq!(
        (alone.hulls, alone.skipped_meshes.len(), alone.capsules),
        (0, 3, 3)
    );
    let sim_options = RapierOptions {
        contact_shapes: shapes.shapes,
        ..RapierOptions::default()
    };
    RapierSim::new(&model, &sim_options).unwrap();
}

/// The G1's 38 collision meshes, resolved near its URDF (`meshes/`, their convex hulls), all
/// become hulls; with the four foot spheres and the arms' cylinders and boxes every body with
/// mass has a shape except the two waist links, which get capsules.
#[test]
fn the_g1_meshes_become_hulls() {
    let model = load_urdf(G1, Root::FreeFlyer).unwrap();
    let options = LinkShapeOptions {
        ros_package_path: false,
        ..LinkShapeOptions::default()
    };
    let shapes = link_shapes_from_urdf(G1, &model, &options).unwrap();
    let text = std::fs::read_to_string(G1).unwrap();
    let meshes = text.matches("<mesh").count() - visual_meshes(&text);
    println!(
        "G1: {} shapes, {} hulls ({meshes} collision meshes in the URDF), {} capsules, skipped: {:?}",
        shapes.shapes.len(),
        shapes.hulls,
        shapes.capsules,
        shapes.skipped_meshes_summary()
    );
    assert_eq!(shapes.hulls, 38);
    assert_eq!(shapes.hulls, meshes);
    assert!(shapes.skipped_meshes.is_empty());
    assert_eq!(shapes.capsules, 2);
    for name in ["waist_yaw_joint", "waist_roll_joint"] {
        let body = model.joint_id(name).unwrap();
        assert!(shapes
            .shapes
            .iter()
            .any(|s| s.body == Some(body) && matches!(s.shape, Shape::Capsule { .. })));
    }
}

/// Meshes inside `<visual>` elements.
fn visual_meshes(text: &str) -> usize {
    text.split("<visual")
        .skip(1)
        .filter(|v| v.split("</visual>").next().unwrap_or("").contains("<mesh"))
        .count()
}

fn scratch_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("saffron_meshes_{name}_{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// What urdfdom ignores never fails the shapes either: a `<texture/>` without a filename in the
/// visuals' materials loads, and its boxes and cylinders are drawn and collide.
#[test]
fn shapes_read_urdfs_with_textures_without_filenames() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../multibody/tests/fixtures/texture_without_filename.urdf");
    let model = load_urdf(&path, Root::Fixed).unwrap();
    let options = LinkShapeOptions::default();
    let visuals = visual_shapes_from_urdf(&path, &model, &options).expect("visuals load");
    assert!(
        visuals.shapes.len() >= 2,
        "{} visual shapes",
        visuals.shapes.len()
    );
    link_shapes_from_urdf(&path, &model, &options).expect("collision shapes load");
}
