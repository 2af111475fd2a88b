//! Determinism of frames and datasets; shards merge into the single-run output; resume;
//! argument errors before any work; datasets randomised around a fixed world; COCO ids.
//! (pycocotools and Ultralytics' rules on the files: `tests/dataset_interop.rs`.)

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;

use lagoon_camera::render::dataset::manifest::Manifest;
use lagoon_camera::render::dataset::merge::merge;
use lagoon_camera::render::dataset::scene::{SceneBase, sample_frame_on};
use lagoon_camera::render::dataset::{DatasetConfig, Shard, generate, generate_from, prepare};
use lagoon_camera::render::scenes::FixedScene;
use lagoon_camera::render::snapshot::{Distractor, DistractorKind, Pose};
use lagoon_camera::render::{KinectModel, RenderError, RenderJob, RenderPool, Renderer};
use lagoon_engine::SunSpec;
use lagoon_engine::waves::WaveSpec;

/// Every file under `root` with its bytes, but `data.yaml`, whose `path` is `root` itself
/// (checked by [`data_yaml_names`]).
fn tree(root: &Path) -> BTreeMap<PathBuf, Vec<u8>> {
    let mut out = BTreeMap::new();
    let mut stack = vec![root.to_path_buf()];
    while let Some(dir) = stack.pop() {
        for entry in std::fs::read_dir(&dir).expect("read dir") {
            let path = entry.expect("entry").path();
            if path.is_dir() {
                stack.push(path);
            } else if path != root.join("data.yaml") {
                out.insert(
                    path.strip_prefix(root).expect("prefix").to_path_buf(),
                    std::fs::read(&path).expect("read"),
                );
            }
        }
    }
    out
}

/// Whether `dir`'s `data.yaml` names `dir` (absolute) as its `path`.
fn data_yaml_names(dir: &Path) -> bool {
    let text = std::fs::read_to_string(dir.join("data.yaml")).expect("data.yaml");
    let root = std::fs::canonicalize(dir).expect("canonical");
    text.contains(&format!("path: {:?}\n", root.to_str().expect("utf-8")))
}

