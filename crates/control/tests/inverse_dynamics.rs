//! The TSID-style inverse-dynamics controller on the project's biped and the Unitree G1:
//! the eliminated equalities hold at the returned solution, the closed loop on welded soles
//! behaves like the designed second-order CoM system, a friction-limited request goes through
//! clarabel and keeps the cone, flight and re-anchoring, typed errors, and the cycle time.

use nalgebra::{DMatrix, DVector, Matrix6xX, Vector3};
use saffron_control::inverse_dynamics::TOUCHDOWN_SEARCH_DEPTH;
use saffron_control::task_force::actuated_dofs;
use saffron_control::{ControlError, InverseDynamicsController, InverseDynamicsGains};
use saffron_multibody::spatial::Se3;
use saffron_multibody::{self as mb, Data, Model};
use saffron_qp::QpStatus;
use std::time::Instant;

mod common;

use common::{base_rotation, biped, controller, g1, matching_gains, placements, Robot, DT};

/// `Sᵀ τ` (nv) from the actuated torques.
fn generalized(model: &Model, torques: &DVector<f64>) -> DVector<f64> {
    let mut tau = DVector::zeros(model.nv());
    for (i, &dof) in actuated_dofs(model).iter().enumerate() {
        tau[dof] = torques[i];
    }
    tau
}

/// `M`, `h`, and per foot `(J, J̇ v, world placement)` at `(q, v)`.
struct Dynamics {
    mass: DMatrix<f64>,
    h: DVector<f64>,
    feet: Vec<(Matrix6xX<f64>, nalgebra::Vector6<f64>, Se3)>,
}

fn dynamics(model: &Model, feet: &[String], q: &DVector<f64>, v: &DVector<f64>) -> Dynamics {
    let (q, v) = (q.as_slice(), v.as_slice());
    let mut data = Data::new(model);
    let mass = mb::crba(model, &mut data, q).clone();
    let h = mb::nonlinear_effects(model, &mut data, q, v).clone();
    mb::forward_kinematics_bias(model, &mut data, q, v);
    mb::compute_joint_jacobians(model, &mut data, q);
    mb::update_frame_placements(model, &mut data);
    let feet = feet
        .iter()
        .map(|name| {
            let frame = model.frame_id(name).unwrap();
            let mut jacobian = Matrix6xX::zeros(model.nv());
            mb::frame_jacobian(model, &data, frame, &mut jacobian);
            let bias = mb::frame_bias_acceleration(model, &data, frame);
            (jacobian, bias, data.o_m_f[frame])
        })
        .collect();
    Dynamics { mass, h, feet }
}

/// Largest entry of `M v̇ + h − Sᵀτ − Σ J_iᵀ w_i` at the controller's last `v̇`, `w` and the
/// torques `torques`, relative to the largest entry of `h`.
fn dynamics_residual(
    d: &Dynamics,
    model: &Model,
    c: &InverseDynamicsController,
    torques: &DVector<f64>,
) -> f64 {
    let mut residual = &d.mass * c.accelerations() + &d.h - generalized(model, torques);
    for (i, (jacobian, _, _)) in d.feet.iter().enumerate() {
        residual -= jacobian.transpose() * c.wrenches().rows(6 * i, 6);
    }
    residual.amax() / d.h.amax()
}

/// `J_i v̇ + J̇_i v` of foot `i` at the controller's last `v̇`.
fn foot_acceleration(d: &Dynamics, c: &InverseDynamicsController, i: usize) -> DVector<f64> {
    let (jacobian, bias, _) = &d.feet[i];
    DVector::from_iterator(6, (jacobian * c.accelerations() + bias).iter().copied())
}

/// `J_com v̇ + J̇_com v` at the controller's last `v̇`.
fn com_acceleration(
    model: &Model,
    q: &DVector<f64>,
    v: &DVector<f64>,
    c: &InverseDynamicsController,
) -> Vector3<f64> {
    let mut data = Data::new(model);
    let jacobian = mb::com_jacobian(model, &mut data, q.as_slice()).clone();
    let bias = mb::com_bias_acceleration(model, &mut data, q.as_slice(), v.as_slice());
    jacobian * c.accelerations() + bias
}

/// The local wrench of foot `i`: `(force, moment)` in the foot frame.
fn local_wrench(
    d: &Dynamics,
    c: &InverseDynamicsController,
    i: usize,
) -> (Vector3<f64>, Vector3<f64>) {
    let rotation = d.feet[i].2.rotation.transpose();
    let w = c.wrenches();
    let force = Vector3::new(w[6 * i], w[6 * i + 1], w[6 * i + 2]);
    let moment = Vector3::new(w[6 * i + 3], w[6 * i + 4], w[6 * i + 5]);
    (rotation * force, rotation * moment)
}

