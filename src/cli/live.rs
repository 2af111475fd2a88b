//! `--live [ADDR]` and `--live-wait`, shared by the commands that write a Foxglove log.

use clap::Args;
use lagoon::foxglove_log::Live;

#[derive(Args)]
pub struct LiveArgs {
    /// Serve the run live over the Foxglove WebSocket protocol while it runs, on ADDR
    /// (HOST:PORT; port 0 takes a free one), 127.0.0.1:8765 when given bare. The run itself
    /// is the same with and without clients (see README "Foxglove").
    #[arg(long, num_args = 0..=1, default_missing_value = "", value_name = "ADDR")]
    live: Option<String>,
    /// With --live: wait before the run starts until a client has subscribed to a topic.
    #[arg(long)]
    live_wait: bool,
}

impl LiveArgs {
    /// The live server's settings, when `--live` was given; the flags checked.
    pub fn live(&self) -> anyhow::Result<Option<Live>> {
        match &self.live {
            Some(addr) => Ok(Some(
                Live::parse(addr, self.live_wait).map_err(anyhow::Error::msg)?,
            )),
            None => {
                anyhow::ensure!(!self.live_wait, "--live-wait needs --live");
                Ok(None)
            }
        }
    }
}
