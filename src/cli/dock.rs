//! `lagoon dock`: one headless closed-loop docking attempt.

use std::path::PathBuf;
use std::sync::atomic::Ordering;
use std::time::Instant;

use anyhow::Context;
use clap::Args;
use lagoon::closed_loop::{self, DockOutcome, Interruptible, LoopIo, LoopParams, load_detector};
use lagoon::dock_log::DockLog;
use lagoon::dock_log::report::DockReport;
use lagoon::dock_log::samples::write_samples;
use lagoon::output::{prepare_dir, require_space};
use lagoon::ros_dock::dock_over_ros;
use lagoon::scenario::{DEFAULT_DOCK_SCENARIO, DEFAULT_DOCK_SCENARIO_ORIGIN, Scenario};
use lagoon_bridge::ros1::{BridgeParams, Control, Ros1Bridge};
use lagoon_camera::render::{KinectModel, Renderer};
use lagoon_vessels::docking::ParameterSet;

#[derive(Args)]
pub struct DockArgs {
    /// Scenario file (RON); the embedded calm-water docking scenario when omitted.
    #[arg(long)]
    scenario: Option<PathBuf>,
    /// Override the scenario's seed.
    #[arg(long)]
    seed: Option<u64>,
    /// Which dock (0..3) to dock with; the scenario's `docking.dock` when omitted.
    #[arg(long)]
    dock: Option<usize>,
    /// Table 2.2's parameter set; the scenario's `docking_parameters` when omitted.
    #[arg(long, value_parser = clap::value_parser!(ParameterSet))]
    parameters: Option<ParameterSet>,
    /// Run the hue (or IR) thresholder alone, without the SSD detector (overrides the
    /// scenario's `docking.detector`).
    #[arg(long)]
    no_detector: bool,
    /// Publish the run live on a ROS 1 master: this URI, or ROS_MASTER_URI, or
    /// http://127.0.0.1:11311 when given bare (see README "ROS").
    #[arg(long, num_args = 0..=1, default_missing_value = "", value_name = "MASTER_URI")]
    ros: Option<String>,
    /// With --ros: who drives the aPad, `lagoon` (its docking controller) or `external` (a
    /// geometry_msgs/Twist on /apad/cmd_vel in the aPad's body frame).
    #[arg(long, default_value = "lagoon", value_parser = ["lagoon", "external"])]
    ros_control: String,
    /// With --ros-control external: wait for the controller's answer to every tick
    /// (deterministic for a seed when the controller is).
    #[arg(long)]
    lock_step: bool,
    /// With --ros, free running: simulated seconds per wall-clock second (default 1).
    #[arg(long)]
    realtime_factor: Option<f64>,
    /// With --ros: longest wait for the external controller (wall-clock s).
    #[arg(long, default_value_t = 10.0)]
    ros_timeout_s: f64,
    /// Override the scenario's length (simulated s).
    #[arg(long)]
    duration_s: Option<f32>,
    /// Also write the run as a ROS 2 bag (`dock_ros2/`: MCAP storage, CDR standard
    /// messages) for `ros2 bag`, `rosbags` and Foxglove.
    #[arg(long)]
    ros2_bag: bool,
    #[command(flatten)]
    live: super::live::LiveArgs,
    /// Output directory.
    #[arg(long, default_value = "out/dock")]
    out: PathBuf,
}

/// About what a docking run of at most `max_time_s` writes, with a margin of 1.5: the
/// contact sheet and plots (2.3 MB on the default scenario) and per simulated second the
/// log (63 kB/s in `dock.mcap` there; as much again in a ROS 2 bag).
fn expected_output_bytes(max_time_s: f64, ros2_bag: bool) -> u64 {
    let log_per_s = if ros2_bag { 126e3 } else { 63e3 };
    (1.5 * (2.3e6 + log_per_s * max_time_s.max(0.0))) as u64
}

pub fn run(args: &DockArgs) -> anyhow::Result<()> {
    let (scenario, origin, base_dir) = scenario_of(args)?;
    let ros = ros_params(args)?;
    let live = args.live.live()?;
    let params = LoopParams::for_scenario(&scenario)
        .with_context(|| format!("{origin}: the scenario has no aPad"))?;
    let set = scenario.docking_parameters;
    let max_time_s = f64::from(scenario.duration_s);
    require_space(
        &args.out,
        expected_output_bytes(max_time_s, args.ros2_bag),
        "a docking run's outputs",
    )?;
    prepare_dir(&args.out)?;
    let mut sim = scenario.build(&base_dir, &origin)?;
    let mut renderer =
        Renderer::new(KinectModel::default()).context("starting the off-screen renderer")?;
    let mut detector = scenario.docking.detector.then(load_detector).transpose()?;
    println!(
        "lagoon dock: scenario `{}` ({origin}), seed {}, aPad {} dock {}, {} parameters, renderer {}",
        scenario.name,
        scenario.seed,
        params.apad_id,
        params.dock,
        set.name(),
        renderer.adapter_label()
    );
    let interrupt = super::interrupt::flag()?;
    let mut log = DockLog::create(&args.out, max_time_s, scenario.log_clock(), live.as_ref())?;
    if args.ros2_bag {
        log = log.with_ros2_bag(&args.out)?;
    }
    if let Some(server) = log.live()
        && !server.wait_for_client(&interrupt)
    {
        return Err(super::exit::interrupted("nothing was written"));
    }
    let wall = Instant::now();
    let io = LoopIo {
        renderer: &mut renderer,
        detector: detector.as_mut(),
        observer: &mut Interruptible {
            inner: &mut log,
            flag: &interrupt,
        },
    };
    let outcome = match &ros {
        Some((bridge_params, pace)) => {
            let mut bridge = Ros1Bridge::connect(bridge_params)?;
            println!(
                "ROS 1: node {} on {} ({:?})",
                bridge_params.node_name, bridge_params.master_uri, bridge_params.control
            );
            dock_over_ros(&mut sim, io, &params, max_time_s, &mut bridge, *pace)
        }
        None => closed_loop::dock(&mut sim, io, &params, max_time_s),
    };
    if interrupt.load(Ordering::Relaxed) {
        return Err(super::exit::interrupted("nothing was written"));
    }
    let outcome = outcome?;
    let wall_s = wall.elapsed().as_secs_f64();
    let outputs = log.finish(&outcome.samples)?;

    write_samples(&args.out.join("samples.csv"), &outcome.samples)?;
    DockReport::new(&scenario.name, scenario.seed, &outcome, wall_s)
        .write(&args.out.join("report.json"))?;
    print_summary(&outcome, wall_s);
    println!("outputs:");
    for path in [
        &args.out.join("report.json"),
        &args.out.join("samples.csv"),
        &outputs.trajectory,
        &outputs.offsets,
        &outputs.contact_sheet,
        &outputs.mcap,
    ]
    .into_iter()
    .chain(&outputs.ros2_bag)
    {
        println!("  {}", path.display());
    }
    if outcome.success {
        Ok(())
    } else {
        Err(super::exit::not_docked(format!(
            "ended in {:?}",
            outcome.final_phase
        )))
    }
}

