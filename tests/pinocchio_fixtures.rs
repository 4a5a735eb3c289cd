//! Cross-validation of every multibody algorithm against Pinocchio 4.x fixtures
//! (`tools/pinocchio/generate_fixtures.py`). Relative error of a quantity x against the
//! fixture x*: ‖x − x*‖∞ / max(‖x*‖∞, 1e-3); every quantity must stay ≤ 1e-9.

mod common;

use common::{fixture, load_fixture_model, repo_path, RobotFixture};
use nalgebra::{DMatrix, DVector, Matrix6xX};
use saffron::multibody::{self as mb, Data, JointKind, Model};
use std::collections::BTreeMap;

const TOLERANCE: f64 = 1e-9;

fn matrix(rows: &[Vec<f64>]) -> DMatrix<f64> {
    let ncols = rows.first().map_or(0, |r| r.len());
    DMatrix::from_fn(rows.len(), ncols, |i, j| rows[i][j])
}

fn relative_error(ours: &[f64], theirs: &[f64]) -> f64 {
    assert_eq!(ours.len(), theirs.len(), "size mismatch");
    let scale = theirs.iter().fold(0.0f64, |m, x| m.max(x.abs())).max(1e-3);
    ours.iter()
        .zip(theirs)
        .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()))
        / scale
}

