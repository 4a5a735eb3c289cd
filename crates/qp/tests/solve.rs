//! Correctness of the closed-form and clarabel paths, and of the failure fallbacks.

mod common;

use common::*;
use nalgebra::{DMatrix, DVector};
use rand::Rng;
use saffron_qp::{Allocator, FailureReason, Fallback, QpData, QpSettings, QpShape, QpStatus};

fn tight() -> QpSettings {
    QpSettings {
        tolerance: 1e-9,
        ..QpSettings::default()
    }
}

/// u* = (AᵀWA + εI)⁻¹AᵀWb by nalgebra's SVD of S = W^½A = UΣVᵀ:
/// u* = Σ_i v_i σ_i/(σ_i² + ε) u_iᵀW^½b (for ε = 0 and σ_i = 0 the term is dropped: the
/// minimum-norm least-squares solution).
fn reference_closed_form(data: &QpData) -> DVector<f64> {
    let sw = data.weights.map(f64::sqrt);
    let s = DMatrix::from_diagonal(&sw) * &data.a;
    let sb = data.b.component_mul(&sw);
    let svd = s.svd(true, true);
    let (u, vt) = (svd.u.unwrap(), svd.v_t.unwrap());
    let mut x = DVector::zeros(data.a.ncols());
    for (i, &sigma) in svd.singular_values.iter().enumerate() {
        let denom = sigma * sigma + data.regularization;
        if sigma > 1e-12 && denom > 0.0 {
            x += vt.row(i).transpose() * (sigma / denom * u.column(i).dot(&sb));
        }
    }
    x
}

#[test]
fn unconstrained_matches_svd_solution() {
    // Both closed forms: m ≥ n (n × n Cholesky of AᵀWA + εI) and m < n (m × m row form),
    // with ε = 1e-8 and ε = 0 (m < n, ε = 0: the minimum-norm minimizer).
    let mut rng = rng(1);
    let mut worst = 0.0f64;
    for trial in 0..40 {
        let n = 3 + trial % 9;
        let m = if trial % 4 < 2 {
            n + trial % 5
        } else {
            1 + trial % n
        };
        let shape = QpShape {
            n,
            m,
            inequalities: 2,
            cones: 1,
            bounds: true,
        };
        let mut data = QpData::new(&shape);
        data.a = random_matrix(&mut rng, m, n);
        data.b = random_vector(&mut rng, m);
        data.weights = DVector::from_fn(m, |_, _| rng.random_range(0.1..5.0));
        data.regularization = if trial % 2 == 0 { 1e-8 } else { 0.0 };
        // Loose constraints: satisfied by u*, so the closed form must be taken.
        data.g = random_matrix(&mut rng, 2, n);
        data.h.fill(1e6);
        data.lower.fill(-1e6);
        data.upper.fill(1e6);
        data.cone_offset[0] = 1e6;

        let mut qp = Allocator::new(shape, QpSettings::default());
        let (u, status) = qp.solve(&data);
        assert_eq!(
            status,
            QpStatus::Unconstrained,
            "trial {trial} (m {m}, n {n})"
        );
        let reference = reference_closed_form(&data);
        let err = (u - &reference).amax() / reference.amax().max(1.0);
        worst = worst.max(err);
        assert!(
            err < 1e-9,
            "trial {trial} (m {m}, n {n}): relative error {err:e}"
        );
    }
    println!("unconstrained: 40 problems, worst relative error vs SVD {worst:.1e}");
}

