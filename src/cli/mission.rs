//! `lagoon mission`: one mission at one fidelity. A `PlannerScenario(...)` file runs at
//! `des` only; a `Scenario(...)` with a `mission` section at `des`, `physics` or `pixels`.

use std::path::{Path, PathBuf};
use std::sync::atomic::Ordering;

use std::sync::Arc;

use anyhow::{Context, bail, ensure};
use clap::Args;
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use lagoon::closed_loop::load_detector;
use lagoon::mission::kits::{CameraKit, MeasuredKit};
use lagoon::mission::log::MissionLog;
use lagoon::mission::physics::MissionView;
use lagoon::mission::{self, Fidelity, MissionError, MissionRun, RunId};
use lagoon::scenario::{Scenario, base_dir_of};
use lagoon_bridge::ros1::fleet::{FleetBridge, FleetControl, FleetTopics};
use lagoon_camera::home::Home;
use lagoon_camera::render::{KinectModel, Renderer};
use lagoon_camera::vision::DetectorWorker;
use lagoon_camera::vision::measurement::CALIBRATION;
use lagoon_camera::vision::measurement::MeasurementModel;
use lagoon_planner::mission::Method;
use lagoon_planner::scenario::PlannerScenario;
use serde_json::json;

use super::exit;
use super::planner::{write_atomic, write_csv, write_mission_csvs};
use lagoon::dock_log::phase_name;
use lagoon::mission::physics::DockingAttempt;
use lagoon::output::prepare_dir;

#[derive(Args)]
pub struct MissionArgs {
    /// Mission scenario: a `Scenario(...)` with a `mission: PlannerScenario(...)` section
    /// (any fidelity), or a bare `PlannerScenario(...)` file (`des` only).
    #[arg(long)]
    scenario: PathBuf,
    /// Method: roulette, random, ucb, a heuristic (greedy, cautious, rescue, rush,
    /// random-heuristic), or none (no charging).
    #[arg(long)]
    method: String,
    /// Seed of the start state and of every random stream.
    #[arg(long)]
    seed: u64,
    /// What executes the planner's orders: des (the discrete-event model), physics (rapier
    /// aPads, docking through the vision's measurement model), pixels (docking through the
    /// rendered Kinect and the real vision).
    #[arg(long, default_value = "des", value_parser = clap::value_parser!(Fidelity))]
    fidelity: Fidelity,
    /// Mission length (s), in place of the scenario's `mission_s`.
    #[arg(long)]
    mission_s: Option<f64>,
    /// Also write the mission (physics or pixels) as a ROS 2 bag, `mission_ros2/` in --out.
    #[arg(long)]
    ros2_bag: bool,
    /// (physics or pixels) `mission.mcap` served live too.
    #[command(flatten)]
    live: super::live::LiveArgs,
    /// (physics or pixels) Publish the mission live on a ROS 1 master (this URI, or
    /// ROS_MASTER_URI, or http://127.0.0.1:11311 when given bare): every vessel once per
    /// simulated second, the planner's records as they happen (see README "ROS and robots").
    #[arg(long, num_args = 0..=1, default_missing_value = "", value_name = "MASTER_URI")]
    ros: Option<String>,
    /// With --ros: simulated seconds per wall-clock second (default: as fast as it runs).
    #[arg(long)]
    realtime_factor: Option<f64>,
    /// With --ros: before the mission starts, wait until the master lists this node (may be
    /// given more than once) as a subscriber of the mission's topics, then 1 s for it to
    /// connect, so that it misses nothing.
    #[arg(long, value_name = "NODE")]
    ros_wait_for: Vec<String>,
    /// With --ros-wait-for: longest wait (wall-clock s).
    #[arg(long, default_value_t = 30.0)]
    ros_timeout_s: f64,
    /// Output directory.
    #[arg(long, default_value = "out/mission")]
    out: PathBuf,
    /// Print the report as JSON on the last line.
    #[arg(long)]
    json: bool,
}

/// The method called `name`, or a clear error listing them all.
pub fn parse_method(name: &str) -> anyhow::Result<Method> {
    Method::parse(name).ok_or_else(|| {
        let valid: Vec<&str> = Method::every().map(Method::name).collect();
        anyhow::anyhow!(
            "unknown --method {name:?}; expected one of {}",
            valid.join(", ")
        )
    })
}

/// A `--mission-s` value, checked.
fn mission_length(s: f64) -> anyhow::Result<f64> {
    ensure!(
        s.is_finite() && s > 0.0 && s <= 1.0e7,
        "--mission-s: expected a length in (0, 1e7] s, got {s}"
    );
    Ok(s)
}

