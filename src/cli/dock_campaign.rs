//! `lagoon dock-campaign`: randomised closed-loop docking trials, in parallel, journalled,
//! resumable and shardable; `lagoon merge campaign`: the shards joined.

use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::Context;
use clap::Args;
use lagoon::campaign::journal::{self, Journal, Manifest, Shard};
use lagoon::campaign::{
    Campaign, CampaignError, CampaignRanges, CampaignReport, DISTANCE_LIMITS_M,
    MAX_REPORTED_ERROR_M, MAX_TRIALS, SUN_RELATIVE_LIMITS_DEG, Tally, check_range, run_trials,
};
use lagoon::merge::{MergeManifest, MergedShard};
use lagoon::output::{prepare_dir, write_atomic};
use lagoon::scenario::{Scenario, base_dir_of};
use lagoon_vessels::docking::ParameterSet;

#[derive(Args)]
pub struct DockCampaignArgs {
    /// Base scenario (RON): its first aPad docks with its first aMussel.
    #[arg(long)]
    scenario: PathBuf,
    /// Number of trials.
    #[arg(long)]
    trials: u32,
    /// Seed of the trial draws.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Shortest and longest start distance (m); the base scenario's distance ±0.5 m when
    /// omitted. Beyond 6 m the camera cannot find the cap alone: add --reported-error-m.
    #[arg(long, num_args = 2)]
    distance_m: Option<Vec<f32>>,
    /// Table 2.2's parameter set; the scenario's `docking_parameters` when omitted.
    #[arg(long, value_parser = clap::value_parser!(ParameterSet))]
    parameters: Option<ParameterSet>,
    /// Sea-state levels drawn from [MIN, MAX] ⊂ [0, 1]: each trial scales Hs 0.3 m, wind
    /// 8 m/s and current 0.3 m/s by its level. When omitted every trial keeps the base
    /// scenario's sea, wind and current.
    #[arg(long, num_args = 2)]
    sea_level: Option<Vec<f32>>,
    /// Tell the aPad where the aMussel is, with a GPS-like error up to this many metres in
    /// each axis: it transits towards the fix before searching (as a mission would).
    #[arg(long)]
    reported_error_m: Option<f32>,
    /// With a reported fix, choose the approach side that keeps a low sun behind the camera.
    #[arg(long)]
    sun_side: bool,
    /// Sun azimuth relative to the approach drawn from [MIN, MAX] degrees (0 = straight
    /// into the sun).
    #[arg(long, num_args = 2, allow_negative_numbers = true, default_values_t = [-180.0, 180.0])]
    sun_relative_deg: Vec<f32>,
    /// Fraction of trials at night (sun below the horizon: IR camera and thresholder).
    #[arg(long, default_value_t = 0.0)]
    night_fraction: f32,
    /// Run the hue (or IR) thresholder alone, without the SSD detector.
    #[arg(long)]
    no_detector: bool,
    /// Trials run at once, each with its own renderer and detector; the results do not
    /// depend on it.
    #[arg(long, default_value_t = 2)]
    jobs: usize,
    /// Run only shard i of N (the trials whose index is i modulo N); join the shards'
    /// directories with `lagoon merge campaign`.
    #[arg(long, default_value = "0/1")]
    shard: Shard,
    /// Start over in an --out that holds another (or this) campaign, discarding its trials.
    #[arg(long)]
    restart: bool,
    /// Output directory: campaign-manifest.json, trials.jsonl (each trial as it finishes;
    /// rerunning the same command resumes), failed-trial-NNN.ron, campaign.json.
    #[arg(long, default_value = "out/dock-campaign")]
    out: PathBuf,
    /// Print the summary as one JSON object on the last line.
    #[arg(long)]
    json: bool,
}

/// A `[min, max]` pair from the command line, checked against `limits`.
fn range(flag: &str, v: &[f32], limits: (f32, f32)) -> anyhow::Result<(f32, f32)> {
    let pair = (v[0], v[1]);
    check_range(flag, pair, limits)
        .map_err(|e| anyhow::anyhow!("{flag}: expected {}", e.expected))?;
    Ok(pair)
}

