//! `lagoon dock`: one headless closed-loop docking attempt.

use std::path::PathBuf;
use std::sync::atomic::Ordering;
use std::time::Instant;

use anyhow::Context;
use clap::Args;
use lagoon::closed_loop::{self, Interruptible, LoopIo, LoopParams, load_detector};
use lagoon::dock_log::DockLog;
use lagoon::dock_log::report::DockReport;
use lagoon::dock_log::samples::write_samples;
use lagoon::output::prepare_dir;
use lagoon::scenario::{DEFAULT_DOCK_SCENARIO, DEFAULT_DOCK_SCENARIO_ORIGIN, Scenario};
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
    /// Output directory.
    #[arg(long, default_value = "out/dock")]
    out: PathBuf,
}

pub fn run(args: &DockArgs) -> anyhow::Result<()> {
    let (mut scenario, origin, base_dir) = Scenario::load_or_embedded(
        args.scenario.as_deref(),
        DEFAULT_DOCK_SCENARIO,
        DEFAULT_DOCK_SCENARIO_ORIGIN,
    )?;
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
    let params = LoopParams::for_scenario(&scenario)
        .with_context(|| format!("{origin}: the scenario has no aPad"))?;
    let set = scenario.docking_parameters;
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
    let max_time_s = f64::from(scenario.duration_s);
    let interrupt = super::interrupt::flag()?;
    let mut log = DockLog::create(&args.out, max_time_s)?;
    let wall = Instant::now();
    let io = LoopIo {
        renderer: &mut renderer,
        detector: detector.as_mut(),
        observer: &mut Interruptible {
            inner: &mut log,
            flag: &interrupt,
        },
    };
    let outcome = closed_loop::dock(&mut sim, io, &params, max_time_s);
    if interrupt.load(Ordering::Relaxed) {
        return Err(super::exit::interrupted("nothing was written"));
    }
    let outcome = outcome?;
    let wall_s = wall.elapsed().as_secs_f64();
    let outputs = log.finish(&outcome.samples)?;
    let simulated_s = outcome.samples.last().map_or(0.0, |s| s.time_s);

    write_samples(&args.out.join("samples.csv"), &outcome.samples)?;
    DockReport::new(&scenario.name, scenario.seed, &outcome, wall_s)
        .write(&args.out.join("report.json"))?;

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
    println!("outputs:");
    for path in [
        &args.out.join("report.json"),
        &args.out.join("samples.csv"),
        &outputs.trajectory,
        &outputs.offsets,
        &outputs.contact_sheet,
        &outputs.mcap,
    ] {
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