/// The committed calibration of the vision's measurement model, loaded.
pub(super) fn measurement_model() -> anyhow::Result<Arc<MeasurementModel>> {
    let path = Home::locate()?.join(CALIBRATION);
    Ok(Arc::new(MeasurementModel::load(&path)?))
}

/// `n` off-screen renderers, and as many detectors when `detector` (else none).
pub(super) fn renderers_and_detectors(
    n: usize,
    detector: bool,
) -> anyhow::Result<(Vec<Renderer>, Vec<Option<DetectorWorker>>)> {
    let renderers = (0..n)
        .map(|_| Renderer::new(KinectModel::default()))
        .collect::<Result<Vec<_>, _>>()
        .context("starting the off-screen renderers")?;
    let detectors = (0..n)
        .map(|_| detector.then(load_detector).transpose())
        .collect::<Result<Vec<_>, _>>()?;
    Ok((renderers, detectors))
}

/// Whether the RON text's top level is `Scenario(...)` (else `PlannerScenario(...)`).
pub(super) fn is_world_scenario(text: &str) -> bool {
    text.lines()
        .map(str::trim_start)
        .find(|l| !l.is_empty() && !l.starts_with("//"))
        .is_some_and(|l| l.starts_with("Scenario"))
}

pub fn run(args: &MissionArgs) -> anyhow::Result<()> {
    ensure!(
        !args.ros2_bag || args.fidelity != Fidelity::Des,
        "--ros2-bag: a des mission has no vessels to log; use --fidelity physics or pixels"
    );
    ensure!(
        args.live.live()?.is_none() || args.fidelity != Fidelity::Des,
        "--live: a des mission has no vessels to serve; use --fidelity physics or pixels"
    );
    check_ros_flags(args)?;
    let method = parse_method(&args.method)?;
    let origin = args.scenario.display().to_string();
    let text = std::fs::read_to_string(&args.scenario)
        .map_err(|e| anyhow::anyhow!("{origin}: cannot read scenario: {e}"))?;
    let run = if is_world_scenario(&text) {
        let mut scenario = Scenario::from_ron_str(&text, &origin)?;
        if let (Some(m), Some(s)) = (scenario.mission.as_mut(), args.mission_s) {
            m.mission.mission_s = mission_length(s)?;
        }
        let Some(planner) = &scenario.mission else {
            bail!("{origin}: the scenario has no `mission: PlannerScenario(...)` section");
        };
        if args.fidelity != Fidelity::Des {
            scenario.check_physical(&origin)?;
        }
        if args.fidelity == Fidelity::Pixels {
            scenario.check_renderable(&origin)?;
        }
        prepare_dir(&args.out)?;
        run_world(
            &scenario,
            planner,
            (&origin, &base_dir_of(&args.scenario)),
            method,
            args,
        )?
    } else {
        ensure!(
            args.fidelity == Fidelity::Des,
            "{origin}: a PlannerScenario file has no world, so it runs at --fidelity des only; \
             --fidelity {} needs a Scenario(...) with a `mission` section (e.g. \
             assets/scenarios/vil-pool.ron)",
            args.fidelity.name()
        );
        let mut s = PlannerScenario::from_ron_str(&text, &origin)?;
        if let Some(m) = args.mission_s {
            s.mission.mission_s = mission_length(m)?;
        }
        prepare_dir(&args.out)?;
        mission::run_des(&s, method, args.seed, 0)?
    };
    report(&run, &scenario_name(&text, &origin), args)
}

/// Runs `scenario`'s mission at `how`'s fidelity: the discrete-event model, or the
/// testbed docking through the committed measurement model (`physics`) or with one renderer
/// and detector per aPad (`pixels`: every aPad may dock at once); `progress` as
/// [`mission::run_physical`] takes it.
pub fn execute(
    scenario: &Scenario,
    at: (&str, &Path),
    how: RunId,
    progress: impl FnMut(&MissionView) -> bool,
) -> anyhow::Result<MissionRun> {
    let Some(planner) = &scenario.mission else {
        bail!(
            "{}: the scenario has no `mission: PlannerScenario(...)` section",
            at.0
        );
    };
    Ok(match how.fidelity {
        Fidelity::Des => mission::run_des(planner, how.method, how.seed, how.replicate)?,
        Fidelity::Physics => {
            let kit = MeasuredKit::new(scenario, measurement_model()?);
            mission::run_physical(scenario, at, how, kit, progress)?
        }
        Fidelity::Pixels => {
            let (mut renderers, mut detectors) =
                renderers_and_detectors(planner.fleet.apads.len(), scenario.docking.detector)?;
            let lent = renderers
                .iter_mut()
                .zip(detectors.iter_mut())
                .map(|(r, d)| (r, d.as_mut()))
                .collect();
            mission::run_physical(scenario, at, how, CameraKit::new(scenario, lent), progress)?
        }
    })
}