#[test]
fn box_constrained_least_squares_is_the_clamp() {
    // min ½ Σ w_j (a_j u_j − b_j)² + ½ε‖u‖², l ≤ u ≤ u: separable, u_j = clamp(w a b/(w a² + ε)).
    let n = 8;
    let a = DVector::from_vec(vec![1.0, 2.0, -0.5, 3.0, 1.5, -2.0, 0.7, 1.0]);
    let b = DVector::from_vec(vec![3.0, -5.0, 1.0, 0.3, 4.0, 6.0, -2.0, 0.5]);
    let w = DVector::from_vec(vec![1.0, 0.5, 2.0, 1.0, 3.0, 1.0, 0.2, 1.0]);
    let eps: f64 = 1e-6;
    let (lo, hi): (f64, f64) = (-1.0, 1.5);
    let expected = DVector::from_fn(n, |j, _| {
        (w[j] * a[j] * b[j] / (w[j] * a[j] * a[j] + eps)).clamp(lo, hi)
    });
    let active = (0..n)
        .filter(|&j| expected[j] == lo || expected[j] == hi)
        .count();
    assert!(active >= 4, "the test must activate bounds");

    for as_rows in [false, true] {
        let shape = QpShape {
            n,
            m: n,
            inequalities: if as_rows { 2 * n } else { 0 },
            cones: 0,
            bounds: !as_rows,
        };
        let mut data = QpData::new(&shape);
        data.a = DMatrix::from_diagonal(&a);
        data.b = b.clone();
        data.weights = w.clone();
        data.regularization = eps;
        if as_rows {
            for j in 0..n {
                data.g[(2 * j, j)] = 1.0;
                data.h[2 * j] = hi;
                data.g[(2 * j + 1, j)] = -1.0;
                data.h[2 * j + 1] = -lo;
            }
        } else {
            data.lower.fill(lo);
            data.upper.fill(hi);
        }
        let mut qp = Allocator::new(shape, tight());
        let (u, status) = qp.solve(&data);
        assert!(
            matches!(
                status,
                QpStatus::Solved {
                    reduced_accuracy: false,
                    ..
                }
            ),
            "{status:?}"
        );
        let err = (u - &expected).amax();
        println!(
            "box LS (bounds as {}): {status:?}, max error {err:.2e}",
            if as_rows { "G rows" } else { "box" }
        );
        assert!(err < 1e-6, "error {err:e}");
    }
}

#[test]
fn friction_cone_solution_is_the_projection() {
    // min ½‖f − f_des‖² + ½ε‖f‖² s.t. ‖(f_x, f_y)‖ ≤ μ f_z: the projection of f_des/(1+ε).
    let shape = QpShape {
        n: 3,
        m: 3,
        inequalities: 0,
        cones: 1,
        bounds: false,
    };
    let mut data = QpData::new(&shape);
    data.a = DMatrix::identity(3, 3);
    data.regularization = 1e-9;
    data.cone_matrix = DMatrix::from_row_slice(3, 3, &[0.0, 0.0, MU, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0]);
    let mut qp = Allocator::new(shape, tight());
    let cases = [
        [30.0, 40.0, 50.0],  // outside, tangential 50 > μ f_z = 25
        [-100.0, 5.0, 10.0], // far outside
        [1.0, -2.0, -20.0],  // in the polar cone → 0
        [3.0, 4.0, -1.0],    // below the plane, outside the polar cone
        [1.0, 1.0, 100.0],   // inside → closed form
    ];
    for f_des in cases {
        data.b = DVector::from_row_slice(&f_des);
        let expected = project_friction_cone(&(&data.b / (1.0 + data.regularization)), MU);
        let (f, status) = qp.solve(&data);
        let err = (f - &expected).amax();
        println!("cone f_des = {f_des:?}: {status:?}, error {err:.2e}");
        assert!(status.is_optimal(), "{status:?}");
        assert!(
            err < 1e-6,
            "f_des {f_des:?}: got {f:?}, expected {expected:?}"
        );
        if f_des == [1.0, 1.0, 100.0] {
            assert_eq!(status, QpStatus::Unconstrained);
        }
    }
}

#[test]
fn friction_cone_on_an_affine_contact_force() {
    // f = Φu + φ with invertible Φ: minimizing ½‖f − f_des‖² over u projects f_des − ... onto
    // the cone in f-coordinates, i.e. f = Proj(f_des) (ε = 0 keeps the mapping exact).
    let mut rng = rng(7);
    let phi_m = DMatrix::from_row_slice(3, 3, &[1.0, 0.2, 0.0, -0.3, 1.1, 0.1, 0.0, 0.4, 0.9]);
    let phi_o = DVector::from_vec(vec![1.0, -2.0, 30.0]);
    let shape = QpShape {
        n: 3,
        m: 3,
        inequalities: 0,
        cones: 1,
        bounds: false,
    };
    let mut data = QpData::new(&shape);
    data.a = phi_m.clone();
    data.regularization = 0.0;
    let select = DMatrix::from_row_slice(3, 3, &[0.0, 0.0, MU, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0]);
    data.cone_matrix = &select * &phi_m;
    data.cone_offset = &select * &phi_o;
    let mut qp = Allocator::new(shape, tight());
    for _ in 0..10 {
        let f_des = DVector::from_vec(vec![
            rng.random_range(-60.0..60.0),
            rng.random_range(-60.0..60.0),
            rng.random_range(-10.0..60.0),
        ]);
        data.b = &f_des - &phi_o;
        let (u, status) = qp.solve(&data);
        assert!(status.is_optimal(), "{status:?}");
        let f = &phi_m * u + &phi_o;
        let err = (&f - project_friction_cone(&f_des, MU)).amax();
        assert!(err < 1e-6, "error {err:e}");
    }
}

