//! `saffron`: the command-line front of the Saffron framework.
//!
//! Every failure caused by input (a bad file, a bad vector) prints one line on stderr and exits
//! with code 2, with nothing on stdout.

mod bench;
mod bench_controller;
mod input;
mod inspect;
mod interrupt;
mod output;
mod plot;
mod replay;
mod robustness;
mod run;

use clap::{Parser, Subcommand};
use std::io::Write as _;
use std::process::ExitCode;

#[derive(Parser)]
#[command(
    name = "saffron",
    version,
    about = "Floating-base robot dynamics, control and simulation"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Load a URDF and print its dynamics at one state as JSON.
    Inspect(inspect::InspectArgs),
    /// Time the multibody algorithms over random states of a URDF robot.
    Bench(bench::BenchArgs),
    /// Run a scenario file: simulate, write CSV and an SVG plot.
    Run(run::RunArgs),
    /// Write the 3D replay (one self-contained HTML file) of a recording.
    Replay(replay::ReplayArgs),
    /// Contact-robustness benchmark: drop heights × perturbations × controllers, stand-again shares.
    Robustness(robustness::RobustnessArgs),
}

/// How a command failed: bad input (exit code 2), a failure while running (exit code 1), or
/// SIGINT/SIGTERM (exit code 130, the outputs completed up to where the run stopped).
pub enum CliError {
    Input(String),
    Failed(String),
    Interrupted(String),
}

impl CliError {
    /// A scenario that cannot be run as it is written (bad input): its name, then why.
    pub fn scenario(name: &str, why: impl std::fmt::Display) -> Self {
        CliError::Input(format!("{name}: {why}"))
    }

    /// The one line printed on stderr.
    fn message(&self) -> &str {
        match self {
            CliError::Input(m) | CliError::Failed(m) | CliError::Interrupted(m) => m,
        }
    }

    /// The process's exit code for this failure.
    fn exit_code(&self) -> ExitCode {
        ExitCode::from(match self {
            CliError::Input(_) => 2,
            CliError::Failed(_) => 1,
            CliError::Interrupted(_) => 130,
        })
    }
}

impl From<String> for CliError {
    fn from(message: String) -> Self {
        CliError::Input(message)
    }
}

/// Panics are bugs: one line naming them. The XML layer under urdf-rs can panic on malformed
/// input; those panics come back as parse errors, so the hook stays silent for them.
fn install_panic_hook() {
    std::panic::set_hook(Box::new(|info| {
        if !saffron_multibody::urdf::is_parsing_urdf() {
            eprintln!("saffron: internal error (please report): {info}");
        }
    }));
}

/// Prints the failure's line on stderr and gives its exit code.
fn report(e: &CliError) -> ExitCode {
    eprintln!("saffron: {}", e.message());
    e.exit_code()
}

fn main() -> ExitCode {
    install_panic_hook();
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) if e.use_stderr() => {
            let message = e.to_string();
            let first = message.lines().next().unwrap_or("invalid arguments");
            return report(&CliError::Input(first.trim_start_matches("error: ").into()));
        }
        Err(e) => {
            // --help and --version.
            let _ = e.print();
            return ExitCode::SUCCESS;
        }
    };
    let result = match cli.command {
        Command::Inspect(args) => inspect::run(&args).map_err(CliError::from),
        Command::Bench(args) => bench::run(&args).map_err(CliError::from),
        Command::Run(args) => interrupt::Interrupt::install()
            .map_err(CliError::Failed)
            .and_then(|i| run::run(&args, &i)),
        Command::Replay(args) => replay::run(&args).map_err(CliError::from),
        Command::Robustness(args) => interrupt::Interrupt::install()
            .map_err(CliError::Failed)
            .and_then(|i| robustness::run(&args, &i)),
    };
    match result {
        Ok(output) => {
            // A reader that stops early (`| head`) is not an error of the command.
            let _ = writeln!(std::io::stdout(), "{output}");
            ExitCode::SUCCESS
        }
        Err(e) => report(&e),
    }
}
