//! The per-trial robustness CSVs published in `docs/` are what the code computes today: rows of
//! every table listed in `docs/robustness-tables.toml` are run again with the command that
//! made them and must come out identical, outcome and metrics, character for character.
//!
//! By default a sample: each table's last row (its highest drop, the hardest landing) and its
//! first trial that does not stand again. `SAFFRON_TABLE_ROWS=all` runs every row, keeps each
//! finished group under `target/tmp/published_tables/` (an interrupted run resumes there) and
//! writes the recomputed tables beside them. `SAFFRON_TABLES=TEXT` keeps only the tables whose
//! CSV path contains `TEXT`.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::Mutex;
mod common;

use common::{repo, robustness_csv_rows};

/// One published table: its CSV, the scenario and the extra arguments that computed it.
struct Table {
    csv: String,
    scenario: String,
    args: Vec<String>,
    set: Option<toml::Table>,
}

/// Rows of one drop height and one controller, trials `first..first + rows.len()` in order.
struct Group {
    drop: String,
    controller: String,
    first: usize,
    rows: Vec<String>,
}

/// Trials of one group to run again: as many as `expected` rows, from trial `first`.
struct Job<'a> {
    table: &'a Table,
    scenario: PathBuf,
    drop: String,
    controller: String,
    first: usize,
    expected: Vec<String>,
}

fn tables() -> Vec<Table> {
    let path = repo("docs/robustness-tables.toml");
    let text = std::fs::read_to_string(&path).unwrap();
    let manifest: toml::Table = text.parse().unwrap();
    let entries = manifest["table"].as_array().unwrap();
    entries
        .iter()
        .map(|entry| Table {
            csv: entry["csv"].as_str().unwrap().to_owned(),
            scenario: entry["scenario"].as_str().unwrap().to_owned(),
            args: entry["args"]
                .as_array()
                .unwrap()
                .iter()
                .map(|a| a.as_str().unwrap().to_owned())
                .collect(),
            set: entry.get("set").map(|s| s.as_table().unwrap().clone()),
        })
        .collect()
}

/// The header and the groups of a per-trial CSV, in file order.
fn groups(csv: &str) -> (String, Vec<Group>) {
    let text = std::fs::read_to_string(repo(csv)).unwrap();
    let mut lines = text.lines();
    let header = lines.next().unwrap().to_owned();
    let mut groups: Vec<Group> = Vec::new();
    for line in lines {
        let fields: Vec<&str> = line.split(',').collect();
        let (drop, trial, controller) = (fields[0], fields[1].parse::<usize>().unwrap(), fields[2]);
        match groups.last_mut() {
            Some(g) if g.drop == drop && g.controller == controller => {
                assert_eq!(trial, g.first + g.rows.len(), "{csv}: trials out of order");
                g.rows.push(line.to_owned());
            }
            _ => groups.push(Group {
                drop: drop.to_owned(),
                controller: controller.to_owned(),
                first: trial,
                rows: vec![line.to_owned()],
            }),
        }
    }
    (header, groups)
}

/// Replaces `set`'s keys in `scenario`, recursing into tables present in both.
fn merge(scenario: &mut toml::Table, set: &toml::Table) {
    for (key, value) in set {
        match (scenario.get_mut(key), value) {
            (Some(toml::Value::Table(inner)), toml::Value::Table(replacement)) => {
                merge(inner, replacement)
            }
            _ => {
                scenario.insert(key.clone(), value.clone());
            }
        }
    }
}

/// The scenario a table ran: the shipped file, or a copy under `dir` with the table's keys
/// replaced and its file paths made absolute.
fn scenario_of(table: &Table, dir: &Path) -> PathBuf {
    let shipped = PathBuf::from(repo(&table.scenario));
    let Some(set) = &table.set else {
        return shipped;
    };
    let mut scenario: toml::Table = std::fs::read_to_string(&shipped).unwrap().parse().unwrap();
    merge(&mut scenario, set);
    let base = shipped.parent().unwrap();
    let absolute =
        |p: &toml::Value| toml::Value::from(base.join(p.as_str().unwrap()).display().to_string());
    let model = absolute(&scenario["model"]);
    scenario.insert("model".into(), model);
    if let Some(toml::Value::Array(paths)) = scenario.get_mut("package_path") {
        for p in paths.iter_mut() {
            *p = absolute(p);
        }
    }
    let stem = Path::new(&table.csv).file_stem().unwrap().to_string_lossy();
    let path = dir.join(format!("{stem}.toml"));
    std::fs::write(&path, toml::to_string(&scenario).unwrap()).unwrap();
    path
}

/// Runs the job's trials into `out` and returns its CSV rows (without the header).
fn run(job: &Job, out: &Path) -> Vec<String> {
    let mut args: Vec<String> = vec![
        job.scenario.display().to_string(),
        "--drops".into(),
        job.drop.clone(),
        "--controllers".into(),
        job.controller.clone(),
        "--trials".into(),
        (job.first + job.expected.len()).to_string(),
        "--first-trial".into(),
        job.first.to_string(),
    ];
    args.extend(job.table.args.iter().cloned());
    robustness_csv_rows(&args, out)
}

