//! Tests of the exact SAFF simulator against closed-form solutions. Default masses m1 = 40 kg,
//! m2 = 10 kg, g = 9.81 m/s², z up (the paper's z points down; signs mapped as in the module docs).
//!
//! Where RK4 is exact (solutions polynomial of degree ≤ 4 in t) the tolerances only cover
//! round-off: about 1e-16 relative per operation over ≤ 1000 steps of metre-sized values, so
//! 1e-12 m leaves a margin of 10–100. Event times are located to 1e-12 s; tolerances of 1e-9 s
//! leave three orders of margin.

use super::model::accelerations;
use super::*;

const M1: f64 = 40.0;
const M2: f64 = 10.0;
const M: f64 = M1 + M2;
const G: f64 = 9.81;

fn sim(ground: Ground, dt: f64, initial: SaffState) -> ExactSaffSim {
    ExactSaffSim::new(SaffParams::default(), ground, dt, initial).expect("valid simulator")
}

fn run<P>(sim: &mut ExactSaffSim, policy: &mut P, steps: usize) -> Vec<StepRecord>
where
    P: FnMut(f64, &SaffState) -> f64,
{
    (0..steps)
        .map(|_| sim.step(policy).expect("step"))
        .collect()
}

fn max_abs(values: impl Iterator<Item = f64>) -> f64 {
    values.fold(0.0, |acc, x| acc.max(x.abs()))
}

#[test]
fn free_fall_is_an_exact_parabola() {
    // The ground breaks at t = 0 towards a lower ground 1 km down: nothing to meet within 1 s.
    let ground = Ground::breaking(0.0, 1e3);
    let (z1, z2) = (1.0, 0.5);
    let mut s = sim(ground, DEFAULT_DT, SaffState::flying(z1, z2));
    let records = run(&mut s, &mut |_, _| 0.0, 1000);
    // RK4 is exact for the quadratic z0 − ½ g t²; what remains is round-off (see module doc).
    let err = max_abs(records.iter().flat_map(|r| {
        let t = r.state.t;
        [
            r.state.z_trunk - (z1 - 0.5 * G * t * t),
            r.state.z_foot - (z2 - 0.5 * G * t * t),
            r.state.vz_trunk + G * t,
            r.state.vz_foot + G * t,
        ]
    }));
    assert!(err < 1e-12, "free-fall error {err:e}");
    assert!(records.iter().all(|r| !r.state.contact && r.w_foot == 0.0));
    assert!((records[999].state.t - 1.0).abs() < 1e-15);
}

#[test]
fn a_standing_foot_falls_when_the_ground_breaks_at_the_initial_time() {
    let mut s = sim(
        Ground::breaking(0.0, 1e3),
        DEFAULT_DT,
        SaffState::standing(0.8),
    );
    let records = run(&mut s, &mut |_, _| 0.0, 500);
    assert_eq!(records[0].lifted_off_at, Some(0.0));
    // Both masses fall freely from t = 0: exact up to round-off.
    let err = max_abs(records.iter().flat_map(|r| {
        let t = r.state.t;
        [
            r.state.z_foot + 0.5 * G * t * t,
            r.state.z_trunk - (0.8 - 0.5 * G * t * t),
        ]
    }));
    assert!(err < 1e-12, "free-fall error {err:e}");
}

#[test]
fn standing_with_the_trunk_weight_is_an_equilibrium() {
    // m1 z̈1 = −m1 g − τ = 0 for τ = −m1 g, and the ground carries everything: w = m2 g − τ = m g.
    let mut hold = |_: f64, _: &SaffState| -M1 * G;
    let mut s = sim(Ground::firm(), DEFAULT_DT, SaffState::standing(0.8));
    let first = s.record(&mut hold).unwrap();
    assert!((first.w_foot - M * G).abs() < 1e-12 * M * G);
    let records = run(&mut s, &mut hold, 1000);
    for r in &records {
        assert!(r.state.contact && r.state.z_foot == 0.0 && r.state.vz_foot == 0.0);
        // −g − τ/m1 may round to ±1 ulp of g per stage: ≤ 1e-15·1000 steps of drift at most.
        assert!((r.state.z_trunk - 0.8).abs() < 1e-12, "{:?}", r.state);
        assert!(r.state.vz_trunk.abs() < 1e-12);
        assert!((r.w_foot - M * G).abs() < 1e-12 * M * G, "w = {}", r.w_foot);
    }
}

