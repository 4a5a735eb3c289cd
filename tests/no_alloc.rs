//! The hot paths allocate nothing once `Data` and the workspaces exist: every multibody
//! algorithm on the 49-DoF humanoid, and a full control cycle of the paper's controllers.
//! A counting global allocator sees every allocation of this test binary; the one test in it
//! runs alone.

mod common;

use common::{fixture, load_fixture_model, repo_path};
use nalgebra::Matrix6xX;
use nalgebra::Vector3;
use rand::rngs::StdRng;
use rand::SeedableRng;
use saffron::control::reference::WholeBodyTask;
use saffron::control::saff::{RelativeReference, SaffController, SaffControllerKind, SaffGains};
use saffron::control::whole_body::WholeBodyKind;
use saffron::control::Feedback;
use saffron::multibody::{self as mb, load_urdf, Data, Root};
use saffron::scenario::whole_body_run;
use saffron::scenario::whole_body_scenario::WholeBodyScenario;
use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};

struct Counting;

static ALLOCATIONS: AtomicUsize = AtomicUsize::new(0);

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

fn allocations_during(f: impl FnOnce()) -> usize {
    let before = ALLOCATIONS.load(Ordering::Relaxed);
    f();
    ALLOCATIONS.load(Ordering::Relaxed) - before
}

#[test]
fn algorithms_and_control_cycles_allocate_nothing() {
    let model = load_fixture_model(&fixture("humanoid"));
    let mut data = Data::new(&model);
    let mut rng = StdRng::seed_from_u64(1);
    let q = mb::random_configuration(&model, &mut rng);
    let v = mb::random_tangent(&model, &mut rng, 1.0);
    let tau = mb::random_tangent(&model, &mut rng, 10.0);
    let (q, v, tau) = (q.as_slice(), v.as_slice(), tau.as_slice());
    let mut jacobian = Matrix6xX::zeros(model.nv());
    let mut q_next = vec![0.0; model.nq()];
    let mut x = vec![1.0; model.nv()];
    let foot = model.frame_id("left_ankle_roll_link").unwrap();
    let n = allocations_during(|| {
        mb::forward_kinematics(&model, &mut data, q, v, v);
        mb::crba(&model, &mut data, q);
        mb::cholesky::decompose(&model, &mut data);
        mb::cholesky::solve_in_place(&model, &data, &mut x);
        mb::rnea(&model, &mut data, q, v, v);
        mb::nonlinear_effects(&model, &mut data, q, v);
        mb::gravity_torques(&model, &mut data, q);
        mb::aba(&model, &mut data, q, v, tau);
        mb::center_of_mass(&model, &mut data, q);
        mb::com_jacobian(&model, &mut data, q);
        mb::com_bias_acceleration(&model, &mut data, q, v);
        mb::centroidal_momentum_matrix(&model, &mut data, q);
        mb::compute_joint_jacobians(&model, &mut data, q);
        mb::update_frame_placements(&model, &mut data);
        mb::frame_jacobian(&model, &data, foot, &mut jacobian);
        mb::forward_kinematics_bias(&model, &mut data, q, v);
        mb::frame_bias_acceleration(&model, &data, foot);
        mb::kinetic_energy(&model, &data);
        mb::integrate(&model, q, v, 1e-3, &mut q_next);
    });
    assert_eq!(n, 0, "multibody algorithms allocated {n} times");

    let saff = load_urdf(repo_path("models/saff.urdf"), Root::Fixed).unwrap();
    let mut data = Data::new(&saff);
    let gains = SaffGains {
        stiffness: 5000.0,
        damping: 500.0,
        foot_stiffness: 2000.0,
        foot_damping: 280.0,
    };
    for kind in [
        SaffControllerKind::Rcf,
        SaffControllerKind::AbsoluteCom,
        SaffControllerKind::AbsoluteComFoot,
    ] {
        let mut controller = SaffController::new(&saff, kind, gains).unwrap();
        controller.set_reference(
            RelativeReference {
                z: 1.0,
                zdot: 0.0,
                zddot: 0.0,
            },
            0.0,
        );
        controller
            .torque(&saff, &mut data, &[1.1, -0.9], &[0.1, -0.2])
            .unwrap();
        let n = allocations_during(|| {
            for k in 0..100 {
                let z = 1.0 + 0.001 * k as f64;
                controller.set_reference(
                    RelativeReference {
                        z,
                        zdot: 0.1,
                        zddot: -0.2,
                    },
                    0.0,
                );
                controller
                    .torque(&saff, &mut data, &[1.1, -0.9], &[0.1, -0.2])
                    .unwrap();
                controller.lyapunov();
            }
        });
        assert_eq!(
            n,
            0,
            "{}: 100 control cycles allocated {n} times",
            kind.name()
        );
    }

    // Whole-body RCF on the biped standing (closed-form allocation path), with the passive
    // and the consistent feedback: no allocation.
    for feedback in [Feedback::Passive, Feedback::Consistent] {
        whole_body_cycles_allocate_nothing(feedback);
    }
}

