//! Planner commands: `lagoon mission`, `lagoon benchmark-planners` and `lagoon bench planner`.

use clap::Subcommand;

#[derive(Subcommand)]
pub enum PlannerCommand {}

pub fn run(command: PlannerCommand) -> anyhow::Result<()> {
    match command {}
}

/// `lagoon bench planner`: prints the planner figures; with `json` the last line is JSON.
pub fn bench(_json: bool) -> anyhow::Result<()> {
    anyhow::bail!("the planner benchmark is not built yet")
}
