//! Regression tests of the paper's claims on SAFF (Sec. V–VI), standing → falling → standing,
//! through the generic path: scenario file → task-force controller → exact simulator.
//!
//! With z up and `e = z_R − z_R,ref` (the paper's `−z̃_R`), the RCF closed loop is
//! - in stance, eq. (62): `m_R ë + d_R ė + k_R e = 0`;
//! - in the fall, eq. (64): `m_R ë + (m/m2) d_R ė + (m/m2) k_R e = m (g + z̈_R,ref)`,
//!   whose regulation steady state is the over-stretch `e = m2 g / k_R` (footnote 5).
//!
//! Tolerances: the simulator is RK4 with the controller in every stage; for a mode with
//! eigenvalue λ its global error is about `|λ dt|⁴/120 · |λ| t` times that mode's amplitude.
//! With dt = 1 ms, λ = −20 (stance) gives < 1e-9 of the 0.1 m transient; the fall's fast mode
//! λ = −189 gives < 1e-5 of its 1.2 mm amplitude. The tests use 1e-8 m in stance and 1e-7 m
//! in the fall.

mod common;

use common::repo_path;
use saffron::control::saff::SaffControllerKind;
use saffron::scenario::saff_run::{run_saff, SaffRow, SaffRun};
use saffron::scenario::saff_scenario::{Reference, SaffScenario};

const M1: f64 = 40.0;
const M2: f64 = 10.0;
const M: f64 = M1 + M2;
const G: f64 = 9.81;
const K_R: f64 = 5000.0;
const D_R: f64 = 500.0;
/// Relative task inertia, eq. (29).
const M_R: f64 = M2 * M / M1;

fn scenario(name: &str) -> SaffScenario {
    SaffScenario::load(&repo_path(&format!("scenarios/{name}.toml"))).expect("shipped scenario")
}

fn run(s: &SaffScenario) -> SaffRun {
    let run = run_saff(s).expect("run");
    assert!(run.error.is_none(), "{:?}", run.error);
    run
}

fn error(r: &SaffRow) -> f64 {
    r.z_r - r.z_r_ref
}

/// `ż_R = ż_com − ż_foot`.
fn relative_velocity(r: &SaffRow) -> f64 {
    (M1 * r.vz_trunk + M2 * r.vz_foot) / M - r.vz_foot
}

/// Solution of `m ë + c ė + κ e = u` (u constant) from `e(0) = e0`, `ė(0) = v0`, at time t,
/// for real eigenvalues (the overdamped and critically damped cases used here).
fn second_order(m: f64, c: f64, kappa: f64, u: f64, e0: f64, v0: f64, t: f64) -> f64 {
    let e_inf = u / kappa;
    let disc = c * c - 4.0 * m * kappa;
    assert!(disc >= -1e-9 * c * c, "complex eigenvalues");
    if disc.abs() <= 1e-9 * c * c {
        let lambda = -c / (2.0 * m);
        let a = e0 - e_inf;
        let b = v0 - lambda * a;
        e_inf + (a + b * t) * (lambda * t).exp()
    } else {
        let (l1, l2) = (
            (-c + disc.sqrt()) / (2.0 * m),
            (-c - disc.sqrt()) / (2.0 * m),
        );
        let b = (v0 - l1 * (e0 - e_inf)) / (l2 - l1);
        let a = e0 - e_inf - b;
        e_inf + a * (l1 * t).exp() + b * (l2 * t).exp()
    }
}

/// Stance rows before the break, flight rows between the break and the first landing, and
/// the rows after the landing.
fn phases(run: &SaffRun) -> (Vec<SaffRow>, Vec<SaffRow>, Vec<SaffRow>) {
    let t_break = run.break_time.expect("a breaking ground");
    let t_land = run.landings[0];
    let stance = run.rows.iter().filter(|r| r.t < t_break).copied().collect();
    let flight = run
        .rows
        .iter()
        .filter(|r| r.t > t_break && r.t < t_land)
        .copied()
        .collect();
    let after = run.rows.iter().filter(|r| r.t > t_land).copied().collect();
    (stance, flight, after)
}

