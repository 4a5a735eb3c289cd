//! The Rust side of the Python package's bit-for-bit tests: every multibody algorithm on the
//! fixture robots and the biped's whole-body controller in a user's loop, computed here and
//! compared with the committed `tests/fixtures/python/reference.json` as text (shortest
//! round-trip decimals, so equal text is equal bits). The Python tests
//! (`crates/python/tests/`) compute the same through the extension and compare with the same
//! file bit for bit. `SAFFRON_BLESS=1 cargo test --test python_reference` rewrites the file.

mod common;

use common::{fixture, load_fixture_model, repo_path};
use nalgebra::{DVector, Matrix6xX};
use rand::rngs::StdRng;
use rand::SeedableRng;
use saffron::control::reference::WholeBodyTask;
use saffron::control::whole_body::{WholeBodyConfig, WholeBodyController, WholeBodyKind};
use saffron::multibody::{self as mb, load_urdf, Data, Model, Root};
use saffron::sim::standing::stand_on_ground;
use serde_json::{json, Value};

/// Robots (by Pinocchio fixture name) and the seed of their random state.
const ROBOTS: [(&str, u64); 6] = [
    ("humanoid", 11),
    ("anymal_c", 12),
    ("solo12", 13),
    ("panda", 14),
    ("pr2", 15),
    ("saff", 16),
];

fn rows<R: nalgebra::Dim, C: nalgebra::Dim, S: nalgebra::RawStorage<f64, R, C>>(
    m: &nalgebra::Matrix<f64, R, C, S>,
) -> Value {
    let rows: Vec<Vec<f64>> = (0..m.nrows())
        .map(|i| (0..m.ncols()).map(|j| m[(i, j)]).collect())
        .collect();
    json!(rows)
}

fn vector(x: &[f64]) -> Value {
    json!(x)
}

/// Every algorithm the package exposes at a random state of `model` from `seed`.
fn dynamics(name: &str, urdf: &str, root: &str, model: &Model, seed: u64) -> Value {
    let mut rng = StdRng::seed_from_u64(seed);
    let q = mb::random_configuration(model, &mut rng);
    let v = mb::random_tangent(model, &mut rng, 1.0);
    let a = mb::random_tangent(model, &mut rng, 1.0);
    let tau = mb::random_tangent(model, &mut rng, 10.0);
    let (q, v, a, tau) = (q.as_slice(), v.as_slice(), a.as_slice(), tau.as_slice());
    let mut data = Data::new(model);
    let mut frames = serde_json::Map::new();
    let picked = [1.min(model.frames().len() - 1), model.frames().len() - 1];
    for &id in &picked {
        let mut jacobian = Matrix6xX::zeros(model.nv());
        mb::compute_frame_jacobian(model, &mut data, q, id, &mut jacobian);
        mb::forward_kinematics_positions(model, &mut data, q);
        mb::update_frame_placements(model, &mut data);
        let placement = data.o_m_f[id];
        frames.insert(
            model.frames()[id].name.clone(),
            json!({
                "rotation": rows(&placement.rotation),
                "translation": vector(placement.translation.as_slice()),
                "jacobian": rows(&jacobian),
            }),
        );
    }
    let mut q_next = vec![0.0; model.nq()];
    mb::integrate(model, q, v, 0.01, &mut q_next);
    let zero = vec![0.0; model.nv()];
    mb::forward_kinematics(model, &mut data, q, v, &zero);
    let kinetic_energy = mb::kinetic_energy(model, &data);
    json!({
        "robot": name,
        "urdf": urdf,
        "root": root,
        "seed": seed,
        "q": vector(q),
        "v": vector(v),
        "a": vector(a),
        "tau": vector(tau),
        "neutral": vector(model.neutral().as_slice()),
        "total_mass": model.total_mass(),
        "crba": rows(mb::crba(model, &mut data, q)),
        "rnea": vector(mb::rnea(model, &mut data, q, v, a).as_slice()),
        "aba": vector(mb::aba(model, &mut data, q, v, tau).as_slice()),
        "nonlinear_effects": vector(mb::nonlinear_effects(model, &mut data, q, v).as_slice()),
        "gravity_torques": vector(mb::gravity_torques(model, &mut data, q).as_slice()),
        "center_of_mass": vector(mb::center_of_mass(model, &mut data, q).as_slice()),
        "com_jacobian": rows(mb::com_jacobian(model, &mut data, q)),
        "centroidal_momentum_matrix": rows(mb::centroidal_momentum_matrix(model, &mut data, q)),
        "kinetic_energy": kinetic_energy,
        "integrate": { "dt": 0.01, "q_next": vector(&q_next) },
        "frames": Value::Object(frames),
    })
}

