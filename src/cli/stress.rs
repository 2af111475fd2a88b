//! `lagoon stress`: a scenario's activity under its timeline, every invariant checked each
//! physics step, metrics per timeline window.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

use anyhow::{Context, bail, ensure};
use clap::Args;
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use lagoon::closed_loop::LoopError;
use lagoon::dock_log::DockLogError;
use lagoon::invariants::{Extremes, Violation};
use lagoon::mission::kits::{CameraKit, MeasuredKit};
use lagoon::mission::physics::{DockingKit, MissionView, TICK_S};
use lagoon::mission::{Fidelity, MissionError, RunId};
use lagoon::scenario::{Scenario, base_dir_of};
use lagoon::simulation::Simulation;
use lagoon::stress::log::StressLog;
use lagoon::stress::rounds::{RoundAttempt, Rounds, RoundsParams};
use lagoon::stress::windows::Windows;
use lagoon::stress::{Activity, MissionOutcome, StressReport};
use serde_json::json;

use super::exit;
use super::mission::{measurement_model, parse_method, renderers_and_detectors};
use super::planner::write_atomic;
use lagoon::output::prepare_dir;

#[derive(Args)]
pub struct StressArgs {
    /// Scenario with a `timeline`: its first aPad docks its first aMussel again and again, or
    /// with a `mission: PlannerScenario(...)` section, the mission runs.
    #[arg(long)]
    scenario: PathBuf,
    /// Seed of every random stream (and of a mission's start state), in place of the
    /// scenario's.
    #[arg(long)]
    seed: Option<u64>,
    /// physics (docking through the vision's measurement model) or pixels (rendered Kinect
    /// frames through the real vision).
    #[arg(long, default_value = "pixels", value_parser = clap::value_parser!(Fidelity))]
    fidelity: Fidelity,
    /// Length of the run (s), in place of the scenario's `duration_s` (a mission's
    /// `mission_s`).
    #[arg(long)]
    duration_s: Option<f64>,
    /// The mission's planner method (roulette, random, ucb, a heuristic, none).
    #[arg(long, default_value = "roulette")]
    method: String,
    /// Also write the run as a ROS 2 bag, `stress_ros2/` in --out.
    #[arg(long)]
    ros2_bag: bool,
    /// `stress.mcap` served live too.
    #[command(flatten)]
    live: super::live::LiveArgs,
    /// Output directory.
    #[arg(long, default_value = "out/stress")]
    out: PathBuf,
    /// Print the report's summary as JSON on the last line.
    #[arg(long)]
    json: bool,
}

/// What the activity left for the report.
#[derive(Default)]
struct Outcome {
    sim_s: f64,
    violation: Option<Violation>,
    steps: u64,
    extremes: Extremes,
    timeline: Vec<lagoon::timeline::Applied>,
    attempts: Vec<RoundAttempt>,
    mission: Option<MissionOutcome>,
}

impl Outcome {
    /// Takes the checker's figures and the timeline's progress from `sim`.
    fn observe(&mut self, sim: &Simulation) {
        self.sim_s = sim.world.time_s();
        if let Some(i) = sim.invariants() {
            self.steps = i.steps();
            self.extremes = i.extremes();
        }
        self.timeline = sim.timeline().applied().collect();
    }
}

