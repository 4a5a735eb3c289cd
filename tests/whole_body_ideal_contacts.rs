//! Whole-body RCF on *ideal* contacts: both soles welded to the ground (bilateral, rigid), the
//! biped's own dynamics stepped with a KKT solve — no rapier, no contact compliance. With a
//! stiff CoM (`com_stiffness` 20000, `scenarios/biped_sine.toml`'s gain) and the default
//! posture damping, a small joint-velocity kick must die out. With the trunk's gains cut by
//! the old stiffness cap (0.3) the same kick grows into a ≈ 1 Hz trunk pitch flutter, at a
//! 1 ms and at a 0.5 ms control period alike: the instability is in the control law (the
//! CoM's circulatory stiffness against joint damping), not in rapier or in the sampling.

mod common;

use common::repo_path;
use nalgebra::{DMatrix, DVector, Matrix6xX};
use saffron::control::task_force::actuated_dofs;
use saffron::control::whole_body::WholeBodyKind;
use saffron::multibody::spatial::{log3, Se3};
use saffron::multibody::{self as mb, Data, Model};
use saffron::scenario::whole_body_run::{base_rotation, setup, Setup};
use saffron::scenario::whole_body_scenario::WholeBodyScenario;

/// Baumgarte rate of the welds' position and orientation drift, 1/step.
const WELD_CORRECTION: f64 = 0.2;

/// One semi-implicit Euler step with both soles welded where they were at the start:
/// `[M Jᵀ; J 0] [v⁺; −p] = [M v + dt (Sᵀτ − h); −β e/dt]`, then `q⁺ = q ⊕ dt v⁺`.
struct WeldedSoles {
    data: Data,
    soles: Vec<(usize, Se3)>,
    jacobian: Matrix6xX<f64>,
}

impl WeldedSoles {
    fn new(model: &Model, setup: &Setup, q: &DVector<f64>) -> WeldedSoles {
        let mut data = Data::new(model);
        mb::forward_kinematics_positions(model, &mut data, q.as_slice());
        mb::update_frame_placements(model, &mut data);
        let soles = setup.feet.iter().map(|&f| (f, data.o_m_f[f])).collect();
        WeldedSoles {
            data,
            soles,
            jacobian: Matrix6xX::zeros(model.nv()),
        }
    }

    fn step(
        &mut self,
        model: &Model,
        q: &mut DVector<f64>,
        v: &mut DVector<f64>,
        tau: &DVector<f64>,
        dt: f64,
    ) {
        let (nv, nc) = (model.nv(), 6 * self.soles.len());
        let mass = mb::crba(model, &mut self.data, q.as_slice()).clone();
        let h = mb::nonlinear_effects(model, &mut self.data, q.as_slice(), v.as_slice()).clone();
        mb::compute_joint_jacobians(model, &mut self.data, q.as_slice());
        mb::update_frame_placements(model, &mut self.data);
        let mut kkt = DMatrix::zeros(nv + nc, nv + nc);
        kkt.view_mut((0, 0), (nv, nv)).copy_from(&mass);
        let mut rhs = DVector::zeros(nv + nc);
        rhs.rows_mut(0, nv)
            .copy_from(&(&mass * &*v + dt * (tau - h)));
        for (c, (frame, weld)) in self.soles.iter().enumerate() {
            mb::frame_jacobian(model, &self.data, *frame, &mut self.jacobian);
            let row = nv + 6 * c;
            kkt.view_mut((row, 0), (6, nv)).copy_from(&self.jacobian);
            kkt.view_mut((0, row), (nv, 6))
                .copy_from(&self.jacobian.transpose());
            let pose = self.data.o_m_f[*frame];
            let drift = pose.translation - weld.translation;
            let turn = log3(&(pose.rotation * weld.rotation.transpose()));
            for r in 0..3 {
                rhs[row + r] = -WELD_CORRECTION * drift[r] / dt;
                rhs[row + 3 + r] = -WELD_CORRECTION * turn[r] / dt;
            }
        }
        let solution = kkt
            .lu()
            .solve(&rhs)
            .expect("welded soles: singular KKT system");
        v.copy_from(&solution.rows(0, nv));
        let mut next = q.clone();
        mb::integrate(model, q.as_slice(), v.as_slice(), dt, next.as_mut_slice());
        q.copy_from(&next);
    }
}

/// Largest trunk pitch (deg) in 1–3 s and in 8–10 s after a joint-velocity kick at rest, the
/// controller's gains capped at `stiffness_cap` for a 1 ms period, stepped every `dt`.
fn trunk_pitch_after_kick(stiffness_cap: f64, dt: f64) -> (f64, f64) {
    let mut scenario = WholeBodyScenario::load(&repo_path("scenarios/biped_sine.toml")).unwrap();
    scenario.com_sine = None;
    scenario.gains.stiffness_cap = stiffness_cap;
    let setup = setup(&scenario).unwrap();
    let model = &setup.model;
    let mut data = Data::new(model);
    let mut controller = setup
        .controller(&scenario, WholeBodyKind::Rcf, &mut data)
        .unwrap();
    let mut q = setup.q_nominal.clone();
    let mut v = DVector::from_fn(model.nv(), |i, _| {
        if i < 6 {
            0.0
        } else {
            0.01 * ((i * 7919 % 13) as f64 / 13.0 - 0.5)
        }
    });
    let mut soles = WeldedSoles::new(model, &setup, &q);
    let actuated = actuated_dofs(model);
    let mut tau = DVector::zeros(model.nv());
    let (mut early, mut late): (f64, f64) = (0.0, 0.0);
    let steps = (10.0 / dt).round() as usize;
    for k in 0..steps {
        let t = k as f64 * dt;
        let none = [nalgebra::Vector3::zeros(); 3];
        let torques = controller
            .compute(model, &mut data, q.as_slice(), v.as_slice(), none)
            .unwrap();
        for (i, &dof) in actuated.iter().enumerate() {
            tau[dof] = torques[i];
        }
        soles.step(model, &mut q, &mut v, &tau, dt);
        let pitch = base_rotation(&q).euler_angles().1.abs().to_degrees();
        if (1.0..3.0).contains(&t) {
            early = early.max(pitch);
        } else if t >= 8.0 {
            late = late.max(pitch);
        }
    }
    (early, late)
}

#[test]
fn a_kick_dies_out_under_stiff_com_tracking_on_ideal_contacts() {
    let (early, late) = trunk_pitch_after_kick(0.6, 1e-3);
    eprintln!("default caps: max pitch {early:.4}° in 1–3 s, {late:.4}° in 8–10 s");
    assert!(late < 0.05 && late <= early, "{early}° → {late}°");
}

#[test]
fn with_the_trunk_under_capped_the_kick_grows_into_a_flutter_at_any_control_period() {
    for dt in [1e-3, 5e-4] {
        let (early, late) = trunk_pitch_after_kick(0.3, dt);
        eprintln!(
            "stiffness cap 0.3, dt {dt}: max pitch {early:.4}° in 1–3 s, {late:.4}° in 8–10 s"
        );
        assert!(late > 5.0 * early, "dt {dt}: {early}° → {late}°");
    }
}
