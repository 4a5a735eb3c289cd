//! The project's biped in rapier loses the ground, falls and lands. Under
//! whole-body RCF the posture stays bounded in the fall, the torque limits hold and the robot
//! stands again; under the absolute-CoM baseline (same QP, same contact estimate) the posture
//! diverges in the fall.

mod common;

use common::repo_path;
use saffron::control::whole_body::WholeBodyKind;
use saffron::scenario::loop_controller::ControllerKind;
use saffron::scenario::robustness::{outcome, Trials, DEFAULT_PUSH};
use saffron::scenario::whole_body_run::{run_whole_body, WholeBodyRun};
use saffron::scenario::whole_body_scenario::WholeBodyScenario;

fn run(file: &str, drop: Option<f64>) -> WholeBodyRun {
    let mut scenario = WholeBodyScenario::load(&repo_path(file)).unwrap();
    if let (Some(drop), Some(ground)) = (drop, scenario.ground.as_mut()) {
        ground.1 = drop;
    }
    let run = run_whole_body(&scenario).unwrap();
    assert!(run.error.is_none(), "{file}: {:?}", run.error);
    run
}

fn tilt_deg(r: &saffron::scenario::whole_body_run::WholeBodyRow) -> f64 {
    r.base_roll.hypot(r.base_pitch).to_degrees()
}

#[test]
fn rcf_keeps_its_posture_in_the_fall_and_stands_again_after_landing() {
    for drop in [0.1, 0.3] {
        let run = run("scenarios/biped_fall.toml", Some(drop));
        let landing = run.landing.expect("the robot lands");
        let fall: Vec<_> = run
            .rows
            .iter()
            .filter(|r| r.t > 1.0 && r.t < landing)
            .collect();
        let worst_fall = fall.iter().map(|r| r.rel_error).fold(0.0, f64::max);
        let worst_tau = run.rows.iter().map(|r| r.max_tau_ratio).fold(0.0, f64::max);
        let last = run.rows.last().unwrap();
        eprintln!(
            "drop {drop} m: landing {landing:.3} s, fall rel error ≤ {worst_fall:.4} m, max τ/limit {worst_tau:.6}, final rel error {:.4} m, tilt {:.2}°, feet {}",
            last.rel_error,
            tilt_deg(last),
            last.feet_in_contact
        );
        assert!(
            fall.len() > 100,
            "an actual fall: {} steps airborne",
            fall.len()
        );
        assert!(
            worst_fall < 0.05,
            "posture bounded in the fall: {worst_fall}"
        );
        assert!(worst_tau <= 1.0 + 1e-6, "torque limits: {worst_tau}");
        // Standing again: the last second on both feet, small error and tilt.
        let settled: Vec<_> = run.rows.iter().filter(|r| r.t > last.t - 1.0).collect();
        assert!(settled.iter().all(|r| r.feet_in_contact == 2));
        let rel = settled.iter().map(|r| r.rel_error).fold(0.0, f64::max);
        let tilt = settled.iter().map(|r| tilt_deg(r)).fold(0.0, f64::max);
        assert!(rel < 0.01, "relative error after landing {rel}");
        assert!(tilt < 10.0, "trunk tilt after landing {tilt}°");
    }
}

#[test]
fn absolute_com_loses_its_posture_in_the_fall() {
    let run = run("scenarios/biped_fall_absolute_com.toml", None);
    let scenario =
        WholeBodyScenario::load(&repo_path("scenarios/biped_fall_absolute_com.toml")).unwrap();
    assert_eq!(scenario.controller, ControllerKind::AbsoluteCom);
    let worst = run.rows.iter().map(|r| r.rel_error).fold(0.0, f64::max);
    let tilt = run.rows.iter().map(tilt_deg).fold(0.0, f64::max);
    eprintln!("absolute-com: max rel error {worst:.3} m, max tilt {tilt:.1}°");
    assert!(worst > 0.3, "posture diverges: {worst}");
    assert!(tilt > 45.0, "the robot tumbles: {tilt}°");
}

