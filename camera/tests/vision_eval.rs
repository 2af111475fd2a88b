//! `eval-vision`'s scoring: AP and the frame breakdown on hand-made cases, and the whole
//! report on a small dataset rendered by the dataset generator during the test.
//!
//! With `LAGOON_VISION_EVAL_DATASET=DIR` the report test scores that dataset instead and
//! prints the report (the figures in BENCHMARKS.md come from `lagoon eval-vision`).

use std::path::PathBuf;
use std::sync::atomic::AtomicBool;

use lagoon_camera::render::dataset::{DatasetConfig, Shard, generate};
use lagoon_camera::render::{KinectModel, RenderPool};
use lagoon_camera::vision::Detection;
use lagoon_camera::vision::detector::Detector;
use lagoon_camera::vision::eval::evaluate;
use lagoon_camera::vision::eval::metrics::{FrameResult, average_precision, score};
use lagoon_camera::vision::runtime::{find_library, repo_root};
use lagoon_camera::vision::truth::Truth;

fn det(b: [f32; 4], score: f32) -> Detection {
    Detection { bbox_px: b, score }
}

fn truth(boxes: &[[f32; 4]]) -> Truth {
    Truth {
        boxes: boxes.to_vec(),
        ..Truth::default()
    }
}

#[test]
fn average_precision_is_voc_all_point() {
    // Hits at ranks 1 and 3 of 3 detections, 2 caps: precision envelope 1 up to recall 0.5,
    // then 2/3 up to recall 1 → AP = 0.5·1 + 0.5·2/3.
    let ap = average_precision(vec![(0.9, true), (0.8, false), (0.7, true)], 2);
    assert!((ap - (0.5 + 1.0 / 3.0)).abs() < 1e-12, "{ap}");
    assert_eq!(average_precision(vec![(0.9, true)], 2), 0.5);
    assert_eq!(average_precision(vec![], 0), 0.0);
}

#[test]
fn frame_breakdown_follows_table_2_4() {
    let cap = [100.0, 100.0, 140.0, 150.0];
    let frames = [
        // Correct empty.
        FrameResult {
            detections: vec![],
            truth: truth(&[]),
        },
        // False positive.
        FrameResult {
            detections: vec![det([10.0, 10.0, 30.0, 30.0], 0.9)],
            truth: truth(&[]),
        },
        // Missed: nothing, or a box elsewhere.
        FrameResult {
            detections: vec![],
            truth: truth(&[cap]),
        },
        FrameResult {
            detections: vec![det([300.0, 300.0, 340.0, 350.0], 0.8)],
            truth: truth(&[cap]),
        },
        // Correct detection, plus a duplicate that is a false positive for precision.
        FrameResult {
            detections: vec![det(cap, 0.95), det([101.0, 100.0, 141.0, 150.0], 0.5)],
            truth: truth(&[cap]),
        },
        // A detection on an ignored cap counts for nothing.
        FrameResult {
            detections: vec![det(cap, 0.7)],
            truth: Truth {
                ignore: vec![cap],
                ..Truth::default()
            },
        },
    ];
    let s = score(&frames, 0.0);
    assert_eq!(
        (
            s.correct_empty,
            s.false_positive,
            s.missed,
            s.correct_detection
        ),
        (2, 1, 2, 1)
    );
    assert_eq!(s.frames, 6);
    assert!((s.frame_accuracy - 0.5).abs() < 1e-12);
    assert_eq!(s.caps, 3);
    assert!((s.recall - 1.0 / 3.0).abs() < 1e-12);
    // 4 scored detections (the ignored one left out), 1 hit.
    assert!((s.precision - 0.25).abs() < 1e-12, "{}", s.precision);
}

