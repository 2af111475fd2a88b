//! The outputs of `lagoon dock` from short headless docking runs: the MCAP log reads back,
//! the plots and the contact sheet decode, `samples.csv` and `report.json` parse column by
//! column and field by field as README.md documents them, and an aborted run leaves no file.

use std::collections::{BTreeMap, BTreeSet};
use std::fs;
use std::io;
use std::path::{Path, PathBuf};

mod common;

use foxglove::Decode;
use foxglove::messages::{CompressedImage, PoseInFrame};
use lagoon::closed_loop::{
    DockOutcome, LoopError, LoopIo, LoopObserver, LoopParams, LoopSample, ObserverError, dock,
};
use lagoon::dock_log::mcap_log::topics;
use lagoon::dock_log::plots::{OFFSETS_PX, TRAJECTORY_PX};
use lagoon::dock_log::report::DockReport;
use lagoon::dock_log::samples::{SAMPLE_COLUMNS, write_samples};
use lagoon::dock_log::{DockLog, DockLogPaths, phase_name};
use lagoon::foxglove_log::{LogClock, StartUtc};
use lagoon::scenario::Scenario;
use lagoon_camera::render::snapshot::Environment;
use lagoon_camera::render::{Frame, KinectModel, Renderer};
use lagoon_vessels::ApadId;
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
    sim.camera = Environment::default();
    let mut renderer = Renderer::new(KinectModel::default()).unwrap();
    let io = LoopIo {
        renderer: &mut renderer,
        detector: None,
        observer,
    };
    dock(
        &mut sim,
        io,
        &LoopParams::new(ApadId(1), 0, ParameterSet::Calm, 1),
        max_time_s,
    )
}

/// The logs' clock of these runs: the scenario's default start.
fn clock() -> LogClock {
    LogClock::new(StartUtc::default())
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
    let mut log = DockLog::create(&dir, 3.0, clock(), None).unwrap();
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
    // 2018-10-11T12:43:07.349Z, the default start, in UTC nanoseconds.
    let start_ns = 1_539_261_787_349_000_000u64;
    for message in mcap::MessageStream::new(&bytes).unwrap() {
        let message = message.unwrap();
        let topic = message.channel.topic.clone();
        let tick = counts.entry(topic.clone()).or_default();
        let sample: &LoopSample = &outcome.samples[*tick];
        *tick += 1;
        let log_time = start_ns + (sample.time_s * 1e9).round() as u64;
        assert_eq!(
            message.log_time, log_time,
            "UTC: the start plus the simulated time"
        );
        match topic.as_str() {
            topics::IMAGE if image.is_none() => {
                image = Some(CompressedImage::decode(&message.data[..]).unwrap());
            }
            topics::APAD_POSE | topics::APAD_ESTIMATE => {
                let pose = PoseInFrame::decode(&message.data[..]).unwrap();
                let stamp = pose.timestamp.expect("a timestamp");
                assert_eq!(stamp.total_nanos(), log_time);
                assert_eq!(pose.frame_id, "world");
                let x = pose.pose.unwrap().position.unwrap().x;
                let want = if topic == topics::APAD_POSE {
                    sample.truth.apad_m[0]
                } else {
                    sample.estimate_m[0]
                };
                assert!(
                    (x - f64::from(want)).abs() < 1e-6,
                    "{topic}: {x} against {want}"
                );
            }
            _ => {}
        }
    }
    for topic in topics::ALL {
        assert_eq!(counts.get(topic), Some(&30), "one {topic} message per tick");
    }
    let image = image.expect("a frame message");
    assert_eq!(image.format, "jpeg");
    let frame = image::load_from_memory(&image.data).unwrap();
    assert_eq!(
        (frame.width(), frame.height()),
        (240, 320),
        "upright, half size"
    );
    // The field's readers agree: the official `mcap` reader with CRCs, every message against
    // the schema stored with it, Foxglove's against the official schemas.
    let checked = common::python("foxglove_check.py", &[&paths.mcap]);
    assert_eq!(checked["first_log_time_ns"], start_ns);
    assert_eq!(
        checked["schemas"][topics::IMAGE],
        "foxglove.CompressedImage"
    );
    assert_eq!(checked["schemas"][topics::TF], "foxglove.FrameTransforms");
    for topic in topics::ALL {
        assert_eq!(checked["messages"][topic], 30, "{topic}");
    }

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
        log: DockLog::create(&dir, 3.0, clock(), None)
            .unwrap()
            .with_ros2_bag(&dir)
            .unwrap(),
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
    let error = DockLog::create(&missing, 3.0, clock(), None)
        .err()
        .expect("no directory to write in");
    assert!(error.to_string().contains("missing"), "{error}");
    assert_eq!(names(&dir), Vec::<String>::new());
    fs::remove_dir_all(&dir).unwrap();
}

