//! The loader takes what urdfdom takes: elements it does not read never fail a load, inertias
//! that are not physical load as written with a warning (errors under strict checks), and a
//! document that is not a URDF is an error naming the file and the line, never a panic.

use nalgebra::DMatrix;
use saffron_multibody::{
    crba, load_urdf_str_with, load_urdf_with, Data, LoadOptions, LoadWarning, Model, ModelError,
    Root,
};
use std::path::{Path, PathBuf};

fn fixture(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fixtures")
        .join(name)
}

fn options(strict: bool) -> LoadOptions {
    LoadOptions {
        strict_inertia: strict,
        ..LoadOptions::new(Root::FreeFlyer)
    }
}

/// Loads a fixture with lenient checks; it must load.
fn load(name: &str) -> (Model, Vec<LoadWarning>) {
    load_urdf_with(fixture(name), &options(false)).unwrap_or_else(|e| panic!("{e}"))
}

/// The error of loading a fixture with strict inertia checks; it must fail.
fn strict_error(name: &str) -> String {
    match load_urdf_with(fixture(name), &options(true)) {
        Ok(_) => panic!("{name} loads under strict inertia checks"),
        Err(e) => e.to_string(),
    }
}

/// The mass matrix at a configuration away from the neutral one.
fn mass_matrix(model: &Model) -> DMatrix<f64> {
    let mut q = model.neutral();
    for (k, x) in q.iter_mut().enumerate().take(3) {
        *x = 0.1 * (k as f64 + 1.0);
    }
    for (k, x) in q.iter_mut().enumerate().skip(7) {
        *x = 0.3 + 0.2 * k as f64;
    }
    let mut data = Data::new(model);
    crba(model, &mut data, q.as_slice()).clone()
}

fn joint_names(model: &Model) -> Vec<&str> {
    model.joints().iter().map(|j| j.name.as_str()).collect()
}

/// Each fixture is `arm.urdf` plus what the loader ignores: same joints, same dynamics.
#[test]
fn ignored_elements_change_nothing() {
    let (reference, none) = load("arm.urdf");
    assert!(none.is_empty());
    for name in [
        "texture_without_filename.urdf",
        "ignored_tags.urdf",
        "namespaced_tags.urdf",
    ] {
        let (model, warnings) =
            load_urdf_with(fixture(name), &options(true)).unwrap_or_else(|e| panic!("{name}: {e}"));
        assert!(warnings.is_empty(), "{name}: {warnings:?}");
        assert_eq!(joint_names(&model), joint_names(&reference), "{name}");
        assert_eq!(model.frames().len(), reference.frames().len(), "{name}");
        let difference = (mass_matrix(&model) - mass_matrix(&reference)).amax();
        assert!(
            difference == 0.0,
            "{name}: mass matrices differ by {difference}"
        );
    }
}

#[test]
fn triangle_inequality_loads_with_one_warning_naming_every_link() {
    let (model, warnings) = load("triangle_inequality.urdf");
    assert_eq!(model.nv(), 7);
    let path = fixture("triangle_inequality.urdf");
    assert_eq!(
        warnings,
        vec![LoadWarning::TriangleInequality {
            path: path.clone(),
            links: vec!["massless_base".into(), "camera_mount".into()],
        }]
    );
    let line = warnings[0].to_string();
    assert_eq!(line.lines().count(), 1, "{line}");
    for piece in [path.to_str().unwrap(), "massless_base", "camera_mount"] {
        assert!(line.contains(piece), "{line} should name {piece}");
    }
    // Loaded as written: the camera mount's tensor is part of the trunk's body.
    assert!((model.total_mass() - 6.1).abs() < 1e-12);
}

#[test]
fn triangle_inequality_is_an_error_under_strict_checks() {
    let message = strict_error("triangle_inequality.urdf");
    for piece in [
        "triangle_inequality.urdf",
        "link 'massless_base'",
        "triangle inequality",
    ] {
        assert!(message.contains(piece), "{message} should name {piece}");
    }
}

#[test]
fn massless_zero_inertia_is_physical() {
    for strict in [false, true] {
        let (model, warnings) = load_urdf_with(fixture("zero_inertia.urdf"), &options(strict))
            .unwrap_or_else(|e| panic!("{e}"));
        assert!(warnings.is_empty(), "{warnings:?}");
        assert_eq!(model.nv(), 7);
    }
}

#[test]
fn rounding_negative_moment_loads_with_a_warning() {
    let (model, warnings) = load("negative_moment.urdf");
    assert_eq!(model.nv(), 7);
    assert_eq!(
        warnings,
        vec![LoadWarning::NegativeMoment {
            path: fixture("negative_moment.urdf"),
            links: vec!["antenna_link".into()],
        }]
    );
    let message = strict_error("negative_moment.urdf");
    for piece in [
        "negative_moment.urdf",
        "link 'antenna_link'",
        "negative principal moment",
    ] {
        assert!(message.contains(piece), "{message} should name {piece}");
    }
}

