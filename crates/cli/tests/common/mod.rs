//! Helpers shared by the CLI integration tests.
#![allow(dead_code)]

use std::path::Path;
use std::process::{Command, Output};

/// Runs the `saffron` binary with `args`.
pub fn saffron(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_saffron"))
        .args(args)
        .output()
        .expect("run saffron")
}

/// Asserts that a run of `saffron` exited with 0, showing its stderr otherwise.
pub fn assert_succeeded(out: &Output) {
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

/// A path of the repository, from the CLI crate.
pub fn repo(relative: &str) -> String {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../..")
        .join(relative)
        .display()
        .to_string()
}

/// Runs `saffron robustness ARGS --csv CSV`, which must succeed, and returns the CSV's rows
/// without its header.
pub fn robustness_csv_rows(args: &[String], csv: &Path) -> Vec<String> {
    let csv_arg = csv.display().to_string();
    let mut all = vec!["robustness"];
    all.extend(args.iter().map(String::as_str));
    all.extend(["--csv", &csv_arg]);
    assert_succeeded(&saffron(&all));
    let text = std::fs::read_to_string(csv).unwrap();
    text.lines().skip(1).map(str::to_owned).collect()
}
