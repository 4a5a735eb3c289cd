//! The generic task machinery and controllers on `models/saff.urdf` against the paper's scalar
//! closed forms (eqs. 19, 23, 29–32, 37, 44–45, 57), to 1e-12.
//!
//! The paper's z points down, Saffron's up. Mapping used here: positions, velocities,
//! accelerations, generalized coordinates and the joint force all flip sign
//! (`z^p = −z`, `q^p = −q`, `τ^p = −τ`, `w^p = −w`), masses and `g = 9.81 > 0` do not.
//! Jacobians, task inertias and `T` are sign-invariant under this mapping.

mod common;

use common::repo_path;
use nalgebra::DVector;
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};
use saffron::control::saff::{RelativeReference, SaffController, SaffControllerKind, SaffGains};
use saffron::multibody::compute_all_terms;
use saffron::multibody::{load_urdf, Data, Model, Root};
use saffron::tasks::mptc::{desired_task_force, task_force, update_task_dynamics};
use saffron::tasks::{Task, TaskGains, TaskReference, TaskState};

const M1: f64 = 40.0;
const M2: f64 = 10.0;
const M: f64 = M1 + M2;
const G: f64 = 9.81;
const TOL: f64 = 1e-12;

fn saff() -> Model {
    load_urdf(repo_path("models/saff.urdf"), Root::Fixed).expect("saff loads")
}

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= TOL * b.abs().max(1.0)
}

/// The paper's closed forms, in its own (z down) coordinates.
mod paper {
    use super::{G, M, M1, M2};

    /// RCF control law, eq. (57), with the velocity error `ż̃_R = ż_R,ref − ż_R` of eq. (31).
    pub fn rcf(
        z2ddot_est: f64,
        zr_ref_ddot: f64,
        zr_err: f64,
        zr_err_dot: f64,
        k: f64,
        d: f64,
    ) -> f64 {
        -M1 * (z2ddot_est - G) - M * zr_ref_ddot - M1 / M2 * d * zr_err_dot - M1 / M2 * k * zr_err
    }

    /// Absolute CoM control law, eq. (37).
    pub fn absolute_com(
        z2ddot_est: f64,
        com_ref_ddot: f64,
        com_err: f64,
        com_err_dot: f64,
        k: f64,
        d: f64,
    ) -> f64 {
        M1 * G + M2 * z2ddot_est - M * com_ref_ddot - d * com_err_dot - k * com_err
    }

    /// Absolute CoM + foot control law, eq. (44), and the commanded foot force, eq. (45).
    #[allow(clippy::too_many_arguments)]
    pub fn absolute_com_foot(
        com_ref_ddot: f64,
        foot_ref_ddot: f64,
        com_err: f64,
        com_err_dot: f64,
        foot_err: f64,
        foot_err_dot: f64,
        gains: [f64; 4],
    ) -> (f64, f64) {
        let [k_com, d_com, k2, d2] = gains;
        let tau = M1 * (G - com_ref_ddot) + M2 * (foot_ref_ddot - com_ref_ddot)
            - d_com * com_err_dot
            - k_com * com_err
            + d2 * foot_err_dot
            + k2 * foot_err;
        let w = M * (com_ref_ddot - G) + d_com * com_err_dot + k_com * com_err;
        (tau, w)
    }
}

struct SaffState {
    q: [f64; 2],
    v: [f64; 2],
}

impl SaffState {
    fn random(rng: &mut StdRng) -> Self {
        SaffState {
            q: [rng.random_range(0.5..2.0), rng.random_range(-1.5..-0.3)],
            v: [rng.random_range(-2.0..2.0), rng.random_range(-2.0..2.0)],
        }
    }
    fn z_com(&self) -> f64 {
        self.q[0] + M2 / M * self.q[1]
    }
    fn vz_com(&self) -> f64 {
        self.v[0] + M2 / M * self.v[1]
    }
    fn z_foot(&self) -> f64 {
        self.q[0] + self.q[1]
    }
    fn vz_foot(&self) -> f64 {
        self.v[0] + self.v[1]
    }
}

fn task_at(model: &Model, data: &mut Data, task: &Task, s: &SaffState) -> TaskState {
    compute_all_terms(model, data, &s.q, &s.v);
    let mut state = TaskState::new(model, task);
    task.update_kinematics(model, data, &s.q, &s.v, &mut state);
    update_task_dynamics(model, data, &mut state).unwrap();
    state
}