/// KKT residuals of the returned solution with the returned multipliers:
/// stationarity ‖Hu − r + A_cᵀz‖∞, dual feasibility, complementarity max |z_i s_i| and
/// primal feasibility.
fn kkt_residuals(data: &QpData, u: &DVector<f64>, z: &DVector<f64>) -> (f64, f64, f64, f64) {
    let w = DMatrix::from_diagonal(&data.weights);
    let n = u.len();
    let h = data.a.transpose() * &w * &data.a + DMatrix::identity(n, n) * data.regularization;
    let r = data.a.transpose() * &w * &data.b;
    let p = data.g.nrows();
    let zg = z.rows(0, p).clone_owned();
    let zc = z.rows(p, z.len() - p).clone_owned();
    let grad = &h * u - &r + data.g.transpose() * &zg - data.cone_matrix.transpose() * &zc;
    let slack_g = &data.h - &data.g * u;
    let slack_c = &data.cone_matrix * u + &data.cone_offset;
    let mut dual = zg.min().min(0.0).abs();
    let mut comp = zg.component_mul(&slack_g).amax();
    for i in 0..zc.len() / 3 {
        let zi = zc.rows(3 * i, 3);
        let si = slack_c.rows(3 * i, 3);
        dual = dual.max((zi[1].hypot(zi[2]) - zi[0]).max(0.0));
        comp = comp.max(zi.dot(&si).abs());
    }
    (grad.amax(), dual, comp, data.max_violation(u))
}

#[test]
fn random_feasible_problems_satisfy_kkt_and_beat_nearby_points() {
    for equilibrate in [false, true] {
        random_feasible_problems(equilibrate);
    }
}

fn random_feasible_problems(equilibrate: bool) {
    let mut rng = rng(42);
    let mut worst = [0.0f64; 4];
    let mut worst_gap = f64::NEG_INFINITY;
    let mut solved = 0;
    for trial in 0..30 {
        let (n, m, p, k) = (4 + trial % 9, 6 + trial % 7, 5 + trial % 11, 1 + trial % 3);
        let (shape, data, u0) = random_feasible(&mut rng, n, m, p, k);
        let settings = QpSettings {
            equilibrate,
            ..tight()
        };
        let mut qp = Allocator::new(shape, settings);
        let (u, status) = qp.solve(&data);
        let u = u.clone();
        assert!(status.is_optimal(), "trial {trial}: {status:?}");
        if matches!(status, QpStatus::Solved { .. }) {
            solved += 1;
        }
        let scale = 1.0 + data.objective(&u).abs();
        let (stat, dual, comp, prim) = kkt_residuals(&data, &u, qp.multipliers());
        for (w, v) in worst.iter_mut().zip([stat, dual, comp, prim]) {
            *w = w.max(v / scale);
        }
        assert!(prim < 1e-7, "trial {trial}: violation {prim:e}");
        assert!(stat < 1e-6 * scale, "trial {trial}: stationarity {stat:e}");
        assert!(
            dual < 1e-7 && comp < 1e-6 * scale,
            "trial {trial}: {dual:e} {comp:e}"
        );

        // 1000 random feasible points near u are no better (up to clarabel's accuracy): convex
        // combinations v = (1 − s) u + s w with w a feasible point near the interior point u0,
        // s ∈ {1e-1, …, 1e-4}, so v is feasible by convexity and sweeps the feasible directions.
        let f_star = data.objective(&u);
        let mut tested = 0;
        for s in 0..4000 {
            let w = &u0 + random_vector(&mut rng, n) * 0.05;
            if data.max_violation(&w) > 0.0 {
                continue;
            }
            let step = [1e-1, 1e-2, 1e-3, 1e-4][s % 4];
            let v = &u * (1.0 - step) + &w * step;
            tested += 1;
            let gap = f_star - data.objective(&v);
            worst_gap = worst_gap.max(gap / scale);
            assert!(
                gap <= 1e-7 * scale,
                "trial {trial}: nearby point better by {gap:e}"
            );
            if tested == 1000 {
                break;
            }
        }
        assert_eq!(
            tested, 1000,
            "trial {trial}: too few feasible nearby points"
        );
    }
    println!(
        "equilibrate {equilibrate}: 30 random problems ({solved} through clarabel): relative KKT residuals stationarity {:.1e}, \
         dual {:.1e}, complementarity {:.1e}, primal {:.1e}; best nearby point gain {:.1e}",
        worst[0], worst[1], worst[2], worst[3], worst_gap
    );
    assert!(solved >= 20, "the generator must activate constraints");
}

