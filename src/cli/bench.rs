//! `lagoon bench <target>`: benchmarks; with `--json` the last line printed is JSON.

use clap::{Args, ValueEnum};
use lagoon::physics_bench;

#[derive(Args)]
pub struct BenchArgs {
    /// What to benchmark.
    target: Target,
    /// Print the figures as one JSON object on the last line.
    #[arg(long)]
    json: bool,
}

#[derive(Clone, Copy, ValueEnum)]
enum Target {
    /// The rapier water world: swarm scene with and without waves.
    Physics,
    /// The vessels: thrusters, controllers and buoyancy engines in the swarm scene.
    Vessels,
    /// The off-screen Kinect renderer and the dataset writer.
    Render,
    /// The planner stack and the discrete-event missions.
    Planner,
}

pub fn run(args: &BenchArgs) -> anyhow::Result<()> {
    match args.target {
        Target::Physics => physics(args.json),
        Target::Vessels => super::vessels::bench(args.json),
        Target::Render => super::camera::bench(args.json),
        Target::Planner => super::planner::bench(args.json),
    }
}

/// Simulated seconds measured per scene, after a settling warm-up.
const MEASURED_STEPS: u64 = 3000;
const WARMUP_STEPS: u64 = 500;

fn physics(json: bool) -> anyhow::Result<()> {
    let mut waves = physics_bench::swarm_world(true, 1)?;
    let rtf_waves = physics_bench::real_time_factor(&mut waves, WARMUP_STEPS, MEASURED_STEPS);
    let mut calm = physics_bench::swarm_world(false, 1)?;
    let rtf_calm = physics_bench::real_time_factor(&mut calm, WARMUP_STEPS, MEASURED_STEPS);
    let bodies = physics_bench::HULLS + physics_bench::FLOATS;
    println!(
        "swarm scene: {bodies} bodies, dt {} s, {} measured steps after {} warm-up steps, one thread",
        physics_bench::DT_S,
        MEASURED_STEPS,
        WARMUP_STEPS
    );
    for (name, rtf, world) in [
        (
            "irregular sea (32 components), current, wind",
            rtf_waves,
            &waves,
        ),
        ("flat water, current, wind", rtf_calm, &calm),
    ] {
        println!(
            "  {name:<46} {:>5.0}× real time (wall), {:>5.0}× per CPU second; {} bodies asleep",
            rtf.wall,
            rtf.thread_cpu,
            physics_bench::sleeping_bodies(world)
        );
    }
    if json {
        println!(
            "{}",
            serde_json::json!({
                "rtf_swarm_waves": rtf_waves.wall,
                "rtf_swarm_calm": rtf_calm.wall,
                "rtf_swarm_waves_thread_cpu": rtf_waves.thread_cpu,
                "rtf_swarm_calm_thread_cpu": rtf_calm.thread_cpu,
                "bodies": bodies,
                "dt_s": physics_bench::DT_S,
            })
        );
    }
    Ok(())
}