#[test]
fn relative_task_matches_equations_28_to_32() {
    let model = saff();
    let mut data = Data::new(&model);
    let task = Task::relative_com_to_frame(&model, "foot", &[2]).unwrap();
    let mut rng = StdRng::seed_from_u64(3);
    for _ in 0..10 {
        let s = SaffState::random(&mut rng);
        let state = task_at(&model, &mut data, &task, &s);
        // eq. (28): J_R = [0, −m1/m]; eq. (29): m_R = m2 m / m1; eq. (30): T_R = [m2/m1, −m/m1].
        assert!(close(state.jacobian[(0, 0)], 0.0) && close(state.jacobian[(0, 1)], -M1 / M));
        assert!(
            close(state.inertia[(0, 0)], M2 * M / M1),
            "m_R = {}",
            state.inertia[(0, 0)]
        );
        assert!(close(state.pinv[(0, 0)], M2 / M1) && close(state.pinv[(0, 1)], -M / M1));
        // eq. (31): T_R τ_g = 0.
        assert!(
            state.gravity_force[0].abs() <= TOL * M * G,
            "T_R τ_g = {}",
            state.gravity_force[0]
        );
        // eq. (32): f_R = −(m/m1) τ_j − w2 for τ = Sᵀτ_j + J2ᵀ w2 = [w2, τ_j + w2]. Both sides
        // are linear and flip sign together under the z mapping.
        let (tau_j, w2) = (
            rng.random_range(-500.0..500.0),
            rng.random_range(0.0..800.0),
        );
        let mut f = DVector::zeros(1);
        task_force(&state, &DVector::from_vec(vec![w2, tau_j + w2]), &mut f);
        assert!(close(f[0], -M / M1 * tau_j - w2));
    }
}

#[test]
fn absolute_tasks_match_equations_19_and_23() {
    let model = saff();
    let mut data = Data::new(&model);
    let mut rng = StdRng::seed_from_u64(4);
    let s = SaffState::random(&mut rng);
    let com = task_at(&model, &mut data, &Task::center_of_mass(&[2]).unwrap(), &s);
    assert!(
        close(com.inertia[(0, 0)], M)
            && close(com.pinv[(0, 0)], 1.0)
            && close(com.pinv[(0, 1)], 0.0)
    );
    let foot = task_at(
        &model,
        &mut data,
        &Task::frame_position(&model, "foot", &[2]).unwrap(),
        &s,
    );
    assert!(
        close(foot.inertia[(0, 0)], M2)
            && close(foot.pinv[(0, 0)], 0.0)
            && close(foot.pinv[(0, 1)], 1.0)
    );
    // eq. (19): f_com,des = m (z̈_com,ref − g) + d ż̃ + k z̃ in paper coordinates.
    let (k, d) = (5000.0, 1000.0);
    let reference = TaskReference {
        x: DVector::from_element(1, 1.0),
        xdot: DVector::from_element(1, 0.2),
        xddot: DVector::from_element(1, -0.3),
    };
    let mut f = DVector::zeros(1);
    desired_task_force(&com, &TaskGains::uniform(1, k, d), &reference, &mut f);
    let (err, err_dot) = (-(1.0 - s.z_com()), -(0.2 - s.vz_com()));
    let paper = M * (0.3 - G) + d * err_dot + k * err;
    assert!(close(-f[0], paper), "{} vs {paper}", -f[0]);
    // eq. (23) for the foot.
    desired_task_force(&foot, &TaskGains::uniform(1, k, d), &reference, &mut f);
    let (err, err_dot) = (-(1.0 - s.z_foot()), -(0.2 - s.vz_foot()));
    let paper = M2 * (0.3 - G) + d * err_dot + k * err;
    assert!(close(-f[0], paper), "{} vs {paper}", -f[0]);
}

/// Random references and states; the generic controller against the paper's law.
fn check_controller(
    kind: SaffControllerKind,
    gains: SaffGains,
    oracle: impl Fn(&SaffState, RelativeReference) -> f64,
) {
    let model = saff();
    let mut data = Data::new(&model);
    let mut controller = SaffController::new(&model, kind, gains).unwrap();
    let mut rng = StdRng::seed_from_u64(5);
    for _ in 0..50 {
        let s = SaffState::random(&mut rng);
        let reference = RelativeReference {
            z: rng.random_range(0.8..1.2),
            zdot: rng.random_range(-0.5..0.5),
            zddot: rng.random_range(-2.0..2.0),
        };
        controller.set_reference(reference, 0.0);
        let tau = controller.torque(&model, &mut data, &s.q, &s.v).unwrap();
        let expected = -oracle(&s, reference); // τ = −τ^p
        assert!(
            close(tau, expected),
            "{}: {tau} vs paper {expected}",
            kind.name()
        );
    }
}

const GAINS: SaffGains = SaffGains {
    stiffness: 5000.0,
    damping: 500.0,
    foot_stiffness: 3000.0,
    foot_damping: 200.0,
};