#[test]
fn at_rest_in_the_nominal_crouch_the_solution_satisfies_dynamics_contacts_and_the_com_task() {
    for robot in [biped(), g1()] {
        let model = &robot.model;
        let mut data = Data::new(model);
        // The regularization trades a little task accuracy for smaller wrenches and torques
        // (4e-6 m/s² of CoM acceleration at the default ε): here it only picks the internal
        // forces among the exact solutions.
        let gains = InverseDynamicsGains {
            wrench_weight: 0.0,
            torque_weight: 1e-10,
            ..matching_gains(&robot)
        };
        let q = robot.q.as_slice();
        let mut c =
            InverseDynamicsController::new(model, &mut data, &robot.config, gains, q).unwrap();
        let v = DVector::zeros(model.nv());
        let torques = c
            .compute(model, &mut data, robot.q.as_slice(), v.as_slice())
            .unwrap()
            .clone();
        // Biped: the closed form. The G1's closed form, its internal forces chosen by ε alone,
        // breaks an inequality, and clarabel answers.
        eprintln!("{}: {:?}", model.name, c.status());
        assert!(c.status().is_optimal(), "{}: {:?}", model.name, c.status());
        let d = dynamics(model, &robot.config.feet, &robot.q, &v);
        let residual = dynamics_residual(&d, model, &c, &torques);
        assert!(
            residual < 1e-9,
            "{}: dynamics residual {residual:e}",
            model.name
        );
        for i in 0..2 {
            let a = foot_acceleration(&d, &c, i).amax();
            assert!(a < 1e-9, "{}: foot {i} accelerates {a:e}", model.name);
        }
        let com = com_acceleration(model, &robot.q, &v, &c);
        let error = (com - c.desired_com_acceleration()).amax();
        eprintln!("{}: CoM acceleration error {error:e} m/s²", model.name);
        assert!(
            error < 1e-6,
            "{}: CoM acceleration error {error:e}",
            model.name
        );
        let weight: f64 = (0..2).map(|i| local_wrench(&d, &c, i).0.z).sum();
        let mg = model.total_mass() * 9.81;
        assert!(
            (weight - mg).abs() < 1e-6 * mg,
            "{}: {weight} N vs {mg} N",
            model.name
        );
    }
}

/// One semi-implicit Euler step of the robot with every foot welded (ideal rigid contacts):
/// `[M −J_cᵀ; J_c 0] [v̇; w] = [Sᵀτ − h; −J̇_c v]`, `v ← v + dt v̇`, `q ← q ⊕ dt v`.
fn welded_step(robot: &Robot, q: &mut DVector<f64>, v: &mut DVector<f64>, torques: &DVector<f64>) {
    let model = &robot.model;
    let d = dynamics(model, &robot.config.feet, q, v);
    let (nv, nc) = (model.nv(), 6 * d.feet.len());
    let mut kkt = DMatrix::zeros(nv + nc, nv + nc);
    kkt.view_mut((0, 0), (nv, nv)).copy_from(&d.mass);
    let mut rhs = DVector::zeros(nv + nc);
    rhs.rows_mut(0, nv)
        .copy_from(&(generalized(model, torques) - &d.h));
    for (i, (jacobian, bias, _)) in d.feet.iter().enumerate() {
        let row = nv + 6 * i;
        kkt.view_mut((row, 0), (6, nv)).copy_from(jacobian);
        kkt.view_mut((0, row), (nv, 6))
            .copy_from(&(-jacobian.transpose()));
        rhs.rows_mut(row, 6).copy_from(&(-bias));
    }
    let solution = kkt
        .lu()
        .solve(&rhs)
        .expect("welded feet: singular KKT system");
    *v += solution.rows(0, nv) * DT;
    let mut next = q.clone();
    mb::integrate(model, q.as_slice(), v.as_slice(), DT, next.as_mut_slice());
    q.copy_from(&next);
}

/// `e(t)` of `ë + k_d ė + k_p e = 0` from `e(0) = e0`, `ė(0) = 0`, underdamped or not.
fn designed_error(kp: f64, kd: f64, e0: f64, t: f64) -> f64 {
    let (omega, zeta) = (kp.sqrt(), kd / (2.0 * kp.sqrt()));
    if zeta < 1.0 {
        let wd = omega * (1.0 - zeta * zeta).sqrt();
        e0 * (-zeta * omega * t).exp() * ((wd * t).cos() + zeta * omega / wd * (wd * t).sin())
    } else if zeta == 1.0 {
        e0 * (-omega * t).exp() * (1.0 + omega * t)
    } else {
        let s = omega * (zeta * zeta - 1.0).sqrt();
        let (r1, r2) = (-zeta * omega + s, -zeta * omega - s);
        e0 * (r2 * (r1 * t).exp() - r1 * (r2 * t).exp()) / (r2 - r1)
    }
}