/// The biped in a mild crouch on the ground (as `examples/standing_loop.rs` stands it).
pub fn crouched_biped(model: &Model) -> DVector<f64> {
    let mut q = model.neutral();
    for side in ["left", "right"] {
        for (joint, angle) in [("hip_pitch", -0.3), ("knee", 0.6), ("ankle_pitch", -0.3)] {
            let j = model.joint_id(&format!("{side}_{joint}_joint")).unwrap();
            q[model.joints()[j].idx_q] = angle;
        }
    }
    stand_on_ground(model, q.as_slice(), "left_sole").unwrap()
}

/// Whole-body RCF on the biped with default gains, built at the crouch at rest; five cycles
/// at nearby states with a moving CoM reference.
fn controller() -> Value {
    let model = load_urdf(repo_path("models/biped.urdf"), Root::FreeFlyer).unwrap();
    let mut data = Data::new(&model);
    let q0 = crouched_biped(&model);
    let rest = vec![0.0; model.nv()];
    let feet = ["left_sole", "right_sole"];
    let config = WholeBodyConfig::standing(&feet, (0.20, 0.12));
    let mut controller = WholeBodyController::new(
        &model,
        &mut data,
        &config,
        WholeBodyKind::Rcf,
        q0.as_slice(),
        &rest,
    )
    .unwrap();
    let com0 = controller
        .initial_value(WholeBodyTask::Com)
        .unwrap()
        .clone();
    let mut cycles = Vec::new();
    for k in 0..5 {
        let v: Vec<f64> = (0..model.nv())
            .map(|i| 0.05 * ((i + 3 * k) as f64).sin())
            .collect();
        let mut q = vec![0.0; model.nq()];
        mb::integrate(&model, q0.as_slice(), &v, 0.02 * k as f64, &mut q);
        let mut com = com0.clone();
        com[1] += 0.005 * k as f64;
        let (velocity, acceleration) = ([0.0, 0.01, 0.0], [0.0, 0.0, -0.02]);
        controller
            .set_reference(WholeBodyTask::Com, com.as_slice(), &velocity, &acceleration)
            .unwrap();
        let tau = controller
            .compute_references(&model, &mut data, &q, &v)
            .unwrap()
            .clone();
        let mut error = [0.0; 3];
        controller
            .task_error(WholeBodyTask::Com, &mut error)
            .unwrap();
        cycles.push(json!({
            "q": vector(&q),
            "v": vector(&v),
            "com_reference": vector(com.as_slice()),
            "com_velocity": velocity,
            "com_acceleration": acceleration,
            "tau": vector(tau.as_slice()),
            "com_error": vector(&error),
        }));
    }
    json!({
        "urdf": "models/biped.urdf",
        "feet": feet,
        "sole": [0.20, 0.12],
        "q0": vector(q0.as_slice()),
        "com0": vector(com0.as_slice()),
        "actuated_dofs": controller.actuated_dofs(),
        "cycles": cycles,
    })
}

#[test]
fn python_reference_values_are_current() {
    let robots: Vec<Value> = ROBOTS
        .iter()
        .map(|&(name, seed)| {
            let f = fixture(name);
            let model = load_fixture_model(&f);
            dynamics(name, &f.urdf, &f.root, &model, seed)
        })
        .collect();
    let reference = json!({ "robots": robots, "controller": controller() });
    let text = serde_json::to_string(&reference).unwrap() + "\n";
    let path = repo_path("tests/fixtures/python/reference.json");
    if std::env::var_os("SAFFRON_BLESS").is_some() {
        std::fs::create_dir_all(path.parent().unwrap()).unwrap();
        std::fs::write(&path, &text).unwrap();
    }
    let committed = std::fs::read_to_string(&path)
        .unwrap_or_else(|e| panic!("{}: {e} (SAFFRON_BLESS=1 writes it)", path.display()));
    assert!(
        committed == text,
        "{} differs from what the library computes now: the Python tests would compare against stale values (SAFFRON_BLESS=1 rewrites it)",
        path.display()
    );
}
