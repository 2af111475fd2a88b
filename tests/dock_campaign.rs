//! Docking campaigns: the report does not depend on how many workers ran the trials, on a
//! split into shards, or on an interruption; failed trials replay exactly from their
//! scenario file; the journal refuses another campaign and keeps nothing stale.

use std::fs;
use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;

use lagoon::campaign::journal::{self, Journal, JournalError, Manifest, Shard};
use lagoon::campaign::{
    Campaign, CampaignRanges, CampaignReport, Trial, TrialResult, TrialSetup, run_trial, run_trials,
};
use lagoon::scenario::Scenario;
use lagoon_camera::render::{KinectModel, Renderer};

fn scenario_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/scenarios")
}

/// Four short trials of the calm scenario, the thresholder alone: 3 s each, so most time
/// out, and trial times and failures differ between them.
fn short_campaign() -> Campaign {
    let mut base = Scenario::load(&scenario_dir().join("dock-calm.ron")).unwrap();
    base.duration_s = 3.0;
    Campaign {
        set: base.docking_parameters,
        detector: false,
        sun_side: false,
        ranges: CampaignRanges {
            distance_m: Some((1.2, 2.0)),
            ..CampaignRanges::default()
        },
        trials: 4,
        seed: 11,
        base,
    }
}

fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("lagoon-campaign-{name}-{}", std::process::id()));
    let _ = fs::remove_dir_all(&dir);
    fs::create_dir_all(&dir).unwrap();
    dir
}

/// Runs `setups` on `jobs` workers into `journal`.
fn run_into(setups: &[TrialSetup], jobs: usize, journal: &mut Journal) {
    let todo: Vec<TrialSetup> = setups
        .iter()
        .filter(|s| !journal.finished().contains_key(&s.index))
        .cloned()
        .collect();
    run_trials(
        &todo,
        jobs,
        (&scenario_dir(), "dock-calm"),
        false,
        &AtomicBool::new(false),
        |t, _| Ok(journal.append(&t)?),
    )
    .unwrap();
}

fn report_of(journal: &Journal) -> CampaignReport {
    CampaignReport::of(journal.finished().values().cloned().collect())
}

#[test]
fn the_report_is_the_same_for_any_jobs_shards_and_interruption() {
    let campaign = short_campaign();
    let setups = campaign.draw().unwrap();
    let whole = Manifest::new(campaign.clone(), Shard::ALL);

    let one = temp_dir("jobs1");
    let mut j1 = Journal::open(&one, &whole, false).unwrap();
    run_into(&setups, 1, &mut j1);
    let reference = report_of(&j1);
    assert_eq!(reference.trials.len(), 4);
    assert!(
        reference
            .trials
            .windows(2)
            .any(|w| w[0].result != w[1].result || w[0].time_to_dock_s != w[1].time_to_dock_s),
        "the trials differ, so the comparison means something: {:?}",
        reference.trials
    );

    let two = temp_dir("jobs2");
    let mut j2 = Journal::open(&two, &whole, false).unwrap();
    run_into(&setups, 2, &mut j2);
    assert_eq!(report_of(&j2), reference, "two workers");

    // Interrupted after two trials (the journal holds them), a torn third line, resumed.
    let resumed = temp_dir("resume");
    let mut j3 = Journal::open(&resumed, &whole, false).unwrap();
    run_into(&setups[..2], 1, &mut j3);
    drop(j3);
    let trials = resumed.join(journal::TRIALS);
    let mut text = fs::read_to_string(&trials).unwrap();
    text.push_str("{\"index\":2,\"seed\":");
    fs::write(&trials, text).unwrap();
    let mut j3 = Journal::open(&resumed, &whole, false).unwrap();
    assert_eq!(j3.finished().len(), 2, "the torn line is dropped");
    run_into(&setups, 2, &mut j3);
    assert_eq!(report_of(&j3), reference, "resumed");

    // Two shards, merged.
    let shard_dirs: Vec<PathBuf> = (0..2)
        .map(|i| {
            let dir = temp_dir(&format!("shard{i}"));
            let shard = Shard { index: i, count: 2 };
            let mut j =
                Journal::open(&dir, &Manifest::new(campaign.clone(), shard), false).unwrap();
            let mine: Vec<TrialSetup> = setups
                .iter()
                .filter(|s| shard.owns(s.index))
                .cloned()
                .collect();
            run_into(&mine, 1, &mut j);
            dir
        })
        .collect();
    let (manifest, trials, _) = journal::merge(&shard_dirs).unwrap();
    assert_eq!(manifest.shard, Shard::ALL);
    assert_eq!(CampaignReport::of(trials), reference, "two shards merged");
    assert!(
        matches!(
            journal::merge(&shard_dirs[..1]),
            Err(JournalError::Merge(_))
        ),
        "a missing shard is refused"
    );

    for dir in [one, two, resumed].iter().chain(&shard_dirs) {
        fs::remove_dir_all(dir).unwrap();
    }
}