/// PD on the trunk height in contact: τ = −m1 g + k (z1 − z_ref) + d ż1 gives
/// m1 z̈1 = −k (z1 − z_ref) − d ż1, a damped oscillator with ω0 = √(k/m1), ζ = d / (2√(k m1)).
fn trunk_pd(k: f64, d: f64, z_ref: f64) -> impl FnMut(f64, &SaffState) -> f64 {
    move |_, s| -M1 * G + k * (s.z_trunk - z_ref) + d * s.vz_trunk
}

#[test]
fn stance_under_pd_matches_the_damped_oscillator() {
    let (k, d, z_ref, e0) = (4000.0, 200.0, 0.8, 0.05);
    let (w0, zeta) = ((k / M1).sqrt(), d / (2.0 * (k * M1).sqrt()));
    let wd = w0 * (1.0 - zeta * zeta).sqrt();
    let analytic = |t: f64| {
        let (a, b) = (e0, zeta * w0 * e0 / wd);
        z_ref + (-zeta * w0 * t).exp() * (a * (wd * t).cos() + b * (wd * t).sin())
    };
    let mut s = sim(Ground::firm(), DEFAULT_DT, SaffState::standing(z_ref + e0));
    let records = run(&mut s, &mut trunk_pd(k, d, z_ref), 1000);
    // RK4 global error ≈ T ω0⁵ dt⁴ e0 / 120 ≈ 1·1e5·1e-12·0.05/120 ≈ 4e-11 m: 1e-8 has margin 250.
    // A zero-order hold of τ would be O(dt): about e0 ω0 dt ≈ 5e-4 m, far outside.
    let err = max_abs(
        records
            .iter()
            .map(|r| r.state.z_trunk - analytic(r.state.t)),
    );
    assert!(err < 1e-8, "error against the analytic solution {err:e}");
    assert!(records.iter().all(|r| r.state.contact && r.w_foot > 0.0));
}

/// A relative-CoM PD with a nonlinear term and a moving reference: x = z_com − z_foot tracks
/// x_ref(t) = 0.7 + 0.05 sin(2πt) (in contact, ẍ = −(m1/m) g − τ/m).
fn relative_com_policy(t: f64, s: &SaffState) -> f64 {
    let p = SaffParams::default();
    let w = 2.0 * std::f64::consts::PI;
    let (x_ref, v_ref, a_ref) = (
        0.7 + 0.05 * (w * t).sin(),
        0.05 * w * (w * t).cos(),
        -0.05 * w * w * (w * t).sin(),
    );
    let e = s.z_com(&p) - s.z_foot - x_ref;
    let de = s.vz_com(&p) - s.vz_foot - v_ref;
    let a_des = a_ref - 100.0 * e - 2000.0 * e * e * e - 20.0 * de;
    -M1 * G - M * a_des
}

/// Trunk heights at t = 0.1, 0.2, …, 1 s with step `dt`.
fn relative_com_run(dt: f64) -> Vec<f64> {
    let per_tenth = (0.1 / dt).round() as usize;
    let mut s = sim(Ground::firm(), dt, SaffState::standing(0.9));
    let records = run(&mut s, &mut relative_com_policy, 10 * per_tenth);
    assert!(records.iter().all(|r| r.state.contact));
    records
        .iter()
        .skip(per_tenth - 1)
        .step_by(per_tenth)
        .map(|r| r.state.z_trunk)
        .collect()
}

fn max_diff(a: &[f64], b: &[f64]) -> f64 {
    max_abs(a.iter().zip(b).map(|(x, y)| x - y))
}

#[test]
fn halving_dt_moves_the_stance_trajectory_by_less_than_a_micrometre() {
    let diff = max_diff(&relative_com_run(1e-3), &relative_com_run(5e-4));
    // Requirement: < 1e-6 m. O(dt⁴) predicts ~1e-11 m for ω ≈ 10 rad/s.
    assert!(diff < 1e-6, "dt-halving difference {diff:e}");
    assert!(
        diff < 1e-9,
        "dt-halving difference {diff:e} is not fourth order"
    );
}

