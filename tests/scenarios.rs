//! Every scenario file in assets/scenarios parses and validates; malformed files fail with
//! file:line:column and what was expected.

use std::path::{Path, PathBuf};

use lagoon::scenario::{Scenario, ScenarioError};
use lagoon_planner::scenario::PlannerScenario;

fn scenario_files() -> Vec<PathBuf> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/scenarios");
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "ron"))
        .collect();
    files.sort();
    files
}

/// The top-level struct name of a RON file, after comments.
fn top_level_name(text: &str) -> String {
    text.lines()
        .map(str::trim)
        .find(|l| !l.is_empty() && !l.starts_with("//") && !l.starts_with("#!"))
        .unwrap_or("")
        .split('(')
        .next()
        .unwrap_or("")
        .to_string()
}

#[test]
fn every_scenario_file_parses_and_validates() {
    let files = scenario_files();
    assert!(files.len() >= 7, "{files:?}");
    for file in files {
        let text = std::fs::read_to_string(&file).unwrap();
        match top_level_name(&text).as_str() {
            "Scenario" => {
                let mut scenario = Scenario::load(&file).unwrap_or_else(|e| panic!("{e}"));
                let base = lagoon::scenario::base_dir_of(&file);
                // A mission's fleet (which its faults name) comes from the mission.
                if let Some(mission) = scenario.mission.clone() {
                    scenario = lagoon::mission::mission_scenario(&scenario, &mission, 0).0;
                }
                scenario
                    .build(&base, &file.display().to_string())
                    .unwrap_or_else(|e| panic!("{e}"));
            }
            "PlannerScenario" => {
                PlannerScenario::load(&file).unwrap_or_else(|e| panic!("{e}"));
            }
            other => panic!("{}: unknown scenario kind `{other}`", file.display()),
        }
    }
}

fn error_of(text: &str) -> String {
    match Scenario::from_ron_str(text, "bad.ron") {
        Err(e) => e.to_string(),
        Ok(_) => panic!("accepted a bad scenario"),
    }
}

const GOOD: &str = r#"Scenario(
    name: "t",
    world: World(
        area: [(0.0, 0.0), (10.0, 0.0), (10.0, 10.0)],
        seabed: Flat(depth_m: 2.0),
        waves: Irregular(hs_m: 0.3, tp_s: 2.0, direction_deg: 0.0),
    ),
)"#;

#[test]
fn malformed_files_point_at_the_problem() {
    Scenario::from_ron_str(GOOD, "good.ron").unwrap();
    let syntax = error_of(&GOOD.replace("depth_m: 2.0)", "depth_m: 2.0"));
    assert!(syntax.starts_with("bad.ron:"), "{syntax}");
    let unknown = error_of(&GOOD.replace("name: \"t\",", "name: \"t\",\n    colour: 3,"));
    assert!(
        unknown.starts_with("bad.ron:3:") && unknown.contains("colour"),
        "{unknown}"
    );
    let range = error_of(&GOOD.replace("hs_m: 0.3", "hs_m: 50.0"));
    assert!(
        range.starts_with("bad.ron:6:26:") && range.contains("world.waves.hs_m"),
        "{range}"
    );
    assert!(range.contains("expected a wave height"), "{range}");
    let negative = error_of(&GOOD.replace("depth_m: 2.0", "depth_m: -2.0"));
    assert!(
        negative.starts_with("bad.ron:5:") && negative.contains("seabed.depth_m"),
        "{negative}"
    );
    let dt = error_of(&GOOD.replace("name: \"t\",", "name: \"t\",\n    dt_s: 0.0,"));
    assert!(
        dt.starts_with("bad.ron:3:5:") && dt.contains("dt_s"),
        "{dt}"
    );
    let nan = error_of(&GOOD.replace("tp_s: 2.0", "tp_s: NaN"));
    assert!(nan.contains("world.waves.tp_s"), "{nan}");
    let start = error_of(&GOOD.replace(
        "name: \"t\",",
        "name: \"t\",\n    start_utc: \"2018-13-01T00:00:00Z\",",
    ));
    assert!(
        start.starts_with("bad.ron:3:") && start.contains("RFC 3339"),
        "{start}"
    );
}

