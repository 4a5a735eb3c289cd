//! Whole-body torque allocation on the project's biped standing on both soles: relative
//! CoM-to-foot and foot-to-foot tasks plus a low-weight posture, the paper's contact estimate
//! (eq. 13) for both 6D sole contacts estimated jointly, the soles' contact wrench cones and
//! URDF torque limits, solved by `saffron-qp`.

mod common;

use common::repo_path;
use nalgebra::{DVector, Vector3};
use saffron::control::task_force::actuated_dofs;
use saffron::control::{
    effort_limits, Allocation, AllocationSettings, ContactConstraints, Feedback, Saturation,
    TaskForceController,
};
use saffron::multibody::{self as mb, load_urdf, Data, Model, Root};
use saffron::qp::QpStatus;
use saffron::tasks::{Task, TaskGains, TaskReference};

const SOLES: [&str; 2] = ["left_sole", "right_sole"];
const CONTACT: ContactConstraints = ContactConstraints {
    friction: 0.8,
    half_length: 0.10,
    half_width: 0.06,
};

fn biped() -> Model {
    load_urdf(repo_path("models/biped.urdf"), Root::FreeFlyer).unwrap()
}

/// Standing: neutral joints, soles flat on z = 0 (pelvis 0.98 m above them).
fn standing(model: &Model) -> (DVector<f64>, DVector<f64>) {
    let mut q = model.neutral();
    q[2] = 0.98;
    (q, DVector::zeros(model.nv()))
}

fn controller(model: &Model) -> TaskForceController {
    let joints = common::joints_below_root(model);
    let tasks = vec![
        (
            Task::relative_com_to_frame(model, "left_sole", &[0, 1, 2]).unwrap(),
            TaskGains::uniform(3, 2000.0, 400.0),
        ),
        (
            Task::relative_frame_position(model, "right_sole", "left_sole", &[0, 1, 2]).unwrap(),
            TaskGains::uniform(3, 2000.0, 100.0),
        ),
        (
            Task::joint_posture(model, &joints).unwrap(),
            TaskGains::uniform(joints.len(), 50.0, 5.0),
        ),
    ];
    let settings = AllocationSettings {
        weights: vec![1.0, 1.0, 1e-3],
        regularization: 1e-6,
        torque_limits: Some(effort_limits(model)),
        contact: Some(CONTACT),
        feedback: Feedback::TaskForce,
        consistent_tasks: Vec::new(),
        max_flight_gain: f64::INFINITY,
        saturation: Saturation::PerJoint,
    };
    let contacts = vec![Task::contact_frames(model, &SOLES).unwrap()];
    TaskForceController::with_settings(
        model,
        tasks,
        contacts,
        Allocation::ContactEstimate,
        settings,
    )
}

/// References at the current task values, the CoM one shifted by `com_offset`.
fn references(ctrl: &TaskForceController, com_offset: Vector3<f64>) -> Vec<TaskReference> {
    ctrl.task_states()
        .iter()
        .enumerate()
        .map(|(k, s)| {
            let mut x = s.x.clone();
            if k == 0 {
                x += DVector::from_column_slice(com_offset.as_slice());
            }
            TaskReference::constant(x)
        })
        .collect()
}

/// Estimated contact wrenches `w = T_c h − Λ_c J̇_c v − T_c Sᵀ τ_j` (eq. 13 generalized).
fn estimated_wrenches(
    model: &Model,
    ctrl: &TaskForceController,
    tau: &DVector<f64>,
) -> DVector<f64> {
    let contact = &ctrl.contact_states()[0];
    let mut w = contact.nonlinear_force.clone();
    for (i, &dof) in actuated_dofs(model).iter().enumerate() {
        for s in 0..w.len() {
            w[s] -= contact.pinv[(s, dof)] * tau[i];
        }
    }
    w
}

/// Cone and CoP violations of each sole's wrench (soles flat: world axes are the sole's).
fn contact_violation(w: &DVector<f64>) -> f64 {
    (0..2)
        .map(|i| {
            let (f, n) = (w.fixed_rows::<3>(6 * i), w.fixed_rows::<3>(6 * i + 3));
            let cone = f.xy().norm() - CONTACT.friction * f.z;
            let cop_x = n.y.abs() - CONTACT.half_length * f.z;
            let cop_y = n.x.abs() - CONTACT.half_width * f.z;
            cone.max(cop_x).max(cop_y)
        })
        .fold(f64::NEG_INFINITY, f64::max)
}