#[test]
fn the_closed_loop_converges_at_fourth_order() {
    // Steps large enough for truncation error to dominate round-off.
    let (a, b, c) = (
        relative_com_run(1e-2),
        relative_com_run(5e-3),
        relative_com_run(2.5e-3),
    );
    let ratio = max_diff(&a, &b) / max_diff(&b, &c);
    // 2⁴ = 16 for a fourth-order method (2 for a zero-order hold of τ).
    assert!((12.0..20.0).contains(&ratio), "convergence ratio {ratio}");
}

#[test]
fn the_policy_is_evaluated_at_every_rk4_stage() {
    let mut times = Vec::new();
    let mut s = sim(Ground::firm(), DEFAULT_DT, SaffState::standing(0.8));
    let mut policy = |t: f64, _: &SaffState| {
        times.push(t);
        -M1 * G
    };
    s.step(&mut policy).unwrap();
    // k1 at 0 (also the lift-off check), k2 and k3 at dt/2, k4 at dt, then the end state at dt
    // (the lift-off check and the record, reused as the next step's k1).
    assert_eq!(times, [0.0, 5e-4, 5e-4, 1e-3, 1e-3]);
    times.clear();
    let mut policy = |t: f64, _: &SaffState| {
        times.push(t);
        -M1 * G
    };
    for _ in 0..10 {
        s.step(&mut policy).unwrap();
    }
    assert_eq!(
        times.len(),
        40,
        "four evaluations per step in steady stance"
    );
}

#[test]
fn landing_is_located_and_plastic() {
    // Released at rest with τ = 0: the foot falls from 0.5 m and meets the ground at √(2·0.5/g).
    let (z1, z2) = (1.3, 0.5);
    let t_land = (2.0 * z2 / G).sqrt();
    let mut s = sim(Ground::firm(), DEFAULT_DT, SaffState::flying(z1, z2));
    let records = run(&mut s, &mut |_, _| 0.0, 400);
    let landings: Vec<_> = records.iter().filter(|r| r.landed).collect();
    assert_eq!(landings.len(), 1);
    let r = landings[0];
    let err = (r.landed_at.unwrap() - t_land).abs();
    // RK4 is exact on the parabola; bisection brackets to 1e-12 s.
    assert!(err < 1e-9, "landing time error {err:e} s");
    assert!(r.state.contact && r.state.z_foot == 0.0 && r.state.vz_foot == 0.0);
    // The trunk is not touched by the impact: it still falls freely (exact up to round-off).
    let t = r.state.t;
    assert!((r.state.vz_trunk + G * t).abs() < 1e-12);
    assert!((r.state.z_trunk - (z1 - 0.5 * G * t * t)).abs() < 1e-12);
    // In contact with τ = 0 the ground holds the foot's weight.
    assert!((r.w_foot - M2 * G).abs() < 1e-12);
    assert!(records.iter().all(|r| r.state.z_foot >= 0.0));
}

#[test]
fn a_dip_below_the_ground_within_one_step_is_a_landing() {
    // Foot 0.1 mm up, falling at 1 m/s, pulled up at 2000 m/s²: gap(t) = 1e-4 − t + 1000 t² is
    // positive at both ends of the first step but negative in between; it first vanishes at
    // t* = (1 − √0.6) / 2000 ≈ 0.113 ms.
    let a_up = 2000.0;
    let initial = SaffState {
        z_foot: 1e-4,
        vz_foot: -1.0,
        ..SaffState::flying(1.0, 1e-4)
    };
    let mut s = sim(Ground::firm(), DEFAULT_DT, initial);
    let mut pull = |_: f64, _: &SaffState| M2 * (a_up + G);
    let r = s.step(&mut pull).unwrap();
    let t_land = (1.0 - (1.0 - 2.0 * a_up * 1e-4).sqrt()) / a_up; // root of ½ a t² − t + 1e-4
    assert!(r.landed && r.lifted_off, "{r:?}");
    assert!((r.landed_at.unwrap() - t_land).abs() < 1e-9);
    // The pull exceeds the foot's weight: it leaves again at once, at rest, and rises at a_up.
    assert_eq!(r.lifted_off_at, r.landed_at);
    // Measured from the located time: RK4 is exact on the parabola (an error of the located time
    // δ ≤ 1e-12 s alone would move z2 by a_up (t − t*) δ ≈ 2e-12 m).
    let rise = 0.5 * a_up * (r.state.t - r.landed_at.unwrap()).powi(2);
    assert!(
        (r.state.z_foot - rise).abs() < 1e-15,
        "{} vs {rise}",
        r.state.z_foot
    );
}

