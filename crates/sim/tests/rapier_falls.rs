//! Real falls: robots whose every link collides, dropped torque-free and tilted, end lying on the
//! ground, not through it.

use nalgebra::{DVector, UnitQuaternion, Vector3};
use saffron_multibody::{forward_kinematics_positions, load_urdf, Data, Model, Root};
use saffron_sim::rapier::{
    collision_shapes_from_urdf, link_shapes_from_urdf, ContactShape, LinkShapeOptions,
    RapierOptions, RapierSim, Shape,
};

const BIPED: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../models/biped.urdf");
const G1: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../../tests/fixtures/robots/humanoid/g1_29dof_with_hand_rev_1_0.urdf"
);

/// Height of the lowest point of `shape` with its body at `data`'s configuration.
fn lowest_point(data: &Data, shape: &ContactShape) -> f64 {
    let pose = data.o_m_i[shape.body.expect("robot shapes move")].compose(&shape.placement);
    let axis_z = pose.rotation[(2, 2)];
    let centre = pose.translation.z;
    match &shape.shape {
        Shape::Box { half_extents: h } => (0..8)
            .map(|k| {
                let sign = |bit: usize| if k >> bit & 1 == 0 { -1.0 } else { 1.0 };
                pose.act_point(&Vector3::new(sign(0) * h.x, sign(1) * h.y, sign(2) * h.z))
                    .z
            })
            .fold(f64::INFINITY, f64::min),
        Shape::Sphere { radius } => centre - radius,
        Shape::Capsule {
            radius,
            half_height,
        } => centre - half_height * axis_z.abs() - radius,
        Shape::Cylinder {
            radius,
            half_height,
        } => centre - half_height * axis_z.abs() - radius * (1.0 - axis_z * axis_z).sqrt(),
        Shape::ConvexHull { points } => points
            .iter()
            .map(|p| pose.act_point(p).z)
            .fold(f64::INFINITY, f64::min),
    }
}

fn lowest(model: &Model, q: &DVector<f64>, shapes: &[ContactShape]) -> f64 {
    let mut data = Data::new(model);
    forward_kinematics_positions(model, &mut data, q.as_slice());
    shapes
        .iter()
        .map(|s| lowest_point(&data, s))
        .fold(f64::INFINITY, f64::min)
}

/// How a torque-free drop ended.
struct Landing {
    /// Lowest point of all the shapes at the end (m; the ground is at 0).
    lowest: f64,
    /// Lowest point over the whole run.
    lowest_ever: f64,
    base_height: f64,
    /// Base linear speed (m/s) and angular speed (rad/s) at the end.
    base_speed: f64,
    base_spin: f64,
    /// Bodies touching the ground at the end, and how many of them are not `feet`.
    touching: usize,
    others_touching: usize,
}

/// Drops the model, joints at zero and torque-free, its base tilted by `tilt` (rotation vector,
/// rad), its lowest point `height` above the ground, for `seconds`.
fn drop(model: &Model, shapes: &[ContactShape], feet: &[&str], tilt: Vector3<f64>) -> Landing {
    let (height, seconds) = (0.5, 4.0);
    let options = RapierOptions {
        contact_shapes: shapes.to_vec(),
        ..RapierOptions::default()
    };
    let mut sim = RapierSim::new(model, &options).unwrap();
    let mut q = model.neutral();
    let rotation = UnitQuaternion::from_scaled_axis(tilt);
    q.as_mut_slice()[3..7].copy_from_slice(rotation.as_ref().coords.as_slice());
    q[2] += height - lowest(model, &q, shapes);
    sim.set_state(q.as_slice(), DVector::zeros(model.nv()).as_slice())
        .unwrap();
    let steps = (seconds / sim.dt()).round() as usize;
    let mut lowest_ever = f64::INFINITY;
    for k in 0..steps {
        sim.step().unwrap();
        if k % 10 == 0 {
            lowest_ever = lowest_ever.min(lowest(model, sim.state().0, shapes));
        }
    }
    let (q, v) = sim.state();
    let feet: Vec<usize> = feet.iter().map(|f| model.joint_id(f).unwrap()).collect();
    let touching: Vec<usize> = sim
        .contacts()
        .iter()
        .filter(|c| c.in_contact)
        .map(|c| c.body)
        .collect();
    Landing {
        lowest: lowest(model, q, shapes),
        lowest_ever,
        base_height: q[2],
        base_speed: v.rows(0, 3).norm(),
        base_spin: v.rows(3, 3).norm(),
        touching: touching.len(),
        others_touching: touching.iter().filter(|b| !feet.contains(b)).count(),
    }
}

fn print(label: &str, l: &Landing) {
    println!(
        "{label}: lowest point {:.4} m at the end, {:.4} m over the run; base at {:.3} m, \
         |v| {:.2e} m/s, |ω| {:.2e} rad/s; {} bodies touch the ground, {} of them not feet",
        l.lowest,
        l.lowest_ever,
        l.base_height,
        l.base_speed,
        l.base_spin,
        l.touching,
        l.others_touching
    );
}