#[test]
fn detections_half_inside_an_ignored_region_count_for_nothing() {
    // A far cap 4 px wide, ignored; its region is 6 × 18 px.
    let ignored = Truth {
        ignore: vec![[100.0, 100.0, 104.0, 112.0]],
        ..Truth::default()
    };
    let frame = |d: [f32; 4]| FrameResult {
        detections: vec![det(d, 0.9)],
        truth: ignored.clone(),
    };
    // The detector's 8 px box on it: 3/4 inside the region (IoU with the cap 0.5).
    let on_cap = score(&[frame([98.0, 100.0, 106.0, 112.0])], 0.0);
    assert_eq!((on_cap.correct_empty, on_cap.false_positive), (1, 0));
    // Beside it (1/4 inside), or a box 40 px wide around it (1/15 inside): false positives.
    for d in [[103.0, 100.0, 111.0, 112.0], [82.0, 86.0, 122.0, 126.0]] {
        let s = score(&[frame(d)], 0.0);
        assert_eq!((s.correct_empty, s.false_positive), (0, 1), "{d:?}");
    }
}

#[test]
fn operating_threshold_splits_the_breakdown_from_ap() {
    let cap = [100.0, 100.0, 140.0, 150.0];
    let frames = [
        FrameResult {
            detections: vec![det(cap, 0.2)],
            truth: truth(&[cap]),
        },
        FrameResult {
            detections: vec![det(cap, 0.9)],
            truth: truth(&[cap]),
        },
    ];
    let s = score(&frames, 0.35);
    assert_eq!((s.missed, s.correct_detection), (1, 1));
    assert!((s.recall - 0.5).abs() < 1e-12);
    assert_eq!(s.precision, 1.0);
    // Both hits rank for AP, below the operating threshold too.
    assert!((s.map50 - 1.0).abs() < 1e-12, "{}", s.map50);
    assert!((score(&frames, 0.0).recall - 1.0).abs() < 1e-12);
}

#[test]
fn report_has_every_source_and_condition() {
    let dataset = match std::env::var_os("LAGOON_VISION_EVAL_DATASET") {
        Some(dir) => PathBuf::from(dir),
        None => {
            let out =
                std::env::temp_dir().join(format!("lagoon-vision-eval-{}", std::process::id()));
            let _ = std::fs::remove_dir_all(&out);
            let config = DatasetConfig {
                frames: 6,
                seed: 31,
                out: out.clone(),
                shard: Shard::ALL,
            };
            let mut renderer = RenderPool::new(KinectModel::default(), 1).expect("renderer");
            generate(&config, &mut renderer, &AtomicBool::new(false), &mut |_| {})
                .expect("dataset");
            out
        }
    };
    let root = repo_root();
    let library = find_library(None, &root).expect("run scripts/setup.sh first");
    let mut detector = Detector::load(&Detector::default_model(&root), &library, 1).expect("model");
    let report = evaluate(&dataset, &mut detector, None).expect("evaluate");
    let json: serde_json::Value = serde_json::to_value(&report).expect("json");
    println!("{}", serde_json::to_string(&report).expect("json"));
    for source in ["ir", "hue", "ssd", "ssd_first_stage", "ssd_network"] {
        for key in [
            "precision",
            "recall",
            "map50",
            "correct_empty",
            "false_positive",
            "missed",
            "correct_detection",
            "frame_accuracy",
            "latency_ms",
            "by_condition",
        ] {
            assert!(json[source].get(key).is_some(), "{source}.{key} missing");
        }
    }
    assert_eq!(
        report.ir.overall.frames + report.hue.overall.frames,
        report.ssd.overall.frames
    );
    assert_eq!(report.ssd.overall.frames, report.frames);
    assert_eq!(report.ssd_network.overall.frames, report.frames);
    assert_eq!(report.ssd_first_stage.overall.frames, report.frames);
    // The committed model has its second stage beside it.
    assert!(
        detector.has_verifier(),
        "assets/models/amussel_ssdlite.verifier.onnx"
    );
    let conditions = &json["ssd"]["by_condition"];
    for c in ["glare", "no_glare"] {
        let n = conditions
            .get(c)
            .map_or(0, |v| v["frames"].as_u64().unwrap_or(0));
        assert!(n <= report.frames as u64);
    }
    if std::env::var_os("LAGOON_VISION_EVAL_DATASET").is_none() {
        std::fs::remove_dir_all(&dataset).expect("cleanup");
    }
}