#[test]
fn a_hard_pull_lifts_the_foot_and_w_is_never_negative() {
    // τ = 2 m2 g: holding the foot would need w = m2 g − τ = −m2 g < 0, so it flies from t = 0 and
    // rises at −g + τ/m2 = g.
    let mut pull = |_: f64, _: &SaffState| 2.0 * M2 * G;
    let mut s = sim(Ground::firm(), DEFAULT_DT, SaffState::standing(0.8));
    let r0 = s.record(&mut pull).unwrap();
    assert!(r0.lifted_off && r0.w_foot == 0.0);
    let records = run(&mut s, &mut pull, 100);
    assert_eq!(records[0].lifted_off_at, Some(0.0));
    assert!(records.iter().all(|r| !r.state.contact && r.w_foot == 0.0));
    let end = records[99].state;
    assert!((end.z_foot - 0.5 * G * end.t * end.t).abs() < 1e-12);
}

#[test]
fn lift_off_under_a_force_ramp_is_located() {
    // τ = −m1 g + c t: w = m g − c t vanishes at t* = m g / c. The trunk obeys m1 z̈1 = −c t in both
    // modes (z1 = z0 − c t³ / (6 m1)); after t* the foot rises as z2 = c (t − t*)³ / (6 m2).
    // Both are cubic, so RK4 is exact up to round-off and the lift-off bracket (1e-12 s).
    let t_star = 0.312_345_678_9;
    let c = M * G / t_star;
    let mut ramp = move |t: f64, _: &SaffState| -M1 * G + c * t;
    let mut s = sim(Ground::firm(), DEFAULT_DT, SaffState::standing(0.8));
    let records = run(&mut s, &mut ramp, 500);
    let lifts: Vec<_> = records.iter().filter(|r| r.lifted_off).collect();
    assert_eq!(lifts.len(), 1);
    let err = (lifts[0].lifted_off_at.unwrap() - t_star).abs();
    assert!(err < 1e-9, "lift-off time error {err:e} s");
    for r in &records {
        let t = r.state.t;
        assert!(r.w_foot >= 0.0);
        assert!((r.state.z_trunk - (0.8 - c * t.powi(3) / (6.0 * M1))).abs() < 1e-12);
        if t < t_star {
            assert!(r.state.contact && (r.w_foot - (M * G - c * t)).abs() < 1e-9);
        } else {
            let z2 = c * (t - t_star).powi(3) / (6.0 * M2);
            assert!(!r.state.contact && (r.state.z_foot - z2).abs() < 1e-12);
        }
    }
}

#[test]
fn the_ground_breaks_at_its_exact_time_and_the_foot_lands_below() {
    // Held trunk (τ = −m1 g): the trunk stays put; after the break the joint pushes the foot down
    // at −g + τ/m2 = −m g/m2, so z2 = −½ (m g/m2)(t − tb)² until it meets −drop at
    // tb + √(2 drop m2 / (m g)). Snapping the break to 0.124 s would put z2 off by
    // (m g/m2)(t − tb)·4.3e-4 s ≈ 1e-3 m.
    let (tb, drop) = (0.123_456_7, 0.05);
    let a_down = M * G / M2;
    let t_land = tb + (2.0 * drop / a_down).sqrt();
    let mut hold = |_: f64, _: &SaffState| -M1 * G;
    let mut s = sim(
        Ground::breaking(tb, drop),
        DEFAULT_DT,
        SaffState::standing(0.8),
    );
    assert_eq!(s.ground_height(tb - 1e-9), 0.0);
    assert_eq!(s.ground_height(tb), -drop);
    let records = run(&mut s, &mut hold, 300);
    let lifts: Vec<_> = records.iter().filter(|r| r.lifted_off).collect();
    assert_eq!(lifts.len(), 1);
    assert_eq!(lifts[0].lifted_off_at, Some(tb));
    let landings: Vec<_> = records.iter().filter(|r| r.landed).collect();
    assert_eq!(landings.len(), 1);
    let err = (landings[0].landed_at.unwrap() - t_land).abs();
    assert!(err < 1e-9, "landing time error {err:e} s");
    for r in &records {
        let t = r.state.t;
        assert!((r.state.z_trunk - 0.8).abs() < 1e-12 && r.w_foot >= 0.0);
        if t < tb {
            assert!(r.state.contact && r.state.z_foot == 0.0);
        } else if t < t_land {
            let z2 = -0.5 * a_down * (t - tb).powi(2);
            assert!(!r.state.contact && (r.state.z_foot - z2).abs() < 1e-12);
        } else {
            assert!(r.state.contact && r.state.z_foot == -drop && r.state.vz_foot == 0.0);
            assert!((r.w_foot - M * G).abs() < 1e-12 * M * G);
        }
    }
}