/// Beyond rounding the tensor is indefinite: loaded as written (as Pinocchio loads it) with its
/// own warning, refused when strict.
#[test]
fn negative_moment_beyond_rounding_loads_as_written_unless_strict() {
    let text = std::fs::read_to_string(fixture("negative_moment.urdf"))
        .unwrap()
        .replace("izz=\"-3.5e-8\"", "izz=\"-2e-6\"");
    let (_, warnings) = load_urdf_str_with(&text, Path::new("antenna.urdf"), &options(false))
        .expect("loads as written");
    assert_eq!(
        warnings,
        vec![LoadWarning::Indefinite {
            path: "antenna.urdf".into(),
            links: vec!["antenna_link".into()],
        }]
    );
    let error = load_urdf_str_with(&text, Path::new("antenna.urdf"), &options(true))
        .expect_err("a moment of -2e-6 kg m^2 exceeds the 1e-6 rounding tolerance");
    let message = error.to_string();
    assert!(
        matches!(&error, ModelError::BadInertia { link, .. } if link == "antenna_link"),
        "{message}"
    );
    assert!(message.contains("antenna.urdf") && message.contains("positive semidefinite"));
}

/// Loads `text`, which must fail, and returns the error.
fn parse_failure(text: &str) -> ModelError {
    match load_urdf_str_with(text, Path::new("bad.urdf"), &options(false)) {
        Ok(_) => panic!("loads: {text}"),
        Err(e) => e,
    }
}

fn assert_malformed_at(text: &str, expected_line: usize, pieces: &[&str]) {
    let error = parse_failure(text);
    let message = error.to_string();
    match &error {
        ModelError::Malformed { line, .. } => assert_eq!(*line, expected_line, "{message}"),
        other => panic!("expected a located error, got: {other}"),
    }
    assert!(
        message.starts_with(&format!("bad.urdf:{expected_line}: ")),
        "{message}"
    );
    for piece in pieces {
        assert!(message.contains(piece), "{message} should name {piece}");
    }
}

#[test]
fn invalid_documents_name_the_line_and_the_element() {
    let link = "<link name=\"a\"/>";
    assert_malformed_at(
        &format!(
            "<robot name=\"r\">\n{link}\n<joint name=\"j\" type=\"fixed\">\n</link>\n</robot>"
        ),
        4,
        &["</link>", "<joint>", "line 3"],
    );
    assert_malformed_at(
        "<robot name=\"r\">\n  <link name=\"a\">\n",
        3,
        &["<link>", "line 2", "never closed"],
    );
    assert_malformed_at(
        "<robot name=\"r\">\n<link name=\"a\"><inertial>\n<mass/>\n\
         <inertia ixx=\"1\" ixy=\"0\" ixz=\"0\" iyy=\"1\" iyz=\"0\" izz=\"1\"/>\
         </inertial></link></robot>",
        3,
        &["<mass>", "'value'"],
    );
    assert_malformed_at(
        "<robot name=\"r\"><link name=\"a\"><inertial><mass value=\"1\"/>\n\n\
         <inertia ixx=\"one\" ixy=\"0\" ixz=\"0\" iyy=\"1\" iyz=\"0\" izz=\"1\"/>\
         </inertial></link></robot>",
        3,
        &["<inertia>", "ixx=\"one\"", "not a number"],
    );
    assert_malformed_at(
        "<robot name=\"r\">\n<link name=\"a\"><inertial>\n<mass value=\"1\"/>\n</inertial></link></robot>",
        2,
        &["<inertial>", "<inertia>"],
    );
    assert_malformed_at(
        "<robot name=\"r\"><link name=\"a\"/>\n<joint name=\"j\" type=\"fixed\"><parent link=\"a\"/>\n\
         <origin xyz=\"0 0\"/></joint></robot>",
        3,
        &["<origin>", "three numbers"],
    );
    assert_malformed_at(
        "<robot name=\"r\">\n<link name=\"a\" name=\"b\"/></robot>",
        2,
        &["twice"],
    );
    assert_malformed_at("\n\n<model name=\"r\"/>", 3, &["<model>", "<robot>"]);
    assert_malformed_at("", 1, &["no <robot>"]);
    assert_malformed_at("<robot name=\"r\">\n<!-- open", 2, &["comment"]);
}

#[test]
fn unknown_joint_types_name_the_joint() {
    let text = "<robot name=\"r\"><link name=\"a\"/><link name=\"b\"/>\
                <joint name=\"hinge\" type=\"telescopic\"><parent link=\"a\"/><child link=\"b\"/>\
                </joint></robot>";
    let message = parse_failure(text).to_string();
    assert!(
        message.contains("joint 'hinge'") && message.contains("telescopic"),
        "{message}"
    );
}

/// Every prefix of every fixture is loaded or refused with an error naming the file.
#[test]
fn truncated_fixtures_never_panic() {
    for name in [
        "ignored_tags.urdf",
        "namespaced_tags.urdf",
        "texture_without_filename.urdf",
    ] {
        let text = std::fs::read_to_string(fixture(name)).unwrap();
        let end = text.rfind("</robot>").unwrap();
        let cuts = (0..end).step_by(5).filter(|&i| text.is_char_boundary(i));
        for cut in cuts {
            let result = std::panic::catch_unwind(|| {
                load_urdf_str_with(&text[..cut], Path::new("cut.urdf"), &options(false))
            });
            match result {
                Ok(Ok(_)) => panic!("{name} cut at byte {cut} loads"),
                Ok(Err(e)) => assert!(e.to_string().starts_with("cut.urdf"), "{e}"),
                Err(_) => panic!("{name} cut at byte {cut}: the loader panicked"),
            }
        }
    }
}