#[test]
fn rcf_is_equation_57() {
    check_controller(SaffControllerKind::Rcf, GAINS, |s, r| {
        // z_R = z_com − z_foot; paper coordinates flip every length.
        let (zr, zr_dot) = (s.z_com() - s.z_foot(), s.vz_com() - s.vz_foot());
        paper::rcf(
            0.0,
            -r.zddot,
            -(r.z - zr),
            -(r.zdot - zr_dot),
            GAINS.stiffness,
            GAINS.damping,
        )
    });
}

#[test]
fn absolute_com_is_equation_37() {
    check_controller(SaffControllerKind::AbsoluteCom, GAINS, |s, r| {
        paper::absolute_com(
            0.0,
            -r.zddot,
            -(r.z - s.z_com()),
            -(r.zdot - s.vz_com()),
            GAINS.stiffness,
            GAINS.damping,
        )
    });
}

#[test]
fn absolute_com_foot_is_equations_44_and_45() {
    let gains = [
        GAINS.stiffness,
        GAINS.damping,
        GAINS.foot_stiffness,
        GAINS.foot_damping,
    ];
    check_controller(SaffControllerKind::AbsoluteComFoot, GAINS, |s, r| {
        let (com_err, com_err_dot) = (-(r.z - s.z_com()), -(r.zdot - s.vz_com()));
        let (foot_err, foot_err_dot) = (-(0.0 - s.z_foot()), -(0.0 - s.vz_foot()));
        paper::absolute_com_foot(
            -r.zddot,
            0.0,
            com_err,
            com_err_dot,
            foot_err,
            foot_err_dot,
            gains,
        )
        .0
    });
    // eq. (45): the commanded foot force is the controller's second input.
    let model = saff();
    let mut data = Data::new(&model);
    let mut controller =
        SaffController::new(&model, SaffControllerKind::AbsoluteComFoot, GAINS).unwrap();
    let s = SaffState {
        q: [1.1, -0.95],
        v: [0.3, -0.1],
    };
    let r = RelativeReference {
        z: 1.0,
        zdot: 0.1,
        zddot: 0.4,
    };
    controller.set_reference(r, 0.0);
    controller.torque(&model, &mut data, &s.q, &s.v).unwrap();
    let w = controller.task_force().inputs()[1];
    let (_, w_paper) = paper::absolute_com_foot(
        -r.zddot,
        0.0,
        -(r.z - s.z_com()),
        -(r.zdot - s.vz_com()),
        s.z_foot(),
        s.vz_foot(),
        gains,
    );
    assert!(close(w, -w_paper), "{w} vs {}", -w_paper);
}

/// The dynamically consistent feedback (`Feedback::Consistent`, the impedance through the
/// planned contact's dynamics next to an allocation of the feedforward at rest) is the
/// paper's RCF law, eq. (57), on SAFF: one joint and one task leave a single right inverse.
#[test]
fn consistent_feedback_is_equation_57() {
    use saffron::control::{Allocation, AllocationSettings, Feedback, TaskForceController};
    let model = saff();
    let mut data = Data::new(&model);
    let foot = saffron::control::saff::FOOT_FRAME;
    let task = Task::relative_com_to_frame(&model, foot, &[2]).unwrap();
    let gains = TaskGains::uniform(1, GAINS.stiffness, GAINS.damping);
    let settings = AllocationSettings {
        feedback: Feedback::Consistent,
        consistent_tasks: vec![0],
        ..AllocationSettings::exact(1)
    };
    let contact = Task::frame_position(&model, foot, &[2]).unwrap();
    let mut controller = TaskForceController::with_settings(
        &model,
        vec![(task, gains)],
        vec![contact],
        Allocation::ContactEstimate,
        settings,
    );
    let mut rng = StdRng::seed_from_u64(9);
    for _ in 0..50 {
        let s = SaffState::random(&mut rng);
        let (z, zdot, zddot) = (
            rng.random_range(0.8..1.2),
            rng.random_range(-0.5..0.5),
            rng.random_range(-2.0..2.0),
        );
        let reference = TaskReference {
            x: DVector::from_element(1, z),
            xdot: DVector::from_element(1, zdot),
            xddot: DVector::from_element(1, zddot),
        };
        let tau = controller
            .compute(&model, &mut data, &s.q, &s.v, &[reference])
            .unwrap()[0];
        let (zr, zr_dot) = (s.z_com() - s.z_foot(), s.vz_com() - s.vz_foot());
        let expected = -paper::rcf(
            0.0,
            -zddot,
            -(z - zr),
            -(zdot - zr_dot),
            GAINS.stiffness,
            GAINS.damping,
        );
        assert!(close(tau, expected), "{tau} vs paper {expected}");
    }
}