#[test]
fn a_break_to_the_same_height_changes_nothing() {
    let mut hold = |_: f64, _: &SaffState| -M1 * G;
    let mut s = sim(
        Ground::breaking(0.0105, 0.0),
        DEFAULT_DT,
        SaffState::standing(0.8),
    );
    let records = run(&mut s, &mut hold, 30);
    assert!(records
        .iter()
        .all(|r| r.state.contact && !r.landed && !r.lifted_off));
}

#[test]
fn accelerations_satisfy_the_equation_of_motion() {
    // Eq. (9), z up: M q̈ + τ_g = Sᵀ τ + J₂ᵀ w with M = [[m, m2], [m2, m2]], τ_g = [m g, m2 g],
    // q̈ = [z̈1, z̈2 − z̈1]; w from contact_force (0 in flight).
    let p = SaffParams::default();
    for contact in [true, false] {
        for tau in [-600.0, -M1 * G, 0.0, 37.5, 250.0] {
            let s = SaffState {
                contact,
                ..SaffState::standing(0.8)
            };
            let [a1, a2] = accelerations(&p, tau, contact);
            let qdd = [a1, a2 - a1];
            let w = contact_force(&p, &s, tau);
            let lhs = [
                M * qdd[0] + M2 * qdd[1] + M * G,
                M2 * qdd[0] + M2 * qdd[1] + M2 * G,
            ];
            let rhs = [w, tau + w];
            for (l, r) in lhs.iter().zip(rhs) {
                assert!(
                    (l - r).abs() < 1e-12 * (M * G + tau.abs()),
                    "{lhs:?} vs {rhs:?}"
                );
            }
        }
    }
}

#[test]
fn bad_parameters_are_typed_errors() {
    let ok = SaffParams::default();
    let stand = SaffState::standing(0.8);
    let new = |p, g, dt, s| ExactSaffSim::new(p, g, dt, s).unwrap_err();
    let firm = Ground::firm();
    let err = new(SaffParams { m_trunk: 0.0, ..ok }, firm, 1e-3, stand);
    assert!(matches!(
        err,
        SimError::NonPositiveMass {
            quantity: "m_trunk",
            ..
        }
    ));
    let err = new(SaffParams { m_foot: -1.0, ..ok }, firm, 1e-3, stand);
    assert!(matches!(
        err,
        SimError::NonPositiveMass {
            quantity: "m_foot",
            ..
        }
    ));
    let err = new(
        SaffParams {
            m_foot: f64::NAN,
            ..ok
        },
        firm,
        1e-3,
        stand,
    );
    assert!(matches!(
        err,
        SimError::NonFinite {
            quantity: "m_foot",
            ..
        }
    ));
    let err = new(
        SaffParams {
            gravity: f64::INFINITY,
            ..ok
        },
        firm,
        1e-3,
        stand,
    );
    assert!(matches!(
        err,
        SimError::NonFinite {
            quantity: "gravity",
            ..
        }
    ));
    for dt in [0.0, -1e-3] {
        assert!(matches!(
            new(ok, firm, dt, stand),
            SimError::NonPositiveTimeStep { .. }
        ));
    }
    assert!(matches!(
        new(ok, firm, f64::NAN, stand),
        SimError::NonFinite { quantity: "dt", .. }
    ));
    let err = new(ok, Ground::breaking(0.5, -0.1), 1e-3, stand);
    assert_eq!(err, SimError::NegativeDrop { drop: -0.1 });
    let err = new(ok, Ground::breaking(f64::NAN, 0.1), 1e-3, stand);
    assert!(matches!(
        err,
        SimError::NonFinite {
            quantity: "ground breaks_at",
            ..
        }
    ));
    let err = new(
        ok,
        firm,
        1e-3,
        SaffState {
            vz_trunk: f64::NAN,
            ..stand
        },
    );
    assert!(matches!(
        err,
        SimError::NonFinite {
            quantity: "vz_trunk",
            ..
        }
    ));
    let err = new(
        ok,
        firm,
        1e-3,
        SaffState {
            z_foot: 0.01,
            ..stand
        },
    );
    assert!(matches!(err, SimError::FootNotOnGround { .. }));
    let err = new(ok, firm, 1e-3, SaffState::flying(0.8, -0.01));
    assert!(matches!(err, SimError::FootBelowGround { .. }));
    // A ground broken before the initial time: the foot must stand on the lower ground.
    let late = SaffState { t: 1.0, ..stand };
    let err = new(ok, Ground::breaking(0.5, 0.1), 1e-3, late);
    assert!(matches!(err, SimError::FootNotOnGround { ground, .. } if ground == -0.1));
}