/// `lagoon dock --ros2-bag`: the bag opens with `rosbags` (every message deserialises with the
/// definitions stored in it, header stamps equal log times), one message per topic per tick
/// (the camera's on the 30 camera ticks), and the poses are the samples'.
#[test]
fn the_ros2_bag_of_a_short_docking_reads_back_with_rosbags() {
    use lagoon_bridge::bag2::dock::TOPICS;
    use lagoon_bridge::tick::topics as ros;
    let dir = out_dir("ros2");
    // 6 s: the cap comes into view, so the detections are filled as well as empty.
    let mut log = DockLog::create(&dir, 6.0, clock(), None)
        .unwrap()
        .with_ros2_bag(&dir)
        .unwrap();
    let outcome = run(&mut log, 6.0).unwrap();
    let paths = log.finish(&outcome.samples).unwrap();
    let bag = paths.ros2_bag.expect("a bag was asked for");
    assert_eq!(bag, dir.join("dock_ros2"));
    assert_eq!(names(&bag), ["dock_ros2_0.mcap", "metadata.yaml"]);
    let summary = common::python("ros2_bag_check.py", &[&bag]);
    let topics = &summary["topics"];
    let ticks = outcome.samples.len() as u64;
    let camera_ticks = outcome.frames;
    for (topic, msgtype) in TOPICS {
        let count = match topic {
            ros::IMAGE_COMPRESSED | ros::CAMERA_INFO => camera_ticks,
            ros::SPEED_REFERENCE => outcome
                .samples
                .iter()
                .filter(|s| s.command.nu_ref.is_some())
                .count() as u64,
            _ => ticks,
        };
        if count == 0 {
            assert!(topics.get(topic).is_none(), "{topic}");
            continue;
        }
        assert_eq!(topics[topic]["type"], msgtype, "{topic}");
        assert_eq!(topics[topic]["count"], count, "{topic}");
    }
    assert_eq!(
        topics[ros::TF]["frames"],
        serde_json::json!(["world->apad/base_link", "world->apad/kinect_optical"])
    );
    assert_eq!(
        topics[ros::IMAGE_COMPRESSED]["frames"],
        serde_json::json!(["apad/kinect_optical"])
    );
    let info = &topics[ros::CAMERA_INFO]["first"];
    assert_eq!(
        (info["width"].as_u64(), info["height"].as_u64()),
        (Some(640), Some(480))
    );
    let last = outcome.samples.last().unwrap();
    let pose = &topics[ros::APAD_TRUTH]["last"]["pose"];
    let x = pose["position"]["x"].as_f64().unwrap();
    let qz = pose["orientation"]["z"].as_f64().unwrap();
    assert!((x - f64::from(last.truth.apad_m[0])).abs() < 1e-6, "{x}");
    assert!(
        (qz - (f64::from(last.truth.heading_rad) / 2.0).sin()).abs() < 1e-6,
        "{qz}"
    );
    assert_eq!(
        topics[ros::PHASE]["last"]["data"],
        phase_name(last.phase),
        "the last phase"
    );
    assert_eq!(
        topics[ros::APAD_TRUTH]["last_time_ns"],
        (last.time_s * 1e9).round() as u64
    );
    // The aPad's own gauges: its pack as the sample read it, four docks, open and empty.
    let pack = &topics[ros::BATTERY]["last"];
    let percentage = pack["percentage"].as_f64().unwrap();
    assert!(
        (percentage - last.gauges.battery.charge).abs() < 1e-6 && percentage > 0.0,
        "{pack}"
    );
    let voltage = pack["voltage"].as_f64().unwrap();
    assert!(
        (voltage - last.gauges.battery.voltage_v).abs() < 1e-4 && voltage > 10.0,
        "{pack}"
    );
    assert_eq!(
        topics[ros::BATTERY]["frames"],
        serde_json::json!(["apad/base_link"])
    );
    let docks: serde_json::Value =
        serde_json::from_str(topics[ros::DOCKS]["last"]["data"].as_str().unwrap()).unwrap();
    assert_eq!(docks.as_array().unwrap().len(), 4, "{docks}");
    assert_eq!(docks[0]["slot_occupied"], false, "{docks}");
    assert_eq!(docks[3]["index"], 3, "{docks}");
    assert_eq!(docks, serde_json::to_value(last.gauges.docks).unwrap());
    // The finds as vision_msgs/Detection2DArray: one Detection2D per find, in the raw frame.
    let finds = |s: &LoopSample| {
        [s.vision.threshold_box, s.vision.detector_box]
            .iter()
            .flatten()
            .count()
    };
    let detections = &topics[ros::DETECTIONS]["last"];
    assert_eq!(detections["header"]["frame_id"], "apad/kinect_optical");
    assert_eq!(
        detections["detections"].as_array().unwrap().len(),
        finds(last)
    );
    let seen = outcome
        .samples
        .iter()
        .rev()
        .find(|s| finds(s) > 0)
        .expect("the cap is found within the run");
    let detected = &topics[ros::DETECTIONS]["last_detected"];
    assert_eq!(
        topics[ros::DETECTIONS]["last_detected_time_ns"],
        (seen.time_s * 1e9).round() as u64
    );
    let first = &detected["detections"][0];
    assert_eq!(first["id"], "threshold", "{detected}");
    let [x0, y0, x1, y1] = seen.vision.threshold_box.unwrap().map(f64::from);
    let bbox = &first["bbox"];
    for (got, want) in [
        (&bbox["center"]["position"]["x"], (x0 + x1) / 2.0),
        (&bbox["center"]["position"]["y"], (y0 + y1) / 2.0),
        (&bbox["size_x"], x1 - x0),
        (&bbox["size_y"], y1 - y0),
    ] {
        assert!((got.as_f64().unwrap() - want).abs() < 1e-9, "{bbox}");
    }
    let hypothesis = &first["results"][0]["hypothesis"];
    assert_eq!(hypothesis["class_id"], "amussel_cap");
    assert_eq!(hypothesis["score"], 1.0);
    fs::remove_dir_all(&dir).unwrap();
}