#[test]
fn on_welded_feet_a_com_offset_decays_like_the_designed_second_order_system() {
    let robot = biped();
    let model = &robot.model;
    let mut data = Data::new(model);
    let mut c = controller(&robot, &mut data);
    let gains = matching_gains(&robot);
    let offset = 0.01;
    let [x0, _, _] = *c.com_reference();
    c.set_com_reference([
        x0 + Vector3::new(offset, 0.0, 0.0),
        Vector3::zeros(),
        Vector3::zeros(),
    ]);
    let (mut q, mut v) = (robot.q.clone(), DVector::zeros(model.nv()));
    let (mut worst_deviation, mut worst_tilt, mut error_at_1s) = (0.0f64, 0.0f64, f64::NAN);
    for k in 0..=1500 {
        let t = k as f64 * DT;
        let com = mb::center_of_mass(model, &mut data, q.as_slice());
        let error = x0.x + offset - com.x;
        if k == 1000 {
            error_at_1s = error;
        }
        let designed = designed_error(gains.com_kp, gains.com_kd[0], offset, t);
        worst_deviation = worst_deviation.max((error - designed).abs());
        worst_tilt = worst_tilt.max(base_rotation(&q).angle().to_degrees());
        let torques = c
            .compute(model, &mut data, q.as_slice(), v.as_slice())
            .unwrap()
            .clone();
        welded_step(&robot, &mut q, &mut v, &torques);
    }
    eprintln!(
        "CoM error at 1 s {:.3} % of the offset; largest deviation from the designed \
         response {:.3} %; largest trunk tilt {worst_tilt:.4}°; ω = {:.2} rad/s, ζ = {:.3}",
        100.0 * error_at_1s / offset,
        100.0 * worst_deviation / offset,
        gains.com_kp.sqrt(),
        gains.com_kd[0] / (2.0 * gains.com_kp.sqrt())
    );
    assert!(error_at_1s.abs() < 0.1 * offset, "{error_at_1s} m at 1 s");
    assert!(
        worst_deviation < 0.1 * offset,
        "{worst_deviation} m from the design"
    );
    assert!(worst_tilt < 0.5, "trunk tilted {worst_tilt}°");
}

#[test]
fn a_com_request_beyond_friction_goes_through_clarabel_and_keeps_cones_cop_and_limits() {
    // On μ = 0.8 the sole's CoP bounds the horizontal CoM acceleration first (≈ g L/h): a
    // slippery floor makes the friction cone the binding constraint.
    let mut robot = biped();
    robot.config.contact.friction = 0.05;
    let model = &robot.model;
    let mut data = Data::new(model);
    let mut c = controller(&robot, &mut data);
    let [x0, _, _] = *c.com_reference();
    // K_p · 0.5 m asks ≈ 80 m/s² of horizontal CoM acceleration, far beyond μ g.
    c.set_com_reference([
        x0 + Vector3::new(0.5, 0.0, 0.0),
        Vector3::zeros(),
        Vector3::zeros(),
    ]);
    let v = DVector::zeros(model.nv());
    let torques = c
        .compute(model, &mut data, robot.q.as_slice(), v.as_slice())
        .unwrap()
        .clone();
    assert!(
        matches!(c.status(), QpStatus::Solved { .. }),
        "status {:?}",
        c.status()
    );
    let d = dynamics(model, &robot.config.feet, &robot.q, &v);
    let limits = robot.config.contact;
    let mut traction = 0.0;
    for i in 0..2 {
        let (f, n) = local_wrench(&d, &c, i);
        let slack = 1e-6 * (1.0 + f.z);
        eprintln!("foot {i}: f = {f:?}, n = {n:?}");
        assert!(
            f.xy().norm() <= limits.friction * f.z + slack,
            "foot {i}: {f:?}"
        );
        assert!(
            n.x.abs() <= limits.half_width * f.z + slack,
            "foot {i}: {n:?}"
        );
        assert!(
            n.y.abs() <= limits.half_length * f.z + slack,
            "foot {i}: {n:?}"
        );
        traction += f.x;
    }
    // The cone binds: the feet push as far forward as μ allows.
    let weight: f64 = (0..2).map(|i| local_wrench(&d, &c, i).0.z).sum();
    assert!(
        traction > 0.9 * limits.friction * weight,
        "{traction} N of {weight} N"
    );
    let effort = saffron_control::effort_limits(model);
    for (t, l) in torques.iter().zip(effort.iter()) {
        assert!(t.abs() <= l * (1.0 + 1e-6), "{t} beyond {l}");
    }
    let residual = dynamics_residual(&d, model, &c, &torques);
    assert!(residual < 1e-9, "dynamics residual {residual:e}");
}

