//! `lagoon`: the command-line front end of the testbed.

mod cli;

use clap::{Parser, Subcommand};

/// Lagoon: a physics-based 3D testbed of the subCULTron marine robot swarm.
#[derive(Parser)]
#[command(name = "lagoon", version, about)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Headless physics run of a scenario: prints a summary, writes a trajectory CSV.
    Run(cli::run::RunArgs),
    /// Benchmarks; with --json the last line printed is a JSON object.
    Bench(cli::bench::BenchArgs),
    #[command(flatten)]
    Planner(cli::planner::PlannerCommand),
}

fn main() -> anyhow::Result<()> {
    match Cli::parse().command {
        Command::Run(args) => cli::run::run(&args),
        Command::Bench(args) => cli::bench::run(&args),
        Command::Planner(command) => cli::planner::run(command),
    }
}
