//! The files the tool reads, mutated thousands of ways (truncated, bytes flipped, numbers
//! replaced by NaN, infinities, huge, tiny or negative values, lines removed, duplicated or
//! swapped), give an error or run: never a panic. Every committed physics scenario (read,
//! validated and, every valid one, built and stepped), every planner scenario (read, validated
//! and, when valid, its start state drawn and partitioned), the vision calibration file
//! (read and validated), a docking campaign's base scenarios (their trials drawn, checked
//! and one built) and journal (resumed and merged), and a dataset's identity, frame record
//! and manifest (resumed, merged, finalised and evaluated). `LAGOON_MUTANT_SEED=N` draws another set of mutants;
//! `LAGOON_MUTANT_TRACE=1` prints each before it is tried (to find one that aborts).

use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::{Path, PathBuf};
use std::time::Instant;

use std::sync::atomic::AtomicBool;

use lagoon::campaign::journal::{self, Journal, Manifest, Shard};
use lagoon::campaign::{Campaign, CampaignRanges, CampaignReport, Trial, TrialResult};
use lagoon::scenario::Scenario;
use lagoon_camera::render::dataset::manifest::{
    FrameRecord, MANIFEST_FILE, Manifest as DatasetManifest,
};
use lagoon_camera::render::dataset::merge::merge;
use lagoon_camera::render::dataset::{
    DatasetConfig, ID_FILE, Shard as Shard2, finalise, generate, prepare,
};
use lagoon_camera::render::{KinectModel, RenderPool};
use lagoon_camera::vision::Detector;
use lagoon_camera::vision::eval::evaluate;
use lagoon_camera::vision::measurement::MeasurementModel;
use lagoon_camera::vision::runtime::{find_library, repo_root};
use lagoon_planner::mission::start_state;
use lagoon_planner::partition::partition;
use lagoon_planner::scenario::PlannerScenario;
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};

/// Mutants per file.
const MUTANTS: usize = 1000;

/// What replaces a number.
const NUMBERS: [&str; 12] = [
    "NaN",
    "inf",
    "-inf",
    "1e308",
    "-1e308",
    "-1",
    "0",
    "-0.0",
    "1e-320",
    "4294967296",
    "18446744073709551616",
    "99999999",
];

fn repo(path: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(path)
}

/// One mutation of `text` drawn from `rng`, and what it did.
fn mutate(text: &str, rng: &mut StdRng) -> (String, String) {
    let chars: Vec<char> = text.chars().collect();
    let lines: Vec<&str> = text.lines().collect();
    match rng.random_range(0..6) {
        0 => {
            let at = rng.random_range(0..chars.len());
            (
                chars[..at].iter().collect(),
                format!("truncated at char {at}"),
            )
        }
        1 => {
            let at = rng.random_range(0..chars.len());
            let by = char::from(rng.random_range(0x20u8..0x7f));
            let mut c = chars.clone();
            c[at] = by;
            (c.into_iter().collect(), format!("char {at} set to {by:?}"))
        }
        2 => {
            // The starts of the number tokens (a digit not inside a name).
            let starts: Vec<usize> = (0..chars.len())
                .filter(|&i| {
                    chars[i].is_ascii_digit()
                        && (i == 0
                            || !(chars[i - 1].is_alphanumeric() || "._-".contains(chars[i - 1])))
                })
                .collect();
            if starts.is_empty() {
                return (text.to_string(), "unchanged".into());
            }
            let start = starts[rng.random_range(0..starts.len())];
            let end = (start..chars.len())
                .find(|&i| !(chars[i].is_ascii_alphanumeric() || ".+-".contains(chars[i])))
                .unwrap_or(chars.len());
            let by = NUMBERS[rng.random_range(0..NUMBERS.len())];
            let old: String = chars[start..end].iter().collect();
            let mut out: String = chars[..start].iter().collect();
            out.push_str(by);
            out.extend(&chars[end..]);
            (out, format!("number {old} at char {start} set to {by}"))
        }
        3 => {
            let at = rng.random_range(0..lines.len());
            let mut l = lines.clone();
            l.remove(at);
            (l.join("\n"), format!("line {} removed", at + 1))
        }
        4 => {
            let at = rng.random_range(0..lines.len());
            let mut l = lines.clone();
            l.insert(at, lines[at]);
            (l.join("\n"), format!("line {} duplicated", at + 1))
        }
        _ => {
            let (a, b) = (
                rng.random_range(0..lines.len()),
                rng.random_range(0..lines.len()),
            );
            let mut l = lines.clone();
            l.swap(a, b);
            (
                l.join("\n"),
                format!("lines {} and {} swapped", a + 1, b + 1),
            )
        }
    }
}