#[test]
fn rcf_stance_follows_equation_62_and_its_lyapunov_function_never_increases() {
    let run = run(&scenario("saff_fall"));
    let (stance, _, _) = phases(&run);
    assert!(stance.iter().all(|r| r.contact));
    let worst = stance
        .iter()
        .map(|r| (error(r) - second_order(M_R, D_R, K_R, 0.0, -0.1, 0.0, r.t)).abs())
        .fold(0.0, f64::max);
    eprintln!("RCF stance vs eq. (62): worst {worst:.2e} m");
    assert!(worst < 1e-8, "stance vs eq. (62): {worst:e} m");
    // eq. (61): V̇ = −d_R ż_R² ≤ 0, so the sampled V never increases (up to round-off).
    let v0 = stance[0].lyapunov;
    assert!(
        (v0 - 0.5 * K_R * 0.01).abs() < 1e-9,
        "V(0) = ½ k_R z̃² = {v0}"
    );
    for pair in stance.windows(2) {
        assert!(
            pair[1].lyapunov <= pair[0].lyapunov + 1e-12 * v0,
            "V increased at t = {}",
            pair[1].t
        );
    }
    assert!(stance.last().unwrap().lyapunov < 1e-12 * v0);
}

#[test]
fn rcf_fall_follows_equation_64_and_settles_at_the_over_stretch() {
    let run = run(&scenario("saff_fall"));
    let (stance, flight, _) = phases(&run);
    assert!(flight.iter().all(|r| !r.contact && r.w_foot == 0.0));
    let at_break = stance.last().unwrap();
    let (e0, v0, t0) = (error(at_break), relative_velocity(at_break), 1.0);
    // Integrate from the break itself: the last stance row is 1 ms before it and the stance
    // dynamics hold until then; its residual is below 1e-8 m.
    let e_break = second_order(M_R, D_R, K_R, 0.0, e0, v0, t0 - at_break.t);
    let v_break = v0 * (-20.0 * (t0 - at_break.t)).exp();
    let (c, kappa) = (M / M2 * D_R, M / M2 * K_R);
    let worst = flight
        .iter()
        .map(|r| (error(r) - second_order(M_R, c, kappa, M * G, e_break, v_break, r.t - t0)).abs())
        .fold(0.0, f64::max);
    eprintln!("RCF fall vs eq. (64): worst {worst:.2e} m");
    assert!(worst < 1e-7, "fall vs eq. (64): {worst:e} m");
    // Bounded and settling at the over-stretch m2 g / k_R (eq. 64, footnote 5).
    let over_stretch = M2 * G / K_R;
    let before_landing = flight.last().unwrap();
    assert!(
        flight
            .iter()
            .all(|r| error(r) <= over_stretch * (1.0 + 1e-9)),
        "bounded by the over-stretch"
    );
    let settled = (error(before_landing) - over_stretch).abs() / over_stretch;
    eprintln!(
        "RCF over-stretch before landing {:.6} m vs m2 g / k_R = {over_stretch:.6} m ({:.2} %), landing at {:.6} s",
        error(before_landing),
        100.0 * settled,
        run.landings[0]
    );
    assert!(
        settled < 5e-3,
        "z_R − z_R,ref = {} vs m2 g / k_R = {over_stretch}",
        error(before_landing)
    );
    // The fall lasts as long as a free fall of the foot over the drop, minus the over-stretch.
    let t_fall = (2.0 * (1.8 - over_stretch) / G).sqrt();
    assert!(
        (run.landings[0] - 1.0 - t_fall).abs() < 2e-3,
        "landing at {}",
        run.landings[0]
    );
}

#[test]
fn rcf_converges_back_after_landing() {
    let run = run(&scenario("saff_fall"));
    let (_, _, after) = phases(&run);
    assert!(
        after.iter().all(|r| r.contact),
        "the foot stays on the lower ground"
    );
    let first = after[0];
    let worst = after
        .iter()
        .map(|r| {
            (error(r)
                - second_order(
                    M_R,
                    D_R,
                    K_R,
                    0.0,
                    error(&first),
                    relative_velocity(&first),
                    r.t - first.t,
                ))
            .abs()
        })
        .fold(0.0, f64::max);
    assert!(worst < 1e-8, "after landing vs eq. (62): {worst:e} m");
    let last = run.rows.last().unwrap();
    eprintln!(
        "RCF after landing vs eq. (62): worst {worst:.2e} m; final error {:.2e} m",
        error(last)
    );
    assert!(error(last).abs() < 1e-6, "final error {:e}", error(last));
    // The controller never switched: the same relative task, now on the lower ground.
    assert!((last.z_foot + 1.8).abs() < 1e-12);
}