#[test]
fn updates_reuse_the_solver_and_match_a_fresh_one() {
    // One allocator across 20 different cycles of the benchmark problem (its clarabel solver
    // built once, then only updated) against a fresh allocator per cycle. Without
    // equilibration (the default) the answers are identical; with it, clarabel reuses the
    // scaling computed from the first cycle, and the answers differ within the tolerance.
    for equilibrate in [false, true] {
        let settings = QpSettings {
            equilibrate,
            ..tight()
        };
        let mut rng = rng(3);
        let (shape, first) = humanoid(&mut rng, Limits::Box, 3.0);
        let mut reused = Allocator::new(shape.clone(), settings.clone());
        reused.solve(&first);
        let (mut worst, mut worst_obj) = (0.0f64, 0.0f64);
        for cycle in 0..20 {
            let demand = if cycle % 3 == 0 { 0.05 } else { 3.0 };
            let (_, data) = humanoid(&mut rng, Limits::Box, demand);
            let (u, s1) = reused.solve(&data);
            let u = u.clone();
            let mut fresh = Allocator::new(shape.clone(), settings.clone());
            let (v, s2) = fresh.solve(&data);
            assert!(s1.is_optimal() && s2.is_optimal(), "{s1:?} {s2:?}");
            let err = (&u - v).amax() / v.amax().max(1.0);
            let obj_err =
                (data.objective(&u) - data.objective(v)).abs() / data.objective(v).max(1.0);
            worst = worst.max(err);
            worst_obj = worst_obj.max(obj_err);
            assert!(data.max_violation(&u) < 1e-6 * TORQUE_LIMIT);
        }
        let stats = reused.stats();
        println!(
            "equilibrate {equilibrate}: reused solver {stats:?}; worst relative difference to a \
             fresh solver: u {worst:.1e}, objective {worst_obj:.1e}"
        );
        assert_eq!(stats.solver_builds, 1);
        assert!(stats.unconstrained >= 1 && stats.solved >= 10);
        if equilibrate {
            assert!(worst < 1e-4 && worst_obj < 1e-7);
        } else {
            assert_eq!(
                worst, 0.0,
                "without equilibration a cycle depends on its data alone"
            );
        }
    }
}

#[test]
fn clarabel_agrees_with_the_closed_form_when_nothing_binds() {
    let mut rng = rng(5);
    let (shape, data) = humanoid(&mut rng, Limits::Box, 0.1);
    let mut closed = Allocator::new(shape.clone(), QpSettings::default());
    let (u, status) = closed.solve(&data);
    assert_eq!(status, QpStatus::Unconstrained);
    let u = u.clone();
    let mut forced = Allocator::new(
        shape,
        QpSettings {
            closed_form_first: false,
            ..tight()
        },
    );
    let (v, status) = forced.solve(&data);
    assert!(matches!(status, QpStatus::Solved { .. }), "{status:?}");
    let err = (&u - v).amax() / u.amax();
    println!("closed form vs clarabel on a non-binding problem: relative difference {err:.1e}");
    assert!(err < 1e-6);
}