/// Runs `check` on `MUTANTS` mutants of the file at `path`; the mutations that panicked.
/// `check` returns whether the mutant was valid.
fn survive(path: &Path, seed: u64, check: impl FnMut(&str) -> bool) -> (Vec<String>, usize) {
    let text = std::fs::read_to_string(path).expect("readable");
    survive_text(&path.display().to_string(), &text, MUTANTS, seed, check)
}

/// [`survive`] on `count` mutants of `text`, the file called `name`.
fn survive_text(
    name: &str,
    text: &str,
    count: usize,
    seed: u64,
    mut check: impl FnMut(&str) -> bool,
) -> (Vec<String>, usize) {
    let offset: u64 = std::env::var("LAGOON_MUTANT_SEED")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(0);
    let mut rng = StdRng::seed_from_u64(seed ^ offset.wrapping_mul(0x9E37_79B9_7F4A_7C15));
    let (mut panics, mut valid) = (Vec::new(), 0);
    for k in 0..count {
        let (mutant, what) = mutate(text, &mut rng);
        if std::env::var_os("LAGOON_MUTANT_TRACE").is_some() {
            eprintln!("{name} mutant {k}: {what}");
        }
        match catch_unwind(AssertUnwindSafe(|| check(&mutant))) {
            Ok(ok) => valid += usize::from(ok),
            Err(e) => {
                let message = e
                    .downcast_ref::<String>()
                    .cloned()
                    .or_else(|| e.downcast_ref::<&str>().map(|s| s.to_string()))
                    .unwrap_or_default();
                panics.push(format!("{name} mutant {k} ({what}): {message}"));
            }
        }
    }
    (panics, valid)
}

fn files(ending: &str, first_word: &str) -> Vec<PathBuf> {
    let mut found: Vec<PathBuf> = std::fs::read_dir(repo("assets/scenarios"))
        .expect("the scenarios")
        .map(|e| e.expect("entry").path())
        .filter(|p| p.to_string_lossy().ends_with(ending))
        .filter(|p| {
            let text = std::fs::read_to_string(p).unwrap_or_default();
            text.lines()
                .map(str::trim_start)
                .find(|l| !l.is_empty() && !l.starts_with("//"))
                .is_some_and(|l| l.starts_with(first_word))
        })
        .collect();
    found.sort();
    found
}

fn report(kind: &str, results: Vec<(Vec<String>, usize)>, files: usize, started: Instant) {
    report_n(kind, results, files, MUTANTS, started);
}

fn report_n(
    kind: &str,
    results: Vec<(Vec<String>, usize)>,
    files: usize,
    mutants: usize,
    started: Instant,
) {
    let valid: usize = results.iter().map(|r| r.1).sum();
    let panics: Vec<String> = results.into_iter().flat_map(|r| r.0).collect();
    println!(
        "{kind}: {files} files × {mutants} mutants, {valid} valid, {} panicked, {:.1} s",
        panics.len(),
        started.elapsed().as_secs_f64()
    );
    assert!(
        panics.is_empty(),
        "{} mutants panicked:\n{}",
        panics.len(),
        panics[..panics.len().min(10)].join("\n")
    );
}