/// The campaign the arguments describe, checked before any work starts.
fn campaign(args: &DockCampaignArgs) -> anyhow::Result<Campaign> {
    anyhow::ensure!(
        (1..=MAX_TRIALS).contains(&args.trials),
        "--trials: expected 1 to {MAX_TRIALS}, got {}",
        args.trials
    );
    anyhow::ensure!(
        (1..=64).contains(&args.jobs),
        "--jobs: expected 1 to 64, got {}",
        args.jobs
    );
    let distance_m = args
        .distance_m
        .as_deref()
        .map(|v| range("--distance-m", v, DISTANCE_LIMITS_M))
        .transpose()?;
    let sea_level = args
        .sea_level
        .as_deref()
        .map(|v| range("--sea-level", v, (0.0, 1.0)))
        .transpose()?;
    anyhow::ensure!(
        args.reported_error_m
            .is_none_or(|e| e.is_finite() && (0.0..=MAX_REPORTED_ERROR_M).contains(&e)),
        "--reported-error-m: expected 0 to {MAX_REPORTED_ERROR_M} m"
    );
    anyhow::ensure!(
        !args.sun_side || args.reported_error_m.is_some(),
        "--sun-side: needs --reported-error-m (the side is chosen from the reported fix)"
    );
    let sun_relative_deg = range(
        "--sun-relative-deg",
        &args.sun_relative_deg,
        SUN_RELATIVE_LIMITS_DEG,
    )?;
    anyhow::ensure!(
        (0.0..=1.0).contains(&args.night_fraction),
        "--night-fraction: expected 0 to 1, got {}",
        args.night_fraction
    );
    let base = Scenario::load(&args.scenario)?;
    base.check_renderable(&args.scenario.display().to_string())?;
    let campaign = Campaign {
        set: args.parameters.unwrap_or(base.docking_parameters),
        detector: !args.no_detector,
        sun_side: args.sun_side,
        ranges: CampaignRanges {
            distance_m,
            sea_level,
            reported_error_m: args.reported_error_m,
            sun_relative_deg,
            night_fraction: args.night_fraction,
            ..CampaignRanges::default()
        },
        trials: args.trials,
        seed: args.seed,
        base,
    };
    campaign
        .validate()
        .with_context(|| args.scenario.display().to_string())?;
    Ok(campaign)
}

pub fn run(args: &DockCampaignArgs) -> anyhow::Result<()> {
    let campaign = campaign(args)?;
    let setups = campaign.draw()?;
    let interrupt = super::interrupt::flag()?;
    prepare_dir(&args.out)?;
    let manifest = Manifest::new(campaign.clone(), args.shard);
    let mut journal = Journal::open(&args.out, &manifest, args.restart)?;
    let todo: Vec<_> = setups
        .into_iter()
        .filter(|s| args.shard.owns(s.index) && !journal.finished().contains_key(&s.index))
        .collect();
    let owned = (0..args.trials).filter(|i| args.shard.owns(*i)).count();
    if journal.finished().is_empty() {
        eprintln!(
            "dock-campaign: {owned} trials (shard {}/{}), {} at once",
            args.shard.index, args.shard.count, args.jobs
        );
    } else {
        eprintln!(
            "dock-campaign: resuming, {} of {owned} trials already in {}",
            journal.finished().len(),
            args.out.join(journal::TRIALS).display()
        );
    }
    let base_dir = base_dir_of(&args.scenario);
    let origin = args.scenario.display().to_string();
    let wall = Instant::now();
    let mut simulated_s = 0.0;
    let pretty = ron::ser::PrettyConfig::new().struct_names(true);
    let result = run_trials(
        &todo,
        args.jobs,
        (&base_dir, &origin),
        campaign.detector,
        &interrupt,
        |t, setup| {
            if !t.success {
                let path = args
                    .out
                    .join(format!("failed-trial-{:03}.ron", t.index + 1));
                let failed = |e: &dyn std::fmt::Display| {
                    CampaignError::Output(format!("{}: {e}", path.display()))
                };
                let text = ron::ser::to_string_pretty(&setup.scenario, pretty.clone())
                    .map_err(|e| failed(&e))?;
                write_atomic(&path, text.as_bytes()).map_err(|e| failed(&e))?;
            }
            journal.append(&t)?;
            simulated_s += t.simulated_s;
            eprintln!(
                "trial {:>3}/{}: {:>4.1} m, bearing {:>5.0}°, sun {:>5.0}° at {:>3.0}°, Hs {:.2} m → {:?}{}{}",
                t.index + 1,
                args.trials,
                t.distance_m,
                t.bearing_deg,
                t.sun_relative_deg,
                t.sun_elevation_deg,
                t.hs_m,
                t.result,
                t.time_to_dock_s
                    .map_or(String::new(), |s| format!(" in {s:.1} s")),
                match (t.success, t.docked_and_charging) {
                    (true, true) => ", charging",
                    (true, false) => ", NOT charging",
                    _ => "",
                }
            );
            Ok(())
        },
    );
    let wall_s = wall.elapsed().as_secs_f64();
    match result {
        Err(CampaignError::Interrupted) => {
            return Err(super::exit::interrupted(format!(
                "{} of {owned} trials are in {}; run the same command to resume",
                journal.finished().len(),
                args.out.join(journal::TRIALS).display()
            )));
        }
        other => other?,
    }
    let trials: Vec<_> = journal.finished().values().cloned().collect();
    let report = CampaignReport::of(trials);
    write_atomic(
        &args.out.join(journal::REPORT),
        serde_json::to_string_pretty(&report)?.as_bytes(),
    )?;
    for t in report.trials.iter().filter(|t| !t.success) {
        eprintln!(
            "replay trial {}: lagoon dock --scenario {}",
            t.index + 1,
            args.out
                .join(format!("failed-trial-{:03}.ron", t.index + 1))
                .display()
        );
    }
    let rate = (wall_s > 0.0 && !todo.is_empty()).then(|| simulated_s / wall_s);
    summary(&report, rate, args.json);
    Ok(())
}