#[test]
fn rcf_tracks_a_com_sine_while_standing() {
    let run = run("scenarios/biped_sine.toml", None);
    let worst = run.rows.iter().map(|r| r.rel_error).fold(0.0, f64::max);
    let tilt = run.rows.iter().map(tilt_deg).fold(0.0, f64::max);
    let amplitude = run.rows.iter().map(|r| r.com.y.abs()).fold(0.0, f64::max);
    eprintln!("sine: max rel error {worst:.4} m, tilt {tilt:.2}°, |com_y| ≤ {amplitude:.4} m");
    assert!(run
        .rows
        .iter()
        .all(|r| r.feet_in_contact == 2 || r.t < 0.05));
    assert!(worst < 0.01, "tracking error {worst}");
    assert!(amplitude > 0.025, "the CoM actually sways: {amplitude}");
    assert!(tilt < 10.0);
}

/// Tracking the sine for 20 s (ten periods) does not pump the trunk: the pitch sway of the last
/// 4 s is no larger than that of the first 4 s after the start. With this scenario's stiff CoM
/// gain and the trunk's orientation gains cut by the old stiffness cap (0.3) the sway grew
/// until the biped fell at about 12 s (`tests/whole_body_ideal_contacts.rs` has the mechanism).
#[test]
fn rcf_tracks_the_com_sine_for_ten_periods_without_pumping_the_trunk() {
    let mut scenario = WholeBodyScenario::load(&repo_path("scenarios/biped_sine.toml")).unwrap();
    scenario.duration = 20.0;
    let run = run_whole_body(&scenario).unwrap();
    assert!(run.error.is_none(), "{:?}", run.error);
    let max_pitch = |from: f64, to: f64| {
        run.rows
            .iter()
            .filter(|r| r.t >= from && r.t < to)
            .map(|r| r.base_pitch.abs().to_degrees())
            .fold(0.0, f64::max)
    };
    let (early, late) = (max_pitch(0.0, 4.0), max_pitch(16.0, 20.1));
    let last = run.rows.last().unwrap();
    eprintln!(
        "sine 20 s: max |pitch| {early:.2}° in 0–4 s, {late:.2}° in 16–20 s; final error {:.4} m",
        last.rel_error
    );
    assert!(run
        .rows
        .iter()
        .all(|r| r.feet_in_contact == 2 || r.t < 0.05));
    assert!(
        late <= early.max(1.0) * 1.5,
        "the sway grows: {early}° → {late}°"
    );
    assert!(late < 3.0 && last.rel_error < 0.01);
}

#[test]
fn feet_given_at_the_ankle_with_a_sole_offset_are_the_same_robot() {
    // The biped's sole frames sit 8 cm below the ankle-roll links: naming the ankle links with
    // that sole offset must give the same contact frames, hence the same run.
    let path = repo_path("scenarios/biped_sine.toml");
    let mut soles = WholeBodyScenario::load(&path).unwrap();
    soles.duration = 0.5;
    let mut ankles = soles.clone();
    ankles.feet = vec![
        "left_ankle_roll_link".into(),
        "right_ankle_roll_link".into(),
    ];
    ankles.sole_offset = [0.0, 0.0, -0.08];
    let (a, b) = (
        run_whole_body(&soles).unwrap(),
        run_whole_body(&ankles).unwrap(),
    );
    assert_eq!(a.rows.len(), b.rows.len());
    let worst = a
        .rows
        .iter()
        .zip(&b.rows)
        .map(|(x, y)| {
            (x.com - y.com)
                .amax()
                .max((x.rel_error - y.rel_error).abs())
        })
        .fold(0.0, f64::max);
    eprintln!("ankle frames + sole offset vs sole frames: {worst:.2e} m");
    assert!(worst < 1e-9, "{worst}");
    assert!(b.rows.iter().skip(50).all(|r| r.feet_in_contact == 2));
}