#[test]
fn mutated_physics_scenarios_give_an_error_or_run() {
    let started = Instant::now();
    let files = files(".ron", "Scenario(");
    assert!(files.len() >= 10, "{files:?}");
    let base = repo("assets/scenarios");
    let results = files
        .iter()
        .enumerate()
        .map(|(i, path)| {
            survive(path, i as u64, |text| {
                let Ok(scenario) = Scenario::from_ron_str(text, "mutant.ron") else {
                    return false;
                };
                if let Ok(mut sim) = scenario.build(&base, "mutant.ron") {
                    for _ in 0..5 {
                        if sim.step().is_err() {
                            break;
                        }
                    }
                }
                true
            })
        })
        .collect();
    report("physics scenarios", results, files.len(), started);
}

#[test]
fn mutated_planner_scenarios_give_an_error_or_run() {
    let started = Instant::now();
    let files = files(".ron", "PlannerScenario(");
    assert!(files.len() >= 4, "{files:?}");
    let results = files
        .iter()
        .enumerate()
        .map(|(i, path)| {
            survive(path, 100 + i as u64, |text| {
                let Ok(s) = PlannerScenario::from_ron_str(text, "mutant.ron") else {
                    return false;
                };
                let start = start_state(&s, 0);
                let _ = partition(&s, &start.homes, &start.batteries, 0);
                true
            })
        })
        .collect();
    report("planner scenarios", results, files.len(), started);
}

#[test]
fn a_mutated_vision_calibration_gives_an_error_or_loads() {
    let started = Instant::now();
    let path = repo("assets/calibration/vision-measurement.json");
    let results = vec![survive(&path, 200, |text| {
        MeasurementModel::from_json(text, Path::new("mutant.json")).is_ok()
    })];
    report("vision calibration", results, 1, started);
}

/// A docking campaign of `trials` around `base`, over the whole sea-state range.
fn campaign_of(base: Scenario, trials: u32) -> Campaign {
    Campaign {
        set: base.docking_parameters,
        detector: false,
        sun_side: false,
        ranges: CampaignRanges {
            sea_level: Some((0.0, 1.0)),
            night_fraction: 0.5,
            ..CampaignRanges::default()
        },
        trials,
        seed: 1,
        base,
    }
}

#[test]
fn mutated_campaign_bases_give_an_error_or_draw_their_trials() {
    let started = Instant::now();
    let files: Vec<PathBuf> = files(".ron", "Scenario(")
        .into_iter()
        .filter(|p| {
            p.file_name()
                .is_some_and(|n| n.to_string_lossy().starts_with("dock-"))
        })
        .collect();
    assert!(files.len() >= 3, "{files:?}");
    let base_dir = repo("assets/scenarios");
    let results = files
        .iter()
        .enumerate()
        .map(|(i, path)| {
            survive(path, 300 + i as u64, |text| {
                let Ok(base) = Scenario::from_ron_str(text, "mutant.ron") else {
                    return false;
                };
                let Ok(setups) = campaign_of(base, 6).draw() else {
                    return false;
                };
                for setup in &setups {
                    let _ = setup.scenario.check_renderable("mutant.ron");
                }
                if let Ok(mut sim) = setups[0].scenario.build(&base_dir, "mutant.ron") {
                    let _ = sim.step();
                }
                true
            })
        })
        .collect();
    report("campaign bases", results, files.len(), started);
}

/// A scratch directory for one test.
fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("lagoon-formats-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("scratch");
    dir
}

