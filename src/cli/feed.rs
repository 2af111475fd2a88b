//! `lagoon amussel-feed`: the original system's simulated aMussels as UDP/JSON packets, for
//! real aPads (or any client) to plan around, dock and charge (see `lagoon_bridge::feed`).

use std::net::SocketAddr;
use std::path::PathBuf;

use anyhow::{Context, ensure};
use clap::Args;
use lagoon::scenario::Scenario;
use lagoon_bridge::feed::net::{NetParams, serve};
use lagoon_bridge::feed::{Feed, FeedParams};
use lagoon_engine::config::SeabedSpec;
use lagoon_planner::scenario::PlannerScenario;

use super::mission::is_world_scenario;

#[derive(Args)]
pub struct FeedArgs {
    /// Mission scenario: a `Scenario(...)` with a `mission` section (its flat seabed gives
    /// the aMussels' depth) or a bare `PlannerScenario(...)`. Its aMussels, area, batteries,
    /// drift, time scale θ and pool threshold are used.
    #[arg(long)]
    scenario: PathBuf,
    /// Seed: the same aMussels as `lagoon mission` on this seed.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Address the feed sends from and listens on for aPad statuses.
    #[arg(long, default_value = "127.0.0.1:47800")]
    bind: SocketAddr,
    /// Where the packets go; repeat for several aPads, or name a broadcast address. aPads
    /// that send a status are added. Loopback unless you name another address.
    #[arg(long = "to", default_value = "127.0.0.1:47801")]
    to: Vec<SocketAddr>,
    /// Simulated seconds between an aMussel's packets.
    #[arg(long, default_value_t = 1.0)]
    period_s: f64,
    /// Simulated seconds per wall-clock second.
    #[arg(long, default_value_t = 1.0)]
    realtime_factor: f64,
    /// Simulated time to run (s); until Ctrl-C when omitted.
    #[arg(long)]
    duration_s: Option<f64>,
    /// Id of the first aMussel (keep clear of real agents' ids).
    #[arg(long, default_value_t = 1)]
    first_id: u32,
    /// Depth of the aMussels at rest (m) when the scenario has no flat seabed.
    #[arg(long, default_value_t = 2.5)]
    depth_m: f64,
}

pub fn run(args: &FeedArgs) -> anyhow::Result<()> {
    let positive = |name: &str, v: f64| {
        ensure!(
            v.is_finite() && v > 0.0,
            "{name}: expected a positive number, got {v}"
        );
        Ok(())
    };
    positive("--period-s", args.period_s)?;
    positive("--realtime-factor", args.realtime_factor)?;
    positive("--depth-m", args.depth_m)?;
    if let Some(d) = args.duration_s {
        positive("--duration-s", d)?;
    }
    let origin = args.scenario.display().to_string();
    let text = std::fs::read_to_string(&args.scenario)
        .with_context(|| format!("{origin}: cannot read scenario"))?;
    let (planner, depth_m) = if is_world_scenario(&text) {
        let scenario = Scenario::from_ron_str(&text, &origin)?;
        let depth_m = match scenario.world.seabed {
            SeabedSpec::Flat { depth_m } => f64::from(depth_m),
            SeabedSpec::Bathymetry { .. } => args.depth_m,
        };
        let planner = scenario.mission.with_context(|| {
            format!("{origin}: the scenario has no `mission: PlannerScenario(...)` section")
        })?;
        (planner, depth_m)
    } else {
        (PlannerScenario::from_ron_str(&text, &origin)?, args.depth_m)
    };
    let params = FeedParams {
        first_id: args.first_id,
        depth_m,
    };
    let mut feed = Feed::new(&planner, args.seed, &params);
    let net = NetParams {
        bind: args.bind,
        peers: args.to.clone(),
        period_s: args.period_s,
        realtime_factor: args.realtime_factor,
        duration_s: args.duration_s,
    };
    let interrupt = super::interrupt::flag()?;
    let ids: Vec<u32> = feed.ids().collect();
    println!(
        "lagoon amussel-feed: `{}` ({origin}), seed {}, {} aMussels (ids {}..={}), θ = {}, \
         from {} to {:?}, every {} s at {}× real time",
        planner.name,
        args.seed,
        ids.len(),
        ids.first().copied().unwrap_or(0),
        ids.last().copied().unwrap_or(0),
        planner.mission.time_scale,
        net.bind,
        net.peers,
        net.period_s,
        net.realtime_factor,
    );
    let summary = serve(&mut feed, &net, &interrupt, |t, change| {
        println!("  {t:>9.1} s  {change}");
    })?;
    for (from, why) in &summary.rejected {
        eprintln!("rejected a datagram from {from}: {why}");
    }
    println!(
        "stopped at {:.1} s: {} packets sent, {} statuses received, {} rejected",
        summary.time_s,
        summary.packets_sent,
        summary.statuses_received,
        summary.rejected.len()
    );
    Ok(())
}