pub fn run(args: &StressArgs) -> anyhow::Result<()> {
    let origin = args.scenario.display().to_string();
    let mut scenario = Scenario::load(&args.scenario)?;
    if args.fidelity == Fidelity::Pixels {
        scenario.check_renderable(&origin)?;
    }
    ensure!(
        args.fidelity != Fidelity::Des,
        "--fidelity des has no physical world to check; a stress run is physics or pixels"
    );
    if let Some(seed) = args.seed {
        scenario.seed = seed;
    }
    let duration_s = args
        .duration_s
        .or_else(|| scenario.mission.as_ref().map(|m| m.mission.mission_s))
        .unwrap_or(f64::from(scenario.duration_s));
    ensure!(
        duration_s.is_finite() && duration_s > 0.0 && duration_s <= 1.0e7,
        "--duration-s: expected a length in (0, 1e7] s, got {duration_s}"
    );
    if let Some(m) = scenario.mission.as_mut() {
        m.mission.mission_s = duration_s;
    }
    let method = parse_method(&args.method)?;
    let live = args.live.live()?;
    let bounds = scenario.invariants;
    scenario.watch = true;
    prepare_dir(&args.out)?;
    let activity = if scenario.mission.is_some() {
        Activity::Mission
    } else {
        Activity::Docking
    };
    let entries: Vec<(f64, &'static str)> = scenario
        .timeline
        .iter()
        .map(|e| (e.at_s, e.set.name()))
        .collect();
    let mut windows = Windows::new(&entries, duration_s, activity == Activity::Mission);
    let mut log = StressLog::create(&args.out, scenario.log_clock(), live.as_ref())?;
    if args.ros2_bag {
        log = log.with_ros2_bag(&args.out)?;
    }
    let flag = super::interrupt::flag()?;
    if let Some(server) = log.live()
        && !server.wait_for_client(&flag)
    {
        return Err(super::exit::interrupted("nothing was written"));
    }
    let bar = ProgressBar::with_draw_target(
        Some(duration_s.round() as u64),
        ProgressDrawTarget::stderr(),
    );
    bar.set_style(
        ProgressStyle::with_template("{elapsed:>4} wall [{bar:32}] {pos}/{len} s simulated {msg}")
            .unwrap_or_else(|_| ProgressStyle::default_bar())
            .progress_chars("=> "),
    );
    let wall = Instant::now();
    let at = (origin.as_str(), base_dir_of(&args.scenario));
    let mut sink = Sink {
        windows: &mut windows,
        log: &mut log,
        bar: &bar,
        flag: &flag,
        error: None,
    };
    let outcome = match activity {
        Activity::Docking => docking(
            &scenario,
            (at.0, &at.1),
            args.fidelity,
            duration_s,
            &mut sink,
        ),
        Activity::Mission => mission(&scenario, (at.0, &at.1), (method, args.fidelity), &mut sink),
    };
    bar.finish_and_clear();
    if let Some(e) = sink.error.take() {
        return Err(anyhow::Error::new(e).context("writing the stress log"));
    }
    let outcome = outcome?;
    if flag.load(Ordering::Relaxed) {
        return Err(exit::interrupted(format_args!(
            "stress run stopped at {:.1} s simulated; no report written to {}",
            outcome.sim_s,
            args.out.display()
        )));
    }
    let wall_s = wall.elapsed().as_secs_f64();
    let window_reports = windows.report();
    let report = StressReport {
        scenario: scenario.name.clone(),
        seed: scenario.seed,
        fidelity: args.fidelity,
        activity,
        duration_s,
        sim_s: outcome.sim_s,
        violations: u32::from(outcome.violation.is_some()),
        first_violation: outcome.violation.clone(),
        steps_checked: outcome.steps,
        bounds,
        extremes: outcome.extremes,
        timeline: outcome.timeline,
        windows: window_reports,
        by_sun: lagoon::stress::by_sun(&outcome.attempts),
        attempts: outcome.attempts,
        mission: outcome.mission,
    };
    log.finish(&args.out, report.first_violation.as_ref(), &report.windows)?;
    write_atomic(
        &args.out.join("report.json"),
        serde_json::to_string_pretty(&report)?.as_bytes(),
    )?;
    print_summary(&report, wall_s, &args.out);
    if args.json {
        let line = json!({
            "scenario": report.scenario,
            "seed": report.seed,
            "fidelity": report.fidelity,
            "activity": report.activity,
            "sim_s": report.sim_s,
            "violations": report.violations,
            "first_violation": report.first_violation,
            "windows": report.windows,
            "wall_s": wall_s,
            "peak_resident_mb": super::bench::peak_resident_mb(),
        });
        println!("{line}");
    }
    match &report.first_violation {
        Some(v) => Err(exit::violated(v, &args.out)),
        None => Ok(()),
    }
}

/// Where every tick of the activity goes: the windows, the log, the progress bar.
struct Sink<'a> {
    windows: &'a mut Windows,
    log: &'a mut StressLog,
    bar: &'a ProgressBar,
    flag: &'a AtomicBool,
    error: Option<DockLogError>,
}

impl Sink<'_> {
    /// One tick of the activity (doing `doing`); `false` to stop (interrupted, or the log
    /// failed).
    fn tick(&mut self, sim: &Simulation, doing: &str) -> bool {
        self.windows.tick(sim, TICK_S);
        self.observe(sim, doing);
        self.bar.set_position(sim.world.time_s() as u64);
        self.error.is_none() && !self.flag.load(Ordering::Relaxed)
    }

    /// Logs `sim` (doing `doing`) without counting a tick.
    fn observe(&mut self, sim: &Simulation, doing: &str) {
        if let Err(e) = self.log.observe(sim, doing) {
            self.error.get_or_insert(e);
        }
    }
}

/// The docking rounds at `fidelity` until `duration_s`.
fn docking(
    scenario: &Scenario,
    (origin, base_dir): (&str, &Path),
    fidelity: Fidelity,
    duration_s: f64,
    sink: &mut Sink,
) -> anyhow::Result<Outcome> {
    let sim = scenario.build(base_dir, origin)?;
    let dock = scenario.docking.dock;
    let params = RoundsParams::default();
    match fidelity {
        Fidelity::Pixels => {
            let (mut renderers, mut detectors) =
                renderers_and_detectors(1, scenario.docking.detector)?;
            let lent = vec![(&mut renderers[0], detectors[0].as_mut())];
            let kit = CameraKit::new(scenario, lent).labelled();
            drive(
                Rounds::new(sim, kit, dock, params),
                origin,
                duration_s,
                sink,
            )
        }
        _ => {
            let kit = MeasuredKit::new(scenario, measurement_model()?).labelled();
            drive(
                Rounds::new(sim, kit, dock, params),
                origin,
                duration_s,
                sink,
            )
        }
    }
}