fn cycle(
    model: &Model,
    ctrl: &mut TaskForceController,
    com_offset: Vector3<f64>,
) -> (DVector<f64>, QpStatus) {
    let mut data = Data::new(model);
    let (q, v) = standing(model);
    // One cycle to fill the task states, then the references around them.
    let zero: Vec<TaskReference> = ctrl
        .task_states()
        .iter()
        .map(|s| TaskReference::constant(DVector::zeros(s.x.len())))
        .collect();
    let _ = ctrl.compute(model, &mut data, q.as_slice(), v.as_slice(), &zero);
    let refs = references(ctrl, com_offset);
    let tau = ctrl
        .compute(model, &mut data, q.as_slice(), v.as_slice(), &refs)
        .unwrap()
        .clone();
    (tau, *ctrl.status())
}

#[test]
fn standing_allocation_holds_the_weight_with_feet_that_do_not_accelerate() {
    let model = biped();
    let mut ctrl = controller(&model);
    let (tau, status) = cycle(&model, &mut ctrl, Vector3::zeros());
    assert!(status.is_optimal(), "{status:?}");
    let w = estimated_wrenches(&model, &ctrl, &tau);
    // The estimate is consistent: with these wrenches the soles do not accelerate.
    let mut data = Data::new(&model);
    let (q, v) = standing(&model);
    let contact = &ctrl.contact_states()[0];
    let mut generalized = DVector::zeros(model.nv());
    for (i, &dof) in actuated_dofs(&model).iter().enumerate() {
        generalized[dof] = tau[i];
    }
    generalized += contact.jacobian.transpose() * &w;
    let vdot = mb::aba(
        &model,
        &mut data,
        q.as_slice(),
        v.as_slice(),
        generalized.as_slice(),
    )
    .clone();
    let sole_acceleration = &contact.jacobian * &vdot + &contact.bias;
    assert!(
        sole_acceleration.amax() < 1e-8,
        "soles accelerate: {:e}",
        sole_acceleration.amax()
    );
    // Standing still: the soles carry the weight, inside their cones and sole rectangles.
    let weight = model.total_mass() * 9.81;
    let vertical = w[2] + w[8];
    eprintln!("standing: Σ f_z = {vertical:.3} N (weight {weight:.3} N), status {status:?}, max |τ| {:.2} N·m", tau.amax());
    assert!((vertical - weight).abs() < 1e-3 * weight);
    assert!(
        contact_violation(&w) < 1e-9,
        "contact constraints: {:e}",
        contact_violation(&w)
    );
    let limits = effort_limits(&model);
    assert!(tau.iter().zip(limits.iter()).all(|(t, l)| t.abs() <= *l));
}

#[test]
fn a_demand_beyond_friction_and_cop_is_cut_to_the_constraints() {
    let model = biped();
    let mut ctrl = controller(&model);
    // Pull the CoM 0.3 m sideways with a stiff task: the unconstrained optimum needs more
    // lateral force than friction and the soles' CoP allow.
    let (tau, status) = cycle(&model, &mut ctrl, Vector3::new(0.0, 0.3, 0.0));
    let w = estimated_wrenches(&model, &ctrl, &tau);
    eprintln!(
        "lateral pull: status {status:?}, contact violation {:.2e}",
        contact_violation(&w)
    );
    assert!(
        matches!(status, QpStatus::Solved { .. }),
        "the QP path runs: {status:?}"
    );
    assert!(
        contact_violation(&w) < 1e-6 * model.total_mass() * 9.81,
        "contact constraints: {:e}",
        contact_violation(&w)
    );
    let limits = effort_limits(&model);
    assert!(tau
        .iter()
        .zip(limits.iter())
        .all(|(t, l)| t.abs() <= l * (1.0 + 1e-9)));
}

#[test]
fn a_non_finite_state_or_reference_is_an_error_not_zero_torques() {
    let model = biped();
    let mut ctrl = controller(&model);
    let mut data = Data::new(&model);
    let (q, v) = standing(&model);
    cycle(&model, &mut ctrl, Vector3::zeros());
    let mut error = |q: &DVector<f64>, v: &DVector<f64>, offset: Vector3<f64>| {
        let refs = references(&ctrl, offset);
        let result = ctrl.compute(&model, &mut data, q.as_slice(), v.as_slice(), &refs);
        result.cloned().unwrap_err().to_string()
    };
    let nan = Vector3::new(f64::NAN, 0.0, 0.0);
    assert_eq!(
        error(&q, &v, nan),
        "the reference of task com relative to 'left_sole' is not finite"
    );
    let mut bad_v = v.clone();
    bad_v[7] = f64::INFINITY;
    assert_eq!(error(&q, &bad_v, Vector3::zeros()), "v[7] is not finite");
}
