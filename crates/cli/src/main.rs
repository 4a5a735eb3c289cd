//! `saffron`: the command-line front of the Saffron framework.
//!
//! Every failure caused by input (a bad file, a bad vector) prints one line on stderr and exits
//! with code 2, with nothing on stdout.

mod bench;
mod input;
mod inspect;

use clap::{Parser, Subcommand};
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
}

fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) if e.use_stderr() => {
            let message = e.to_string();
            let first = message.lines().next().unwrap_or("invalid arguments");
            eprintln!("saffron: {}", first.trim_start_matches("error: "));
            return ExitCode::from(2);
        }
        Err(e) => {
            // --help and --version.
            let _ = e.print();
            return ExitCode::SUCCESS;
        }
    };
    let result = match cli.command {
        Command::Inspect(args) => inspect::run(&args),
        Command::Bench(args) => bench::run(&args),
    };
    match result {
        Ok(output) => {
            println!("{output}");
            ExitCode::SUCCESS
        }
        Err(message) => {
            eprintln!("saffron: {message}");
            ExitCode::from(2)
        }
    }
}