fn drive<K: DockingKit>(
    rounds: Option<Rounds<K>>,
    origin: &str,
    duration_s: f64,
    sink: &mut Sink,
) -> anyhow::Result<Outcome> {
    let Some(mut rounds) = rounds else {
        bail!(
            "{origin}: a docking stress run needs an aPad and an aMussel (or a `mission` section)"
        );
    };
    let mut outcome = Outcome::default();
    sink.observe(rounds.sim(), "start");
    while rounds.sim().world.time_s() < duration_s {
        match rounds.tick() {
            Ok(()) => {}
            Err(LoopError::Violation(v)) => {
                outcome.violation = Some(*v);
                // The state that broke it closes the replay.
                sink.observe(rounds.sim(), "violation");
                break;
            }
            Err(e) => return Err(e.into()),
        }
        if let Some((attempt, samples)) = rounds.take_ended() {
            sink.windows
                .attempt(attempt.start_s, attempt.time_to_dock_s, &samples);
            let span = (attempt.start_s, attempt.end_s);
            if let Err(e) = sink.log.attempt(span, attempt.captured, &attempt) {
                sink.error.get_or_insert(e);
            }
            outcome.attempts.push(attempt);
        }
        let doing = rounds.state_name();
        if !sink.tick(rounds.sim(), doing) {
            break;
        }
    }
    outcome.observe(rounds.sim());
    Ok(outcome)
}

/// The scenario's mission with `method` at `fidelity`, its seed the start state's.
fn mission(
    scenario: &Scenario,
    at: (&str, &Path),
    (method, fidelity): (lagoon_planner::mission::Method, Fidelity),
    sink: &mut Sink,
) -> anyhow::Result<Outcome> {
    let mut outcome = Outcome::default();
    let mut seen = 0;
    let progress = |v: &MissionView| {
        outcome.observe(v.sim);
        // Attempts as they end, so a run a violation stops keeps them.
        for a in &v.attempts[seen..] {
            let docked = a.captured.then_some(a.end_s - a.start_s);
            sink.windows.attempt(a.start_s, docked, &[]);
            if let Err(e) = sink.log.attempt((a.start_s, a.end_s), a.captured, a) {
                sink.error.get_or_insert(e);
            }
        }
        seen = v.attempts.len();
        sink.tick(v.sim, v.tasks.first().copied().unwrap_or("idle"))
    };
    let run = super::mission::execute(
        scenario,
        at,
        RunId::new(method, scenario.seed, fidelity),
        progress,
    );
    match run {
        Ok(run) => {
            let r = &run.result;
            outcome.sim_s = run.sim_s;
            outcome.mission = Some(MissionOutcome {
                method: r.method.to_string(),
                uptime_pct: r.indices.uptime_pct,
                attempts: run.attempts.len(),
                captures: run.attempts.iter().filter(|a| a.captured).count(),
                lost: r
                    .events
                    .iter()
                    .filter(|e| e.kind == "lost")
                    .map(|e| e.amussel)
                    .collect(),
            });
        }
        Err(e) => match e.downcast::<MissionError>() {
            Ok(MissionError::Loop(LoopError::Violation(v))) => outcome.violation = Some(*v),
            // Stopped by the progress callback: interrupted or the log failed; said after.
            Ok(MissionError::Interrupted(_)) => {}
            Ok(other) => return Err(other).context("the stress run's mission"),
            Err(e) => return Err(e),
        },
    }
    Ok(outcome)
}

fn print_summary(report: &StressReport, wall_s: f64, out: &Path) {
    println!(
        "{} seed {} ({:?}, {}): {:.0} s simulated in {:.1} s wall, {} physics steps checked",
        report.scenario,
        report.seed,
        report.activity,
        report.fidelity.name(),
        report.sim_s,
        wall_s,
        report.steps_checked
    );
    for w in &report.windows {
        let pct = |v: Option<f64>| v.map_or("-".to_string(), |v| format!("{:.0} %", 100.0 * v));
        println!(
            "  {:>7.0}–{:<7.0} s {:<24} docked {}/{} ({}), recall thr {} det {}, saturation {}{}",
            w.start_s,
            w.end_s,
            w.changes.join(", "),
            w.docked,
            w.attempts,
            pct(w.success_rate),
            pct(w.threshold_recall),
            pct(w.detector_recall),
            pct(w.thrust_saturation),
            w.uptime_pct
                .map_or(String::new(), |u| format!(", uptime {u:.1} %"))
        );
    }
    for s in &report.by_sun {
        println!(
            "  {:<10} docked {}/{}, median {}",
            s.sun,
            s.docked,
            s.attempts,
            s.median_time_to_dock_s
                .map_or("-".into(), |t| format!("{t:.1} s"))
        );
    }
    match &report.first_violation {
        Some(v) => println!("  VIOLATION: {v}"),
        None => println!("  every invariant held -> {}", out.display()),
    }
}