/// `start_utc` is the logs' epoch: the default is the 2018 trial, any RFC 3339 offset is
/// the same instant, and it writes back as it was read.
#[test]
fn the_start_time_reads_and_writes_back() {
    let default = Scenario::from_ron_str(GOOD, "good.ron").unwrap();
    assert_eq!(default.start_utc.to_string(), "2018-10-11T12:43:07.349Z");
    let text = GOOD.replace(
        "name: \"t\",",
        "name: \"t\",\n    start_utc: \"2026-06-21T14:00:00+02:00\",",
    );
    let scenario = Scenario::from_ron_str(&text, "good.ron").unwrap();
    assert_eq!(scenario.start_utc.to_string(), "2026-06-21T12:00:00Z");
    assert_eq!(scenario.log_clock().ns(1.5), 1_782_043_201_500_000_000);
    let back = ron::to_string(&scenario).unwrap();
    assert_eq!(Scenario::from_ron_str(&back, "back.ron").unwrap(), scenario);
}

#[test]
fn a_missing_file_names_it() {
    let err = Scenario::load(Path::new("/nonexistent/scenario.ron")).unwrap_err();
    assert!(matches!(err, ScenarioError::Io { .. }));
    assert!(err.to_string().contains("/nonexistent/scenario.ron"));
}

/// The README's example scenario is a valid scenario, camera and docking sections included.
#[test]
fn the_readme_example_scenario_parses_and_validates() {
    let readme =
        std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("README.md")).unwrap();
    let section = &readme[readme.find("## Scenario files").expect("the section")..];
    let start = section.find("```ron\n").expect("a RON block") + "```ron\n".len();
    let text = &section[start..start + section[start..].find("```").unwrap()];
    let scenario = Scenario::from_ron_str(text, "README.md").unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(scenario.camera.detector_latency_s, 0.2);
    assert_eq!(scenario.camera.thresholder_latency_s, 0.1);
    assert_eq!(scenario.docking.reported_position_m, Some((0.5, 4.0)));
    assert_eq!(scenario.camera.environment.map(|e| e.droplets), Some(0.3));
}

/// Camera and docking settings a scenario cannot use are refused with their field.
#[test]
fn camera_and_docking_limits_are_validated() {
    let base = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/scenarios/dock-calm.ron"),
    )
    .unwrap();
    let with = |section: &str| {
        let text = base.replacen("Scenario(", &format!("Scenario(\n    {section},"), 1);
        Scenario::from_ron_str(&text, "x.ron")
            .err()
            .map(|e| e.to_string())
    };
    let latency = with("camera: (detector_latency_s: -1.0)").expect("refused");
    assert!(latency.contains("camera.detector_latency_s"), "{latency}");
    let hue = with("camera: (thresholder_latency_s: 9.0)").expect("refused");
    assert!(hue.contains("camera.thresholder_latency_s"), "{hue}");
    let dock = with("docking: (dock: 7)").expect("refused");
    assert!(dock.contains("docking.dock"), "{dock}");
    assert!(with("camera: (detector_latency_s: 0.0), docking: (settle_s: 0.0)").is_none());
}

/// Planner scenarios with non-finite or out-of-area positions are refused with their field,
/// before a mission can panic or report garbage (issue 18).
#[test]
fn planner_positions_must_be_finite_and_inside_the_area() {
    let venice = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/scenarios/venice-baseline.ron"),
    )
    .unwrap();
    let refused = |from: &str, to: &str, field: &str| {
        assert!(venice.contains(from), "venice-baseline.ron changed: {from}");
        let text = venice.replacen(from, to, 1);
        let error = PlannerScenario::from_ron_str(&text, "x.ron")
            .expect_err(to)
            .to_string();
        assert!(error.contains(field), "{to}: {error}");
    };
    let area = "max: (x: 100.0, y: 100.0)";
    refused(area, "max: (x: inf, y: 100.0)", "world.area");
    refused(area, "max: (x: 1e308, y: 100.0)", "world.area");
    refused(
        "min: (x: 0.0, y: 0.0)",
        "min: (x: NaN, y: 0.0)",
        "world.area",
    );
    let apad = "apads: [(x: 50.0, y: 50.0)]";
    refused(apad, "apads: [(x: NaN, y: 50.0)]", "fleet.apads[0]");
    refused(apad, "apads: [(x: 500.0, y: 50.0)]", "fleet.apads[0]");
    refused(
        "drift_m_s: 0.0,",
        "drift_m_s: 0.0, outlier: Some((x: NaN, y: 0.0)),",
        "world.outlier",
    );
}