/// An optional number: empty, or a float.
fn optional(field: &str) -> Option<f64> {
    (!field.is_empty()).then(|| field.parse().unwrap_or_else(|e| panic!("{field:?}: {e}")))
}

#[test]
fn samples_csv_and_report_json_parse_as_documented() {
    let dir = out_dir("samples");
    // 6 s: the cap comes into view, so the finds' columns are filled as well as empty.
    let outcome = run(&mut (), 6.0).unwrap();
    let ticks = outcome.samples.len();
    assert_eq!(ticks, 60, "6 s at the camera's 10 Hz");
    let samples_path = dir.join("samples.csv");
    write_samples(&samples_path, &outcome.samples).unwrap();
    let report = DockReport::new("dock-calm", 1, &outcome, 6.0);
    report.write(&dir.join("report.json")).unwrap();
    assert_eq!(
        names(&dir),
        ["report.json", "samples.csv"],
        "no temporary file"
    );

    // samples.csv: the documented header, one row per tick, every column parses and holds
    // the tick's value.
    assert_eq!(
        common::documented_names(&common::readme_section("#### `samples.csv`")),
        SAMPLE_COLUMNS,
        "README.md documents every column, in order"
    );
    let mut reader = csv::Reader::from_path(&samples_path).unwrap();
    assert_eq!(reader.headers().unwrap(), SAMPLE_COLUMNS.as_slice());
    let rows: Vec<csv::StringRecord> = reader.records().map(Result::unwrap).collect();
    assert_eq!(rows.len(), ticks, "one row per tick");
    let phases = [
        "Idle",
        "Transit",
        "Pan",
        "Search",
        "Approach",
        "Grasp",
        "Docked",
        "Undock",
        "Failed(Timeout)",
        "Failed(MissedGrasp)",
    ];
    let close = |field: &str, value: f64, decimals: i32| {
        let parsed: f64 = field.parse().unwrap_or_else(|e| panic!("{field:?}: {e}"));
        assert!(
            (parsed - value).abs() <= 0.51 * 10f64.powi(-decimals),
            "{field} for {value}"
        );
    };
    let mut found = [0usize; 3];
    for (row, s) in rows.iter().zip(&outcome.samples) {
        assert_eq!(row.len(), SAMPLE_COLUMNS.len());
        close(&row[0], s.time_s, 2);
        close(&row[1], f64::from(s.truth.apad_m[0]), 4);
        close(&row[2], f64::from(s.truth.apad_m[1]), 4);
        close(&row[3], f64::from(s.truth.heading_rad), 4);
        assert_eq!(&row[4], phase_name(s.phase));
        assert!(phases.contains(&&row[4]), "{}", &row[4]);
        assert_eq!(&row[5], format!("{:?}", s.sensor));
        assert!(["Rgb", "Ir"].contains(&&row[5]));
        for (k, find) in [s.vision.threshold, s.vision.detector, s.vision.tracked]
            .into_iter()
            .enumerate()
        {
            for axis in 0..2 {
                let field = optional(&row[6 + 2 * k + axis]);
                assert_eq!(
                    field.is_some(),
                    find.is_some(),
                    "column {}",
                    6 + 2 * k + axis
                );
                if let (Some(v), Some(e)) = (field, find) {
                    assert!((v - e[axis]).abs() <= 5.1e-5 && v.abs() <= 1.5);
                    found[k] += 1;
                }
            }
        }
        for axis in 0..3 {
            let field = optional(&row[12 + axis]);
            assert_eq!(field.is_some(), s.command.nu_ref.is_some());
            if let (Some(v), Some(nu)) = (field, s.command.nu_ref) {
                assert!((v - f64::from(nu[axis])).abs() <= 5.1e-5);
            }
        }
        assert_eq!(&row[15], if s.command.shutter_closing { "1" } else { "0" });
        close(&row[16], f64::from(s.truth.nearest_amussel_m[0]), 4);
        close(&row[17], f64::from(s.truth.nearest_amussel_m[1]), 4);
        close(&row[18], f64::from(s.truth.nearest_amussel_distance_m), 3);
    }
    assert!(
        found[0] > 0 && found[2] > 0,
        "the run found and tracked the cap: {found:?}"
    );

    // report.json: exactly the documented fields, each of its type and unit.
    let text = fs::read_to_string(dir.join("report.json")).unwrap();
    let json: serde_json::Value = serde_json::from_str(&text).unwrap();
    assert_eq!(
        text,
        serde_json::to_string_pretty(&json).unwrap(),
        "pretty-printed with the keys sorted at every level, as documented"
    );
    let object = json.as_object().unwrap();
    let keys: Vec<&String> = object.keys().collect();
    assert_eq!(
        common::documented_names(&common::readme_section("#### `report.json`")),
        keys.iter().map(|k| k.as_str()).collect::<Vec<_>>(),
        "README.md documents every field, in the file's (sorted) order"
    );
    let last_time = outcome.samples.last().unwrap().time_s;
    assert_eq!(json["scenario"], "dock-calm");
    assert_eq!(json["seed"], 1);
    assert_eq!(json["success"], outcome.success);
    assert_eq!(json["frames"], 60);
    assert_eq!(json["final_phase"], phase_name(outcome.final_phase));
    assert_eq!(json["simulated_s"].as_f64(), Some(last_time));
    assert_eq!(json["wall_s"].as_f64(), Some(6.0));
    assert_eq!(json["real_time_factor"].as_f64(), Some(last_time / 6.0));
    assert_eq!(json["time_to_dock_s"].as_f64(), outcome.time_to_dock_s);
    assert_eq!(
        json["charging_fraction"].as_f64(),
        outcome.charging_fraction
    );
    assert_eq!(json["settled_s"].as_f64(), Some(outcome.settled_s));
    assert_eq!(json["charging"], outcome.charging);
    assert_eq!(json["docked_and_charging"], outcome.docked_and_charging());
    let tracked: Option<Vec<f64>> = serde_json::from_value(json["last_tracked"].clone()).unwrap();
    assert_eq!(tracked, outcome.last_tracked.map(|e| e.to_vec()));
    let timeline = json["timeline"].as_array().unwrap();
    assert_eq!(timeline.len(), outcome.timeline.len());
    assert!(!timeline.is_empty());
    for (entry, change) in timeline.iter().zip(&outcome.timeline) {
        let keys: Vec<&String> = entry.as_object().unwrap().keys().collect();
        assert_eq!(keys, ["phase", "time_s"]);
        assert_eq!(entry["time_s"].as_f64(), Some(change.time_s));
        assert!(change.time_s <= last_time);
    }
    assert_eq!(
        timeline[0]["phase"], "Pan",
        "the run starts by panning the camera"
    );
    fs::remove_dir_all(&dir).unwrap();
}