#[test]
fn in_flight_there_are_no_contact_wrenches_and_the_torques_drive_the_free_dynamics() {
    let robot = biped();
    let model = &robot.model;
    let mut data = Data::new(model);
    let mut c = controller(&robot, &mut data);
    c.set_active_contacts(&[false, false]).unwrap();
    let mut q = robot.q.clone();
    q[2] -= 0.3;
    let v = DVector::from_fn(model.nv(), |i, _| 0.1 * ((i % 5) as f64 - 2.0));
    let torques = c
        .compute(model, &mut data, q.as_slice(), v.as_slice())
        .unwrap()
        .clone();
    assert!(torques.iter().all(|t| t.is_finite()));
    assert_eq!(c.wrenches().amax(), 0.0);
    let d = dynamics(model, &robot.config.feet, &q, &v);
    let residual = dynamics_residual(&d, model, &c, &torques);
    assert!(residual < 1e-9, "dynamics residual {residual:e}");
}

#[test]
fn reanchoring_moves_the_feet_and_com_references_with_the_support() {
    let robot = biped();
    let model = &robot.model;
    let mut data = Data::new(model);
    let mut c = controller(&robot, &mut data);
    let [com0, _, _] = *c.com_reference();
    let trunk0 = *c.trunk_reference();
    let nominal = placements(model, &robot.q);
    let shift = Vector3::new(0.3, -0.1, -0.2);
    let mut q = robot.q.clone();
    for axis in 0..3 {
        q[axis] += shift[axis];
    }
    // Both feet tilted by their ankles; the right foot is in the air: only the active left
    // foot anchors the CoM, and both are asked to lie flat.
    for ankle in ["left_ankle_pitch_joint", "right_ankle_pitch_joint"] {
        let j = model.joint_id(ankle).unwrap();
        q[model.joints()[j].idx_q] += 0.05;
    }
    c.set_active_contacts(&[true, false]).unwrap();
    c.reanchor(model, &mut data, q.as_slice());
    let now = placements(model, &q);
    let frames: Vec<usize> = robot
        .config
        .feet
        .iter()
        .map(|f| model.frame_id(f).unwrap())
        .collect();
    let (left, right) = (frames[0], frames[1]);
    let references = c.foot_references();
    // The stance foot where it is; the lost foot at its nominal place moved with the stance
    // foot, the touchdown search depth below the floor.
    let left_shift = now.o_m_f[left].translation - nominal.o_m_f[left].translation;
    assert!((references[0].translation - now.o_m_f[left].translation).amax() < 1e-12);
    let below = Vector3::new(0.0, 0.0, TOUCHDOWN_SEARCH_DEPTH);
    let lost = nominal.o_m_f[right].translation + left_shift - below;
    assert!((references[1].translation - lost).amax() < 1e-12);
    // Pitch leaves the heading: both orientations are the nominal (flat) ones, not the tilt.
    for (reference, &frame) in references.iter().zip(&frames) {
        assert!((reference.rotation - nominal.o_m_f[frame].rotation).amax() < 1e-12);
        assert!((reference.rotation - now.o_m_f[frame].rotation).amax() > 1e-3);
    }
    let [com, rate, acceleration] = *c.com_reference();
    let expected = com0 + left_shift;
    assert!((com - expected).amax() < 1e-12, "{com} vs {expected}");
    assert_eq!((rate, acceleration), (Vector3::zeros(), Vector3::zeros()));
    assert_eq!(*c.trunk_reference(), trunk0);
}

#[test]
fn a_turned_foot_is_levelled_at_its_own_heading() {
    let robot = biped();
    let model = &robot.model;
    let mut data = Data::new(model);
    let mut c = controller(&robot, &mut data);
    let nominal = placements(model, &robot.q);
    let mut q = robot.q.clone();
    let left = model.frame_id(&robot.config.feet[0]).unwrap();
    for (joint, angle) in [("left_hip_yaw_joint", 0.2), ("left_ankle_roll_joint", 0.04)] {
        let j = model.joint_id(joint).unwrap();
        q[model.joints()[j].idx_q] += angle;
    }
    c.reanchor(model, &mut data, q.as_slice());
    let now = placements(model, &q);
    let reference = c.foot_references()[0].rotation;
    // Flat: the nominal sole normal; turned: the foot's own heading on the ground.
    let normal = nominal.o_m_f[left].rotation.column(2);
    assert!((reference.column(2) - normal).amax() < 1e-12);
    let heading = |r: &nalgebra::Matrix3<f64>| r[(1, 0)].atan2(r[(0, 0)]);
    let (turned, was) = (heading(&now.o_m_f[left].rotation), heading(&reference));
    assert!((turned - was).abs() < 1e-12, "{turned} vs {was}");
    assert!((heading(&nominal.o_m_f[left].rotation) - was).abs() > 0.1);
}