/// Worst relative error per quantity over all states of a robot.
#[derive(Default)]
struct Worst(BTreeMap<&'static str, f64>);

impl Worst {
    fn record(&mut self, quantity: &'static str, ours: &[f64], theirs: &[f64]) {
        self.note(quantity, relative_error(ours, theirs));
    }

    fn note(&mut self, quantity: &'static str, error: f64) {
        let worst = self.0.entry(quantity).or_insert(0.0);
        *worst = worst.max(error);
    }

    fn record_matrix<R: nalgebra::Dim, C: nalgebra::Dim, S: nalgebra::RawStorage<f64, R, C>>(
        &mut self,
        quantity: &'static str,
        ours: &nalgebra::Matrix<f64, R, C, S>,
        theirs: &[Vec<f64>],
    ) {
        let theirs = matrix(theirs);
        assert_eq!(
            (ours.nrows(), ours.ncols()),
            theirs.shape(),
            "{quantity}: shape"
        );
        let ours: Vec<f64> = ours.iter().copied().collect();
        self.record(quantity, &ours, theirs.as_slice());
    }

    fn check(&self, robot: &str) {
        for (quantity, e) in &self.0 {
            eprintln!("{robot:>10} {quantity:<28} worst relative error {e:.2e}");
        }
        let failing: Vec<_> = self
            .0
            .iter()
            .filter(|(_, e)| e.is_nan() || **e > TOLERANCE)
            .collect();
        assert!(
            failing.is_empty(),
            "{robot}: above {TOLERANCE:e}: {failing:?}"
        );
    }
}

fn check_joint_layout(model: &Model, f: &RobotFixture) {
    assert_eq!(
        (model.nq(), model.nv()),
        (f.nq, f.nv),
        "{}: nq, nv",
        f.robot
    );
    let ours: Vec<_> = model
        .joints()
        .iter()
        .map(|j| {
            (
                j.name.clone(),
                j.kind.type_name().to_string(),
                j.idx_q,
                j.nq(),
                j.idx_v,
                j.nv(),
            )
        })
        .collect();
    let theirs: Vec<_> = f
        .joints
        .iter()
        .map(|j| (j.name.clone(), j.kind.clone(), j.idx_q, j.nq, j.idx_v, j.nv))
        .collect();
    assert_eq!(ours, theirs, "{}: joint order and layout", f.robot);
    let mut mimic: Vec<_> = model
        .joints()
        .iter()
        .filter(|j| j.mimic.is_some())
        .map(|j| j.name.clone())
        .collect();
    let mut expected = f.mimic_joints.clone();
    mimic.sort();
    expected.sort();
    assert_eq!(mimic, expected, "{}: mimic joints", f.robot);
}

/// Configuration difference with continuous angles compared modulo 2π and quaternions up to
/// sign (q and −q are the same rotation).
fn configuration_error(model: &Model, ours: &[f64], theirs: &[f64]) -> f64 {
    let mut ours = ours.to_vec();
    for joint in model.joints() {
        let iq = joint.idx_q;
        match joint.kind {
            JointKind::Continuous { .. } => {
                let d = ours[iq] - theirs[iq];
                ours[iq] = theirs[iq]
                    + (d + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU)
                    - std::f64::consts::PI;
            }
            JointKind::FreeFlyer => {
                let dot: f64 = (3..7).map(|k| ours[iq + k] * theirs[iq + k]).sum();
                if dot < 0.0 {
                    (3..7).for_each(|k| ours[iq + k] = -ours[iq + k]);
                }
            }
            _ => {}
        }
    }
    relative_error(&ours, theirs)
}

fn cross_validate(robot: &str) {
    let f = fixture(robot);
    assert!(
        f.pinocchio_version.starts_with('4'),
        "fixtures come from Pinocchio 4.x"
    );
    assert!(repo_path(&f.urdf).exists());
    let model = load_fixture_model(&f);
    check_joint_layout(&model, &f);
    let mut data = Data::new(&model);
    let mut worst = Worst::default();
    worst.record("total_mass", &[model.total_mass()], &[f.total_mass]);
    let mut jacobian = Matrix6xX::zeros(model.nv());
    let mut q_next = vec![0.0; model.nq()];
    for s in &f.states {
        let (q, v, a, tau) = (&s.q[..], &s.v[..], &s.a[..], &s.tau[..]);
        worst.record_matrix(
            "mass_matrix",
            mb::crba(&model, &mut data, q),
            &s.mass_matrix,
        );
        worst.record(
            "nonlinear_effects",
            mb::nonlinear_effects(&model, &mut data, q, v).as_slice(),
            &s.nonlinear_effects,
        );
        worst.record(
            "gravity_torques",
            mb::gravity_torques(&model, &mut data, q).as_slice(),
            &s.gravity_torques,
        );
        worst.record(
            "inverse_dynamics",
            mb::rnea(&model, &mut data, q, v, a).as_slice(),
            &s.inverse_dynamics,
        );
        worst.record(
            "forward_dynamics",
            mb::aba(&model, &mut data, q, v, tau).as_slice(),
            &s.forward_dynamics,
        );
        mb::forward_kinematics(&model, &mut data, q, v, a);
        worst.record(
            "kinetic_energy",
            &[mb::kinetic_energy(&model, &data)],
            &[s.kinetic_energy],
        );
        worst.record(
            "com",
            mb::center_of_mass(&model, &mut data, q).as_slice(),
            &s.com,
        );
        worst.record_matrix(
            "com_jacobian",
            mb::com_jacobian(&model, &mut data, q),
            &s.com_jacobian,
        );
        worst.record(
            "com_bias_acceleration",
            mb::com_bias_acceleration(&model, &mut data, q, v).as_slice(),
            &s.com_bias_acceleration,
        );
        worst.record_matrix(
            "centroidal_momentum_matrix",
            mb::centroidal_momentum_matrix(&model, &mut data, q),
            &s.centroidal_momentum_matrix,
        );
        // Frames: placements and Jacobians from one joint-Jacobian pass, bias from FK with q̈ = 0.
        mb::compute_joint_jacobians(&model, &mut data, q);
        mb::update_frame_placements(&model, &mut data);
        let placements = data.o_m_f.clone();
        for (name, frame) in &s.frames {
            let id = model
                .frame_id(name)
                .unwrap_or_else(|| panic!("{robot}: no frame {name}"));
            worst.record(
                "frame_translation",
                placements[id].translation.as_slice(),
                &frame.translation,
            );
            worst.record_matrix("frame_rotation", &placements[id].rotation, &frame.rotation);
            mb::frame_jacobian(&model, &data, id, &mut jacobian);
            worst.record_matrix("frame_jacobian", &jacobian, &frame.jacobian);
        }
        mb::forward_kinematics_bias(&model, &mut data, q, v);
        for (name, frame) in &s.frames {
            let id = model.frame_id(name).unwrap();
            worst.record(
                "frame_bias_acceleration",
                mb::frame_bias_acceleration(&model, &data, id).as_slice(),
                &frame.bias_acceleration,
            );
        }
        assert_eq!(
            s.frames.len(),
            model.frames().len(),
            "{robot}: one frame per URDF link"
        );
        mb::integrate(&model, q, v, s.integrate.dt, &mut q_next);
        worst.note(
            "integrate",
            configuration_error(&model, &q_next, &s.integrate.q_next),
        );
        // M⁻¹ through the sparse factorization: M (M⁻¹ b) = b.
        mb::crba(&model, &mut data, q);
        mb::cholesky::decompose(&model, &mut data);
        let mut x = tau.to_vec();
        mb::cholesky::solve_in_place(&model, &data, &mut x);
        let back = matrix(&s.mass_matrix) * DVector::from_column_slice(&x);
        worst.record("cholesky_solve", back.as_slice(), tau);
    }
    worst.check(robot);
}

#[test]
fn humanoid_matches_pinocchio() {
    cross_validate("humanoid");
}

#[test]
fn anymal_c_matches_pinocchio() {
    cross_validate("anymal_c");
}

#[test]
fn solo12_matches_pinocchio() {
    cross_validate("solo12");
}

#[test]
fn panda_matches_pinocchio() {
    cross_validate("panda");
}

#[test]
fn pr2_with_continuous_joints_matches_pinocchio() {
    cross_validate("pr2");
}

#[test]
fn saff_matches_pinocchio() {
    cross_validate("saff");
}
