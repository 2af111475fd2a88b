//! `lagoon bench <target>`: benchmarks; with `--json` the last line printed is JSON.

use anyhow::Context;
use clap::{Args, ValueEnum};
use std::time::Instant;

use lagoon::closed_loop::{DockingLoop, LoopParams, load_detector};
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
    /// `dock` only: the docking scenario to time (default: the built-in default scenario).
    #[arg(long, value_name = "FILE")]
    scenario: Option<std::path::PathBuf>,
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
    /// One closed-loop docking trial: the default docking scenario (or `--scenario`),
    /// rendered, detector on.
    Dock,
    /// Missions on the testbed: physics fidelity in the bay (24 aMussels), pixel fidelity in
    /// the pool, and the memory of a long physics mission against a short one.
    Mission,
}

pub fn run(args: &BenchArgs) -> anyhow::Result<()> {
    anyhow::ensure!(
        args.scenario.is_none() || matches!(args.target, Target::Dock),
        "--scenario applies to `lagoon bench dock` only"
    );
    match args.target {
        Target::Physics => physics(args.json),
        Target::Vessels => super::vessels::bench(args.json),
        Target::Render => super::camera::bench(args.json),
        Target::Planner => super::planner::bench(args.json),
        Target::Dock => dock(args.scenario.as_deref(), args.json),
        Target::Mission => mission(args.json),
    }
}

/// The README's main job without its outputs: render → vision → control → physics, up to
/// the capture (no settling), with the scenario's camera conditions and vision latencies.
/// Besides the real-time factor, `loop_efficiency`: the wall time to render the loop's
/// frames alone (re-rendered afterwards, nothing else running) ÷ the loop's wall time (1 =
/// vision, control and physics entirely hidden behind rendering).
fn dock(path: Option<&std::path::Path>, json: bool) -> anyhow::Result<()> {
    let (scenario, origin, base_dir) =
        Scenario::load_or_embedded(path, DEFAULT_DOCK_SCENARIO, DEFAULT_DOCK_SCENARIO_ORIGIN)?;
    scenario.check_renderable(&origin)?;
    let mut sim = scenario.build(&base_dir, &origin)?;
    let mut renderer = Renderer::new(KinectModel::default())?;
    let mut detector = load_detector()?;
    let params = LoopParams {
        settle_s: 0.0,
        ..LoopParams::for_scenario(&scenario).context("the docking scenario has an aPad")?
    };
    let adapter = renderer.adapter_label();
    let wall = Instant::now();
    let mut run = DockingLoop::new(
        &mut sim,
        &mut renderer,
        Some(&mut detector),
        &params,
        f64::from(scenario.duration_s),
    )?;
    let mut views = Vec::new();
    while let Some(out) = run.tick(&mut sim)? {
        views.extend(out.snapshot.zip(out.frame.map(|f| f.sensor)));
    }
    let wall_s = wall.elapsed().as_secs_f64();
    let outcome = run.finish();
    let alone = Instant::now();
    for (i, (snapshot, sensor)) in views.iter().enumerate() {
        renderer.render(snapshot, *sensor, params.noise_seed ^ i as u64, false)?;
    }
    let render_s = alone.elapsed().as_secs_f64();
    let simulated_s = outcome.samples.last().map_or(0.0, |s| s.time_s);
    let rtf = simulated_s / wall_s.max(1e-9);
    let efficiency = render_s / wall_s.max(1e-9);
    let peak_mb = peak_resident_mb();
    println!(
        "docking trial ({origin}, {adapter}, detector latency {} s, thresholder latency {} s): {} frames, {simulated_s:.1} s simulated in {wall_s:.1} s wall: {rtf:.2}× real time, docked: {}; its frames alone render in {render_s:.1} s (loop_efficiency {efficiency:.2}); peak resident {peak_mb:.0} MB",
        params.vision.detector_latency_s,
        params.vision.thresholder_latency_s,
        outcome.frames,
        outcome.success
    );
    if json {
        println!(
            "{}",
            serde_json::json!({
                "rtf_dock": rtf,
                "loop_efficiency": efficiency,
                "docked": outcome.success,
                "simulated_s": simulated_s,
                "wall_s": wall_s,
                "render_wall_s": render_s,
                "frames": outcome.frames,
                "detector_latency_s": params.vision.detector_latency_s,
                "thresholder_latency_s": params.vision.thresholder_latency_s,
                "peak_resident_mb": peak_mb,
            })
        );
    }
    Ok(())
}

