//! `lagoon dock-campaign`: randomised closed-loop docking trials.

use std::path::PathBuf;

use clap::Args;
use lagoon::campaign::{Campaign, CampaignRanges};
use lagoon::closed_loop::{LoopParams, load_detector};
use lagoon::docking::ParameterSet;
use lagoon::output::{prepare_dir, write_atomic};
use lagoon::scenario::{Scenario, base_dir_of};
use lagoon_camera::render::{KinectModel, Renderer};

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
    /// Shortest and longest start distance (m).
    #[arg(long, num_args = 2, default_values_t = [2.0, 8.0])]
    distance_m: Vec<f32>,
    /// Table 2.2's parameter set; the scenario's `docking_parameters` when omitted.
    #[arg(long, value_enum)]
    parameters: Option<ParameterSet>,
    /// Sea-state levels drawn from [MIN, MAX] ⊂ [0, 1]: each trial scales Hs 0.3 m, wind
    /// 8 m/s and current 0.3 m/s by its level (0 0 keeps the water calm).
    #[arg(long, num_args = 2, default_values_t = [0.0, 1.0])]
    sea_level: Vec<f32>,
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
    /// Output directory for campaign.json.
    #[arg(long, default_value = "out/dock-campaign")]
    out: PathBuf,
    /// Print the summary as one JSON object on the last line.
    #[arg(long)]
    json: bool,
}

pub fn run(args: &DockCampaignArgs) -> anyhow::Result<()> {
    anyhow::ensure!(args.trials > 0, "--trials: expected at least 1");
    let (lo, hi) = (args.distance_m[0], args.distance_m[1]);
    anyhow::ensure!(
        0.5 <= lo && lo <= hi && hi <= 30.0,
        "--distance-m: expected 0.5 ≤ min ≤ max ≤ 30, got {lo} {hi}"
    );
    let (sea_lo, sea_hi) = (args.sea_level[0], args.sea_level[1]);
    anyhow::ensure!(
        0.0 <= sea_lo && sea_lo <= sea_hi && sea_hi <= 1.0,
        "--sea-level: expected 0 ≤ min ≤ max ≤ 1, got {sea_lo} {sea_hi}"
    );
    anyhow::ensure!(
        args.reported_error_m
            .is_none_or(|e| e.is_finite() && (0.0..=10.0).contains(&e)),
        "--reported-error-m: expected 0 to 10 m"
    );
    let (sun_lo, sun_hi) = (args.sun_relative_deg[0], args.sun_relative_deg[1]);
    anyhow::ensure!(
        -180.0 <= sun_lo && sun_lo <= sun_hi && sun_hi <= 180.0,
        "--sun-relative-deg: expected −180 ≤ min ≤ max ≤ 180, got {sun_lo} {sun_hi}"
    );
    anyhow::ensure!(
        (0.0..=1.0).contains(&args.night_fraction),
        "--night-fraction: expected 0 to 1, got {}",
        args.night_fraction
    );
    let scenario = Scenario::load(&args.scenario)?;
    let origin = args.scenario.display().to_string();
    prepare_dir(&args.out)?;
    let set = args.parameters.unwrap_or(scenario.docking_parameters);
    let apad_id = scenario.apads.first().map_or(0, |a| a.id);
    let params = LoopParams {
        sun_side: args.sun_side,
        ..LoopParams::new(apad_id, 0, set, 0)
    };
    let mut detector = (!args.no_detector).then(load_detector).transpose()?;
    let ranges = CampaignRanges {
        distance_m: (lo, hi),
        sea_level: (sea_lo, sea_hi),
        reported_error_m: args.reported_error_m,
        sun_relative_deg: (args.sun_relative_deg[0], args.sun_relative_deg[1]),
        night_fraction: args.night_fraction,
        ..CampaignRanges::default()
    };
    let mut renderer = Renderer::new(KinectModel::default())?;
    let base_dir = base_dir_of(&args.scenario);
    let campaign = Campaign {
        base: &scenario,
        base_dir: &base_dir,
        origin: &origin,
        params,
        ranges,
    };
    let mut failed = Vec::new();
    let report = campaign.run(
        args.trials,
        args.seed,
        &mut renderer,
        detector.as_mut(),
        |t, trial_scenario| {
            if !t.success {
                failed.push((t.index, trial_scenario.clone()));
            }
            eprintln!(
                "trial {:>3}/{}: {:>4.1} m, bearing {:>5.0}°, sun {:>5.0}° at {:>3.0}°, Hs {:.2} m → {}{}",
                t.index + 1,
                args.trials,
                t.distance_m,
                t.bearing_deg,
                t.sun_relative_deg,
                t.sun_elevation_deg,
                t.hs_m,
                t.result,
                t.time_to_dock_s
                    .map_or(String::new(), |s| format!(" in {s:.1} s"))
            )
        },
    )?;
    write_atomic(
        &args.out.join("campaign.json"),
        serde_json::to_string_pretty(&report)?.as_bytes(),
    )?;
    let pretty = ron::ser::PrettyConfig::new().struct_names(true);
    for (index, trial_scenario) in &failed {
        let path = args.out.join(format!("failed-trial-{:03}.ron", index + 1));
        let text = ron::ser::to_string_pretty(trial_scenario, pretty.clone())?;
        write_atomic(&path, text.as_bytes())?;
        eprintln!(
            "replay trial {}: lagoon dock --scenario {}",
            index + 1,
            path.display()
        );
    }
    println!(
        "{} trials: {:.0} % docked, median time {} (10–90 %: {} – {})",
        report.overall.trials,
        100.0 * report.overall.success_rate,
        seconds(report.overall.median_time_s),
        seconds(report.overall.time_p10_s),
        seconds(report.overall.time_p90_s)
    );
    for (condition, tally) in &report.by_condition {
        println!(
            "  {condition:<14} {:>3} trials, {:>5.1} % docked, failures {:?}",
            tally.trials,
            100.0 * tally.success_rate,
            tally.failures
        );
    }
    if args.json {
        println!(
            "{}",
            serde_json::json!({
                "trials": report.overall.trials,
                "success_rate": report.overall.success_rate,
                "median_time_s": report.overall.median_time_s,
                "time_p10_s": report.overall.time_p10_s,
                "time_p90_s": report.overall.time_p90_s,
                "failures": report.overall.failures,
                "by_condition": report.by_condition,
            })
        );
    }
    Ok(())
}

/// A time for the summary, `–` when there is none.
fn seconds(t: Option<f64>) -> String {
    t.map_or("–".into(), |t| format!("{t:.1} s"))
}