/// The scenario `args` name (or the embedded default) with the command line's overrides,
/// its origin for messages and the folder its relative paths start from; refused before
/// any work when the renderer cannot draw it or an override is out of range.
fn scenario_of(args: &DockArgs) -> anyhow::Result<(Scenario, String, PathBuf)> {
    let (mut scenario, origin, base_dir) = Scenario::load_or_embedded(
        args.scenario.as_deref(),
        DEFAULT_DOCK_SCENARIO,
        DEFAULT_DOCK_SCENARIO_ORIGIN,
    )?;
    scenario.check_renderable(&origin)?;
    if let Some(seed) = args.seed {
        scenario.seed = seed;
    }
    if let Some(dock) = args.dock {
        anyhow::ensure!(dock < 4, "--dock: expected a dock index 0..3, got {dock}");
        scenario.docking.dock = dock;
    }
    if let Some(set) = args.parameters {
        scenario.docking_parameters = set;
    }
    scenario.docking.detector &= !args.no_detector;
    if let Some(d) = args.duration_s {
        anyhow::ensure!(
            d.is_finite() && d > 0.0,
            "--duration-s: expected a positive length, got {d}"
        );
        scenario.duration_s = d;
    }
    Ok((scenario, origin, base_dir))
}

/// Prints the phases, whether and when it docked and charged, the last tracked offset and
/// the speed of the run (`wall_s` s of wall time).
fn print_summary(outcome: &DockOutcome, wall_s: f64) {
    let simulated_s = outcome.samples.last().map_or(0.0, |s| s.time_s);
    println!("phases:");
    for change in &outcome.timeline {
        println!("  {:>7.2} s  {:?}", change.time_s, change.phase);
    }
    match outcome.time_to_dock_s {
        Some(t) => println!(
            "docked: yes, {t:.1} s after the start; charging over {:.0} % of the {:.0} s after \
             the capture ({}), at the end: {}",
            100.0 * outcome.charging_fraction.unwrap_or(0.0),
            outcome.settled_s,
            if outcome.docked_and_charging() {
                "docked and charging"
            } else {
                "docked, not charging"
            },
            if outcome.charging { "yes" } else { "no" }
        ),
        None => println!("docked: no, ended in {:?}", outcome.final_phase),
    }
    if let Some([x, y]) = outcome.last_tracked {
        println!("last tracked cap offset: ê = ({x:.3}, {y:.3})");
    }
    println!(
        "{} frames, {simulated_s:.1} s simulated in {wall_s:.1} s wall ({:.2}× real time)",
        outcome.frames,
        simulated_s / wall_s.max(1e-9)
    );
}

/// The bridge's settings and the free-running pace, when `--ros` was given; the ROS flags
/// checked.
fn ros_params(args: &DockArgs) -> anyhow::Result<Option<(BridgeParams, Option<f64>)>> {
    let external = args.ros_control == "external";
    let Some(uri) = &args.ros else {
        anyhow::ensure!(
            !external && !args.lock_step && args.realtime_factor.is_none(),
            "--ros-control, --lock-step and --realtime-factor need --ros"
        );
        return Ok(None);
    };
    anyhow::ensure!(
        external || !args.lock_step,
        "--lock-step needs --ros-control external"
    );
    anyhow::ensure!(
        args.ros_timeout_s.is_finite() && args.ros_timeout_s > 0.0,
        "--ros-timeout-s: expected a positive number of seconds, got {}",
        args.ros_timeout_s
    );
    let pace = match (args.lock_step, args.realtime_factor) {
        (true, Some(_)) => anyhow::bail!("--realtime-factor: a lock-step run has no pace"),
        (true, None) => None,
        (false, factor) => Some(factor.unwrap_or(1.0)),
    };
    if let Some(f) = pace {
        anyhow::ensure!(
            f.is_finite() && f > 0.0,
            "--realtime-factor: expected a positive number, got {f}"
        );
    }
    let master_uri = lagoon_bridge::ros1::master_uri(uri);
    let control = if external {
        Control::External {
            lock_step: args.lock_step,
        }
    } else {
        Control::Lagoon
    };
    Ok(Some((
        BridgeParams {
            master_uri,
            node_name: "lagoon".into(),
            control,
            timeout_s: args.ros_timeout_s,
        },
        pace,
    )))
}
