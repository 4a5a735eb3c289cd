//! The SAFF standing → falling → standing scenario in rapier agrees with the exact simulator,
//! and the paper's stable/unstable verdicts hold there too.
//!
//! Rapier differs by design: soft contacts (a ~0.1 mm penetration under the robot's weight), a
//! torque held over each 1 ms step instead of continuous control, a landing resolved within one
//! step, and semi-implicit Euler substeps. The tolerances: stance within 3 mm
//! after settling, landing within 10 ms, the fall offset `m2 g / k_R` within 15 %.

mod common;

use common::repo_path;
use saffron::scenario::saff_run::{run_saff, SaffRun};
use saffron::scenario::saff_scenario::{SaffScenario, Simulator};

fn scenario(name: &str, simulator: Simulator) -> SaffScenario {
    let mut s = SaffScenario::load(&repo_path(&format!("scenarios/{name}.toml"))).unwrap();
    s.simulator = simulator;
    s
}

fn run(s: &SaffScenario) -> SaffRun {
    let run = run_saff(s).unwrap();
    assert!(run.error.is_none(), "{:?}", run.error);
    run
}

#[test]
fn rcf_in_rapier_agrees_with_the_exact_simulator() {
    let exact = run(&scenario("saff_fall", Simulator::Exact));
    let rapier = run(&scenario("saff_fall", Simulator::Rapier));
    assert_eq!(exact.rows.len(), rapier.rows.len());
    let pairs = || exact.rows.iter().zip(&rapier.rows);
    // Stance after settling (0.3 s) and after the landing transient (2.0 s on).
    let settled = |t: f64| (0.3..1.0).contains(&t) || t >= 2.0;
    let stance = pairs()
        .filter(|(a, _)| settled(a.t))
        .map(|(a, b)| (a.z_r - b.z_r).abs())
        .fold(0.0, f64::max);
    let landing = (exact.landings[0] - rapier.landings[0]).abs();
    let offset = |run: &SaffRun| {
        let before = run
            .rows
            .iter()
            .rfind(|r| r.t < run.landings[0] - 0.002)
            .unwrap();
        before.z_r - before.z_r_ref
    };
    let over_stretch = 10.0 * 9.81 / 5000.0;
    let offset_error = (offset(&rapier) - over_stretch).abs() / over_stretch;
    eprintln!(
        "rapier vs exact: stance {stance:.2e} m, landing {:.4} s vs {:.4} s, fall offset {:.6} m ({:.2} % from m2 g / k_R)",
        rapier.landings[0],
        exact.landings[0],
        offset(&rapier),
        100.0 * offset_error
    );
    assert!(stance < 3e-3, "stance tracking differs by {stance} m");
    assert!(landing < 0.010, "landing times differ by {landing} s");
    assert!(
        offset_error < 0.15,
        "fall offset {} vs {over_stretch}",
        offset(&rapier)
    );
    assert_eq!(rapier.landings.len(), 1, "one landing, no bounce");
    let last = rapier.rows.last().unwrap();
    assert!(
        (last.z_r - last.z_r_ref).abs() < 1e-3 && last.contact,
        "standing again"
    );
}

#[test]
fn the_papers_verdicts_hold_in_rapier() {
    // No lower ground within the run: after the break the fall lasts to the end.
    let deep = |name: &str| {
        let mut s = scenario(name, Simulator::Rapier);
        s.ground = Some((1.0, 1.0e4));
        run(&s)
    };
    let worst_after_break = |run: &SaffRun| {
        run.rows
            .iter()
            .filter(|r| r.t > 1.0)
            .map(|r| (r.z_r - r.z_r_ref).abs())
            .fold(0.0, f64::max)
    };
    let rcf = worst_after_break(&deep("saff_fall"));
    assert!(rcf < 0.0197 * 1.01, "RCF bounded in rapier: {rcf}");
    for name in ["saff_fall_absolute_com", "saff_fall_absolute_com_foot"] {
        let stance = run(&scenario(name, Simulator::Rapier));
        let before = stance.rows.iter().rfind(|r| r.t < 1.0).unwrap();
        assert!(
            (before.z_com - before.z_r_ref).abs() < 1e-3,
            "{name}: stable in stance"
        );
        let diverged = worst_after_break(&deep(name));
        eprintln!("{name} in rapier: max |e| after the break {diverged:.2} m (RCF {rcf:.4} m)");
        assert!(
            diverged > 10.0,
            "{name}: diverges in rapier, |e| = {diverged}"
        );
    }
}