/// Runs a world scenario's mission with a progress bar; SIGINT/SIGTERM stop it before any
/// output is written.
fn run_world(
    scenario: &Scenario,
    planner: &PlannerScenario,
    at: (&str, &Path),
    method: Method,
    args: &MissionArgs,
) -> anyhow::Result<MissionRun> {
    let flag = super::interrupt::flag()?;
    let bar = ProgressBar::with_draw_target(
        Some(planner.mission.mission_s.round() as u64),
        ProgressDrawTarget::stderr(),
    );
    bar.set_style(
        ProgressStyle::with_template("{elapsed:>4} wall [{bar:32}] {pos}/{len} s simulated")
            .unwrap_or_else(|_| ProgressStyle::default_bar())
            .progress_chars("=> "),
    );
    let live = args.live.live()?;
    let mut log = (args.fidelity != Fidelity::Des)
        .then(|| {
            let log = MissionLog::create(
                &args.out,
                (planner.mission.mission_s, planner.mission.pool_threshold),
                scenario.log_clock(),
                live.as_ref(),
            )?;
            let log = if args.ros2_bag {
                log.with_ros2_bag(&args.out)?
            } else {
                log
            };
            anyhow::Ok(match &args.ros {
                Some(uri) => log.with_ros1(ros_bridge(planner, uri, args)?),
                None => log,
            })
        })
        .transpose()?;
    if let Some(server) = log.as_ref().and_then(MissionLog::live)
        && !server.wait_for_client(&flag)
    {
        return Err(super::exit::interrupted("nothing was written"));
    }
    let mut log_error = None;
    let mut pace_start = None;
    let progress = |v: &MissionView| {
        bar.set_position(v.time_s as u64);
        if let Some(factor) = args.realtime_factor {
            lagoon::ros_run::pace(&mut pace_start, v.time_s, factor);
        }
        if let Some(log) = log.as_mut()
            && let Err(e) = log.observe(v)
        {
            log_error.get_or_insert(e);
        }
        log_error.is_none() && !flag.load(Ordering::Relaxed)
    };
    let run = execute(
        scenario,
        at,
        RunId::new(method, args.seed, args.fidelity),
        progress,
    );
    bar.finish_and_clear();
    if let Some(e) = log_error {
        return Err(anyhow::Error::new(e).context("writing the mission log"));
    }
    let run = run.map_err(|e| match e.downcast_ref() {
        Some(MissionError::Interrupted(t)) => exit::interrupted(format_args!(
            "mission stopped at {t:.1} s simulated; nothing written to {}",
            args.out.display()
        )),
        _ => e,
    })?;
    if let Some(log) = log {
        log.finish(&run.result, &args.out)?;
    }
    Ok(run)
}

/// The ROS flags checked: each needs `--ros`, and `--ros` a physical fidelity.
fn check_ros_flags(args: &MissionArgs) -> anyhow::Result<()> {
    if args.ros.is_none() {
        ensure!(
            args.realtime_factor.is_none() && args.ros_wait_for.is_empty(),
            "--realtime-factor and --ros-wait-for need --ros"
        );
        return Ok(());
    }
    ensure!(
        args.fidelity != Fidelity::Des,
        "--ros: a des mission has no vessels to publish; use --fidelity physics or pixels"
    );
    if let Some(f) = args.realtime_factor {
        ensure!(
            f.is_finite() && f > 0.0,
            "--realtime-factor: expected a positive number, got {f}"
        );
    }
    ensure!(
        args.ros_timeout_s.is_finite() && args.ros_timeout_s > 0.0,
        "--ros-timeout-s: expected a positive number of seconds, got {}",
        args.ros_timeout_s
    );
    Ok(())
}

/// The mission's live ROS 1 bridge on `uri` (publishing only: the planner drives), once the
/// nodes `--ros-wait-for` names have subscribed.
fn ros_bridge(
    planner: &PlannerScenario,
    uri: &str,
    args: &MissionArgs,
) -> anyhow::Result<FleetBridge> {
    let master_uri = lagoon_bridge::ros1::master_uri(uri);
    let (apads, amussels) = mission::fleet_ids(planner);
    let apads: Vec<u32> = apads.iter().map(|id| id.0).collect();
    let amussels: Vec<u32> = amussels.iter().map(|id| id.0).collect();
    let topics = FleetTopics {
        apads: &apads,
        amussels: &amussels,
        records: &lagoon::mission::log::topics::ALL,
    };
    let bridge = FleetBridge::connect(&master_uri, "lagoon", topics, FleetControl::Lagoon)?;
    eprintln!(
        "ROS 1: node /lagoon on {master_uri}, publishing {} aPads and {} aMussels",
        apads.len(),
        amussels.len()
    );
    bridge.wait_for_nodes(&args.ros_wait_for, args.ros_timeout_s)?;
    Ok(bridge)
}