#[test]
fn mutated_campaign_journals_give_an_error_or_resume() {
    let started = Instant::now();
    let base = Scenario::load(&repo("assets/scenarios/dock-calm.ron")).expect("dock-calm");
    let campaign = campaign_of(base, 4);
    let manifest = Manifest::new(campaign.clone(), Shard::ALL);
    let dir = scratch("journal");
    let mut journal = Journal::open(&dir, &manifest, false).expect("journal");
    for (k, setup) in campaign.draw().expect("trials").iter().enumerate() {
        journal
            .append(&Trial {
                index: setup.index,
                seed: setup.scenario.seed,
                distance_m: setup.distance_m,
                bearing_deg: setup.bearing_deg,
                sun_relative_deg: setup.sun_relative_deg,
                hs_m: setup.hs_m,
                sun_elevation_deg: setup.scenario.world.sun.elevation_deg,
                wind_m_s: setup.wind_m_s,
                current_m_s: setup.current_m_s,
                success: k % 2 == 0,
                docked_and_charging: k % 2 == 0,
                charging_fraction: (k % 2 == 0).then_some(0.97),
                time_to_dock_s: (k % 2 == 0).then_some(20.0 + k as f64),
                simulated_s: 30.0,
                result: if k % 2 == 0 {
                    TrialResult::Docked
                } else {
                    TrialResult::Timeout
                },
            })
            .expect("append");
    }
    drop(journal);
    let originals: Vec<(&str, String)> = [journal::MANIFEST, journal::TRIALS]
        .into_iter()
        .map(|name| (name, std::fs::read_to_string(dir.join(name)).expect(name)))
        .collect();
    let results = originals
        .iter()
        .enumerate()
        .map(|(i, (name, text))| {
            survive_text(name, text, MUTANTS, 400 + i as u64, |mutant| {
                for (other, original) in &originals {
                    let body = if other == name { mutant } else { original };
                    std::fs::write(dir.join(other), body).expect("write");
                }
                let resumed = Journal::open(&dir, &manifest, false).is_ok();
                if let Ok((merged, trials, _)) = journal::merge(std::slice::from_ref(&dir)) {
                    let _ = CampaignReport::of(trials);
                    let _ = merged.campaign.draw();
                }
                resumed
            })
        })
        .collect();
    report("campaign journals", results, originals.len(), started);
    std::fs::remove_dir_all(dir).expect("clean up");
}

#[test]
fn mutated_dataset_files_give_an_error_or_resume() {
    let started = Instant::now();
    let dir = scratch("dataset");
    let config = DatasetConfig {
        frames: 2,
        seed: 3,
        out: dir.clone(),
        shard: Shard2::ALL,
    };
    let kinect = KinectModel::default();
    let mut pool = RenderPool::new(kinect, 1).expect("renderer");
    let never = AtomicBool::new(false);
    generate(&config, &mut pool, &never, &mut |_| {}).expect("dataset");
    let library = find_library(None, &repo_root()).expect("run scripts/setup.sh first");
    let mut detector =
        Detector::load(&Detector::default_model(&repo_root()), &library, 1).expect("detector");
    let merged = scratch("dataset-merged");
    let names = [ID_FILE, "records/000000.json", MANIFEST_FILE];
    let originals: Vec<(&str, String)> = names
        .into_iter()
        .map(|name| (name, std::fs::read_to_string(dir.join(name)).expect(name)))
        .collect();
    // Evaluating runs the detector on each mutant: fewer of them.
    let counts = [MUTANTS, MUTANTS / 5, MUTANTS];
    let results = originals
        .iter()
        .zip(counts)
        .enumerate()
        .map(|(i, ((name, text), count))| {
            survive_text(name, text, count, 500 + i as u64, |mutant| {
                for (other, original) in &originals {
                    let body = if other == name { mutant } else { original };
                    std::fs::write(dir.join(other), body).expect("write");
                }
                match *name {
                    ID_FILE => {
                        let _ = merge(std::slice::from_ref(&dir), &merged, &kinect);
                        prepare(&config).is_ok()
                    }
                    MANIFEST_FILE => DatasetManifest::load(&dir).is_ok(),
                    _ => {
                        let _ = finalise(&config, None, &kinect);
                        let _ = evaluate(&dir, &mut detector, Some(1));
                        FrameRecord::load_intact(&dir, &dir.join(name)).is_some()
                    }
                }
            })
        })
        .collect();
    report_n("dataset files", results, names.len(), MUTANTS, started);
    for d in [dir, merged] {
        std::fs::remove_dir_all(d).expect("clean up");
    }
}
