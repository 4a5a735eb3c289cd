//! `saffron run --replay/--record`, `saffron replay` and `saffron robustness --replay-dir`:
//! the recording agrees with the robot's kinematics, the page is self-contained and carries
//! the recording, and bad input exits with code 2 writing nothing.

use saffron_multibody::{self as mb, load_urdf, Data, Root};
use saffron_replay::{replay_html, Geometry, Recording};
use std::path::{Path, PathBuf};
mod common;

use common::{assert_succeeded, repo, saffron};

fn out_dir(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join("replay")
        .join(name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn ok(out: &std::process::Output) -> String {
    assert_succeeded(out);
    String::from_utf8_lossy(&out.stdout).to_string()
}

/// The recording inlined in a replay page.
fn inlined(html: &str) -> Recording {
    let start = r#"<script type="application/json" id="replay-data">"#;
    let from = html.find(start).expect("the page carries its data") + start.len();
    let to = from + html[from..].find("</script>").unwrap();
    Recording::from_json(&html[from..to].replace("<\\/", "</")).unwrap()
}

/// Fails on anything a page would fetch from elsewhere.
fn assert_self_contained(html: &str) {
    for reference in ["<script src", "<link", "<img", "@import", "<iframe"] {
        assert!(!html.contains(reference), "the page references {reference}");
    }
    assert!(html.contains("The MIT License"), "three.js's licence");
}

#[test]
fn biped_fall_replay_follows_the_robots_kinematics_and_is_self_contained() {
    let dir = out_dir("biped");
    let (html_path, json_path) = (dir.join("fall.html"), dir.join("fall.json"));
    let stdout = ok(&saffron(&[
        "run",
        &repo("scenarios/biped_fall.toml"),
        "--replay",
        html_path.to_str().unwrap(),
        "--record",
        json_path.to_str().unwrap(),
    ]));
    assert!(
        stdout.contains("wrote") && stdout.contains("fall.html"),
        "{stdout}"
    );
    let html = std::fs::read_to_string(&html_path).unwrap();
    assert_self_contained(&html);
    let recording = Recording::from_json(&std::fs::read_to_string(&json_path).unwrap()).unwrap();
    // 4 s at 1 kHz, every 17th step (58.8 frames per second) and the last one.
    assert_eq!(recording.times.len(), 237);
    assert_eq!(recording.times.last(), Some(&4.0));
    assert!(html.len() < 900_000, "{} bytes", html.len());
    let landing = recording.landing.expect("it lands");
    assert!((1.1..1.5).contains(&landing), "landing at {landing}");
    assert_eq!(recording.ground.breaks_at, Some(1.0));
    assert_eq!(recording.ground.drop, 0.3);
    // The page carries the recording without the configuration track.
    let mut drawn = recording.clone();
    drawn.configuration = None;
    assert_eq!(inlined(&html), drawn);

    // Every body's recorded pose is forward kinematics at the recorded q, to the quantization.
    let model = load_urdf(repo("models/biped.urdf"), Root::FreeFlyer).unwrap();
    let configuration = recording.configuration.as_ref().unwrap();
    assert_eq!(configuration.names.len(), model.nq());
    assert_eq!(configuration.names[0], "root_joint.x");
    let poses = recording.decoded_poses().unwrap();
    assert!(
        recording.bodies.len() > 20,
        "{} bodies",
        recording.bodies.len()
    );
    let mut data = Data::new(&model);
    let mut worst: f64 = 0.0;
    for (f, q) in configuration.q.iter().enumerate() {
        let com = mb::center_of_mass(&model, &mut data, q);
        let recorded = recording.com[f];
        worst = worst.max((com - nalgebra::Vector3::from(recorded)).norm());
        for (b, body) in recording.bodies.iter().enumerate() {
            let frame = model.frame_id(&body.name).unwrap();
            let placement = &data.o_m_i[model.frames()[frame].body.unwrap()];
            let p = &poses[f][b];
            let gap = (placement.translation - nalgebra::Vector3::new(p[0], p[1], p[2])).norm();
            worst = worst.max(gap);
            let rotation = nalgebra::UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(
                p[6], p[3], p[4], p[5],
            ));
            let angle = (rotation.to_rotation_matrix().matrix() - placement.rotation).norm();
            assert!(
                angle < 1e-3,
                "frame {f}, body {}: rotation off by {angle}",
                body.name
            );
        }
    }
    assert!(
        worst < 1e-3,
        "poses and CoM within {worst} m of forward kinematics"
    );
    // The robot fell onto the lower ground and stands there at the end.
    let end = recording.com.last().unwrap()[2];
    let start = recording.com[0][2];
    assert!(
        (start - end - 0.3).abs() < 0.05,
        "CoM from {start} to {end}"
    );
    // Both feet push at the end, together about the weight, at the lower ground.
    let contacts = recording.contacts.last().unwrap();
    assert_eq!(contacts.len(), 2, "{contacts:?}");
    let total: f64 = contacts.iter().map(|c| c[5]).sum();
    assert!((total / recording.weight - 1.0).abs() < 0.1, "{total} N");
    assert!(contacts.iter().all(|c| c[2] == -0.3));
    // No contact in flight.
    let flight = recording
        .times
        .iter()
        .position(|&t| t > 1.05 && t < landing - 0.02)
        .unwrap();
    assert!(recording.contacts[flight].is_empty());
    // The biped's URDF has boxes and cylinders only: every shape is a visual primitive.
    let shapes = recording.bodies.iter().flat_map(|b| &b.shapes);
    assert!(shapes
        .clone()
        .all(|s| !matches!(s.geometry, Geometry::Mesh { .. })));
    assert!(shapes
        .clone()
        .any(|s| matches!(s.geometry, Geometry::Box { .. })));
    assert!(shapes
        .clone()
        .any(|s| matches!(s.geometry, Geometry::Cylinder { .. })));

    // `saffron replay` of the recording writes the same page.
    let again = dir.join("again.html");
    let stdout = ok(&saffron(&[
        "replay",
        json_path.to_str().unwrap(),
        "--out",
        again.to_str().unwrap(),
    ]));
    assert!(stdout.contains("237 frames"), "{stdout}");
    assert_eq!(std::fs::read_to_string(&again).unwrap(), html);
    assert_eq!(replay_html(&recording), html);
}

#[test]
fn saff_fall_replay_is_two_boxes_on_a_rail() {
    let dir = out_dir("saff");
    let path = dir.join("saff.html");
    ok(&saffron(&[
        "run",
        &repo("scenarios/saff_fall.toml"),
        "--replay",
        path.to_str().unwrap(),
    ]));
    let html = std::fs::read_to_string(&path).unwrap();
    assert_self_contained(&html);
    let recording = inlined(&html);
    assert_eq!(recording.bodies.len(), 2);
    assert_eq!(recording.scenery.len(), 1);
    assert_eq!(recording.times.len(), 181);
    let landing = recording.landing.unwrap();
    assert!((landing - 1.6025).abs() < 1e-3, "{landing}");
    let poses = recording.decoded_poses().unwrap();
    // The foot stands at 0 before the break and on the lower ground (−1.8 m) at the end.
    assert!(poses[0][1][2].abs() < 1e-3);
    assert!((poses.last().unwrap()[1][2] + 1.8).abs() < 1e-3);
    assert_eq!(recording.plots.len(), 1);
}

#[test]
fn bad_replay_input_exits_with_code_2_and_writes_nothing() {
    let dir = out_dir("bad");
    let out = dir.join("out.html");
    let check = |args: &[&str], expected: &str| {
        let result = saffron(args);
        let stderr = String::from_utf8_lossy(&result.stderr);
        assert_eq!(result.status.code(), Some(2), "{args:?}: {stderr}");
        assert_eq!(stderr.lines().count(), 1, "{stderr}");
        assert!(stderr.contains(expected), "{args:?}: {stderr}");
        assert!(result.stdout.is_empty());
        assert!(!out.exists(), "{args:?} wrote its output");
    };
    let o = out.to_str().unwrap();
    let missing = dir.join("missing.json");
    check(
        &["replay", missing.to_str().unwrap(), "--out", o],
        "missing.json",
    );
    let cases = [
        ("not_json.json", "{ not json", "not JSON"),
        ("other.json", r#"{"format": "csv"}"#, "not a recording"),
        (
            "version.json",
            r#"{"format": "saffron-replay", "version": 99}"#,
            "version 99",
        ),
    ];
    for (name, text, expected) in cases {
        let path = dir.join(name);
        std::fs::write(&path, text).unwrap();
        check(&["replay", path.to_str().unwrap(), "--out", o], expected);
    }
    // A recording whose tracks disagree with its frames.
    let (json, _) = (dir.join("short.json"), ());
    ok(&saffron(&[
        "run",
        &repo("scenarios/saff_fall.toml"),
        "--record",
        json.to_str().unwrap(),
    ]));
    let mut value: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    value["com"].as_array_mut().unwrap().pop();
    std::fs::write(&json, value.to_string()).unwrap();
    check(&["replay", json.to_str().unwrap(), "--out", o], "CoM");
    // Outputs never overwrite an input.
    let before = std::fs::read_to_string(&json).unwrap();
    let result = saffron(&[
        "replay",
        json.to_str().unwrap(),
        "--out",
        json.to_str().unwrap(),
    ]);
    assert_eq!(result.status.code(), Some(2));
    assert_eq!(std::fs::read_to_string(&json).unwrap(), before);
    let scenario = dir.join("saff.toml");
    std::fs::copy(repo("scenarios/saff_fall.toml"), &scenario).unwrap();
    let before = std::fs::read_to_string(&scenario).unwrap();
    let s = scenario.to_str().unwrap();
    for flag in ["--csv", "--plot", "--replay", "--record"] {
        let result = saffron(&["run", s, flag, s]);
        let stderr = String::from_utf8_lossy(&result.stderr);
        assert_eq!(result.status.code(), Some(2), "{stderr}");
        assert!(stderr.contains("is an input"), "{stderr}");
        assert_eq!(std::fs::read_to_string(&scenario).unwrap(), before);
    }
}

#[test]
fn robustness_writes_one_replay_per_trial_that_does_not_stand_again() {
    let dir = out_dir("robustness");
    let (csv, replays) = (dir.join("trials.csv"), dir.join("replays"));
    ok(&saffron(&[
        "robustness",
        &repo("scenarios/biped_fall.toml"),
        "--trials",
        "1",
        "--drops",
        "0.8",
        "--controllers",
        "rcf,joint-impedance",
        "--duration",
        "2.2",
        "--csv",
        csv.to_str().unwrap(),
        "--replay-dir",
        replays.to_str().unwrap(),
    ]));
    let failed: Vec<String> = std::fs::read_to_string(&csv)
        .unwrap()
        .lines()
        .skip(1)
        .filter(|row| row.split(',').nth(3) == Some("false"))
        .map(|row| row.split(',').nth(2).unwrap().to_string())
        .collect();
    assert!(
        failed.contains(&"joint-impedance".to_string()),
        "{failed:?}"
    );
    let mut written: Vec<String> = std::fs::read_dir(&replays)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().to_string())
        .collect();
    written.sort();
    let mut expected: Vec<String> = failed
        .iter()
        .map(|c| format!("{c}_drop-0.8_trial-0.html"))
        .collect();
    expected.sort();
    assert_eq!(written, expected);
    let html =
        std::fs::read_to_string(replays.join("joint-impedance_drop-0.8_trial-0.html")).unwrap();
    let recording = inlined(&html);
    assert!(recording
        .title
        .contains("joint-impedance, drop 0.8 m, trial 0"));
    assert_eq!(recording.ground.drop, 0.8);
}