fn scratch(name: &str) -> PathBuf {
    let dir =
        std::env::temp_dir().join(format!("lagoon-camera-test-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

fn config(out: &Path, shard: Shard) -> DatasetConfig {
    DatasetConfig {
        frames: 8,
        seed: 5,
        out: out.to_path_buf(),
        shard,
    }
}

#[test]
fn frames_are_bit_identical_across_renders_and_renderers() {
    let mut a = Renderer::new(KinectModel::default()).expect("renderer");
    let scene = FixedScene::Waves.snapshot();
    let first = a
        .render(&scene, FixedScene::Waves.sensor(), 9, true)
        .expect("render");
    let again = a
        .render(&scene, FixedScene::Waves.sensor(), 9, true)
        .expect("render");
    let mut b = Renderer::new(KinectModel::default()).expect("renderer");
    let other = b
        .render(&scene, FixedScene::Waves.sensor(), 9, true)
        .expect("render");
    assert_eq!(first, again);
    assert_eq!(first, other);
    let noisier = a
        .render(&scene, FixedScene::Waves.sensor(), 10, true)
        .expect("render");
    assert_ne!(first.pixels, noisier.pixels, "the noise seed matters");

    // A pool of two renderers returns the same frames, in the order asked for.
    let mut pool = RenderPool::new(KinectModel::default(), 2).expect("renderers");
    let jobs = [9, 10, 9].map(|noise_seed| RenderJob {
        snapshot: scene.clone(),
        sensor: FixedScene::Waves.sensor(),
        noise_seed,
        ground_truth: true,
    });
    let mut frames = Vec::new();
    pool.render_all(jobs.into_iter().enumerate(), |i, job, frame| {
        frames.push((i, job.noise_seed, frame));
        Ok(())
    })
    .expect("pool");
    assert_eq!(frames.len(), 3);
    for (k, (i, seed, frame)) in frames.iter().enumerate() {
        assert_eq!((*i, *seed), (k, [9, 10, 9][k]));
        assert_eq!(frame, if *seed == 9 { &first } else { &noisier });
    }
}

#[test]
fn datasets_repeat_shards_merge_and_reruns_resume() {
    // Two renderers at once for most runs, one for the repeat: the output does not depend on it.
    let mut renderer = RenderPool::new(KinectModel::default(), 2).expect("renderers");
    let mut one = RenderPool::new(KinectModel::default(), 1).expect("renderer");
    let never = AtomicBool::new(false);
    let single = scratch("single");
    let whole = config(&single, Shard::ALL);
    let run_single = |pool: &mut RenderPool, what: &str| {
        generate(&whole, pool, &never, &mut |_| {}).expect(what)
    };
    let s = run_single(&mut renderer, "single run");
    assert_eq!((s.written, s.skipped, s.finalised), (8, 0, true));
    let reference = tree(&single);
    for name in [
        "manifest.json",
        "coco/instances_train.json",
        "coco/evaluation.json",
        "splits/train.txt",
    ] {
        assert!(reference.contains_key(Path::new(name)), "{name} missing");
    }
    assert!(data_yaml_names(&single));
    // Ultralytics' layout: images/{split}/X.png beside labels/{split}/X.txt.
    let images: Vec<&PathBuf> = reference
        .keys()
        .filter(|p| p.starts_with("images"))
        .collect();
    assert_eq!(images.len(), 8);
    for image in images {
        let mut parts: Vec<_> = image.iter().collect();
        assert_eq!(parts.len(), 3, "{}", image.display());
        parts[0] = "labels".as_ref();
        let label = parts.iter().collect::<PathBuf>().with_extension("txt");
        assert!(
            reference.contains_key(&label),
            "{} missing",
            label.display()
        );
    }
    // COCO annotation ids: 1, 2, … over the whole dataset, each in one split file.
    let mut ids: Vec<u64> = ["train", "val", "test"]
        .iter()
        .flat_map(|split| {
            let json: serde_json::Value = serde_json::from_slice(
                &reference[Path::new(&format!("coco/instances_{split}.json"))],
            )
            .expect("COCO JSON");
            json["annotations"]
                .as_array()
                .expect("annotations")
                .iter()
                .map(|a| a["id"].as_u64().expect("id"))
                .collect::<Vec<_>>()
        })
        .collect();
    ids.sort_unstable();
    assert!(!ids.is_empty());
    assert_eq!(ids, (1..=ids.len() as u64).collect::<Vec<_>>());

    let repeat = scratch("repeat");
    generate(&config(&repeat, Shard::ALL), &mut one, &never, &mut |_| {}).expect("repeat");
    assert!(tree(&repeat) == reference, "a second run differs");

    let sharded = scratch("sharded");
    let s1 = generate(
        &config(&sharded, Shard { index: 1, count: 3 }),
        &mut renderer,
        &never,
        &mut |_| {},
    )
    .expect("shard");
    assert!(!s1.finalised);
    for index in [2, 0] {
        generate(
            &config(&sharded, Shard { index, count: 3 }),
            &mut renderer,
            &never,
            &mut |_| {},
        )
        .expect("shard");
    }
    assert!(
        tree(&sharded) == reference,
        "merged shards differ from the single run"
    );
    assert!(data_yaml_names(&sharded));

    // Resume: remove one frame's record and image; only that frame is rendered again.
    let record = tree(&single)
        .keys()
        .find(|p| p.starts_with("records"))
        .cloned()
        .expect("record");
    std::fs::remove_file(single.join(&record)).expect("remove");
    let s = run_single(&mut renderer, "resume");
    assert_eq!((s.written, s.skipped), (1, 7));
    assert!(tree(&single) == reference, "a resumed run differs");

    // Resume finds damaged frames by their files: a truncated image, a deleted VOC file and
    // an edited YOLO label are each rendered again, and only they.
    let files: Vec<PathBuf> = reference.keys().cloned().collect();
    let nth = |dir: &str, ext: &str, n: usize| {
        files
            .iter()
            .filter(|p| p.starts_with(dir) && p.extension().is_some_and(|e| e == ext))
            .nth(n)
            .cloned()
            .expect("a frame file")
    };
    let image = nth("images", "png", 0);
    let bytes = &reference[&image];
    std::fs::write(single.join(&image), &bytes[..bytes.len() / 2]).expect("truncate");
    std::fs::remove_file(single.join(nth("voc", "xml", 3))).expect("remove");
    std::fs::write(single.join(nth("labels", "txt", 5)), "0 0.5 0.5 0.1 0.1\n").expect("edit");
    let s = run_single(&mut renderer, "resume");
    assert_eq!((s.written, s.skipped, s.restored), (3, 5, 3));
    assert!(tree(&single) == reference, "a restored run differs");

    // A shard whose image changed after it was written is refused by merge, named.
    let image = nth("images", "png", 1);
    let shard_of = |i: usize| Shard {
        index: i as u64,
        count: 2,
    };
    let halves: Vec<PathBuf> = (0..2).map(|i| scratch(&format!("half{i}"))).collect();
    for (i, dir) in halves.iter().enumerate() {
        generate(
            &config(dir, shard_of(i)),
            &mut renderer,
            &never,
            &mut |_| {},
        )
        .expect("shard");
    }
    let damaged = halves
        .iter()
        .find(|d| d.join(&image).exists())
        .expect("a shard holds the image");
    std::fs::write(damaged.join(&image), b"not a png").expect("damage");
    let merged = scratch("merged");
    let err = merge(&halves, &merged, &KinectModel::default())
        .expect_err("a damaged shard is merged")
        .to_string();
    assert!(
        err.contains(&image.display().to_string()) && err.contains("rerun that shard"),
        "{err}"
    );
    for dir in halves.iter().chain([&merged]) {
        std::fs::remove_dir_all(dir).expect("clean up");
    }

    // Cancelled before the first frame: an Interrupted error, nothing partial.
    let cancelled = scratch("cancelled");
    let err = generate(
        &config(&cancelled, Shard::ALL),
        &mut renderer,
        &AtomicBool::new(true),
        &mut |_| {},
    );
    assert!(
        matches!(err, Err(RenderError::Interrupted { done: 0, .. })),
        "{err:?}"
    );
    for dir in [single, repeat, sharded, cancelled] {
        std::fs::remove_dir_all(dir).expect("clean up");
    }
}

#[test]
fn bad_arguments_fail_before_any_work() {
    assert!(Shard::parse("3/3").is_err());
    assert!(Shard::parse("1/0").is_err());
    assert!(Shard::parse("x").is_err());
    assert_eq!(
        Shard::parse("1/4").expect("valid"),
        Shard { index: 1, count: 4 }
    );
    let zero = DatasetConfig {
        frames: 0,
        ..config(&scratch("zero"), Shard::ALL)
    };
    assert!(matches!(
        prepare(&zero),
        Err(RenderError::InvalidArgument(_))
    ));
    let unwritable = config(Path::new("/proc/lagoon-no-such-dir"), Shard::ALL);
    assert!(matches!(
        prepare(&unwritable),
        Err(RenderError::OutputDir(_))
    ));
    let taken = scratch("taken");
    prepare(&config(&taken, Shard::ALL)).expect("fresh");
    let other_seed = DatasetConfig {
        seed: 6,
        ..config(&taken, Shard::ALL)
    };
    assert!(matches!(
        prepare(&other_seed),
        Err(RenderError::InvalidArgument(_))
    ));
    // A dataset of the layout before Ultralytics' (no `layout` in dataset.json) is refused.
    let id = taken.join("dataset.json");
    let mut old: serde_json::Value =
        serde_json::from_slice(&std::fs::read(&id).expect("dataset.json")).expect("JSON");
    old.as_object_mut().expect("object").remove("layout");
    std::fs::write(&id, old.to_string()).expect("write");
    let err = prepare(&config(&taken, Shard::ALL));
    assert!(
        matches!(&err, Err(RenderError::InvalidArgument(m)) if m.contains("layout 1")),
        "{err:?}"
    );
    std::fs::remove_dir_all(taken).expect("clean up");
}

fn base() -> SceneBase {
    SceneBase {
        name: "test world".into(),
        waves: WaveSpec::Regular {
            height_m: 0.2,
            period_s: 2.0,
            direction_deg: 40.0,
        },
        depth_m: 3.0,
        sun: SunSpec {
            azimuth_deg: 75.0,
            elevation_deg: 30.0,
        },
        apad_xy_m: [2.0, -1.0],
        apad_yaw_rad: 0.5,
        mussels_xy_m: vec![[4.0, 0.5], [6.0, 1.5]],
        distractors: vec![Distractor {
            kind: DistractorKind::RedBuoy,
            world_from_body: Pose::from_position_rpy([5.0, 2.0, 9.0], 0.0, 0.0, 0.0),
            scale: 1.0,
        }],
    }
}

#[test]
fn a_fixed_world_keeps_its_sea_sun_and_objects_in_every_frame() {
    let base = base();
    let kinect = KinectModel::default();
    for index in 0..12 {
        let f = sample_frame_on(Some(&base), 3, index, &kinect);
        assert_eq!(
            (f.params.hs_m, f.params.tp_s, f.params.wave_direction_deg),
            (0.2, 2.0, 40.0)
        );
        assert_eq!(f.snapshot.sun, base.sun);
        let apad = f.snapshot.apads[0].world_from_body.position_m;
        assert_eq!([apad[0], apad[1]], base.apad_xy_m);
        let xy: Vec<[f32; 2]> = f
            .snapshot
            .mussels
            .iter()
            .map(|m| {
                [
                    m.world_from_body.position_m[0],
                    m.world_from_body.position_m[1],
                ]
            })
            .collect();
        assert_eq!(xy, base.mussels_xy_m);
        let buoy = f.snapshot.distractors[0].world_from_body.position_m;
        assert_eq!([buoy[0], buoy[1]], [5.0, 2.0]);
        assert!(
            buoy[2].abs() < 0.2,
            "floats on the surface, not at the given z"
        );
    }

    let out = scratch("base");
    let mut renderer = RenderPool::new(KinectModel::default(), 1).expect("renderer");
    let cfg = DatasetConfig {
        frames: 2,
        ..config(&out, Shard::ALL)
    };
    generate_from(
        &cfg,
        Some(&base),
        &mut renderer,
        &AtomicBool::new(false),
        &mut |_| {},
    )
    .expect("dataset");
    let manifest = Manifest::load(&out).expect("manifest");
    assert_eq!(manifest.scene, "scene test world");
    assert!(manifest.records.iter().all(|r| r.params.sun == base.sun));
    // Another scene's dataset is refused in that directory.
    assert!(prepare(&cfg).is_err());
    std::fs::remove_dir_all(&out).expect("cleanup");
}