#[test]
fn a_failed_trial_replays_exactly_from_its_scenario_file() {
    let mut campaign = short_campaign();
    // A fix off by up to 1 m, the sun side asked for: every setting must travel in the file.
    campaign.ranges.reported_error_m = Some(1.0);
    campaign.sun_side = true;
    let setups = campaign.draw().unwrap();
    let mut renderer = Renderer::new(KinectModel::default()).unwrap();
    let never = AtomicBool::new(false);
    let dir = scenario_dir();
    let failed: Vec<(Trial, &TrialSetup)> = setups
        .iter()
        .map(|s| {
            (
                run_trial(s, &dir, "dock-calm", &mut renderer, None, &never).unwrap(),
                s,
            )
        })
        .filter(|(t, _)| !t.success)
        .collect();
    assert!(!failed.is_empty(), "3 s trials fail");
    for (trial, setup) in failed {
        assert!(setup.scenario.docking.reported_position_m.is_some());
        let file = ron::ser::to_string_pretty(
            &setup.scenario,
            ron::ser::PrettyConfig::new().struct_names(true),
        )
        .unwrap();
        // What `lagoon dock --scenario failed-trial-NNN.ron` runs: the file, parsed and
        // validated, docked as it says.
        let replayed = TrialSetup {
            scenario: Scenario::from_ron_str(&file, "failed-trial.ron").unwrap(),
            ..setup.clone()
        };
        assert_eq!(replayed.scenario, setup.scenario);
        let again = run_trial(
            &replayed,
            &dir,
            "failed-trial.ron",
            &mut renderer,
            None,
            &never,
        )
        .unwrap();
        assert_eq!(again, trial, "trial {} replays bit for bit", trial.index);
        assert_ne!(trial.result, TrialResult::Docked);
    }
}

#[test]
fn the_journal_refuses_another_campaign_and_keeps_nothing_stale() {
    let campaign = short_campaign();
    let dir = temp_dir("journal");
    let manifest = Manifest::new(campaign.clone(), Shard::ALL);
    drop(Journal::open(&dir, &manifest, false).unwrap());
    fs::write(dir.join("failed-trial-001.ron"), "stale").unwrap();
    let other = Manifest::new(
        Campaign {
            seed: 12,
            ..campaign.clone()
        },
        Shard::ALL,
    );
    let refused = Journal::open(&dir, &other, false).err().expect("refused");
    assert!(refused.to_string().contains("--restart"), "{refused}");
    assert!(
        dir.join("failed-trial-001.ron").exists(),
        "a refusal touches nothing"
    );
    drop(Journal::open(&dir, &other, true).unwrap());
    assert!(
        !dir.join("failed-trial-001.ron").exists(),
        "a restart removes the other run's failed trials"
    );
    fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn trials_beyond_the_cameras_reach_need_a_reported_fix() {
    let mut campaign = short_campaign();
    campaign.ranges.distance_m = Some((2.0, 8.0));
    let error = campaign.draw().expect_err("refused").to_string();
    assert!(error.contains("--reported-error-m"), "{error}");
    campaign.ranges.reported_error_m = Some(1.0);
    assert_eq!(campaign.draw().unwrap().len(), 4);
    // Without --distance-m the range follows the base scenario: 4.5 m ± 0.5 m.
    let mut base = short_campaign();
    base.ranges.distance_m = None;
    assert_eq!(base.distance_range_m().unwrap(), (4.0, 5.0));
}
