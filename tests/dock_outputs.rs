//! The outputs of `lagoon dock` from short headless docking runs: the MCAP log reads back,
//! the plots and the contact sheet decode, and an aborted run leaves no file.

use std::collections::{BTreeMap, BTreeSet};
use std::fs;
use std::io;
use std::path::{Path, PathBuf};

use base64::Engine;
use lagoon::closed_loop::{
    DockOutcome, LoopError, LoopIo, LoopObserver, LoopParams, LoopSample, ObserverError, dock,
};
use lagoon::dock_log::mcap_log::topics;
use lagoon::dock_log::plots::{OFFSETS_PX, TRAJECTORY_PX};
use lagoon::dock_log::{DockLog, DockLogPaths, phase_name};
use lagoon::scenario::Scenario;
use lagoon_camera::render::{Frame, KinectModel, Renderer};
use lagoon_vessels::docking::ParameterSet;

/// A fresh empty directory for one test.
fn out_dir(name: &str) -> PathBuf {
    let dir =
        std::env::temp_dir().join(format!("lagoon-dock-outputs-{name}-{}", std::process::id()));
    let _ = fs::remove_dir_all(&dir);
    fs::create_dir_all(&dir).unwrap();
    dir
}

/// Runs `max_time_s` of the calm docking scenario (hue thresholder alone) into `observer`.
fn run(observer: &mut dyn LoopObserver, max_time_s: f64) -> Result<DockOutcome, LoopError> {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/scenarios/dock-calm.ron");
    let scenario = Scenario::load(&path).unwrap();
    let mut sim = scenario.build(path.parent().unwrap(), "dock-calm").unwrap();
    let mut renderer = Renderer::new(KinectModel::default()).unwrap();
    let io = LoopIo {
        renderer: &mut renderer,
        detector: None,
        observer,
    };
    dock(
        &mut sim,
        io,
        &LoopParams::new(1, 0, ParameterSet::Calm, 1),
        max_time_s,
    )
}

fn names(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> = fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    names
}

/// Decodes a PNG and checks its size and that it is more than a few flat colours.
fn check_png(path: &Path, size: (u32, u32)) {
    let img = image::open(path).unwrap().to_rgb8();
    assert_eq!(img.dimensions(), size, "{}", path.display());
    let colours: BTreeSet<[u8; 3]> = img.pixels().map(|p| p.0).collect();
    assert!(
        colours.len() > 20,
        "{} looks blank: {} colours",
        path.display(),
        colours.len()
    );
}

#[test]
fn a_short_docking_writes_a_readable_mcap_plots_and_a_contact_sheet() {
    let dir = out_dir("run");
    let mut log = DockLog::create(&dir, 3.0).unwrap();
    let outcome = run(&mut log, 3.0).unwrap();
    assert_eq!(outcome.frames, 30);
    let paths = log.finish(&outcome.samples).unwrap();
    assert_eq!(paths, DockLogPaths::in_dir(&dir));
    assert_eq!(
        names(&dir),
        [
            "contact_sheet.png",
            "dock.mcap",
            "offsets.png",
            "trajectory.png"
        ],
        "the outputs and no temporary file"
    );

    let bytes = fs::read(&paths.mcap).unwrap();
    let summary = mcap::Summary::read(&bytes)
        .unwrap()
        .expect("a summary section");
    let found: BTreeSet<&str> = summary
        .channels
        .values()
        .map(|c| c.topic.as_str())
        .collect();
    assert_eq!(found, topics::ALL.into_iter().collect());
    let mut counts: BTreeMap<String, usize> = BTreeMap::new();
    let mut image = None;
    for message in mcap::MessageStream::new(&bytes).unwrap() {
        let message = message.unwrap();
        let topic = message.channel.topic.clone();
        let tick = counts.entry(topic.clone()).or_default();
        let sample: &LoopSample = &outcome.samples[*tick];
        *tick += 1;
        assert_eq!(message.log_time, (sample.time_s * 1e9).round() as u64);
        let json: serde_json::Value = serde_json::from_slice(&message.data).unwrap();
        match topic.as_str() {
            topics::IMAGE if image.is_none() => image = Some(json),
            topics::PHASE => assert_eq!(json["phase"], phase_name(sample.phase)),
            topics::APAD_POSE => {
                let x = json["pose"]["position"]["x"].as_f64().unwrap();
                assert!((x - f64::from(sample.truth.apad_m[0])).abs() < 1e-6);
            }
            _ => {}
        }
    }
    for topic in topics::ALL {
        assert_eq!(counts.get(topic), Some(&30), "one {topic} message per tick");
    }
    let image = image.expect("a frame message");
    assert_eq!(image["format"], "jpeg");
    let jpeg = base64::engine::general_purpose::STANDARD
        .decode(image["data"].as_str().unwrap())
        .unwrap();
    let frame = image::load_from_memory(&jpeg).unwrap();
    assert_eq!(
        (frame.width(), frame.height()),
        (240, 320),
        "upright, half size"
    );

    check_png(&paths.trajectory, TRAJECTORY_PX);
    check_png(&paths.offsets, OFFSETS_PX);
    // 30 frames thinned to 20 cells: 5 columns of 240 + 4 px, 4 rows of 320 + 22 + 4 px under
    // a 30 px legend.
    check_png(&paths.contact_sheet, (5 * 244 + 4, 30 + 4 * 346));
    fs::remove_dir_all(&dir).unwrap();
}

/// Forwards ticks to a [`DockLog`] and fails the write at tick `fail_at`.
struct FailingAt {
    log: DockLog,
    ticks: usize,
    fail_at: usize,
}

impl LoopObserver for FailingAt {
    fn tick(&mut self, sample: &LoopSample, frame: Option<&Frame>) -> Result<(), ObserverError> {
        self.ticks += 1;
        if self.ticks == self.fail_at {
            return Err(io::Error::other("disk full").into());
        }
        self.log.tick(sample, frame)
    }
}

#[test]
fn a_failing_or_aborted_run_leaves_no_file() {
    let dir = out_dir("abort");
    let mut failing = FailingAt {
        log: DockLog::create(&dir, 3.0).unwrap(),
        ticks: 0,
        fail_at: 5,
    };
    let error = run(&mut failing, 3.0).unwrap_err();
    assert!(error.to_string().contains("disk full"), "{error}");
    assert_eq!(failing.ticks, 5, "the loop stops at the failed write");
    drop(failing);
    assert_eq!(
        names(&dir),
        Vec::<String>::new(),
        "no output and no temporary file"
    );

    let missing = dir.join("missing");
    let error = DockLog::create(&missing, 3.0)
        .err()
        .expect("no directory to write in");
    assert!(error.to_string().contains("missing"), "{error}");
    assert_eq!(names(&dir), Vec::<String>::new());
    fs::remove_dir_all(&dir).unwrap();
}