/// One `lagoon mission ... --json` in a child process (so that its peak memory is its own);
/// its report.
fn mission_child(args: &[&str]) -> anyhow::Result<serde_json::Value> {
    let exe = std::env::current_exe().context("finding the lagoon binary")?;
    let out = std::env::temp_dir().join(format!("lagoon-bench-mission-{}", std::process::id()));
    let output = std::process::Command::new(exe)
        .arg("mission")
        .args(args)
        .arg("--out")
        .arg(&out)
        .arg("--json")
        .output()
        .context("running lagoon mission")?;
    let _ = std::fs::remove_dir_all(&out);
    anyhow::ensure!(
        output.status.success(),
        "lagoon mission {}: {}",
        args.join(" "),
        String::from_utf8_lossy(&output.stderr).trim()
    );
    let text = String::from_utf8_lossy(&output.stdout);
    let last = text
        .lines()
        .last()
        .context("lagoon mission printed nothing")?;
    Ok(serde_json::from_str(last)?)
}

/// `rtf_mission_physics`: the bay mission (1 aPad, 24 aMussels, θ = 30, 2400 s, Greedy) at
/// physics fidelity, simulated seconds per CPU second of its process (it runs on one
/// thread); `rtf_mission_pixels`: the pool mission's first 600 s at pixel fidelity,
/// simulated per wall second on this machine; `mission_memory_ratio`: peak resident memory
/// of a 7000 s pool mission at physics fidelity ÷ that of a 700 s one.
fn mission(json: bool) -> anyhow::Result<()> {
    let home = lagoon_camera::home::Home::locate()?;
    let (bay, pool) = (
        home.join("assets/scenarios/vil-bay.ron"),
        home.join("assets/scenarios/vil-pool.ron"),
    );
    let (bay, pool) = (bay.to_string_lossy(), pool.to_string_lossy());
    let common = ["--seed", "0", "--fidelity"];
    let physics = mission_child(
        &[
            &["--scenario", &bay, "--method", "greedy"][..],
            &common,
            &["physics"],
        ]
        .concat(),
    )?;
    let num = |v: &serde_json::Value, k: &str| v[k].as_f64().unwrap_or(f64::NAN);
    let rtf_physics = num(&physics, "sim_s") / num(&physics, "cpu_s");
    let short = mission_child(
        &[
            &[
                "--scenario",
                &pool,
                "--method",
                "cautious",
                "--mission-s",
                "700",
            ][..],
            &common,
            &["physics"],
        ]
        .concat(),
    )?;
    let long = mission_child(
        &[
            &[
                "--scenario",
                &pool,
                "--method",
                "cautious",
                "--mission-s",
                "7000",
            ][..],
            &common,
            &["physics"],
        ]
        .concat(),
    )?;
    let ratio = num(&long, "peak_resident_mb") / num(&short, "peak_resident_mb");
    let pixels = mission_child(
        &[
            &[
                "--scenario",
                &pool,
                "--method",
                "cautious",
                "--mission-s",
                "600",
            ][..],
            &common,
            &["pixels"],
        ]
        .concat(),
    )?;
    let rtf_pixels = num(&pixels, "sim_s") / num(&pixels, "wall_s");
    println!(
        "physics, bay (24 aMussels, 2400 s): {:.0} s simulated in {:.1} s CPU ({rtf_physics:.0}× real time), {} dockings; \
         pixels, pool (600 s): {:.1} s wall ({rtf_pixels:.2}×), {} dockings; \
         peak resident {:.1} MB at 7000 s vs {:.1} MB at 700 s ({ratio:.2}×)",
        num(&physics, "sim_s"),
        num(&physics, "cpu_s"),
        physics["captures"],
        num(&pixels, "wall_s"),
        pixels["captures"],
        num(&long, "peak_resident_mb"),
        num(&short, "peak_resident_mb"),
    );
    if json {
        println!(
            "{}",
            serde_json::json!({
                "rtf_mission_physics": rtf_physics,
                "rtf_mission_physics_wall": num(&physics, "sim_s") / num(&physics, "wall_s"),
                "rtf_mission_pixels": rtf_pixels,
                "mission_memory_ratio": ratio,
                "peak_resident_mb_700_s": num(&short, "peak_resident_mb"),
                "peak_resident_mb_7000_s": num(&long, "peak_resident_mb"),
                "peak_resident_mb_pixels": num(&pixels, "peak_resident_mb"),
                "physics": physics,
                "pixels": pixels,
            })
        );
    }
    Ok(())
}

/// Peak resident memory of this process so far (MB), from `/proc/self/status` (`VmHWM`);
/// 0 where it cannot be read.
pub fn peak_resident_mb() -> f64 {
    std::fs::read_to_string("/proc/self/status")
        .ok()
        .and_then(|s| {
            s.lines()
                .find_map(|l| l.strip_prefix("VmHWM:"))
                .and_then(|v| v.trim().trim_end_matches("kB").trim().parse::<f64>().ok())
        })
        .map_or(0.0, |kb| kb / 1000.0)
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
