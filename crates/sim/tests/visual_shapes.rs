//! Visual shapes for drawing: URDF visual primitives with their materials' colours, visual
//! meshes as convex hulls, and collision shapes for the links whose visuals cannot be drawn.

use saffron_multibody::{load_urdf, Root};
use saffron_sim::rapier::{visual_shapes_from_urdf, LinkShapeOptions, Shape};

const BIPED: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../models/biped.urdf");
const G1: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../../tests/fixtures/robots/humanoid/g1_29dof_with_hand_rev_1_0.urdf"
);

#[test]
fn biped_is_drawn_from_its_visual_primitives_in_their_named_materials() {
    let model = load_urdf(BIPED, Root::FreeFlyer).unwrap();
    let visuals = visual_shapes_from_urdf(BIPED, &model, &LinkShapeOptions::default()).unwrap();
    let text = std::fs::read_to_string(BIPED).unwrap();
    assert_eq!(visuals.shapes.len(), text.matches("<visual>").count());
    assert!(visuals.shapes.iter().all(|s| s.from_visual));
    assert!(visuals.skipped_meshes.is_empty() && visuals.warnings.is_empty());
    // `<material name="grey"/>` refers to the robot-level material of that name.
    assert!(visuals.shapes.iter().all(|s| s.rgba.is_some()));
    let mut colours: Vec<String> = visuals
        .shapes
        .iter()
        .map(|s| format!("{:?}", s.rgba.unwrap()))
        .collect();
    colours.sort();
    colours.dedup();
    assert_eq!(colours.len(), 2, "{colours:?}");
    assert!(visuals
        .shapes
        .iter()
        .all(|s| matches!(s.shape.shape, Shape::Box { .. } | Shape::Cylinder { .. })));
}

#[test]
fn g1_meshes_are_hulls_and_links_without_drawable_visuals_show_their_collision_shapes() {
    let model = load_urdf(G1, Root::FreeFlyer).unwrap();
    let options = LinkShapeOptions {
        ros_package_path: false,
        ..LinkShapeOptions::default()
    };
    let visuals = visual_shapes_from_urdf(G1, &model, &options).unwrap();
    let text = std::fs::read_to_string(G1).unwrap();
    let declared = text.matches("<visual>").count();
    let hulls = visuals
        .shapes
        .iter()
        .filter(|s| s.from_visual && matches!(s.shape.shape, Shape::ConvexHull { .. }))
        .count();
    // Every visual is a mesh: drawn as a hull when its file is in the fixtures, else listed.
    assert_eq!(hulls + visuals.skipped_meshes.len(), declared);
    assert!(hulls > 30 && !visuals.skipped_meshes.is_empty(), "{hulls}");
    for shape in &visuals.shapes {
        if let Shape::ConvexHull { points } = &shape.shape.shape {
            assert!(points.len() <= options.max_hull_vertices);
        }
    }
    // Each body with mass is drawn; stand-ins only where a body has no drawn visual.
    let drawn = |body: usize, visual: bool| {
        visuals
            .shapes
            .iter()
            .any(|s| s.shape.body == Some(body) && s.from_visual == visual)
    };
    for body in 0..model.njoints() {
        if model.inertias()[body].mass > 0.0 {
            assert!(drawn(body, true) || drawn(body, false), "body {body}");
        }
        assert!(!(drawn(body, true) && drawn(body, false)), "body {body}");
    }
    assert!(
        (0..model.njoints()).any(|b| drawn(b, false)),
        "some stand-ins"
    );
}
