//! Bad input never panics: exit code 2, one line on stderr naming the file and the offending
//! item, nothing on stdout.

use std::path::{Path, PathBuf};
mod common;

use common::{assert_succeeded, repo, saffron};

/// Writes `text` to a fresh file under the target directory.
fn urdf_file(name: &str, text: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("bad_input");
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join(format!("{name}.urdf"));
    std::fs::write(&path, text).unwrap();
    path
}

const LINK_A: &str = r#"<link name="a"><inertial><mass value="1"/><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial></link>"#;
const LINK_B: &str = r#"<link name="b"><inertial><mass value="1"/><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial></link>"#;

fn joint(name: &str, kind: &str, parent: &str, child: &str, extra: &str) -> String {
    format!(
        r#"<joint name="{name}" type="{kind}"><parent link="{parent}"/><child link="{child}"/>{extra}<limit lower="-1" upper="1" effort="10" velocity="1"/></joint>"#
    )
}

fn robot(body: &str) -> String {
    format!(r#"<?xml version="1.0"?><robot name="r">{body}</robot>"#)
}

/// Asserts the failure contract and that stderr names every `expected` piece.
fn assert_rejected(args: &[&str], expected: &[&str]) {
    let out = saffron(args);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(
        out.status.code(),
        Some(2),
        "exit code for {args:?}; stderr: {stderr}"
    );
    assert!(out.stdout.is_empty(), "stdout must be empty for {args:?}");
    assert_eq!(
        stderr.trim_end().lines().count(),
        1,
        "one line for {args:?}: {stderr}"
    );
    assert!(!stderr.contains("panicked"), "{stderr}");
    for piece in expected {
        assert!(
            stderr.contains(piece),
            "stderr for {args:?} should name '{piece}': {stderr}"
        );
    }
}

fn assert_urdf_rejected(name: &str, text: &str, expected: &[&str]) {
    assert_urdf_rejected_with(name, text, &[], expected);
}

/// As [`assert_urdf_rejected`], with `flags` after the file name.
fn assert_urdf_rejected_with(name: &str, text: &str, flags: &[&str], expected: &[&str]) {
    let path = urdf_file(name, text);
    let path = path.to_str().unwrap();
    let mut pieces = vec![path];
    pieces.extend_from_slice(expected);
    let mut args = vec!["inspect", path, "--json"];
    args.extend_from_slice(flags);
    assert_rejected(&args, &pieces);
}

#[test]
fn missing_file() {
    assert_rejected(
        &["inspect", "no/such/robot.urdf", "--json"],
        &["no/such/robot.urdf", "cannot read"],
    );
}

#[test]
fn malformed_and_truncated_xml() {
    assert_urdf_rejected(
        "malformed",
        "<robot name='r'><link name='a'></robot>",
        &["not a valid URDF"],
    );
    let full = robot(&format!(
        "{LINK_A}{LINK_B}{}",
        joint("j", "revolute", "a", "b", "")
    ));
    assert_urdf_rejected("truncated", &full[..full.len() / 2], &["not a valid URDF"]);
    assert_urdf_rejected("empty", "", &["not a valid URDF"]);
    let mismatched = "<robot name='r'>\n<link name='a'>\n</joint></robot>";
    assert_urdf_rejected(
        "mismatched",
        mismatched,
        &[":3: not a valid URDF", "</joint>", "<link>"],
    );
}

/// What urdfdom ignores loads: here a namespace declaration that makes urdf-rs's XML layer
/// panic when handed to it.
#[test]
fn namespaced_attributes_are_ignored() {
    let text = r#"<robot name="r" xmlns:xmlns="http://x"><link name="a"/></robot>"#;
    let path = urdf_file("xmlns_prefix", text);
    let out = saffron(&["inspect", path.to_str().unwrap(), "--json"]);
    assert_succeeded(&out);
    assert!(out.stderr.is_empty());
}

/// Non-physical inertias load as written with one warning line naming the file and the links;
/// `--strict-inertia` refuses them.
#[test]
fn unphysical_inertias_warn_unless_strict() {
    let thin = r#"<inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="1"/>"#;
    let body = format!(
        r#"<link name="a"><inertial><mass value="1"/>{thin}</inertial></link>
           <link name="b"><inertial><mass value="1"/>{thin}</inertial></link>{}"#,
        joint("j", "revolute", "a", "b", r#"<axis xyz="0 0 1"/>"#)
    );
    let path = urdf_file("two_thin_links", &robot(&body));
    let path = path.to_str().unwrap();
    let out = saffron(&["inspect", path, "--json"]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(0), "{stderr}");
    assert_eq!(stderr.lines().count(), 1, "{stderr}");
    for piece in [path, "warning", "triangle inequality", "a, b"] {
        assert!(
            stderr.contains(piece),
            "stderr should name '{piece}': {stderr}"
        );
    }
    assert!(!out.stdout.is_empty());
    assert_urdf_rejected_with(
        "two_thin_links",
        &robot(&body),
        &["--strict-inertia"],
        &["link 'a'", "triangle inequality"],
    );
    // Indefinite (a principal moment of -1): loaded as written, as Pinocchio loads it.
    let indefinite = r#"<inertia ixx="1" ixy="2" ixz="0" iyy="1" iyz="0" izz="1"/>"#;
    let body = format!(
        r#"<link name="a"><inertial><mass value="1"/>{indefinite}</inertial></link>
           <link name="b"><inertial><mass value="1"/>{thin}</inertial></link>{}"#,
        joint("j", "revolute", "a", "b", r#"<axis xyz="0 0 1"/>"#)
    );
    let path = urdf_file("indefinite_link", &robot(&body));
    let out = saffron(&["inspect", path.to_str().unwrap(), "--json"]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(0), "{stderr}");
    assert!(
        stderr.contains("not positive semidefinite") && stderr.contains("link(s): a"),
        "{stderr}"
    );
}

#[test]
fn tree_structure_errors() {
    assert_urdf_rejected("no_links", &robot(""), &["no links"]);
    assert_urdf_rejected(
        "two_roots",
        &robot(&format!("{LINK_A}{LINK_B}")),
        &["several root", "a", "b"],
    );
    let cycle = format!(
        r#"<link name="root"/>{LINK_A}{LINK_B}{}{}"#,
        joint("ab", "revolute", "a", "b", r#"<axis xyz="0 0 1"/>"#),
        joint("ba", "revolute", "b", "a", r#"<axis xyz="0 0 1"/>"#)
    );
    assert_urdf_rejected("cycle", &robot(&cycle), &["cycle"]);
    let missing = format!("{LINK_A}{}", joint("j", "revolute", "a", "ghost", ""));
    assert_urdf_rejected("missing_link", &robot(&missing), &["joint 'j'", "ghost"]);
    assert_urdf_rejected(
        "duplicate_link",
        &robot(&format!("{LINK_A}{LINK_A}")),
        &["duplicate link", "'a'"],
    );
    let dup_joint = format!(
        r#"{LINK_A}{LINK_B}<link name="c"/>{}{}"#,
        joint("j", "revolute", "a", "b", ""),
        joint("j", "revolute", "a", "c", "")
    );
    assert_urdf_rejected(
        "duplicate_joint",
        &robot(&dup_joint),
        &["duplicate joint", "'j'"],
    );
}

fn link_with(mass: &str, inertia: &str, origin: &str) -> String {
    robot(&format!(
        r#"<link name="body"><inertial>{origin}<mass value="{mass}"/><inertia {inertia}/></inertial></link>"#
    ))
}

const UNIT_INERTIA: &str = r#"ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1""#;

#[test]
fn bad_inertials() {
    assert_urdf_rejected(
        "negative_mass",
        &link_with("-1", UNIT_INERTIA, ""),
        &["link 'body'", "mass"],
    );
    assert_urdf_rejected(
        "nan_mass",
        &link_with("NaN", UNIT_INERTIA, ""),
        &["link 'body'", "mass"],
    );
    let not_psd = r#"ixx="1" ixy="2" ixz="0" iyy="1" iyz="0" izz="1""#;
    assert_urdf_rejected_with(
        "not_psd",
        &link_with("1", not_psd, ""),
        &["--strict-inertia"],
        &["link 'body'", "positive semidefinite"],
    );
    let triangle = r#"ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="1""#;
    assert_urdf_rejected_with(
        "triangle",
        &link_with("1", triangle, ""),
        &["--strict-inertia"],
        &["link 'body'", "triangle inequality"],
    );
    let inf_origin = r#"<origin xyz="0 inf 0"/>"#;
    assert_urdf_rejected(
        "inf_inertial_origin",
        &link_with("1", UNIT_INERTIA, inf_origin),
        &["link 'body'", "origin"],
    );
}

#[test]
fn bad_joints() {
    let with_joint = |kind: &str, extra: &str| {
        robot(&format!(
            "{LINK_A}{LINK_B}{}",
            joint("hinge", kind, "a", "b", extra)
        ))
    };
    assert_urdf_rejected(
        "nan_origin",
        &with_joint("revolute", r#"<origin xyz="0 NaN 0"/>"#),
        &["joint 'hinge'", "origin"],
    );
    assert_urdf_rejected(
        "nan_axis",
        &with_joint("revolute", r#"<axis xyz="0 0 nan"/>"#),
        &["joint 'hinge'", "axis"],
    );
    assert_urdf_rejected(
        "zero_axis",
        &with_joint("prismatic", r#"<axis xyz="0 0 0"/>"#),
        &["joint 'hinge'", "axis is zero"],
    );
    assert_urdf_rejected(
        "unknown_type",
        &with_joint("telescopic", ""),
        &["joint 'hinge'", "telescopic"],
    );
    assert_urdf_rejected(
        "planar",
        &with_joint("planar", ""),
        &["joint 'hinge'", "planar"],
    );
    assert_urdf_rejected(
        "floating",
        &with_joint("floating", ""),
        &["joint 'hinge'", "floating", "--root free-flyer"],
    );
}

#[test]
fn bad_state_vectors() {
    let saff = repo("models/saff.urdf");
    assert_rejected(
        &["inspect", &saff, "--json", "--q", "1,2,3"],
        &[&saff, "--q has 3 entries", "needs 2"],
    );
    assert_rejected(
        &["inspect", &saff, "--json", "--v", "1,NaN"],
        &[&saff, "--v", "entry 1"],
    );
    assert_rejected(
        &["inspect", &saff, "--json", "--q", "1,abc"],
        &["--q", "entry 1 'abc' is not a number"],
    );
    assert_rejected(
        &["inspect", &saff, "--json", "--tau", "1"],
        &[&saff, "--tau has 1 entries"],
    );
    assert_rejected(
        &["inspect", &saff, "--root", "sideways"],
        &["--root", "sideways"],
    );
    let humanoid = repo("tests/fixtures/robots/humanoid/g1_29dof_with_hand_rev_1_0.urdf");
    let mut q = vec!["0"; 50];
    q[6] = "2";
    let q = q.join(",");
    assert_rejected(
        &[
            "inspect",
            &humanoid,
            "--root",
            "free-flyer",
            "--json",
            "--q",
            &q,
        ],
        &["quaternion", "root_joint"],
    );
}

#[test]
fn unknown_flag_is_one_line_and_exit_2() {
    assert_rejected(&["inspect", "--frobnicate"], &["--frobnicate"]);
}

/// `inspect --json` never prints `null`: a quantity that overflows at the given state is an
/// error naming it.
#[test]
fn non_finite_results_are_named_not_printed_as_null() {
    let saff = repo("models/saff.urdf");
    assert_rejected(
        &[
            "inspect",
            &saff,
            "--root",
            "revolute:1,0,0",
            "--json",
            "--v",
            "1e200,1e200,1e200",
        ],
        &[&saff, "nonlinear_effects", "not finite"],
    );
}

/// An axis whose norm overflows is normalized by its direction, not turned into zeros; an axis
/// below 1e-12 is refused.
#[test]
fn root_axes_are_checked_after_normalizing() {
    let saff = repo("models/saff.urdf");
    let com_jacobian = |root: &str| {
        let out = saffron(&["inspect", &saff, "--root", root, "--json"]);
        assert_eq!(out.status.code(), Some(0), "{root}");
        let value: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
        value["com_jacobian"].clone()
    };
    assert_eq!(
        com_jacobian("prismatic:1e300,1e300,0"),
        com_jacobian("prismatic:1,1,0")
    );
    assert_rejected(
        &["inspect", &saff, "--root", "prismatic:1e-300,0,0"],
        &[&saff, "root axis", "non-zero"],
    );
}

/// Work is bounded: states, rounds and their product above documented limits are refused
/// naming the flag, before anything is allocated.
#[test]
fn benchmark_sizes_are_bounded() {
    let saff = repo("models/saff.urdf");
    assert_rejected(&["bench", &saff, "--states", "100000000"], &["--states"]);
    assert_rejected(&["bench", &saff, "--rounds", "100000"], &["--rounds"]);
    assert_rejected(&["bench", &saff, "--rounds", "0"], &["--rounds"]);
    assert_rejected(
        &["bench", &saff, "--states", "100000", "--rounds", "10000"],
        &["--states × --rounds"],
    );
    let scenario = repo("scenarios/biped_sine.toml");
    assert_rejected(&["bench", &scenario, "--rounds", "5000"], &["--rounds"]);
}