fn scenario_name(text: &str, origin: &str) -> String {
    text.lines()
        .find_map(|l| {
            l.trim()
                .strip_prefix("name:")
                .map(|v| v.trim().trim_end_matches(',').trim_matches('"').to_string())
        })
        .unwrap_or_else(|| origin.to_string())
}

/// `dockings.csv`: one row per docking attempt (empty at `des`).
fn write_dockings(attempts: &[DockingAttempt], path: &Path) -> anyhow::Result<()> {
    let header = [
        "apad",
        "amussel",
        "dock",
        "start_s",
        "end_s",
        "captured",
        "final_phase",
        "phases",
    ]
    .map(String::from)
    .to_vec();
    let rows = attempts.iter().map(|a| {
        let phases: Vec<String> = a
            .timeline
            .iter()
            .map(|c| format!("{:.1} {}", c.time_s, phase_name(c.phase)))
            .collect();
        vec![
            a.apad.to_string(),
            a.amussel.to_string(),
            a.dock.to_string(),
            a.start_s.to_string(),
            a.end_s.to_string(),
            a.captured.to_string(),
            phase_name(a.final_phase).to_string(),
            phases.join("; "),
        ]
    });
    write_csv(path, header, rows)
}

/// Writes the logs and the summary and prints the report.
fn report(run: &MissionRun, name: &str, args: &MissionArgs) -> anyhow::Result<()> {
    let r = &run.result;
    let charged = r.events.iter().filter(|e| e.kind == "docked").count();
    let stranded: Vec<_> = r.events.iter().filter(|e| e.kind == "flat").collect();
    let summary = json!({
        "scenario": name,
        "fidelity": run.fidelity,
        "method": r.method,
        "seed": r.seed,
        "uptime_mean_pct": r.indices.uptime_pct,
        "uptime_max_pct": r.uptime_pct.iter().copied().fold(f64::NAN, f64::max),
        "uptime_min_pct": r.uptime_pct.iter().copied().fold(f64::NAN, f64::min),
        "movement_s": r.indices.movement_s,
        "movement_m": r.indices.movement_m,
        "active_mean": r.active_mean,
        "cycles": r.cycles.len(),
        "charged": charged,
        "lost": r.events.iter().filter(|e| e.kind == "lost").map(|e| e.amussel).collect::<Vec<_>>(),
        "stranded": stranded.iter().map(|e| json!({"apad": e.apad, "at_s": e.t_s})).collect::<Vec<_>>(),
        "docking_attempts": run.attempts.len(),
        "captures": run.attempts.iter().filter(|a| a.captured).count(),
        "mission_s": run.mission_s,
        "sim_s": run.sim_s,
        "wall_s": run.wall_s,
        "cpu_s": lagoon_vessels::cpu_time::process_cpu_s(),
        "peak_resident_mb": super::bench::peak_resident_mb(),
        "indices": r.indices,
        "zone_of_apad": r.partition.zone_of_apad,
    });
    write_mission_csvs(r, &args.out)?;
    write_dockings(&run.attempts, &args.out.join("dockings.csv"))?;
    write_atomic(
        &args.out.join("summary.json"),
        serde_json::to_string_pretty(&summary)?.as_bytes(),
    )?;
    println!(
        "{name} {} seed {} at {}: uptime {:.2} % (min {:.2}, max {:.2}), movement {:.0} s ({:.0} m), {:.2} active on average, {} cycles, {charged} dockings ({} attempts), {:.0} s simulated in {:.1} s wall -> {}",
        r.method,
        r.seed,
        run.fidelity.name(),
        r.indices.uptime_pct,
        summary["uptime_min_pct"].as_f64().unwrap_or(f64::NAN),
        summary["uptime_max_pct"].as_f64().unwrap_or(f64::NAN),
        r.indices.movement_s,
        r.indices.movement_m,
        r.active_mean,
        r.cycles.len(),
        run.attempts.len(),
        run.sim_s,
        run.wall_s,
        args.out.display()
    );
    for e in &stranded {
        eprintln!(
            "warning: aPad {}'s own battery ran out at {:.0} s; it could neither move nor charge from then on",
            e.apad, e.t_s
        );
    }
    if args.json {
        println!("{summary}");
    }
    Ok(())
}
