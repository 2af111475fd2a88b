//! `lagoon run`: headless physics run of a scenario.

use std::path::PathBuf;

use anyhow::Context;
use clap::Args;
use lagoon::output::prepare_dir;
use lagoon::physics_run;
use lagoon::scenario::{DEFAULT_SCENARIO, DEFAULT_SCENARIO_ORIGIN, Scenario};

#[derive(Args)]
pub struct RunArgs {
    /// Scenario file (RON); the embedded default scenario when omitted.
    #[arg(long)]
    scenario: Option<PathBuf>,
    /// Override the scenario's seed.
    #[arg(long)]
    seed: Option<u64>,
    /// Override the scenario's duration (simulated seconds).
    #[arg(long)]
    seconds: Option<f32>,
    /// Output directory.
    #[arg(long, default_value = "out/run")]
    out: PathBuf,
}

pub fn run(args: &RunArgs) -> anyhow::Result<()> {
    let (mut scenario, origin, base_dir) = Scenario::load_or_embedded(
        args.scenario.as_deref(),
        DEFAULT_SCENARIO,
        DEFAULT_SCENARIO_ORIGIN,
    )?;
    if let Some(seed) = args.seed {
        scenario.seed = seed;
    }
    if let Some(seconds) = args.seconds {
        anyhow::ensure!(
            seconds.is_finite() && seconds > 0.0 && seconds <= 1.0e7,
            "--seconds: expected a duration in (0, 1e7] s, got {seconds}"
        );
        scenario.duration_s = seconds;
    }
    scenario.validate()?;
    prepare_dir(&args.out)?;
    let mut sim = scenario.build(&base_dir, &origin)?;
    sim.hold_station()?;
    let interrupt = super::interrupt::flag()?;
    let trajectory = args.out.join("trajectory.csv");
    println!(
        "lagoon run: scenario `{}` ({origin}), seed {}, {} s at dt {} s; {} aPads holding station, {} aMussels, {} objects",
        scenario.name,
        scenario.seed,
        scenario.duration_s,
        scenario.dt_s,
        scenario.apads.len(),
        scenario.amussels.len(),
        scenario.objects.len()
    );
    let summary = physics_run::run(
        &mut sim,
        scenario.duration_s,
        scenario.log_rate_hz,
        &trajectory,
        &interrupt,
    )
    .with_context(|| format!("running {origin}"))?;
    if summary.interrupted {
        return Err(super::exit::interrupted(format!(
            "at t = {:.2} s; nothing was written",
            summary.simulated_s
        )));
    }
    println!(
        "simulated {:.1} s in {} steps, {:.2} s wall ({:.0}× real time)",
        summary.simulated_s,
        summary.steps,
        summary.wall_s,
        summary.simulated_s / summary.wall_s.max(1e-9)
    );
    println!(
        "{:<12} {:>28} {:>9} {:>17} {:>9} {:>10}",
        "object", "final x, y, z (m)", "drift m", "z range (m)", "tilt°", "submerged"
    );
    for o in &summary.objects {
        let [x, y, z] = o.final_position_m;
        println!(
            "{:<12} {:>9.2} {:>9.2} {:>8.3} {:>9.2} {:>8.3} {:>8.3} {:>9.1} {:>10.3}",
            o.name,
            x,
            y,
            z,
            o.drift_m,
            o.z_range_m[0],
            o.z_range_m[1],
            o.max_tilt_deg,
            o.submerged_fraction
        );
    }
    println!("trajectory: {}", trajectory.display());
    Ok(())
}
