//! No output costs the user data: outputs that name an input or each other, or that cannot be
//! written, are refused before anything runs; rows are streamed as they are computed; SIGINT
//! and SIGTERM stop a run at its current step with every file complete, exit code 130.

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};
mod common;

use common::{assert_succeeded, repo, saffron};

fn out_dir(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join("outputs")
        .join(name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// A copy of the biped's URDF and a whole-body scenario of `duration` s on it, in `dir`.
fn biped_scenario(dir: &Path, duration: f64, ground: &str) -> (PathBuf, PathBuf) {
    let model = dir.join("biped.urdf");
    std::fs::copy(repo("models/biped.urdf"), &model).unwrap();
    let scenario = dir.join("biped.toml");
    std::fs::write(
        &scenario,
        format!(
            r#"kind = "whole-body"
model = "biped.urdf"
root = "free-flyer"
simulator = "rapier"
duration = {duration}
[robot]
feet = ["left_sole", "right_sole"]
sole = {{ length = 0.20, width = 0.12 }}
[controller]
kind = "rcf"
{ground}
"#
        ),
    )
    .unwrap();
    (scenario, model)
}

/// `saffron robustness SCENARIO` for one RCF trial without a drop, then `extra`.
fn one_trial<'a>(scenario: &'a str, extra: &[&'a str]) -> Vec<&'a str> {
    let mut args = vec![
        "robustness",
        scenario,
        "--trials",
        "1",
        "--drops",
        "0",
        "--controllers",
        "rcf",
    ];
    args.extend(extra);
    args
}

/// Asserts exit code 2, one line naming every piece, nothing on stdout, and `untouched` files
/// as they were.
fn assert_refused(args: &[&str], expected: &[&str], untouched: &[&Path]) {
    let before: Vec<Vec<u8>> = untouched
        .iter()
        .map(|p| std::fs::read(p).unwrap())
        .collect();
    let out = saffron(args);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{args:?}: {stderr}");
    assert!(out.stdout.is_empty(), "{args:?}: stdout");
    assert_eq!(stderr.trim_end().lines().count(), 1, "{args:?}: {stderr}");
    for piece in expected {
        assert!(
            stderr.contains(piece),
            "{args:?}: should name '{piece}': {stderr}"
        );
    }
    for (path, before) in untouched.iter().zip(before) {
        assert_eq!(std::fs::read(path).unwrap(), before, "{}", path.display());
    }
}

#[test]
fn outputs_naming_an_input_or_each_other_are_refused_before_running() {
    let dir = out_dir("names");
    let (scenario, model) = biped_scenario(&dir, 0.05, "");
    let (s, m) = (scenario.to_str().unwrap(), model.to_str().unwrap());
    let csv = dir.join("out.csv");
    let c = csv.to_str().unwrap();
    for flag in ["--csv", "--plot", "--replay", "--record"] {
        assert_refused(
            &["run", s, flag, m],
            &[flag, "biped.urdf", "is an input"],
            &[&scenario, &model],
        );
    }
    assert_refused(
        &["run", s, "--csv", c, "--plot", c],
        &["--plot", "--csv", "same file"],
        &[&scenario, &model],
    );
    // The same file through another spelling of its path.
    let other = format!("{}/./out.csv", dir.display());
    assert_refused(
        &["run", s, "--csv", c, "--record", &other],
        &["--record", "same file"],
        &[&scenario, &model],
    );
    assert!(!csv.exists(), "nothing written");
    let (fall, _) = biped_scenario(
        &out_dir("names_fall"),
        2.5,
        "[ground]\nbreaks_at = 1.0\ndrop = 0.1",
    );
    let f = fall.to_str().unwrap();
    let fall_model = fall.with_file_name("biped.urdf");
    for (flag, path) in [("--csv", f), ("--plot", fall_model.to_str().unwrap())] {
        assert_refused(
            &one_trial(f, &[flag, path]),
            &[flag, "is an input"],
            &[&fall, &fall_model],
        );
    }
    assert_refused(
        &one_trial(f, &["--csv", c, "--plot", c]),
        &["--plot", "same file"],
        &[&fall],
    );
}

#[test]
fn unwritable_output_directories_are_refused_before_simulating() {
    let dir = out_dir("unwritable");
    let (scenario, model) = biped_scenario(&dir, 0.05, "");
    let (s, _) = (scenario.to_str().unwrap(), model.to_str().unwrap());
    // A directory that cannot be created: its parent is a file (root may write anywhere else).
    let blocked = format!("{}/out.csv", model.display());
    assert_refused(
        &["run", s, "--csv", &blocked],
        &["--csv", "cannot create"],
        &[&model],
    );
    assert_refused(
        &["run", s, "--plot", dir.to_str().unwrap()],
        &["--plot", "is a directory"],
        &[],
    );
    let (fall, fall_model) = biped_scenario(
        &out_dir("unwritable_fall"),
        2.5,
        "[ground]\nbreaks_at = 1.0\ndrop = 0.1",
    );
    let f = fall.to_str().unwrap();
    let replays = format!("{}/replays", fall_model.display());
    assert_refused(
        &one_trial(f, &["--replay-dir", &replays]),
        &["--replay-dir", "cannot create"],
        &[&fall_model],
    );
    let blocked = format!("{}/trials.csv", fall_model.display());
    assert_refused(
        &one_trial(f, &["--csv", &blocked]),
        &["--csv", "cannot create"],
        &[&fall_model],
    );
}

/// A spawned `saffron`, killed if the test fails before it is signalled.
struct Running(Option<Child>);

impl Drop for Running {
    fn drop(&mut self) {
        if let Some(child) = self.0.as_mut() {
            let _ = child.kill();
            let _ = child.wait();
        }
    }
}

/// Waits until `path` has at least `lines` lines (the run streams them), at most two minutes.
fn wait_for_lines(running: &mut Running, path: &Path, lines: usize) {
    let child = running.0.as_mut().expect("running");
    let start = Instant::now();
    loop {
        let n = std::fs::read_to_string(path).map_or(0, |t| t.lines().count());
        if n >= lines {
            return;
        }
        assert!(
            child.try_wait().unwrap().is_none(),
            "the run ended before {lines} lines reached {}",
            path.display()
        );
        assert!(
            start.elapsed() < Duration::from_secs(60),
            "no rows streamed"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// Sends `signal` (e.g. "INT") to the child and returns its exit code and stderr.
fn signal(mut running: Running, signal: &str) -> (Option<i32>, String) {
    let child = running.0.take().expect("running");
    let sent = Command::new("kill")
        .args([&format!("-{signal}"), &child.id().to_string()])
        .status()
        .unwrap();
    assert!(sent.success());
    let out = child.wait_with_output().unwrap();
    (
        out.status.code(),
        String::from_utf8_lossy(&out.stderr).to_string(),
    )
}

fn spawn(args: &[&str]) -> Running {
    let child = Command::new(env!("CARGO_BIN_EXE_saffron"))
        .args(args)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    Running(Some(child))
}

/// Every line of `text` has as many fields as its header; returns the number of rows.
fn whole_rows(text: &str) -> usize {
    let mut lines = text.lines();
    let fields = lines.next().expect("header").split(',').count();
    lines
        .map(|l| assert_eq!(l.split(',').count(), fields, "a whole row: {l}"))
        .count()
}

#[test]
fn a_signal_stops_a_run_at_its_step_and_keeps_every_row_streamed() {
    for sig in ["INT", "TERM"] {
        let dir = out_dir(&format!("signal_run_{sig}"));
        let (scenario, _) = biped_scenario(&dir, 600.0, "");
        let csv = dir.join("out.csv");
        let svg = dir.join("out.svg");
        let mut child = spawn(&[
            "run",
            scenario.to_str().unwrap(),
            "--csv",
            csv.to_str().unwrap(),
            "--plot",
            svg.to_str().unwrap(),
        ]);
        // The rows reach the file while the run goes (its temporary sibling until the end).
        wait_for_lines(&mut child, &dir.join(".out.csv.tmp"), 200);
        let (code, stderr) = signal(child, sig);
        assert_eq!(code, Some(130), "{sig}: {stderr}");
        assert!(stderr.contains("interrupted at t = "), "{sig}: {stderr}");
        let rows = whole_rows(&std::fs::read_to_string(&csv).unwrap());
        assert!((200..600_000).contains(&rows), "{sig}: {rows} rows");
        assert!(std::fs::read_to_string(&svg).unwrap().contains("<svg"));
        assert!(
            !dir.join(".out.csv.tmp").exists(),
            "{sig}: renamed into place"
        );
    }
}

#[test]
fn a_signal_stops_a_saff_run_too() {
    let dir = out_dir("signal_saff");
    let scenario = dir.join("saff.toml");
    let text = std::fs::read_to_string(repo("scenarios/saff_fall.toml"))
        .unwrap()
        .replace("duration = 3.0", "duration = 50000.0");
    std::fs::write(&scenario, text).unwrap();
    let csv = dir.join("out.csv");
    let mut child = spawn(&[
        "run",
        scenario.to_str().unwrap(),
        "--csv",
        csv.to_str().unwrap(),
    ]);
    wait_for_lines(&mut child, &dir.join(".out.csv.tmp"), 200);
    let (code, stderr) = signal(child, "INT");
    assert_eq!(code, Some(130), "{stderr}");
    assert!(stderr.contains("interrupted at t = "), "{stderr}");
    let rows = whole_rows(&std::fs::read_to_string(&csv).unwrap());
    assert!((200..50_000_000).contains(&rows), "{rows} rows");
}

#[test]
fn a_signal_stops_the_robustness_benchmark_and_keeps_the_finished_trials() {
    let dir = out_dir("signal_robustness");
    let (fall, _) = biped_scenario(&dir, 2.5, "[ground]\nbreaks_at = 1.0\ndrop = 0.1");
    let csv = dir.join("trials.csv");
    let mut child = spawn(&[
        "robustness",
        fall.to_str().unwrap(),
        "--trials",
        "1000",
        "--drops",
        "0",
        "--controllers",
        "joint-impedance",
        "--csv",
        csv.to_str().unwrap(),
    ]);
    wait_for_lines(&mut child, &dir.join(".trials.csv.tmp"), 2);
    let (code, stderr) = signal(child, "INT");
    assert_eq!(code, Some(130), "{stderr}");
    assert!(stderr.contains("interrupted after"), "{stderr}");
    let text = std::fs::read_to_string(&csv).unwrap();
    let rows = whole_rows(&text);
    assert!((1..1000).contains(&rows), "{rows} trials kept");
    let trials: Vec<usize> = text
        .lines()
        .skip(1)
        .map(|l| {
            assert!(
                l.starts_with("0,") && l.contains(",joint-impedance,"),
                "{l}"
            );
            l.split(',').nth(1).unwrap().parse().unwrap()
        })
        .collect();
    assert!(
        trials.windows(2).all(|w| w[0] < w[1]),
        "in trial order: {trials:?}"
    );
}

#[test]
fn the_first_row_reports_the_feet_that_start_on_the_ground() {
    let dir = out_dir("first_row");
    let (scenario, _) = biped_scenario(&dir, 0.01, "");
    let csv = dir.join("out.csv");
    let out = saffron(&[
        "run",
        scenario.to_str().unwrap(),
        "--csv",
        csv.to_str().unwrap(),
    ]);
    assert_succeeded(&out);
    let text = std::fs::read_to_string(&csv).unwrap();
    let header: Vec<&str> = text.lines().next().unwrap().split(',').collect();
    let column = header.iter().position(|c| *c == "feet_in_contact").unwrap();
    for row in text.lines().skip(1).take(3) {
        assert_eq!(row.split(',').nth(column), Some("2"), "{row}");
    }
}

/// A named pipe as the CSV and the plot (as `/dev/null` or `/dev/stdout` would be): written
/// through, and still a pipe afterwards. Renaming a finished file onto it would replace it
/// (as root, `--csv /dev/null` would replace the device). The pipe's reader opens without
/// blocking, so a regression fails here instead of hanging.
#[cfg(target_os = "linux")]
#[test]
fn a_device_or_pipe_output_is_written_through_not_replaced() {
    use std::io::Read;
    use std::os::unix::fs::{FileTypeExt, OpenOptionsExt};
    const O_NONBLOCK: i32 = 0o4000;
    let dir = out_dir("pipe");
    let pipe = dir.join("rows.csv");
    let made = Command::new("mkfifo").arg(&pipe).status();
    if !made.is_ok_and(|s| s.success()) {
        eprintln!("no mkfifo: skipped");
        return;
    }
    let mut reader = std::fs::OpenOptions::new()
        .read(true)
        .custom_flags(O_NONBLOCK)
        .open(&pipe)
        .unwrap();
    let pipe_name = pipe.display().to_string();
    let mut child = Command::new(env!("CARGO_BIN_EXE_saffron"))
        .args([
            "run",
            &repo("scenarios/saff_fall.toml"),
            "--csv",
            &pipe_name,
        ])
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let (mut text, mut buf) = (Vec::new(), vec![0u8; 1 << 16]);
    let started = Instant::now();
    let status = loop {
        match reader.read(&mut buf) {
            Ok(n) if n > 0 => text.extend_from_slice(&buf[..n]),
            _ => match child.try_wait().unwrap() {
                Some(status) => break status,
                None if started.elapsed() > Duration::from_secs(120) => {
                    let _ = child.kill();
                    panic!("the run did not finish in 120 s");
                }
                None => std::thread::sleep(Duration::from_millis(1)),
            },
        }
    };
    while let Ok(n) = reader.read(&mut buf) {
        if n == 0 {
            break;
        }
        text.extend_from_slice(&buf[..n]);
    }
    assert!(status.success(), "{status:?}");
    let kind = std::fs::symlink_metadata(&pipe).unwrap().file_type();
    assert!(kind.is_fifo(), "the pipe was replaced: {kind:?}");
    let text = String::from_utf8(text).unwrap();
    assert!(
        text.starts_with("t,"),
        "the CSV went through the pipe: {:?}",
        &text[..text.len().min(80)]
    );
    assert!(text.lines().count() > 100, "{} lines", text.lines().count());
    assert!(!dir.join(".rows.csv.tmp").exists());
}