/// `lagoon merge campaign`: the shards' directories `dirs` joined into `out`.
pub fn merge(dirs: &[PathBuf], out: &Path, json: bool) -> anyhow::Result<()> {
    let (manifest, trials, taken) = journal::merge(dirs)?;
    prepare_dir(out)?;
    let report = CampaignReport::of(trials);
    write_atomic(
        &out.join(journal::MANIFEST),
        serde_json::to_string_pretty(&manifest)?.as_bytes(),
    )?;
    let mut lines = String::new();
    for t in &report.trials {
        lines.push_str(&serde_json::to_string(t)?);
        lines.push('\n');
    }
    write_atomic(&out.join(journal::TRIALS), lines.as_bytes())?;
    write_atomic(
        &out.join(journal::REPORT),
        serde_json::to_string_pretty(&report)?.as_bytes(),
    )?;
    for dir in dirs {
        copy_failed_trials(dir, out)?;
    }
    let c = &manifest.campaign;
    let job = serde_json::json!({
        "version": manifest.version,
        "seed": c.seed,
        "trials": c.trials,
        "base_scenario": c.base.name,
        "base_scenario_hash": lagoon::output::fingerprint(&serde_json::to_vec(&c.base)?),
    });
    let shards = dirs
        .iter()
        .zip(taken)
        .map(|(dir, (shard, items))| MergedShard {
            dir: dir.clone(),
            shard: Some(shard.to_string()),
            items,
        })
        .collect();
    MergeManifest::new("campaign", job, shards).write(out)?;
    eprintln!(
        "merged {} shards: {} trials into {}",
        dirs.len(),
        report.trials.len(),
        out.display()
    );
    summary(&report, None, json);
    Ok(())
}

fn copy_failed_trials(from: &Path, to: &Path) -> anyhow::Result<()> {
    for entry in std::fs::read_dir(from)? {
        let path = entry?.path();
        let name = path.file_name().unwrap_or_default().to_string_lossy();
        if name.starts_with("failed-trial-") && name.ends_with(".ron") {
            write_atomic(&to.join(&*name), &std::fs::read(&path)?)?;
        }
    }
    Ok(())
}

/// Prints the tallies (groups with trials only) and, with `json`, one JSON line.
fn summary(report: &CampaignReport, sim_s_per_wall_s: Option<f64>, json: bool) {
    let line = |name: &str, t: &Tally| {
        println!(
            "  {name:<14} {:>3} trials, {:>5.1} % docked, {:>5.1} % docked and charging, failures {:?}",
            t.trials,
            100.0 * t.success_rate.unwrap_or(0.0),
            100.0 * t.docked_and_charging_rate.unwrap_or(0.0),
            t.failures
        )
    };
    let o = &report.overall;
    println!(
        "{} trials: {:.1} % docked, {:.1} % docked and charging, median time {} (10–90 %: {} – {})",
        o.trials,
        100.0 * o.success_rate.unwrap_or(0.0),
        100.0 * o.docked_and_charging_rate.unwrap_or(0.0),
        seconds(o.median_time_s),
        seconds(o.time_p10_s),
        seconds(o.time_p90_s)
    );
    for (condition, tally) in report.by_condition.iter().filter(|(_, t)| t.trials > 0) {
        line(condition, tally);
    }
    if let Some(rate) = sim_s_per_wall_s {
        println!("{rate:.2} simulated s per wall s over the trials run now");
    }
    if json {
        println!(
            "{}",
            serde_json::json!({
                "trials": o.trials,
                "success_rate": o.success_rate,
                "docked_and_charging_rate": o.docked_and_charging_rate,
                "median_time_s": o.median_time_s,
                "time_p10_s": o.time_p10_s,
                "time_p90_s": o.time_p90_s,
                "failures": o.failures,
                "by_condition": report.by_condition,
                "campaign_sim_s_per_wall_s": sim_s_per_wall_s,
            })
        );
    }
}

/// A time for the summary, `–` when there is none.
fn seconds(t: Option<f64>) -> String {
    t.map_or("–".into(), |t| format!("{t:.1} s"))
}
