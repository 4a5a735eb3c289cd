//! `saffron run`: the shipped scenarios write CSV and plot; bad scenarios exit with code 2,
//! one line naming the key, and leave no output file behind.

use std::path::{Path, PathBuf};
mod common;

use common::{assert_succeeded, repo, robustness_csv_rows, saffron};

fn out_dir(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join("run_scenarios")
        .join(name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

const GOOD: &str = r#"
kind = "saff"
model = "saff"
simulator = "exact"
duration = 0.5
dt = 0.001
[saff]
m_trunk = 40.0
m_foot = 10.0
[controller]
kind = "rcf"
stiffness = 5000.0
damping = 500.0
[reference]
z_r = 1.0
[initial]
z_r = 0.9
"#;

/// `saffron run` of a shipped scenario with CSV and plot into a fresh directory; asserts success
/// and returns stdout, the CSV text and the SVG text.
fn run_shipped(name: &str, scenario: &str) -> (String, String, String) {
    let dir = out_dir(name);
    let (csv, svg) = (dir.join("out.csv"), dir.join("out.svg"));
    let out = saffron(&[
        "run",
        &repo(scenario),
        "--csv",
        csv.to_str().unwrap(),
        "--plot",
        svg.to_str().unwrap(),
    ]);
    assert_succeeded(&out);
    (
        String::from_utf8_lossy(&out.stdout).to_string(),
        std::fs::read_to_string(&csv).unwrap(),
        std::fs::read_to_string(&svg).unwrap(),
    )
}

#[test]
fn shipped_fall_scenario_writes_csv_and_plot() {
    let (stdout, text, svg_text) = run_shipped("fall", "scenarios/saff_fall.toml");
    let mut lines = text.lines();
    assert_eq!(
        lines.next(),
        Some("t,z_trunk,z_foot,z_com,z_r,z_r_ref,vz_trunk,vz_foot,tau,w_foot,contact,lyapunov")
    );
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|x| x.parse().unwrap()).collect())
        .collect();
    assert_eq!(rows.len(), 3001, "one row per step from t = 0");
    assert_eq!(rows[0][0], 0.0);
    assert!((rows[3000][0] - 3.0).abs() < 1e-12);
    assert!(
        rows.iter().any(|r| r[10] == 0.0) && rows[3000][10] == 1.0,
        "contact lost and regained"
    );
    assert!(svg_text.starts_with("<svg") && svg_text.len() > 10_000);
    assert!(stdout.contains("landing at 1.6"), "{stdout}");
}

