//! The dataset's files and `eval-vision`'s detections as the field's own tools read them:
//! pycocotools (`scripts/interop/coco_check.py`) and Ultralytics' documented rules for
//! `data.yaml` and label paths (`scripts/interop/yolo_check.py`), run in the repository's
//! venv (`scripts/setup.sh` installs the pinned pycocotools and PyYAML there).

mod common;

use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::atomic::AtomicBool;

use common::python;

use lagoon_camera::render::dataset::manifest::Manifest;
use lagoon_camera::render::dataset::scene::{SceneBase, sample_frame_on};
use lagoon_camera::render::dataset::{DatasetConfig, Shard, generate, generate_from};
use lagoon_camera::render::snapshot::MAX_MUSSELS;
use lagoon_camera::render::{KinectModel, RenderPool, Sensor};
use lagoon_camera::vision::runtime::repo_root;
use lagoon_engine::SunSpec;
use lagoon_engine::rapier3d::glamx::glam::Vec3;
use lagoon_engine::waves::WaveSpec;
use lagoon_vessels::geometry::AMUSSEL_FLOAT_WATERLINE_Z_M;
use serde_json::Value;

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("lagoon-interop-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

fn dataset(out: &Path, frames: u64, seed: u64, base: Option<&SceneBase>) {
    let config = DatasetConfig {
        frames,
        seed,
        out: out.to_path_buf(),
        shard: Shard::ALL,
    };
    let mut pool = RenderPool::new(KinectModel::default(), 2).expect("renderers");
    let never = AtomicBool::new(false);
    match base {
        Some(b) => generate_from(&config, Some(b), &mut pool, &never, &mut |_| {}),
        None => generate(&config, &mut pool, &never, &mut |_| {}),
    }
    .expect("dataset");
}

#[test]
fn coco_files_score_their_own_ground_truth_at_ap_1_and_yolo_loads_by_ultralytics_rules() {
    let out = scratch("files");
    dataset(&out, 16, 77, None);
    let coco = python("coco_check.py", &[Path::new("ground-truth"), &out]);
    let evaluation = &coco["evaluation.json"];
    assert!(evaluation["annotations"].as_u64() > Some(0), "{coco}");
    assert_eq!(evaluation["ap50"], 1.0, "{coco}");
    let train = &coco["instances_train.json"];
    assert!(train["annotations"].as_u64() > Some(0), "{coco}");
    assert_eq!((&train["ap"], &train["ap50"]), (&1.0.into(), &1.0.into()));

    let yolo = python("yolo_check.py", &[&out.join("data.yaml")]);
    let images: u64 = ["train", "val", "test"]
        .iter()
        .map(|s| yolo[s]["labels"].as_u64().expect("labels"))
        .sum();
    assert_eq!(images, 16, "{yolo}");
    assert!(yolo["train"]["boxes"].as_u64() > Some(0), "{yolo}");
    std::fs::remove_dir_all(&out).expect("clean up");
}

/// A calm world whose 32 aMussels (the most a snapshot holds) stand in a staggered grid
/// (1.8–4.8 m, ±19°) in front of the camera of frame 0 of `seed`.
fn crowded_world(seed: u64) -> SceneBase {
    let mut base = SceneBase {
        name: "crowded".into(),
        waves: WaveSpec::Calm,
        depth_m: 5.0,
        sun: SunSpec {
            azimuth_deg: 200.0,
            elevation_deg: 45.0,
        },
        apad_xy_m: [0.0, 0.0],
        apad_yaw_rad: 0.3,
        mussels_xy_m: Vec::new(),
        distractors: Vec::new(),
    };
    let kinect = KinectModel::default();
    let frame = sample_frame_on(Some(&base), seed, 0, &kinect);
    let apad = &frame.snapshot.apads[0].world_from_body;
    let cam = kinect.camera_pose_on(apad, frame.params.pan_rad, Sensor::Rgb);
    let axis = cam.rotation() * Vec3::Z;
    let heading = axis.y.atan2(axis.x);
    let [cx, cy, _] = cam.position_m;
    for (row, range) in [1.8f32, 2.6, 3.6, 4.8].into_iter().enumerate() {
        for column in 0..MAX_MUSSELS / 4 {
            let stagger = if row % 2 == 0 { 0.0 } else { 0.5 };
            let bearing = (-19.0 + (column as f32 + stagger) * 5.0f32).to_radians();
            let a = heading + bearing;
            base.mussels_xy_m
                .push([cx + range * a.cos(), cy + range * a.sin()]);
        }
    }
    base
}

/// The first seed whose frame 0 floats every aMussel of [`crowded_world`] with its cap above
/// the water (each is drawn sunk 0–20 cm one time in three): no rendering, the draws only.
fn crowded_seed() -> (u64, SceneBase) {
    let kinect = KinectModel::default();
    (0..)
        .map(|seed| (seed, crowded_world(seed)))
        .find(|(seed, base)| {
            let frame = sample_frame_on(Some(base), *seed, 0, &kinect);
            frame
                .snapshot
                .mussels
                .iter()
                .all(|m| m.world_from_body.position_m[2] > -AMUSSEL_FLOAT_WATERLINE_Z_M - 0.03)
        })
        .expect("a seed")
}

#[test]
fn a_frame_with_32_visible_caps_keeps_its_annotation_ids_unique() {
    let (seed, base) = crowded_seed();
    println!("seed {seed}");
    let out = scratch("crowded");
    dataset(&out, 2, seed, Some(&base));
    let manifest = Manifest::load(&out).expect("manifest");
    let visible = manifest.records[0]
        .labels
        .caps
        .iter()
        .filter(|c| c.visible && c.bbox_px.is_some())
        .count();
    println!("frame 0 shows {visible} caps");
    assert!(visible >= 32, "frame 0 shows {visible} caps");
    let coco = python("coco_check.py", &[Path::new("ground-truth"), &out]);
    let most = [
        "instances_train.json",
        "instances_val.json",
        "instances_test.json",
    ]
    .iter()
    .filter_map(|f| coco[f]["most_in_one_image"].as_u64())
    .max();
    assert!(most >= Some(32), "{coco}");
    assert!(
        coco["evaluation.json"]["most_in_one_image"].as_u64() > Some(16),
        "{coco}"
    );
    std::fs::remove_dir_all(&out).expect("clean up");
}

#[test]
fn pycocotools_on_eval_vision_detections_reproduces_its_map50() {
    let out = scratch("eval");
    std::fs::create_dir_all(&out).expect("scratch");
    let detections = out.join("detections");
    let lagoon = env!("CARGO_BIN_EXE_lagoon");
    let run = |args: &[&str]| {
        let output = Command::new(lagoon)
            .args(args)
            .current_dir(&out)
            .output()
            .expect("run lagoon");
        assert!(
            output.status.success(),
            "lagoon {args:?}: {}",
            String::from_utf8_lossy(&output.stderr)
        );
        String::from_utf8(output.stdout).expect("utf-8")
    };
    let dir = out.to_str().expect("utf-8 path");
    // Issue 19's case: rough water, far caps, many of them ignored.
    let scenario = repo_root().join("assets/scenarios/dock-rough.ron");
    run(&[
        "dataset",
        "--scenario",
        scenario.to_str().expect("utf-8 path"),
        "--frames",
        "60",
        "--seed",
        "4242",
        "--out",
        dir,
    ]);
    // Relative paths: sources.json must still name the ground truth wherever it is read.
    let printed = run(&[
        "eval-vision",
        "--dataset",
        ".",
        "--json",
        "--detections-out",
        "detections",
    ]);
    let report: Value =
        serde_json::from_str(printed.lines().last().expect("report")).expect("JSON report");
    let coco = python("coco_check.py", &[Path::new("score"), &out, &detections]);
    let mut compared = Vec::new();
    for source in ["ir", "hue", "ssd", "ssd_first_stage", "ssd_network"] {
        let ours = &report[source];
        let theirs = &coco[source];
        assert_eq!(ours["frames"], theirs["images"], "{source}: {theirs}");
        assert_eq!(ours["caps"], theirs["caps"], "{source}: {theirs}");
        if ours["caps"] == 0 {
            continue;
        }
        let (a, b) = (
            ours["map50"].as_f64().expect("map50"),
            theirs["ap50"].as_f64().expect("ap50"),
        );
        assert!(
            (a - b).abs() < 0.01,
            "{source}: eval-vision mAP50 {a:.4}, pycocotools {b:.4}"
        );
        compared.push(format!("{source} {a:.4}/{b:.4}"));
    }
    println!("eval-vision/pycocotools AP50: {}", compared.join(", "));
    assert!(
        compared.iter().filter(|c| c.starts_with("ssd")).count() == 3,
        "the detector's sources saw no caps: {compared:?}"
    );
    std::fs::remove_dir_all(&out).expect("clean up");
}