/// Fine RK4 of a scalar second-order ODE `ë = f(t, e, ė)` from `(t0, e0, v0)` to `t1`: an
/// oracle independent of the simulator (different equations, 20× smaller step).
fn integrate_scalar(
    f: impl Fn(f64, f64, f64) -> f64,
    t0: f64,
    e0: f64,
    v0: f64,
    t1: f64,
    h: f64,
) -> (f64, f64) {
    let (mut t, mut e, mut v) = (t0, e0, v0);
    while t < t1 - 1e-15 {
        let h = h.min(t1 - t);
        let (k1e, k1v) = (v, f(t, e, v));
        let (k2e, k2v) = (
            v + 0.5 * h * k1v,
            f(t + 0.5 * h, e + 0.5 * h * k1e, v + 0.5 * h * k1v),
        );
        let (k3e, k3v) = (
            v + 0.5 * h * k2v,
            f(t + 0.5 * h, e + 0.5 * h * k2e, v + 0.5 * h * k2v),
        );
        let (k4e, k4v) = (v + h * k3v, f(t + h, e + h * k3e, v + h * k3v));
        e += h / 6.0 * (k1e + 2.0 * k2e + 2.0 * k3e + k4e);
        v += h / 6.0 * (k1v + 2.0 * k2v + 2.0 * k3v + k4v);
        t += h;
    }
    (e, v)
}

#[test]
fn rcf_tracks_a_sine_in_stance_and_stays_bounded_in_the_fall() {
    let s = scenario("saff_sine");
    let Reference::Sine(sine) = s.reference else {
        panic!("sine scenario")
    };
    let run = run(&s);
    let (stance, flight, after) = phases(&run);
    let w = std::f64::consts::TAU * sine.frequency;
    // Stance: eq. (62) in the error, from e(0) = 0.9 − 1.0 and ė(0) = −ż_R,ref(0).
    let worst = stance
        .iter()
        .map(|r| {
            (error(r) - second_order(M_R, D_R, K_R, 0.0, -0.1, -sine.amplitude * w, r.t)).abs()
        })
        .fold(0.0, f64::max);
    assert!(worst < 1e-8, "sine stance vs eq. (62): {worst:e} m");
    assert!(
        stance
            .iter()
            .filter(|r| r.t > 0.8)
            .all(|r| error(r).abs() < 1e-5),
        "tracking after 0.8 s"
    );
    // Fall: eq. (64) with the bounded input m (g + z̈_R,ref(t)).
    let zddot_ref = |t: f64| -sine.amplitude * w * w * (w * t).sin();
    let fall =
        |t: f64, e: f64, v: f64| (M * (G + zddot_ref(t)) - M / M2 * (D_R * v + K_R * e)) / M_R;
    let start = stance.last().unwrap();
    let v_start = relative_velocity(start) - sine.amplitude * w * (w * start.t).cos();
    // From the last stance row, stance dynamics up to the break, then the fall, row by row.
    let stance_ode = |_: f64, e: f64, v: f64| -(D_R * v + K_R * e) / M_R;
    let (mut e, mut v) = integrate_scalar(stance_ode, start.t, error(start), v_start, 1.0, 5e-5);
    let mut t = 1.0;
    let mut worst: f64 = 0.0;
    for r in &flight {
        (e, v) = integrate_scalar(fall, t, e, v, r.t, 5e-5);
        t = r.t;
        worst = worst.max((error(r) - e).abs());
    }
    assert!(worst < 1e-6, "sine fall vs eq. (64): {worst:e} m");
    let bound = flight.iter().map(|r| error(r).abs()).fold(0.0, f64::max);
    eprintln!("RCF sine: fall vs eq. (64) worst {worst:.2e} m, max |e| in the fall {bound:.4} m");
    assert!(bound < 0.05, "bounded in the fall: {bound} m");
    assert!(
        after
            .iter()
            .filter(|r| r.t > 2.6)
            .all(|r| error(r).abs() < 1e-4),
        "tracking again after landing"
    );
}

/// The deep-drop variant: no lower ground within the run, so the fall lasts to the end.
fn deep_drop(mut s: SaffScenario) -> SaffScenario {
    s.ground = Some((1.0, 1.0e4));
    s
}