fn assert_rejected(name: &str, scenario: &str, expected: &[&str]) {
    let dir = out_dir(name);
    let path = dir.join(format!("{name}.toml"));
    std::fs::write(&path, scenario).unwrap();
    let (csv, svg) = (dir.join("out.csv"), dir.join("out.svg"));
    let out = saffron(&[
        "run",
        path.to_str().unwrap(),
        "--csv",
        csv.to_str().unwrap(),
        "--plot",
        svg.to_str().unwrap(),
    ]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{name}: {stderr}");
    assert!(out.stdout.is_empty(), "{name}: stdout");
    assert_eq!(
        stderr.trim_end().lines().count(),
        1,
        "{name}: one line: {stderr}"
    );
    assert!(
        stderr.contains(path.to_str().unwrap()),
        "{name}: names the file: {stderr}"
    );
    for piece in expected {
        assert!(
            stderr.contains(piece),
            "{name}: should name '{piece}': {stderr}"
        );
    }
    let left: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(left.len(), 1, "{name}: no output written, found {left:?}");
}

#[test]
fn bad_scenarios_are_rejected_with_one_line_and_no_output() {
    assert_rejected(
        "unknown_key",
        &GOOD.replace("damping = 500.0", "damping = 500.0\ndampign = 1.0"),
        &["dampign"],
    );
    assert_rejected(
        "unknown_table",
        &format!("{GOOD}\n[extra]\nx = 1\n"),
        &["extra"],
    );
    assert_rejected(
        "wrong_type",
        &GOOD.replace("duration = 0.5", "duration = \"long\""),
        &["duration"],
    );
    assert_rejected(
        "negative_mass",
        &GOOD.replace("m_foot = 10.0", "m_foot = -10.0"),
        &["m_foot", "-10"],
    );
    assert_rejected(
        "zero_dt",
        &GOOD.replace("dt = 0.001", "dt = 0.0"),
        &["dt = 0"],
    );
    assert_rejected(
        "negative_dt",
        &GOOD.replace("dt = 0.001", "dt = -0.001"),
        &["dt = -0.001"],
    );
    assert_rejected(
        "too_many_steps",
        &GOOD.replace("duration = 0.5", "duration = 1.0e6"),
        &["duration = 1000000", "steps", "1e8"],
    );
    assert_rejected(
        "dt_too_long",
        &GOOD.replace("dt = 0.001", "dt = 0.3"),
        &["dt = 0.3", "too long", "unstable"],
    );
    assert_rejected(
        "break_after_the_end",
        &GOOD.replace(
            "[initial]",
            "[ground]\nbreaks_at = 0.5\ndrop = 0.1\n[initial]",
        ),
        &["breaks_at = 0.5", "duration"],
    );
    assert_rejected(
        "break_before_the_start",
        &GOOD.replace(
            "[initial]",
            "[ground]\nbreaks_at = -0.1\ndrop = 0.1\n[initial]",
        ),
        &["breaks_at = -0.1"],
    );
    assert_rejected(
        "zero_duration",
        &GOOD.replace("duration = 0.5", "duration = 0.0"),
        &["duration = 0"],
    );
    assert_rejected(
        "unknown_controller",
        &GOOD.replace("kind = \"rcf\"", "kind = \"pid\""),
        &["kind", "pid"],
    );
    assert_rejected(
        "missing_urdf",
        &GOOD.replace("model = \"saff\"", "model = \"robots/nowhere.urdf\""),
        &["model", "nowhere.urdf"],
    );
    assert_rejected(
        "unknown_simulator",
        &GOOD.replace("simulator = \"exact\"", "simulator = \"bullet\""),
        &["simulator", "bullet"],
    );
    assert_rejected(
        "two_references",
        &GOOD.replace(
            "z_r = 1.0",
            "z_r = 1.0\nsine = { offset = 1.0, amplitude = 0.1, frequency = 0.5 }",
        ),
        &["[reference]"],
    );
    assert_rejected(
        "missing_key",
        &GOOD.replace("duration = 0.5\n", ""),
        &["duration"],
    );
    assert_rejected("not_toml", "model = ", &["line 1"]);
    assert_rejected(
        "missing_scenario_kind",
        &GOOD.replace("kind = \"saff\"\n", ""),
        &["kind is missing", "\"saff\"", "\"whole-body\""],
    );
    assert_rejected(
        "unknown_scenario_kind",
        &GOOD.replace("kind = \"saff\"", "kind = \"quadruped\""),
        &["kind = \"quadruped\"", "\"saff\"", "\"whole-body\""],
    );
    assert_rejected(
        "substeps_exact",
        &GOOD.replace(
            "simulator = \"exact\"",
            "simulator = \"exact\"\nsubsteps = 2",
        ),
        &["substeps = 2", "rapier"],
    );
    assert_rejected(
        "substeps_zero",
        &GOOD.replace(
            "simulator = \"exact\"",
            "simulator = \"rapier\"\nsubsteps = 0",
        ),
        &["substeps = 0", "1 to 64"],
    );
    assert_rejected(
        "substeps_fraction",
        &GOOD.replace(
            "simulator = \"exact\"",
            "simulator = \"rapier\"\nsubsteps = 2.5",
        ),
        &["substeps"],
    );
}

#[test]
fn missing_scenario_file() {
    let out = saffron(&["run", "no/such/scenario.toml"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("no/such/scenario.toml"));
}

/// A simulation that blows up stops with one line naming the step and the quantity, exit
/// code 1, and keeps the CSV up to there.
#[test]
fn diverging_simulation_keeps_the_csv_up_to_the_failure() {
    for simulator in ["exact", "rapier"] {
        let dir = out_dir(&format!("diverging_{simulator}"));
        let path = dir.join("diverging.toml");
        // A reference far beyond any finite motion: the first steps overflow the state.
        let text = GOOD
            .replace(
                "simulator = \"exact\"",
                &format!("simulator = \"{simulator}\""),
            )
            .replace(
                "[reference]\nz_r = 1.0",
                "[reference]\nsine = { offset = 1.0, amplitude = 1.0e300, frequency = 0.5 }",
            );
        std::fs::write(&path, text).unwrap();
        let csv = dir.join("out.csv");
        let out = saffron(&[
            "run",
            path.to_str().unwrap(),
            "--csv",
            csv.to_str().unwrap(),
        ]);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{simulator}: {stderr}");
        assert_eq!(
            stderr.trim_end().lines().count(),
            1,
            "{simulator}: {stderr}"
        );
        assert!(
            stderr.contains("step"),
            "{simulator}: names the step: {stderr}"
        );
        let rows = std::fs::read_to_string(&csv).unwrap().lines().count() - 1;
        assert!((1..501).contains(&rows), "{simulator}: {rows} rows kept");
        eprintln!("{simulator}: {stderr}");
    }
}

/// A whole-body scenario around the project's biped, with `extra` appended.
fn whole_body(extra: &str, robot_extra: &str) -> String {
    format!(
        r#"
kind = "whole-body"
model = "{}"
root = "free-flyer"
simulator = "rapier"
duration = 0.05
[robot]
feet = ["left_sole", "right_sole"]
sole = {{ length = 0.20, width = 0.12 }}
{robot_extra}
[controller]
kind = "rcf"
{extra}
"#,
        repo("models/biped.urdf")
    )
}

#[test]
fn bad_whole_body_scenarios_are_rejected_with_one_line_and_no_output() {
    assert_rejected("wb_unknown_key", &whole_body("", "shoe = 3"), &["shoe"]);
    assert_rejected(
        "wb_unknown_kind",
        &whole_body("", "").replace("\"rcf\"", "\"tsid\""),
        &["kind", "tsid"],
    );
    assert_rejected(
        "wb_unknown_foot",
        &whole_body("", "").replace("right_sole", "right_shoe"),
        &["feet", "right_shoe"],
    );
    assert_rejected(
        "wb_unknown_joint",
        &whole_body("", "[robot.initial_posture]\nleft_elbow_bend = 0.3"),
        &["initial_posture", "left_elbow_bend"],
    );
    assert_rejected(
        "wb_negative_gain",
        &whole_body("com_stiffness = -1.0", ""),
        &["com_stiffness"],
    );
    assert_rejected(
        "wb_unknown_factorization",
        &whole_body("", "").replace(
            "simulator = \"rapier\"",
            "simulator = \"rapier\"\nfactorization = \"sparse\"",
        ),
        &["factorization", "sparse", "tree"],
    );
    assert_rejected(
        "wb_unknown_saturation",
        &whole_body("saturation = \"per-limb\"", ""),
        &["saturation", "per-limb", "per-chain"],
    );
    assert_rejected(
        "wb_zero_stiffness_cap",
        &whole_body("stiffness_cap = 0.0", ""),
        &["stiffness_cap"],
    );
    assert_rejected(
        "wb_same_foot_twice",
        &whole_body("", "").replace("\"right_sole\"]", "\"left_sole\"]"),
        &["feet", "left_sole", "twice"],
    );
    assert_rejected(
        "wb_two_feet_on_one_body",
        &whole_body("", "").replace("\"right_sole\"]", "\"left_ankle_roll_link\"]"),
        &["feet", "left_sole", "left_ankle_roll_link", "same body"],
    );
    assert_rejected(
        "wb_foot_is_the_trunk",
        &whole_body("", "trunk = \"left_ankle_roll_link\""),
        &["feet", "left_sole", "trunk", "left_ankle_roll_link"],
    );
    assert_rejected(
        "wb_break_after_the_end",
        &whole_body("[ground]\nbreaks_at = 0.05\ndrop = 0.1", ""),
        &["breaks_at = 0.05", "duration"],
    );
    assert_rejected(
        "wb_dt_too_long",
        &whole_body("", "").replace("duration = 0.05", "duration = 2.0\ndt = 0.3"),
        &["dt = 0.3", "unstable"],
    );
    assert_rejected(
        "wb_too_many_substeps",
        &whole_body("", "").replace("duration = 0.05", "duration = 0.05\nsubsteps = 1000"),
        &["substeps = 1000"],
    );
}

#[test]
fn shipped_whole_body_scenario_writes_the_documented_columns_and_a_plot() {
    let (_, text, svg) = run_shipped("biped_sine", "scenarios/biped_sine.toml");
    let header = text.lines().next().unwrap();
    for column in [
        "t",
        "com_x",
        "com_y",
        "com_z",
        "base_roll",
        "base_pitch",
        "rel_error",
        "max_tau_ratio",
        "feet_in_contact",
        "qp_status",
        "cycle_us",
        "other_contacts",
    ] {
        assert!(
            header.split(',').any(|c| c == column),
            "column {column}: {header}"
        );
    }
    assert_eq!(text.lines().count(), 4002, "header + 4001 rows");
    assert!(
        text.lines().skip(1).all(|l| l.contains(",ok,")),
        "qp ok on firm ground"
    );
    assert!(svg.contains("Relative CoM-to-stance-foot error"));
}

#[test]
fn robustness_benchmark_prints_the_table_and_writes_csv_and_plot() {
    let dir = out_dir("robustness");
    let (csv, svg) = (dir.join("trials.csv"), dir.join("share.svg"));
    let out = saffron(&[
        "robustness",
        &repo("scenarios/biped_fall.toml"),
        "--drops",
        "0.1",
        "--trials",
        "1",
        "--controllers",
        "rcf,absolute-com",
        "--csv",
        csv.to_str().unwrap(),
        "--plot",
        svg.to_str().unwrap(),
    ]);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert_succeeded(&out);
    assert!(
        stdout.contains("| drop [m] | rcf | absolute-com |"),
        "{stdout}"
    );
    assert!(
        stdout.contains("only the feet touch the ground"),
        "{stdout}"
    );
    let rows: Vec<String> = std::fs::read_to_string(&csv)
        .unwrap()
        .lines()
        .map(String::from)
        .collect();
    assert_eq!(rows.len(), 3, "header + one trial per controller: {rows:?}");
    assert!(rows[0].starts_with("drop,trial,controller,stands_again,"));
    assert!(rows[1].starts_with("0.1,0,rcf,"), "{}", rows[1]);
    assert!(
        rows[2].starts_with("0.1,0,absolute-com,false,"),
        "{}",
        rows[2]
    );
    assert!(std::fs::read_to_string(&svg).unwrap().contains("<svg"));
}

#[test]
fn robustness_prints_json_with_wilson_intervals() {
    let out = saffron(&[
        "robustness",
        &repo("scenarios/biped_fall.toml"),
        "--drops",
        "0",
        "--trials",
        "1",
        "--controllers",
        "absolute-com",
        "--json",
    ]);
    assert_eq!(out.status.code(), Some(0));
    let value: serde_json::Value = serde_json::from_slice(&out.stdout).expect("JSON");
    let cell = &value["controllers"]["absolute-com"]["0"];
    assert_eq!(cell["trials"], 1, "{value}");
    assert!(value["criterion"]
        .as_str()
        .unwrap()
        .contains("support polygon"));
    let stood = cell["stood"].as_u64().unwrap();
    let ci = cell["ci95"].as_array().unwrap();
    // Wilson's interval of 0/1 is [0, 0.7935], of 1/1 [0.2065, 1].
    let expected = if stood == 0 {
        [0.0, 0.7935]
    } else {
        [0.2065, 1.0]
    };
    assert_eq!(ci[0].as_f64(), Some(expected[0]), "{value}");
    assert_eq!(ci[1].as_f64(), Some(expected[1]), "{value}");
}

/// The CSV rows (without the header) of `saffron robustness` on the biped with `extra`.
fn robustness_rows(name: &str, extra: &[&str]) -> Vec<String> {
    let mut args = vec![
        repo("scenarios/biped_fall.toml"),
        "--drops=0.2".into(),
        "--controllers=joint-impedance".into(),
        "--duration=2.2".into(),
    ];
    args.extend(extra.iter().map(|a| a.to_string()));
    robustness_csv_rows(&args, &out_dir(name).join("trials.csv"))
}

#[test]
fn a_later_run_of_the_same_seed_adds_trials_equal_to_a_longer_run() {
    let all = robustness_rows("robustness_all_trials", &["--trials=3"]);
    let later = robustness_rows(
        "robustness_later_trials",
        &["--trials=3", "--first-trial=1"],
    );
    assert_eq!(all.len(), 3, "{all:?}");
    assert!(later[0].starts_with("0.2,1,joint-impedance,"), "{later:?}");
    assert_eq!(later, all[1..], "trials 1 and 2 are the same in both runs");
}

#[test]
fn robustness_refuses_unknown_controllers_and_unbounded_work() {
    let path = repo("scenarios/biped_fall.toml");
    for (args, key) in [
        (vec!["--controllers", "tsid"], "--controllers"),
        (vec!["--trials", "0"], "--trials"),
        (vec!["--trials", "1000000"], "--trials"),
        (vec!["--trials", "2", "--first-trial", "2"], "--first-trial"),
        (vec!["--push=-1"], "--push"),
        (vec!["--drops=-0.1"], "--drops"),
    ] {
        let mut all = vec!["robustness", path.as_str()];
        all.extend(args);
        let out = saffron(&all);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{all:?}: {stderr}");
        assert_eq!(stderr.trim_end().lines().count(), 1, "{stderr}");
        assert!(stderr.contains(key), "{all:?}: {stderr}");
    }
}

#[test]
fn robustness_needs_a_breaking_ground() {
    let dir = out_dir("robustness_firm_ground");
    let path = dir.join("firm.toml");
    std::fs::write(&path, whole_body("", "")).unwrap();
    let out = saffron(&["robustness", path.to_str().unwrap(), "--trials", "1"]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert_eq!(stderr.trim_end().lines().count(), 1, "{stderr}");
    assert!(
        stderr.contains("firm.toml") && stderr.contains("breaks away"),
        "{stderr}"
    );
}

/// A `--pinocchio` path that is not a file is refused before the scenario is even read (so
/// before seconds of simulation): one line naming the path, exit 2, nothing on stdout.
#[test]
fn bench_refuses_a_missing_pinocchio_binary_first() {
    for binary in ["no/such/bench", "scenarios"] {
        let out = saffron(&[
            "bench",
            "no/such/scenario.toml",
            "--pinocchio",
            &repo(binary),
        ]);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{binary}: {stderr}");
        assert_eq!(stderr.lines().count(), 1, "{binary}: {stderr}");
        assert!(
            stderr.contains(&format!("--pinocchio {}", repo(binary))),
            "{stderr}"
        );
        assert!(out.stdout.is_empty());
    }
}

/// `saffron bench scenarios/NAME --json --rounds 1`, which must succeed, as JSON.
fn bench_json(name: &str) -> serde_json::Value {
    let out = saffron(&[
        "bench",
        &repo(&format!("scenarios/{name}")),
        "--json",
        "--rounds",
        "1",
    ]);
    assert_succeeded(&out);
    serde_json::from_slice(&out.stdout).unwrap()
}

#[test]
fn controller_bench_reports_cycle_times_and_paths_as_json() {
    let v = bench_json("biped_sine.toml");
    assert_eq!(v["states"], 4001);
    let median = v["cycle_median_us"].as_f64().unwrap();
    let p99 = v["cycle_p99_us"].as_f64().unwrap();
    assert!(median > 0.0 && p99 >= median, "{v}");
    // One round: each state's fastest cycle is its only one, the warm-up left out.
    let fastest = &v["cycle_fastest_round"];
    assert_eq!(fastest["median_us"].as_f64(), Some(median), "{v}");
    assert_eq!(fastest["p99_us"].as_f64(), Some(p99), "{v}");
    for phase in ["dynamics", "tasks", "qp"] {
        assert!(
            v["breakdown_median_us"][phase].as_f64().unwrap() > 0.0,
            "{phase}: {v}"
        );
    }
    // The sine never leaves the ground: every cycle is double support.
    let by_phase = &v["cycle_by_phase"];
    assert_eq!(by_phase["double_support"]["cycles"], 4001, "{by_phase}");
    assert!(
        by_phase["flight"].is_null() && by_phase["impact"].is_null(),
        "{by_phase}"
    );
    let paths = &v["qp_paths"];
    let total: u64 = ["closed_form", "clarabel", "failed"]
        .iter()
        .map(|k| paths[k].as_u64().unwrap())
        .sum();
    assert_eq!(total, 4001);
    let sim = &v["simulation"];
    assert_eq!(sim["substeps"], 4, "{sim}");
    assert_eq!(sim["factorization"], "dense", "{sim}");
    let step = sim["rapier_step_median_us"].as_f64().unwrap();
    assert!(
        step > 0.0 && sim["rapier_step_p99_us"].as_f64().unwrap() >= step,
        "{sim}"
    );
    let rtf = sim["closed_loop_real_time_factor"].as_f64().unwrap();
    assert!(rtf > 0.0 && rtf.is_finite(), "{sim}");
}

#[test]
fn controller_bench_splits_a_fall_into_double_support_flight_and_impact() {
    let v = bench_json("biped_fall.toml");
    let by_phase = &v["cycle_by_phase"];
    // The ground breaks at 1 s (1000 states of 1 ms before it); the impact is the first 50 ms
    // after the touchdown that ends the flight.
    assert_eq!(by_phase["double_support"]["cycles"], 1000, "{by_phase}");
    assert!(
        by_phase["flight"]["cycles"].as_u64().unwrap() > 100,
        "{by_phase}"
    );
    assert_eq!(by_phase["impact"]["cycles"], 50, "{by_phase}");
    for phase in ["double_support", "flight", "impact"] {
        let (summary, name) = (&by_phase[phase], phase);
        let median = summary["median_us"].as_f64().unwrap();
        assert!(median > 0.0 && summary["p99_us"].as_f64().unwrap() >= median);
        // One round: the phase's fastest cycles per state are its cycles.
        assert_eq!(
            summary["fastest_round_median_us"], summary["median_us"],
            "{name}"
        );
        assert_eq!(summary["fastest_round_p99_us"], summary["p99_us"], "{name}");
    }
}

/// `factorization = "tree"` reaches the simulator: the same fall, with the mass matrices
/// factored along the tree instead of by dense LU, rounds differently (some recorded value
/// moves) and agrees to far below what a recorded column resolves.
#[test]
fn the_tree_factorization_key_changes_the_rounding_and_nothing_else() {
    let dir = out_dir("tree_factorization");
    let run = |factorization: &str| {
        let scenario = whole_body("", "").replace(
            "simulator = \"rapier\"",
            &format!("simulator = \"rapier\"\nfactorization = \"{factorization}\""),
        );
        let path = dir.join(format!("{factorization}.toml"));
        let csv = dir.join(format!("{factorization}.csv"));
        std::fs::write(&path, scenario).unwrap();
        assert_succeeded(&saffron(&[
            "run",
            path.to_str().unwrap(),
            "--csv",
            csv.to_str().unwrap(),
        ]));
        let text = std::fs::read_to_string(&csv).unwrap();
        let header: Vec<String> = text
            .lines()
            .next()
            .unwrap()
            .split(',')
            .map(String::from)
            .collect();
        let rows: Vec<Vec<String>> = text
            .lines()
            .skip(1)
            .map(|l| l.split(',').map(String::from).collect())
            .collect();
        (header, rows)
    };
    let ((header, dense), (_, tree)) = (run("dense"), run("tree"));
    assert_eq!(dense.len(), tree.len());
    let (mut moved, mut largest) = (0, 0.0f64);
    for (a, b) in dense.iter().zip(&tree) {
        for ((name, x), y) in header.iter().zip(a).zip(b) {
            if name == "cycle_us" || x == y {
                continue;
            }
            let (x, y): (f64, f64) = (x.parse().unwrap(), y.parse().unwrap());
            moved += 1;
            largest = largest.max((x - y).abs());
        }
    }
    assert!(
        moved > 0,
        "no recorded value moved: the key did not reach rapier"
    );
    assert!(largest < 1e-9, "largest difference {largest:e}");
}
