//! The files the tool reads, mutated thousands of ways (truncated, bytes flipped, numbers
//! replaced by NaN, infinities, huge, tiny or negative values, lines removed, duplicated or
//! swapped), give an error or run: never a panic. Every committed physics scenario (read,
//! validated and, when valid, built and stepped), every planner scenario (read, validated
//! and, when valid, its start state drawn and partitioned) and the vision calibration file
//! (read and validated). `LAGOON_MUTANT_SEED=N` draws another set of mutants;
//! `LAGOON_MUTANT_TRACE=1` prints each before it is tried (to find one that aborts).

use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::{Path, PathBuf};
use std::time::Instant;

use lagoon::scenario::Scenario;
use lagoon_camera::vision::measurement::MeasurementModel;
use lagoon_planner::mission::start_state;
use lagoon_planner::partition::partition;
use lagoon_planner::scenario::PlannerScenario;
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};

/// Mutants per file.
const MUTANTS: usize = 1000;
/// Most valid mutants of one file that are built and stepped (a build takes tens of
/// milliseconds to seconds: the larger areas' seabeds, the bathymetry grids).
const MAX_BUILDS: usize = 3;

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
fn survive(path: &Path, seed: u64, mut check: impl FnMut(&str) -> bool) -> (Vec<String>, usize) {
    let text = std::fs::read_to_string(path).expect("readable");
    let offset: u64 = std::env::var("LAGOON_MUTANT_SEED")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(0);
    let mut rng = StdRng::seed_from_u64(seed ^ offset.wrapping_mul(0x9E37_79B9_7F4A_7C15));
    let (mut panics, mut valid) = (Vec::new(), 0);
    for k in 0..MUTANTS {
        let (mutant, what) = mutate(&text, &mut rng);
        if std::env::var_os("LAGOON_MUTANT_TRACE").is_some() {
            eprintln!("{} mutant {k}: {what}", path.display());
        }
        match catch_unwind(AssertUnwindSafe(|| check(&mutant))) {
            Ok(ok) => valid += usize::from(ok),
            Err(e) => {
                let message = e
                    .downcast_ref::<String>()
                    .cloned()
                    .or_else(|| e.downcast_ref::<&str>().map(|s| s.to_string()))
                    .unwrap_or_default();
                panics.push(format!("{} mutant {k} ({what}): {message}", path.display()));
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
    let valid: usize = results.iter().map(|r| r.1).sum();
    let panics: Vec<String> = results.into_iter().flat_map(|r| r.0).collect();
    println!(
        "{kind}: {files} files × {MUTANTS} mutants, {valid} valid, {} panicked, {:.1} s",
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
            let mut builds = 0;
            survive(path, i as u64, |text| {
                let Ok(scenario) = Scenario::from_ron_str(text, "mutant.ron") else {
                    return false;
                };
                if builds < MAX_BUILDS {
                    builds += 1;
                    if let Ok(mut sim) = scenario.build(&base, "mutant.ron") {
                        for _ in 0..5 {
                            if sim.step().is_err() {
                                break;
                            }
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