#[test]
fn benchmark_problem_binds_when_demand_is_high() {
    let mut rng = rng(11);
    for limits in [Limits::Box, Limits::Rows] {
        let (shape, data) = humanoid(&mut rng, limits, 3.0);
        let mut qp = Allocator::new(shape, tight());
        let (u, status) = qp.solve(&data);
        let u = u.clone();
        assert!(matches!(status, QpStatus::Solved { .. }), "{status:?}");
        assert!(data.max_violation(&u) < 1e-6 * TORQUE_LIMIT);
        let at_limit = u
            .iter()
            .filter(|x| x.abs() > TORQUE_LIMIT * (1.0 - 1e-6))
            .count();
        assert!(data.objective(&u) >= data.objective(qp.closed_form()));
        println!("{limits:?}: {status:?}, {at_limit} torques at their limit");
        assert!(at_limit > 0);
    }
}

#[test]
fn infinite_right_hand_sides_mean_absent_rows() {
    let mut rng = rng(9);
    let (shape, data, _) = random_feasible(&mut rng, 6, 8, 6, 1);
    // Same problem plus 3 rows with h = +∞ and a box of infinite bounds but one.
    let big = QpShape {
        inequalities: 9,
        bounds: true,
        ..shape.clone()
    };
    let mut with_inf = QpData::new(&big);
    with_inf.a = data.a.clone();
    with_inf.b = data.b.clone();
    with_inf.weights = data.weights.clone();
    with_inf.regularization = data.regularization;
    with_inf.g.rows_mut(0, 6).copy_from(&data.g);
    with_inf
        .g
        .rows_mut(6, 3)
        .copy_from(&random_matrix(&mut rng, 3, 6));
    with_inf.h.rows_mut(0, 6).copy_from(&data.h);
    with_inf.h.rows_mut(6, 3).fill(f64::INFINITY);
    with_inf.cone_matrix = data.cone_matrix.clone();
    with_inf.cone_offset = data.cone_offset.clone();
    let mut a = Allocator::new(shape, tight());
    let (u, _) = a.solve(&data);
    let u = u.clone();
    with_inf.upper[2] = u[2] + 10.0;
    let mut b = Allocator::new(big, tight());
    let (v, status) = b.solve(&with_inf);
    assert!(status.is_optimal(), "{status:?}");
    assert!((&u - v).amax() < 1e-6);
}

#[test]
fn infeasible_constraints_fail_with_the_clamped_fallback() {
    // u_0 ≥ 1 and u_0 ≤ −1 (general rows, not a box), and a box −2 ≤ u ≤ 2.
    let shape = QpShape {
        n: 2,
        m: 2,
        inequalities: 2,
        cones: 0,
        bounds: true,
    };
    let mut data = QpData::new(&shape);
    data.a = DMatrix::identity(2, 2);
    data.b = DVector::from_vec(vec![5.0, -0.5]);
    data.g = DMatrix::from_row_slice(2, 2, &[-1.0, 0.0, 1.0, 0.0]);
    data.h = DVector::from_vec(vec![-1.0, -1.0]);
    data.lower.fill(-2.0);
    data.upper.fill(2.0);
    let mut qp = Allocator::new(shape, QpSettings::default());
    let (u, status) = qp.solve(&data);
    println!("infeasible: {status:?}, fallback u = {:?}", u.as_slice());
    assert_eq!(
        status,
        QpStatus::Failed {
            reason: FailureReason::Infeasible,
            fallback: Fallback::ClampedClosedForm
        }
    );
    // u* ≈ (5, −0.5); the detected box on u_0 is [1, −1] (empty → midpoint 0), u_1 in [−2, 2].
    assert!(u[0].abs() < 1e-12 && (u[1] + 0.5).abs() < 1e-6, "{u:?}");

    // An empty box is detected without calling clarabel.
    data.lower[1] = 3.0;
    let (_, status) = qp.solve(&data);
    assert!(matches!(
        status,
        QpStatus::Failed {
            reason: FailureReason::Infeasible,
            ..
        }
    ));
    assert_eq!(qp.stats().failed, 2);

    // An infeasible cone: t = −1 ≥ ‖(x, y)‖.
    let shape = QpShape {
        n: 2,
        m: 2,
        inequalities: 0,
        cones: 1,
        bounds: false,
    };
    let mut data = QpData::new(&shape);
    data.a = DMatrix::identity(2, 2);
    data.b = DVector::from_vec(vec![1.0, 1.0]);
    data.cone_offset[0] = -1.0;
    let mut qp = Allocator::new(shape, QpSettings::default());
    let (u, status) = qp.solve(&data);
    assert!(
        matches!(
            status,
            QpStatus::Failed {
                reason: FailureReason::Infeasible,
                fallback: Fallback::ClampedClosedForm
            }
        ),
        "{status:?}"
    );
    assert!((u[0] - 1.0).abs() < 1e-6);
}