fn whole_body_cycles_allocate_nothing(feedback: Feedback) {
    let mut scenario = WholeBodyScenario::load(&repo_path("scenarios/biped_fall.toml")).unwrap();
    scenario.gains.feedback = feedback;
    let setup = whole_body_run::setup(&scenario).unwrap();
    let biped = &setup.model;
    let mut data = Data::new(biped);
    let (q, v) = (setup.q.as_slice(), setup.v.as_slice());
    let mut controller = setup
        .controller(&scenario, WholeBodyKind::Rcf, &mut data)
        .unwrap();
    let offset = [
        Vector3::new(0.0, 0.01, 0.0),
        Vector3::zeros(),
        Vector3::zeros(),
    ];
    controller.compute(biped, &mut data, q, v, offset).unwrap();
    let n = allocations_during(|| {
        for _ in 0..100 {
            controller.compute(biped, &mut data, q, v, offset).unwrap();
        }
    });
    assert_eq!(*controller.status(), saffron::qp::QpStatus::Unconstrained);
    assert_eq!(
        n, 0,
        "100 whole-body RCF cycles ({feedback:?}) allocated {n} times"
    );

    // The same controller in a user's own loop: references set every cycle, then the cycle,
    // its status and a task error.
    let com = controller
        .initial_value(WholeBodyTask::Com)
        .unwrap()
        .clone();
    let posture = controller
        .initial_value(WholeBodyTask::Posture)
        .unwrap()
        .clone();
    let foot = controller
        .initial_value(WholeBodyTask::FootPosition(1))
        .unwrap()
        .clone();
    let zeros = vec![0.0; posture.len()];
    let mut error = [0.0; 3];
    let mut x = [0.0; 3];
    let n = allocations_during(|| {
        for k in 0..100 {
            x.copy_from_slice(com.as_slice());
            x[1] += 1e-4 * k as f64;
            controller
                .set_reference(WholeBodyTask::Com, &x, &[0.0, 0.01, 0.0], &[0.0; 3])
                .unwrap();
            controller
                .set_reference(WholeBodyTask::Trunk, &[0.0; 3], &[0.0; 3], &[0.0; 3])
                .unwrap();
            controller
                .set_reference(
                    WholeBodyTask::FootPosition(1),
                    foot.as_slice(),
                    &[0.0; 3],
                    &[0.0; 3],
                )
                .unwrap();
            controller
                .set_reference(WholeBodyTask::Posture, posture.as_slice(), &zeros, &zeros)
                .unwrap();
            controller
                .compute_references(biped, &mut data, q, v)
                .unwrap();
            controller
                .task_error(WholeBodyTask::Com, &mut error)
                .unwrap();
            controller.cycle_status();
        }
    });
    assert_eq!(
        n, 0,
        "100 user-loop RCF cycles ({feedback:?}) allocated {n} times"
    );
}