#[test]
fn absolute_controllers_are_stable_in_stance_but_diverge_after_contact_loss_while_rcf_stays_bounded(
) {
    let over_stretch = M2 * G / K_R;
    let rcf = run(&deep_drop(scenario("saff_fall")));
    let rcf_worst = rcf
        .rows
        .iter()
        .filter(|r| r.t > 1.0)
        .map(|r| error(r).abs())
        .fold(0.0, f64::max);
    eprintln!("RCF deep drop: max |e| after the break {rcf_worst:.6} m (over-stretch {over_stretch:.6} m)");
    assert!(
        rcf_worst <= over_stretch * (1.0 + 1e-9),
        "RCF bounded: {rcf_worst}"
    );
    for name in ["saff_fall_absolute_com", "saff_fall_absolute_com_foot"] {
        let s = scenario(name);
        let shipped = run(&s);
        // Stance, eq. (40) (and eq. (50) with a foot at its reference, Δw2 = 0): the CoM
        // error obeys m ë + d_com ė + k_com e = 0, critically damped here.
        let (k, d) = (s.stiffness, s.damping.unwrap());
        let worst = shipped
            .rows
            .iter()
            .filter(|r| r.t < 1.0)
            .map(|r| (r.z_com - r.z_r_ref - second_order(M, d, k, 0.0, -0.1, 0.0, r.t)).abs())
            .fold(0.0, f64::max);
        assert!(worst < 1e-8, "{name}: stance vs eq. (40): {worst:e} m");
        let run = run(&deep_drop(s));
        let at = |t: f64| {
            run.rows
                .iter()
                .find(|r| r.t >= t)
                .map(|r| error(r).abs())
                .unwrap()
        };
        // Growing without bound: ×10 from 0.5 s to 2 s after the break, beyond any posture.
        eprintln!("{name}: stance vs eq. (40) {worst:.2e} m; deep drop |e| at 1.5 s {:.3} m, 2 s {:.3} m, 3 s {:.3} m", at(1.5), at(2.0), at(3.0));
        assert!(
            at(3.0) > 10.0 * at(1.5),
            "{name}: |e| {} → {}",
            at(1.5),
            at(3.0)
        );
        assert!(at(3.0) > 10.0, "{name}: |e(3 s)| = {} m", at(3.0));
    }
}

#[test]
fn absolute_com_foot_with_equal_scaled_gains_is_rcf() {
    let rcf = run(&scenario("saff_fall"));
    let equal = run(&scenario("saff_fall_equal_gains"));
    assert_eq!(
        scenario("saff_fall_equal_gains").controller,
        SaffControllerKind::AbsoluteComFoot
    );
    assert_eq!(rcf.rows.len(), equal.rows.len());
    let worst = rcf
        .rows
        .iter()
        .zip(&equal.rows)
        .map(|(a, b)| {
            (a.z_trunk - b.z_trunk)
                .abs()
                .max((a.z_foot - b.z_foot).abs())
                .max((a.tau - b.tau).abs() * 1e-4)
        })
        .fold(0.0, f64::max);
    eprintln!("absolute-com-foot with (m1/m2)(k_R, d_R) vs RCF: worst difference {worst:.2e}");
    assert!(worst < 1e-9, "trajectories differ by {worst:e}");
    assert_eq!(rcf.landings.len(), equal.landings.len());
}

#[test]
fn critically_damped_gains_give_real_negative_fall_eigenvalues() {
    // Two equal eigenvalues in stance: d_R = 2 √(k_R m_R). The fall dynamics (64) then have
    // discriminant (m/m2)² d_R² − 4 m_R (m/m2) k_R = 4 m_R k_R (m/m2)(m/m2 − 1) > 0.
    for k in [100.0, 1000.0, 5000.0, 2.0e4, 1.0e5] {
        let d = 2.0 * (k * M_R).sqrt();
        assert!(
            (d * d - 4.0 * M_R * k).abs() < 1e-9 * d * d,
            "critical in stance"
        );
        let (c, kappa) = (M / M2 * d, M / M2 * k);
        let disc = c * c - 4.0 * M_R * kappa;
        assert!(disc > 0.0, "k = {k}: real fall eigenvalues");
        let (l1, l2) = (
            (-c + disc.sqrt()) / (2.0 * M_R),
            (-c - disc.sqrt()) / (2.0 * M_R),
        );
        assert!(l1 < 0.0 && l2 < 0.0, "k = {k}: {l1}, {l2}");
        eprintln!("k_R = {k}: d_R = {d:.1}, fall eigenvalues {l1:.2}, {l2:.2}");
    }
    // The shipped scenario's damping is that critical value.
    assert_eq!(
        scenario("saff_fall").damping,
        Some(2.0 * (K_R * M_R).sqrt())
    );
}