#[test]
fn iteration_limit_fails_with_the_clamped_closed_form() {
    let mut rng = rng(13);
    let (shape, data) = humanoid(&mut rng, Limits::Rows, 3.0);
    let mut qp = Allocator::new(
        shape,
        QpSettings {
            max_iterations: 2,
            ..QpSettings::default()
        },
    );
    let (u, status) = qp.solve(&data);
    let u = u.clone();
    assert_eq!(
        status,
        QpStatus::Failed {
            reason: FailureReason::MaxIterations,
            fallback: Fallback::ClampedClosedForm
        }
    );
    // The ±e_j rows of G are detected as bounds: the fallback is clamp(u*, ±τ_max).
    let expected = qp
        .closed_form()
        .map(|x| x.clamp(-TORQUE_LIMIT, TORQUE_LIMIT));
    assert!(qp.closed_form().amax() > TORQUE_LIMIT);
    assert_eq!(u, expected);
}

#[test]
fn invalid_data_fails_without_panicking() {
    let shape = QpShape {
        n: 3,
        m: 3,
        inequalities: 1,
        cones: 1,
        bounds: true,
    };
    let mut qp = Allocator::new(shape.clone(), QpSettings::default());
    let mut data = QpData::new(&shape);
    data.a = DMatrix::identity(3, 3);
    data.b[0] = f64::NAN;
    data.lower.fill(0.5);
    let (u, status) = qp.solve(&data);
    assert_eq!(
        status,
        QpStatus::Failed {
            reason: FailureReason::InvalidData,
            fallback: Fallback::ClampedZero
        }
    );
    assert_eq!(u.as_slice(), &[0.5, 0.5, 0.5]);

    data.b[0] = 1.0;
    data.weights[1] = -1.0;
    assert!(!qp.solve(&data).1.is_optimal());
    data.weights[1] = 1.0;
    data.cone_matrix[(0, 0)] = f64::INFINITY;
    assert!(!qp.solve(&data).1.is_optimal());

    // Wrong dimensions.
    let wrong = QpData::new(&QpShape { n: 4, ..shape });
    let (u, status) = qp.solve(&wrong);
    assert!(!status.is_optimal() && u.len() == 3);
    assert_eq!(qp.stats().failed, 4);
}

#[test]
fn singular_hessian_goes_to_clarabel() {
    // ε = 0 and rank(A) = 1 < n = m = 2: no closed form; clarabel minimizes the PSD problem.
    let shape = QpShape {
        n: 2,
        m: 2,
        inequalities: 0,
        cones: 0,
        bounds: true,
    };
    let mut data = QpData::new(&shape);
    data.a = DMatrix::from_row_slice(2, 2, &[1.0, 1.0, 1.0, 1.0]);
    data.b.fill(3.0);
    data.regularization = 0.0;
    data.lower.fill(-1.0);
    data.upper.fill(1.0);
    let mut qp = Allocator::new(shape, tight());
    let (u, status) = qp.solve(&data);
    println!("singular H with box: {status:?}, u = {:?}", u.as_slice());
    assert!(matches!(status, QpStatus::Solved { .. }), "{status:?}");
    assert!((u[0] - 1.0).abs() < 1e-6 && (u[1] - 1.0).abs() < 1e-6);
    assert_eq!(qp.stats().not_positive_definite, 1);

    // Without any constraint, a singular H still yields a minimizer (objective 0 here).
    let shape = QpShape {
        n: 2,
        m: 2,
        inequalities: 0,
        cones: 0,
        bounds: false,
    };
    let mut free = QpData::new(&shape);
    free.a = data.a.clone();
    free.b = data.b.clone();
    free.regularization = 0.0;
    let mut qp = Allocator::new(shape, tight());
    let (u, status) = qp.solve(&free);
    let u = u.clone();
    println!(
        "singular H, no constraints: {status:?}, u = {:?}",
        u.as_slice()
    );
    assert!(u.iter().all(|x| x.is_finite()));
    if status.is_optimal() {
        assert!(free.objective(&u) < 1e-8);
    }
}
