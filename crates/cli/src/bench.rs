//! `saffron bench`: median time per call of each multibody algorithm over random states.
//!
//! Each algorithm runs over all states once to warm up, then `rounds` times; a round's time
//! divided by the number of states is one sample, and the median sample is reported.

use crate::input::{load_model, LoadArgs};
use clap::Args;
use rand::rngs::StdRng;
use rand::SeedableRng;
use saffron_multibody::{self as mb, Data, Model, RandomState as State};
use serde_json::{json, Map};
use std::hint::black_box;
use std::path::PathBuf;
use std::time::Instant;

#[derive(Args)]
pub struct BenchArgs {
    /// The robot's URDF file, or a whole-body scenario (.toml) whose controller cycle is timed
    /// over the states of the scenario.
    model: PathBuf,
    /// How the root link is attached (see `saffron inspect --help`).
    #[arg(long, default_value = "fixed")]
    root: String,
    /// Number of random states (at least 1000).
    #[arg(long, default_value_t = 1000)]
    states: usize,
    /// Number of timed rounds over all states (default 21 for a URDF, 3 for a scenario).
    #[arg(long)]
    rounds: Option<usize>,
    #[command(flatten)]
    load: LoadArgs,
    /// Print JSON (otherwise a table).
    #[arg(long)]
    json: bool,
    /// Scenario benchmarks: the Pinocchio reference benchmark binary
    /// (tools/pinocchio-bench/build/bench) to time `computeAllTerms` on the same URDF.
    #[arg(long)]
    pinocchio: Option<PathBuf>,
}

type Algorithm = fn(&Model, &mut Data, &State);

/// Bounded work: most random states, most rounds, and most calls of one algorithm
/// (states × rounds) a benchmark may ask for.
const MAX_STATES: usize = 100_000;
const MAX_ROUNDS: usize = 10_000;
const MAX_CALLS: usize = 100_000_000;
/// Most rounds of a scenario benchmark (each replays the whole scenario's states).
const MAX_SCENARIO_ROUNDS: usize = 1_000;

/// The timed algorithms, by the names `saffron bench` reports.
const ALGORITHMS: [(&str, Algorithm); 9] = [
    ("fk", |m, d, s| {
        mb::forward_kinematics(m, d, s.q.as_slice(), s.v.as_slice(), s.a.as_slice())
    }),
    ("crba", |m, d, s| {
        mb::crba(m, d, s.q.as_slice());
    }),
    ("rnea", |m, d, s| {
        mb::rnea(m, d, s.q.as_slice(), s.v.as_slice(), s.a.as_slice());
    }),
    ("nle", |m, d, s| {
        mb::nonlinear_effects(m, d, s.q.as_slice(), s.v.as_slice());
    }),
    ("aba", |m, d, s| {
        mb::aba(m, d, s.q.as_slice(), s.v.as_slice(), s.tau.as_slice());
    }),
    ("jacobians", |m, d, s| {
        mb::compute_joint_jacobians(m, d, s.q.as_slice())
    }),
    ("com_jacobian", |m, d, s| {
        mb::com_jacobian(m, d, s.q.as_slice());
    }),
    ("centroidal", |m, d, s| {
        mb::centroidal_momentum_matrix(m, d, s.q.as_slice());
    }),
    ("crba_cholesky", |m, d, s| {
        mb::crba(m, d, s.q.as_slice());
        mb::cholesky::decompose(m, d);
    }),
];

fn median(mut samples: Vec<f64>) -> f64 {
    samples.sort_by(f64::total_cmp);
    samples[samples.len() / 2]
}

fn time_per_call(
    model: &Model,
    data: &mut Data,
    states: &[State],
    rounds: usize,
    f: Algorithm,
) -> f64 {
    let round = |data: &mut Data| {
        let start = Instant::now();
        for s in states {
            f(model, black_box(&mut *data), black_box(s));
        }
        start.elapsed().as_nanos() as f64 / states.len() as f64
    };
    round(data);
    median((0..rounds).map(|_| round(data)).collect())
}

pub fn run(args: &BenchArgs) -> Result<String, String> {
    if args.model.extension().is_some_and(|e| e == "toml") {
        let rounds = args.rounds.unwrap_or(3);
        if !(1..=MAX_SCENARIO_ROUNDS).contains(&rounds) {
            return Err(format!(
                "--rounds {rounds}: between 1 and {MAX_SCENARIO_ROUNDS} for a scenario"
            ));
        }
        return crate::bench_controller::run(
            &args.model,
            rounds,
            args.pinocchio.as_deref(),
            args.json,
        );
    }
    if !(1000..=MAX_STATES).contains(&args.states) {
        return Err(format!(
            "--states {}: between 1000 and {MAX_STATES}",
            args.states
        ));
    }
    let rounds = args.rounds.unwrap_or(21);
    if !(1..=MAX_ROUNDS).contains(&rounds) {
        return Err(format!("--rounds {rounds}: between 1 and {MAX_ROUNDS}"));
    }
    if args.states.saturating_mul(rounds) > MAX_CALLS {
        return Err(format!(
            "--states × --rounds: at most {MAX_CALLS} calls of each algorithm"
        ));
    }
    let model = load_model(&args.model, &args.root, &args.load)?;
    let mut rng = StdRng::seed_from_u64(2026);
    let states: Vec<State> = (0..args.states)
        .map(|_| State::new(&model, &mut rng))
        .collect();
    let mut data = Data::new(&model);
    let mut medians = Map::new();
    for (name, f) in ALGORITHMS {
        let ns = time_per_call(&model, &mut data, &states, rounds, f);
        medians.insert(name.to_string(), json!((ns * 10.0).round() / 10.0));
    }
    if args.json {
        let out = json!({
            "robot": model.name, "urdf": args.model.display().to_string(), "root": args.root,
            "nq": model.nq(), "nv": model.nv(), "states": args.states, "rounds": rounds,
            "median_ns": medians,
        });
        return serde_json::to_string_pretty(&out).map_err(|e| e.to_string());
    }
    let mut text = format!(
        "{} (nq = {}, nv = {}), median ns per call over {} states\n",
        model.name,
        model.nq(),
        model.nv(),
        args.states
    );
    for (name, ns) in &medians {
        text += &format!("{name:<14} {ns:>10}\n");
    }
    Ok(text.trim_end().to_string())
}