/// A real robot, not tuned for: the G1 lands and stands again by the biped's criterion (over
/// the last second both soles down, relative error below 1 cm, tilt below 10°). With the old
/// stiffness cap (0.3) it kept swaying ≈ 2 cm.
#[test]
fn a_real_robot_unitree_g1_lands_and_stands_again() {
    let run = run("scenarios/g1_fall.toml", None);
    let last = run.rows.last().unwrap();
    let settled: Vec<_> = run.rows.iter().filter(|r| r.t > last.t - 1.0).collect();
    let rel = settled.iter().map(|r| r.rel_error).fold(0.0, f64::max);
    let tilt = settled.iter().map(|r| tilt_deg(r)).fold(0.0, f64::max);
    let worst_tau = run.rows.iter().map(|r| r.max_tau_ratio).fold(0.0, f64::max);
    eprintln!(
        "G1 0.2 m: landing {:?}, last second: rel error ≤ {rel:.4} m, tilt ≤ {tilt:.2}°",
        run.landing
    );
    assert!(run.landing.is_some());
    assert!(worst_tau <= 1.0 + 1e-6);
    assert!(settled.iter().all(|r| r.feet_in_contact == 2));
    assert!(rel < 0.01, "relative error after landing {rel}");
    assert!(tilt < 10.0, "trunk tilt after landing {tilt}°");
}

/// From 1.2 m the G1 lands at 4.9 m/s with its torques at their limits. With the scenario's
/// posture springs (50 N·m/rad per joint) it stands again (the robustness benchmark's
/// criterion, 6 s). With the library's default 200 N·m/rad, which in this crouch make the CoM's
/// height 31 times stiffer than the CoM task asks (`tools/posture_com_stiffness.py`), the
/// compressed legs push the robot back off the ground and it falls over.
#[test]
fn the_g1_lands_from_1_2_m_unless_its_posture_springs_throw_it_back_up() {
    let stands_again = |posture_stiffness: Option<f64>| {
        let mut scenario = WholeBodyScenario::load(&repo_path("scenarios/g1_fall.toml")).unwrap();
        if let Some(k) = posture_stiffness {
            scenario.gains.posture_stiffness = k;
        }
        scenario.ground.as_mut().unwrap().1 = 1.2;
        scenario.duration = 6.0;
        let run = run_whole_body(&scenario).unwrap();
        assert!(run.landing.is_some());
        // The weight only scales the peak force, which is not judged here.
        let judged = outcome(&run, 1.0, 1.2, scenario.dt);
        eprintln!(
            "G1 1.2 m, posture stiffness {}: landing {:?}, last second: tilt ≤ {:.2}°, |v_com| ≤ {:.4} m/s, stands again: {}",
            scenario.gains.posture_stiffness,
            run.landing,
            judged.tilt_deg,
            judged.com_speed,
            judged.stands_again
        );
        judged.stands_again
    };
    assert!(stands_again(None));
    assert!(!stands_again(Some(200.0)));
}

/// The scenario's `substeps` reaches rapier: the first 0.3 s of standing with one substep and
/// with rapier's default four are different simulations of the same stance (both stand).
#[test]
fn scenario_substeps_reach_rapier() {
    let com_heights = |substeps: usize| {
        let mut scenario =
            WholeBodyScenario::load(&repo_path("scenarios/biped_fall.toml")).unwrap();
        scenario.duration = 0.3;
        scenario.substeps = substeps;
        let run = run_whole_body(&scenario).unwrap();
        assert!(run.error.is_none(), "{substeps} substeps: {:?}", run.error);
        run.rows.iter().map(|r| r.com.z).collect::<Vec<_>>()
    };
    let (four, one) = (com_heights(4), com_heights(1));
    let difference = four
        .iter()
        .zip(&one)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    eprintln!("max |Δ com_z| between 4 and 1 substeps over 0.3 s: {difference:.3e} m");
    assert!(difference > 1e-6, "substeps ignored: {difference}");
    assert!(difference < 1e-2, "both stand: {difference}");
}

/// Every controller kind closes the loop on the biped standing on firm ground for 1 s: no
/// error, both feet down throughout, the trunk upright at the end.
#[test]
fn every_controller_kind_stands_on_firm_ground() {
    for kind in ControllerKind::ALL {
        let mut scenario =
            WholeBodyScenario::load(&repo_path("scenarios/biped_fall.toml")).unwrap();
        scenario.ground = None;
        scenario.duration = 1.0;
        scenario.controller = kind;
        let run = run_whole_body(&scenario).unwrap();
        assert!(run.error.is_none(), "{}: {:?}", kind.name(), run.error);
        let last = run.rows.last().unwrap();
        let tilt = last.base_roll.hypot(last.base_pitch).to_degrees();
        eprintln!(
            "{}: tilt {tilt:.2}° and |v_com| {:.4} m/s at 1 s",
            kind.name(),
            last.com_velocity.norm()
        );
        assert!(
            run.rows.iter().skip(1).all(|r| r.feet_in_contact == 2),
            "{}",
            kind.name()
        );
        assert!(tilt < 5.0, "{}: tilt {tilt}°", kind.name());
    }
}