#[test]
fn wrong_sizes_and_non_finite_states_are_errors() {
    let robot = biped();
    let model = &robot.model;
    let mut data = Data::new(model);
    let mut c = controller(&robot, &mut data);
    let (q, v) = (robot.q.as_slice(), vec![0.0; model.nv()]);
    let short = &q[..q.len() - 1];
    assert!(matches!(
        c.compute(model, &mut data, short, &v),
        Err(ControlError::WrongLength { what: "q", .. })
    ));
    assert!(matches!(
        c.compute(model, &mut data, q, &v[1..]),
        Err(ControlError::WrongLength { what: "v", .. })
    ));
    let mut bad = v.clone();
    bad[7] = f64::NAN;
    assert!(matches!(
        c.compute(model, &mut data, q, &bad),
        Err(ControlError::NonFiniteInput(_))
    ));
    assert!(matches!(
        c.set_active_contacts(&[true]),
        Err(ControlError::WrongLength { .. })
    ));
    let gains = matching_gains(&robot);
    let config = robot.config.clone();
    assert!(matches!(
        InverseDynamicsController::new(model, &mut data, &config, gains, short),
        Err(ControlError::WrongLength { what: "q", .. })
    ));
    assert!(c.compute(model, &mut data, q, &v).is_ok());
}

/// Median wall-clock time of `compute` over `cycles` at the nominal state with a small joint
/// velocity, with the path the QP took.
fn median_cycle(robot: &Robot, cycles: usize, com_shift: Vector3<f64>) -> (f64, QpStatus) {
    let model = &robot.model;
    let mut data = Data::new(model);
    let mut c = controller(robot, &mut data);
    let [x0, _, _] = *c.com_reference();
    c.set_com_reference([x0 + com_shift, Vector3::zeros(), Vector3::zeros()]);
    let v = DVector::from_fn(model.nv(), |i, _| if i < 6 { 0.0 } else { 0.01 });
    let mut times = Vec::with_capacity(cycles);
    for _ in 0..cycles {
        let start = Instant::now();
        c.compute(model, &mut data, robot.q.as_slice(), v.as_slice())
            .unwrap();
        times.push(start.elapsed().as_secs_f64() * 1e6);
    }
    times.sort_by(f64::total_cmp);
    (times[cycles / 2], *c.status())
}

/// Median time of the multibody pass alone (`compute_all_terms`), for scale.
fn median_dynamics_pass(robot: &Robot, cycles: usize) -> f64 {
    let model = &robot.model;
    let mut data = Data::new(model);
    let v = DVector::from_fn(model.nv(), |i, _| if i < 6 { 0.0 } else { 0.01 });
    let mut times: Vec<f64> = (0..cycles)
        .map(|_| {
            let start = Instant::now();
            saffron_multibody::compute_all_terms(
                model,
                &mut data,
                robot.q.as_slice(),
                v.as_slice(),
            );
            start.elapsed().as_secs_f64() * 1e6
        })
        .collect();
    times.sort_by(f64::total_cmp);
    times[cycles / 2]
}

#[test]
fn cycle_time() {
    for robot in [biped(), g1()] {
        let (median, status) = median_cycle(&robot, 2000, Vector3::zeros());
        let pass = median_dynamics_pass(&robot, 2000);
        eprintln!(
            "{} (nv = {}): median cycle {median:.1} µs ({status:?}); the multibody pass \
             alone {pass:.1} µs",
            robot.model.name,
            robot.model.nv()
        );
        assert_eq!(status, QpStatus::Unconstrained);
    }
    // The clarabel path: the friction-limited request of the cone test.
    let mut robot = biped();
    robot.config.contact.friction = 0.05;
    let (median, status) = median_cycle(&robot, 500, Vector3::new(0.5, 0.0, 0.0));
    eprintln!(
        "{} through clarabel: median cycle {median:.1} µs ({status:?})",
        robot.model.name
    );
    assert!(matches!(status, QpStatus::Solved { .. }), "{status:?}");
}