const BIPED_FEET: [&str; 2] = ["left_ankle_roll_joint", "right_ankle_roll_joint"];
/// Tilted 0.6 rad about x and 0.3 rad about y: it lands on its side.
const TILT: [f64; 3] = [0.6, 0.3, 0.0];

/// The biped (two URDF collision boxes, fitted capsules on its 27 other bodies) dropped from
/// 0.5 m ends lying on the ground: after 4 s no point of any shape is more than 5 mm below it
/// (rapier's soft contacts let shapes sink under load; 2.5 cm over the run, for the impacts:
/// measured 0.6 mm on the biped, 1.6 cm on the G1's hands and arms), the base is at rest
/// (|v| < 2 cm/s, |ω| < 0.1 rad/s) and bodies other than the feet report contact. With the URDF's
/// two boxes alone the same drop ends with the pelvis under the ground.
#[test]
fn the_biped_falls_onto_the_ground() {
    let model = load_urdf(BIPED, Root::FreeFlyer).unwrap();
    let options = LinkShapeOptions {
        ros_package_path: false,
        ..LinkShapeOptions::default()
    };
    let shapes = link_shapes_from_urdf(BIPED, &model, &options).unwrap();
    println!(
        "biped: {} shapes ({} fitted capsules) on {} bodies",
        shapes.shapes.len(),
        shapes.capsules,
        model.njoints()
    );
    assert!(shapes.skipped_meshes.is_empty() && shapes.warnings.is_empty());
    let landing = drop(&model, &shapes.shapes, &BIPED_FEET, Vector3::from(TILT));
    print("biped, every link", &landing);
    assert!(landing.lowest > -0.005 && landing.lowest_ever > -0.025);
    assert!(landing.base_speed < 0.02 && landing.base_spin < 0.1);
    assert!(landing.others_touching >= 2);

    let (feet_only, _) = collision_shapes_from_urdf(BIPED, &model).unwrap();
    let through = drop(&model, &feet_only, &BIPED_FEET, Vector3::from(TILT));
    print("biped, feet boxes only", &through);
    assert!(through.base_height < 0.0);
}

/// The G1 (its 38 collision meshes as convex hulls, the URDF's primitives, capsules on the two
/// waist links) dropped the same way ends lying on the ground, under the same criteria.
#[test]
fn the_g1_falls_onto_the_ground() {
    let model = load_urdf(G1, Root::FreeFlyer).unwrap();
    let options = LinkShapeOptions {
        ros_package_path: false,
        ..LinkShapeOptions::default()
    };
    let shapes = link_shapes_from_urdf(G1, &model, &options).unwrap();
    println!(
        "G1: {} shapes ({} hulls, {} capsules) on {} bodies",
        shapes.shapes.len(),
        shapes.hulls,
        shapes.capsules,
        model.njoints()
    );
    assert_eq!(shapes.hulls, 38);
    let feet = ["left_ankle_roll_joint", "right_ankle_roll_joint"];
    let landing = drop(&model, &shapes.shapes, &feet, Vector3::from(TILT));
    print("G1, every link", &landing);
    assert!(landing.lowest > -0.005 && landing.lowest_ever > -0.025);
    assert!(landing.base_speed < 0.02 && landing.base_spin < 0.1);
    assert!(landing.others_touching >= 2);
}

/// The shapes add no mass: with every link's shapes attached, each rapier body's mass and
/// rotational inertia (reconstructed by rapier, about its centre of mass, in the body frame)
/// equal the model's, to 1e-12 of the largest tensor entry.
#[test]
fn shapes_leave_the_inertias_intact() {
    let model = load_urdf(G1, Root::FreeFlyer).unwrap();
    let shapes = link_shapes_from_urdf(G1, &model, &LinkShapeOptions::default()).unwrap();
    let options = RapierOptions {
        contact_shapes: shapes.shapes,
        ..RapierOptions::default()
    };
    let sim = RapierSim::new(&model, &options).unwrap();
    let mut worst = 0.0f64;
    for ((_, body), inertia) in sim.world().bodies.iter().zip(model.inertias()) {
        let mprops = &body.mass_properties().local_mprops;
        let tensor = mprops.reconstruct_inertia_matrix().to_cols_array();
        let expected = inertia.rotational;
        let scale = expected.amax();
        let error = (0..9)
            .map(|k| (tensor[k] - expected[(k % 3, k / 3)]).abs())
            .fold(0.0, f64::max)
            / scale;
        worst = worst.max(error);
        assert!((mprops.mass() - inertia.mass).abs() <= 1e-12 * inertia.mass);
    }
    println!("worst relative tensor error with every link's shapes: {worst:.2e}");
    assert!(worst <= 1e-12, "{worst:e}");
}
