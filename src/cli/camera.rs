//! Camera commands: `lagoon dataset` and `lagoon bench render`.

use clap::Subcommand;

#[derive(Subcommand)]
pub enum CameraCommand {}

pub fn run(command: CameraCommand) -> anyhow::Result<()> {
    match command {}
}

/// `lagoon bench render`: prints the renderer figures; with `json` the last line is JSON.
pub fn bench(_json: bool) -> anyhow::Result<()> {
    anyhow::bail!("the render benchmark is not built yet")
}