#[test]
fn halving_dt_moves_the_stance_trajectory_by_less_than_a_micrometre() {
    let coarse = run(&scenario("saff_sine"));
    let mut s = scenario("saff_sine");
    s.dt /= 2.0;
    let fine = run(&s);
    let worst = coarse
        .rows
        .iter()
        .filter(|r| r.t < 1.0)
        .zip(fine.rows.iter().step_by(2))
        .map(|(a, b)| {
            assert!((a.t - b.t).abs() < 1e-12);
            (a.z_trunk - b.z_trunk).abs()
        })
        .fold(0.0, f64::max);
    eprintln!("stance, dt vs dt/2: {worst:.2e} m");
    assert!(worst < 1e-6, "dt vs dt/2: {worst:e} m");
}

#[test]
fn lyapunov_rate_of_equation_17_matches_the_simulated_energy_decay() {
    // In stance the controller achieves f_R,des (eq. 60), so eq. (17) gives V̇ = −d_R ż̃_R²
    // (eq. 61); compare with the central difference of the simulated V. V decays like
    // t² e^(−2ωt), ω = 20 s⁻¹: the difference's relative error is about (2ω dt)²/6 ≈ 3e-4,
    // a few times more where V̇ is small; the bound is 1e-3.
    use saffron::multibody::{load_urdf, Data, Root};
    use saffron::tasks::mptc::{desired_task_force, lyapunov_rate, task_force};
    let s = scenario("saff_fall");
    let run = run(&s);
    let model = load_urdf(repo_path("models/saff.urdf"), Root::Fixed).unwrap();
    let mut data = Data::new(&model);
    let gains = saffron::control::saff::SaffGains {
        stiffness: K_R,
        damping: D_R,
        foot_stiffness: K_R,
        foot_damping: D_R,
    };
    let mut controller =
        saffron::control::saff::SaffController::new(&model, SaffControllerKind::Rcf, gains)
            .unwrap();
    controller.set_reference(
        saffron::control::saff::RelativeReference {
            z: 1.0,
            zdot: 0.0,
            zddot: 0.0,
        },
        0.0,
    );
    let mut worst: f64 = 0.0;
    for w in run
        .rows
        .windows(3)
        .filter(|w| w[1].t > 0.01 && w[1].t < 0.5)
    {
        let r = &w[1];
        let q = [r.z_trunk, r.z_foot - r.z_trunk];
        let v = [r.vz_trunk, r.vz_foot - r.vz_trunk];
        let tau_j = controller.torque(&model, &mut data, &q, &v).unwrap();
        // Actual generalized force in stance: Sᵀ τ_j + J_2ᵀ w_2 = [w, τ_j + w].
        let generalized = nalgebra::DVector::from_vec(vec![r.w_foot, tau_j + r.w_foot]);
        let state = &controller.task_force().task_states()[0];
        let reference = &controller.references()[0];
        let task_gains = &controller.task_force().tasks()[0].1;
        let mut desired = nalgebra::DVector::zeros(1);
        let mut actual = nalgebra::DVector::zeros(1);
        desired_task_force(state, task_gains, reference, &mut desired);
        task_force(state, &generalized, &mut actual);
        let rate = lyapunov_rate(state, task_gains, reference, &desired, &actual);
        let zr_dot = relative_velocity(r);
        assert!(
            (rate + D_R * zr_dot * zr_dot).abs() <= 1e-9 * (D_R * zr_dot * zr_dot).max(1e-9),
            "eq. (61) at t = {}",
            r.t
        );
        let numeric = (w[2].lyapunov - w[0].lyapunov) / (w[2].t - w[0].t);
        worst = worst.max((rate - numeric).abs() / numeric.abs().max(1e-6));
    }
    eprintln!("eq. (17) vs dV/dt of the simulation: worst relative difference {worst:.2e}");
    assert!(worst < 1e-3, "eq. (17) vs simulated dV/dt: {worst:e}");
}
