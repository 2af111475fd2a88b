//! `lagoon merge dataset|campaign|benchmark`: the output directories of a long job's
//! `--shard i/N` runs joined into the outputs one run would give, with a
//! `merge-manifest.json` naming the shards. Shards of another seed, scenario contents or
//! `lagoon` version are refused before anything is written.

use std::path::PathBuf;

use clap::{Args, Subcommand};

#[derive(Subcommand)]
pub enum MergeCommand {
    /// Joins the directories of a `lagoon dataset --shard i/N` run's shards into one
    /// dataset (the same files as one run's; `data.yaml` names the new directory).
    Dataset(MergeArgs),
    /// Joins the directories of a docking campaign's shards into one campaign.json (the
    /// same as one run of the whole campaign).
    Campaign(MergeArgs),
    /// Joins the directories of a `lagoon benchmark-planners --shard i/N` run's shards into
    /// the tables and plots one run over every seed writes.
    Benchmark(MergeArgs),
}

#[derive(Args)]
pub struct MergeArgs {
    /// The shards' output directories.
    #[arg(required = true)]
    dirs: Vec<PathBuf>,
    /// Output directory.
    #[arg(long)]
    out: PathBuf,
    /// Print the merged summary as one JSON object on the last line.
    #[arg(long)]
    json: bool,
}

pub fn run(command: MergeCommand) -> anyhow::Result<()> {
    match command {
        MergeCommand::Dataset(a) => super::camera::merge(&a.dirs, &a.out, a.json),
        MergeCommand::Campaign(a) => super::dock_campaign::merge(&a.dirs, &a.out, a.json),
        MergeCommand::Benchmark(a) => super::planner::merge(&a.dirs, &a.out, a.json),
    }
}
