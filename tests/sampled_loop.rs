//! The sampled closed loop's linearization and the flight-stability design of the whole-body
//! controllers.
//!
//! The linearization is checked against a closed form: SAFF in flight (no gravity, both
//! prismatic DoFs free) under a joint PD `τ_j = −k q₂ − d q̇₂`. The relative coordinate `q₂`
//! has the reduced mass `μ = m₁m₂/m` and, stepped semi-implicitly with the torque held, the
//! characteristic polynomial `λ² − (2 − a − b) λ + (1 − b)` with `a = k dt²/μ`, `b = d dt/μ`;
//! the centre of mass adds a double eigenvalue at one.
//!
//! The design is checked on every shipped humanoid: with the sampling caps the analysis picks,
//! the loop is stable in stance for every controller and in flight for RCF, and with the old
//! fixed caps the biped's flight loop is not (the instability the analysis exists for).

mod common;

use common::repo_path;
use nalgebra::Complex;
use saffron::control::sampled_loop::{self, Plant, STABILITY_TOLERANCE};
use saffron::control::whole_body::{SamplingDesign, WholeBodyController, WholeBodyKind};
use saffron::control::ControlError;
use saffron::multibody::{load_urdf, Data, Root};
use saffron::scenario::whole_body_run::setup;
use saffron::scenario::whole_body_scenario::WholeBodyScenario;

fn quadratic_roots(b: f64, c: f64) -> [Complex<f64>; 2] {
    // λ² + b λ + c = 0
    let disc = Complex::new(b * b - 4.0 * c, 0.0).sqrt();
    [(-b + disc) / 2.0, (-b - disc) / 2.0]
}

#[test]
fn saff_flight_eigenvalues_match_the_closed_form() {
    let model = load_urdf(repo_path("models/saff.urdf"), Root::Fixed).expect("saff loads");
    let (m1, m2) = (40.0, 10.0);
    let mu = m1 * m2 / (m1 + m2);
    let dt = 1e-3;
    let q = [0.3, -1.0];
    let v = [0.0, 0.0];
    // A stable and an unstable (a + 2b > 4) tuning.
    for (k, d) in [(2.0e4, 300.0), (3.0e7, 2.0e4)] {
        let mut policy = |q: &[f64], v: &[f64], tau: &mut [f64]| -> Result<(), ControlError> {
            tau[1] = -k * (q[1] + 1.0) - d * v[1];
            Ok(())
        };
        let jacobian =
            sampled_loop::one_step_jacobian(&model, &Plant::Flight, dt, &q, &v, &mut policy)
                .expect("linearization");
        let mut computed: Vec<Complex<f64>> =
            jacobian.complex_eigenvalues().iter().copied().collect();
        let (a, b) = (k * dt * dt / mu, d * dt / mu);
        let mut expected = quadratic_roots(-(2.0 - a - b), 1.0 - b).to_vec();
        expected.extend([Complex::new(1.0, 0.0); 2]);
        let key = |z: &Complex<f64>| (z.re, z.im);
        computed.sort_by(|x, y| key(x).partial_cmp(&key(y)).unwrap());
        expected.sort_by(|x, y| key(x).partial_cmp(&key(y)).unwrap());
        println!("k = {k}, d = {d}: computed {computed:?}, closed form {expected:?}");
        for (c, e) in computed.iter().zip(&expected) {
            assert!((c - e).norm() < 1e-5, "eigenvalue {c} vs closed form {e}");
        }
    }
}

/// The scenario's controller of `kind` built with `sampling`, and the unperturbed setup.
fn design(scenario: &str, kind: WholeBodyKind, sampling: SamplingDesign) -> WholeBodyController {
    let mut scenario = WholeBodyScenario::load(&repo_path(scenario)).expect("scenario loads");
    scenario.gains.sampling = sampling;
    let setup = setup(&scenario).expect("setup");
    let mut data = Data::new(&setup.model);
    setup
        .controller(&scenario, kind, &mut data)
        .unwrap_or_else(|e| panic!("{e}"))
}

#[test]
fn fixed_caps_leave_the_bipeds_flight_loop_unstable() {
    let fixed = design(
        "scenarios/biped_fall.toml",
        WholeBodyKind::Rcf,
        SamplingDesign::Fixed,
    );
    let report = fixed.loop_design();
    println!("biped, fixed caps: {report:?}");
    assert!(report.flight.fast_radius > 1.5, "{report:?}");
}

#[test]
fn designed_caps_make_every_humanoids_sampled_loop_stable() {
    let limit = 1.0 + STABILITY_TOLERANCE;
    for scenario in ["scenarios/biped_fall.toml", "scenarios/g1_fall.toml"] {
        let bounds = WholeBodyScenario::load(&repo_path(scenario))
            .expect("scenario")
            .gains;
        for kind in [
            WholeBodyKind::Rcf,
            WholeBodyKind::JointImpedance,
            WholeBodyKind::AbsoluteCom,
        ] {
            let controller = design(
                scenario,
                kind,
                SamplingDesign::Analyzed { gain_margin: 1.5 },
            );
            let report = controller.loop_design();
            println!("{scenario} {}: {report:?}", kind.name());
            assert!(report.stance.fast_radius <= limit, "{report:?}");
            if kind != WholeBodyKind::AbsoluteCom {
                assert!(report.flight.fast_radius <= limit, "{report:?}");
            }
            assert!(report.damping_cap <= bounds.damping_cap);
            assert!(report.stiffness_cap <= bounds.stiffness_cap);
        }
    }
}

#[test]
fn the_design_is_the_same_for_every_build() {
    let build = || {
        *design(
            "scenarios/biped_fall.toml",
            WholeBodyKind::Rcf,
            SamplingDesign::Analyzed { gain_margin: 1.5 },
        )
        .loop_design()
    };
    assert_eq!(build(), build());
}