/// The sampled trials of a table: its last row, and its first row that does not stand again
/// (`false` in the header's `stands_again` column).
fn sample(header: &str, groups: &[Group]) -> Vec<(usize, usize)> {
    let stands_again = header
        .split(',')
        .position(|name| name == "stands_again")
        .expect("a per-trial CSV has a stands_again column");
    let last = groups.len() - 1;
    let mut picks = vec![(last, groups[last].rows.len() - 1)];
    let falls = groups.iter().enumerate().find_map(|(g, group)| {
        let r = group
            .rows
            .iter()
            .position(|row| row.split(',').nth(stands_again) == Some("false"))?;
        Some((g, r))
    });
    picks.extend(falls.filter(|&pick| pick != picks[0]));
    picks
}

/// The jobs that run a table's sampled rows again, or all of them; and its header and number
/// of groups.
fn jobs_of<'a>(table: &'a Table, dir: &Path, all: bool) -> (Vec<Job<'a>>, String, usize) {
    let (header, groups) = groups(&table.csv);
    let scenario = scenario_of(table, dir);
    let job = |group: &Group, first: usize, expected: Vec<String>| Job {
        table,
        scenario: scenario.clone(),
        drop: group.drop.clone(),
        controller: group.controller.clone(),
        first,
        expected,
    };
    let jobs = if all {
        groups
            .iter()
            .map(|group| job(group, group.first, group.rows.clone()))
            .collect()
    } else {
        sample(&header, &groups)
            .into_iter()
            .map(|(g, r)| {
                job(
                    &groups[g],
                    groups[g].first + r,
                    vec![groups[g].rows[r].clone()],
                )
            })
            .collect()
    };
    (jobs, header, groups.len())
}

/// The job's rows: kept from an earlier full run if `resume` and complete, else computed.
fn rows_of(job: &Job, dir: &Path, resume: bool) -> Vec<String> {
    let stem = Path::new(&job.table.csv)
        .file_stem()
        .unwrap()
        .to_string_lossy();
    let out = dir.join(format!(
        "{stem}_drop-{}_{}_trials-{}-{}.csv",
        job.drop,
        job.controller,
        job.first,
        job.first + job.expected.len()
    ));
    let kept = std::fs::read_to_string(&out).ok().filter(|_| resume);
    let rows: Vec<String> = match kept {
        Some(text) if text.lines().count() == job.expected.len() + 1 => {
            text.lines().skip(1).map(str::to_owned).collect()
        }
        _ => run(job, &out),
    };
    assert_eq!(rows.len(), job.expected.len(), "{}", out.display());
    rows
}

/// Every job's rows, in the jobs' order, computed on all cores.
fn run_all(jobs: &[Job], dir: &Path, resume: bool) -> Vec<Vec<String>> {
    let queue = Mutex::new((0..jobs.len()).collect::<Vec<_>>());
    let rows = Mutex::new(BTreeMap::new());
    let workers = std::thread::available_parallelism().map_or(2, |n| n.get());
    std::thread::scope(|scope| {
        for _ in 0..workers {
            scope.spawn(|| loop {
                let Some(i) = queue.lock().unwrap().pop() else {
                    break;
                };
                let job_rows = rows_of(&jobs[i], dir, resume);
                rows.lock().unwrap().insert(i, job_rows);
            });
        }
    });
    rows.into_inner().unwrap().into_values().collect()
}

#[test]
fn published_robustness_tables_are_what_the_code_computes() {
    let all = std::env::var("SAFFRON_TABLE_ROWS").is_ok_and(|v| v == "all");
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("published_tables");
    std::fs::create_dir_all(&dir).unwrap();
    let only = std::env::var("SAFFRON_TABLES").unwrap_or_default();
    let tables: Vec<Table> = tables()
        .into_iter()
        .filter(|t| t.csv.contains(&only))
        .collect();
    assert!(!tables.is_empty(), "no table's CSV path contains {only:?}");
    let mut jobs = Vec::new();
    let mut layouts = Vec::new();
    for table in &tables {
        let (table_jobs, header, groups) = jobs_of(table, &dir, all);
        jobs.extend(table_jobs);
        layouts.push((header, groups));
    }
    let rows = run_all(&jobs, &dir, all);

    let mut moved = Vec::new();
    for (job, got) in jobs.iter().zip(&rows) {
        for (want, got) in job.expected.iter().zip(got) {
            if want != got {
                let csv = &job.table.csv;
                moved.push(format!(
                    "{csv}: published {want}\n{:w$}  now {got}",
                    "",
                    w = csv.len() - 3
                ));
            }
        }
    }
    if all {
        let mut groups = rows.iter();
        for (table, (header, count)) in tables.iter().zip(&layouts) {
            let mut text = format!("{header}\n");
            for row in groups.by_ref().take(*count).flatten() {
                text.push_str(row);
                text.push('\n');
            }
            let name = Path::new(&table.csv).file_name().unwrap();
            std::fs::write(dir.join(name), text).unwrap();
        }
    }
    assert!(
        moved.is_empty(),
        "{} published rows moved (measure the tables again, see docs/robustness-tables.toml):\n{}",
        moved.len(),
        moved.join("\n")
    );
}

/// A per-trial CSV published without its command in the manifest would escape the check.
#[test]
fn every_published_robustness_csv_is_in_the_manifest() {
    let listed: Vec<String> = tables().into_iter().map(|t| t.csv).collect();
    let docs = std::fs::read_dir(repo("docs")).unwrap();
    for entry in docs {
        let name = entry.unwrap().file_name().to_string_lossy().into_owned();
        if name.starts_with("robustness-") && name.ends_with(".csv") {
            let csv = format!("docs/{name}");
            assert!(
                listed.contains(&csv),
                "{csv} is not in docs/robustness-tables.toml"
            );
        }
    }
}
