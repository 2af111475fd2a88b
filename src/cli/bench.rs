//! `lagoon bench <target>`: benchmarks; with `--json` the last line printed is JSON.

use anyhow::Context;
use clap::{Args, ValueEnum};
use std::time::Instant;

use lagoon::closed_loop::{self, LoopIo, LoopParams, load_detector};
use lagoon::physics_bench;
use lagoon::scenario::{DEFAULT_DOCK_SCENARIO, DEFAULT_DOCK_SCENARIO_ORIGIN, Scenario};
use lagoon_camera::render::{KinectModel, Renderer};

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
    /// One closed-loop docking trial: the default docking scenario, rendered, detector on.
    Dock,
}

pub fn run(args: &BenchArgs) -> anyhow::Result<()> {
    match args.target {
        Target::Physics => physics(args.json),
        Target::Vessels => super::vessels::bench(args.json),
        Target::Render => super::camera::bench(args.json),
        Target::Planner => super::planner::bench(args.json),
        Target::Dock => dock(args.json),
    }
}

/// The README's main job without its outputs: render → vision → control → physics.
fn dock(json: bool) -> anyhow::Result<()> {
    let (scenario, origin, base_dir) =
        Scenario::load_or_embedded(None, DEFAULT_DOCK_SCENARIO, DEFAULT_DOCK_SCENARIO_ORIGIN)?;
    let mut sim = scenario.build(&base_dir, &origin)?;
    let mut renderer = Renderer::new(KinectModel::default())?;
    let mut detector = load_detector()?;
    // Up to the capture only, so that the figure stays the rate of the camera-driven part.
    let params = LoopParams {
        settle_s: 0.0,
        ..LoopParams::for_scenario(&scenario).context("the docking scenario has an aPad")?
    };
    let io = LoopIo {
        renderer: &mut renderer,
        detector: Some(&mut detector),
        observer: &mut (),
    };
    let wall = Instant::now();
    let outcome = closed_loop::dock(&mut sim, io, &params, f64::from(scenario.duration_s))?;
    let wall_s = wall.elapsed().as_secs_f64();
    let simulated_s = outcome.samples.last().map_or(0.0, |s| s.time_s);
    let rtf = simulated_s / wall_s.max(1e-9);
    println!(
        "docking trial ({origin}, {}): {} frames, {simulated_s:.1} s simulated in {wall_s:.1} s wall: {rtf:.2}× real time, docked: {}",
        renderer.adapter_label(),
        outcome.frames,
        outcome.success
    );
    if json {
        println!(
            "{}",
            serde_json::json!({
                "rtf_dock": rtf,
                "docked": outcome.success,
                "simulated_s": simulated_s,
                "wall_s": wall_s,
                "frames": outcome.frames,
            })
        );
    }
    Ok(())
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