#[test]
fn a_non_finite_policy_output_names_the_step_and_time() {
    let mut s = sim(Ground::firm(), DEFAULT_DT, SaffState::standing(0.8));
    let err = s.step(&mut |_, _| f64::NAN).unwrap_err();
    assert!(matches!(err, SimError::NonFiniteTorque { step: 0, t, .. } if t == 0.0));
    // NaN from t > 10.5 ms: step 10 (10 ms → 11 ms) meets it first at its k4 stage, t = 11 ms.
    let mut late_nan = |t: f64, _: &SaffState| if t > 0.0105 { f64::NAN } else { -M1 * G };
    let mut s = sim(Ground::firm(), DEFAULT_DT, SaffState::standing(0.8));
    for _ in 0..10 {
        s.step(&mut late_nan).unwrap();
    }
    let err = s.step(&mut late_nan).unwrap_err();
    let SimError::NonFiniteTorque { step, t, tau } = err else {
        panic!("{err:?}")
    };
    assert_eq!(step, 10);
    assert!((t - 0.011).abs() < 1e-15 && tau.is_nan());
    let message = err.to_string();
    assert!(
        message.contains("t = 0.011") && message.contains("step 10"),
        "{message}"
    );
}

#[test]
fn a_state_blowing_up_is_an_error() {
    // τ/m2 overflows: 1e300 / 1e-10 = inf.
    let p = SaffParams {
        m_foot: 1e-10,
        ..SaffParams::default()
    };
    let mut s = ExactSaffSim::new(p, Ground::firm(), 1e-3, SaffState::flying(1.0, 0.5)).unwrap();
    let err = s.step(&mut |_, _| 1e300).unwrap_err();
    assert!(
        matches!(err, SimError::NonFiniteState { step: 0, .. }),
        "{err:?}"
    );
}

#[test]
fn chattering_between_contact_and_flight_is_refused() {
    // Pulls while in contact, pushes the foot down hard in flight: lift-off and landing alternate
    // at one instant without end.
    let mut chatter = |_: f64, s: &SaffState| if s.contact { 2.0 * M2 * G } else { -1e4 };
    let mut s = sim(Ground::firm(), DEFAULT_DT, SaffState::standing(0.8));
    let err = s.step(&mut chatter).unwrap_err();
    assert!(
        matches!(err, SimError::TooManyEvents { step: 0, .. }),
        "{err:?}"
    );
}

#[test]
fn hermite_dip_finds_the_interior_minimum() {
    // gap(t) = 1e-4 − t + 1000 t² on [0, 1e-3] (cubic Hermite is exact on it): minimum at 0.5 ms.
    let h = hermite_dip(1e-4, -1.0, 1e-4, 1.0, 1e-3).unwrap();
    assert!((h - 5e-4).abs() < 1e-15);
    // No dip when the minimum stays above zero, or when the gap only decreases.
    assert_eq!(hermite_dip(3e-4, -1.0, 3e-4, 1.0, 1e-3), None);
    assert_eq!(hermite_dip(1e-3, -0.5, 5e-4, -0.5, 1e-3), None);
}