/// The inverse-dynamics baseline from two of the benchmark's perturbed starts at drop 0 (soles
/// tilted, feet up to 2 cm in the air, a push): in trial 1 its QP would twist a sole more
/// than the sole's corners can hold without the yaw-moment bound; in trial 2 one foot lands
/// 20 ms before the other, which a 10 ms detector declares lost.
#[test]
fn inverse_dynamics_stands_again_from_perturbed_starts() {
    let base = WholeBodyScenario::load(&repo_path("scenarios/biped_fall.toml")).unwrap();
    let kinds = [ControllerKind::InverseDynamics];
    let trials = Trials::design(&base, "biped_fall.toml", &kinds).unwrap();
    for index in [1, 2] {
        let mut scenario = trials.scenario(0, 0.0, 2026, index, DEFAULT_PUSH);
        scenario.duration = 3.0;
        let run = run_whole_body(&scenario).unwrap();
        assert!(run.error.is_none(), "trial {index}: {:?}", run.error);
        let outcome = trials.judge(&run, &scenario);
        assert!(outcome.stands_again, "trial {index}: {outcome:?}");
    }
}

/// `[robot] locked_joints` welds joints when the scenario's URDF is loaded (the G1's 14 hand
/// joints: nv 49 → 35) and the controller runs on the reduced model; a pattern that matches no
/// joint is one error line naming the file and the pattern.
#[test]
fn scenario_locked_joints_weld_at_load() {
    let path = repo_path("scenarios/g1_fall.toml");
    let text = std::fs::read_to_string(&path).unwrap();
    let with_locks = |patterns: &str| {
        let text = text.replacen(
            "trunk = \"pelvis\"",
            &format!("trunk = \"pelvis\"\nlocked_joints = {patterns}"),
            1,
        );
        WholeBodyScenario::parse(&text, &path).unwrap()
    };
    let scenario = with_locks("[\"*_hand_*\"]");
    let setup = saffron::scenario::whole_body_run::setup(&scenario).unwrap();
    assert_eq!(setup.model.nv(), 35);
    let mut data = saffron::multibody::Data::new(&setup.model);
    setup
        .controller(&scenario, WholeBodyKind::Rcf, &mut data)
        .unwrap_or_else(|e| panic!("{e}"));
    let error = saffron::scenario::whole_body_run::setup(&with_locks("[\"*_tail_*\"]"))
        .err()
        .expect("a pattern matching nothing is refused")
        .to_string();
    assert!(
        error.contains("*_tail_*") && error.contains("g1_29dof_with_hand"),
        "{error}"
    );
}

/// A joint that moves no mass (a massless finger) makes the posture's task inertia singular:
/// building the controller fails with an error naming that joint, not a task index.
#[test]
fn massless_joints_are_named() {
    let dir = std::env::temp_dir().join(format!("saffron-massless-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let urdf = std::fs::read_to_string(repo_path("models/biped.urdf"))
        .unwrap()
        .replace(
            "</robot>",
            r#"  <joint name="left_finger_joint" type="revolute">
    <parent link="left_hand"/>
    <child link="left_finger"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1" upper="1" effort="5" velocity="5"/>
  </joint>
  <link name="left_finger"/>
</robot>"#,
        );
    std::fs::write(dir.join("biped.urdf"), urdf).unwrap();
    let path = repo_path("scenarios/biped_fall.toml");
    let text = std::fs::read_to_string(&path).unwrap().replace(
        "../models/biped.urdf",
        &dir.join("biped.urdf").display().to_string(),
    );
    let scenario = WholeBodyScenario::parse(&text, &path).unwrap();
    let setup = saffron::scenario::whole_body_run::setup(&scenario).unwrap();
    let mut data = saffron::multibody::Data::new(&setup.model);
    let error = setup
        .controller(&scenario, WholeBodyKind::Rcf, &mut data)
        .err()
        .expect("a massless joint makes the posture singular")
        .to_string();
    std::fs::remove_dir_all(&dir).ok();
    assert!(error.contains("left_finger_joint"), "{error}");
}
