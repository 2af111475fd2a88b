//! Determinism of frames and datasets; shards merge into the single-run output; resume;
//! argument errors before any work.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;

use lagoon_camera::render::dataset::{DatasetConfig, Shard, generate, prepare};
use lagoon_camera::render::scenes::FixedScene;
use lagoon_camera::render::{KinectModel, RenderError, Renderer};

fn tree(root: &Path) -> BTreeMap<PathBuf, Vec<u8>> {
    let mut out = BTreeMap::new();
    let mut stack = vec![root.to_path_buf()];
    while let Some(dir) = stack.pop() {
        for entry in std::fs::read_dir(&dir).expect("read dir") {
            let path = entry.expect("entry").path();
            if path.is_dir() {
                stack.push(path);
            } else {
                out.insert(
                    path.strip_prefix(root).expect("prefix").to_path_buf(),
                    std::fs::read(&path).expect("read"),
                );
            }
        }
    }
    out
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
}

#[test]
fn datasets_repeat_shards_merge_and_reruns_resume() {
    let mut renderer = Renderer::new(KinectModel::default()).expect("renderer");
    let never = AtomicBool::new(false);
    let single = scratch("single");
    let s = generate(
        &config(&single, Shard::ALL),
        &mut renderer,
        &never,
        &mut |_| {},
    )
    .expect("single run");
    assert_eq!((s.written, s.skipped, s.finalised), (8, 0, true));
    let reference = tree(&single);
    for name in [
        "manifest.json",
        "coco/instances_train.json",
        "splits/train.txt",
        "yolo/classes.txt",
    ] {
        assert!(reference.contains_key(Path::new(name)), "{name} missing");
    }
    assert_eq!(
        reference.keys().filter(|p| p.starts_with("images")).count(),
        8
    );

    let repeat = scratch("repeat");
    generate(
        &config(&repeat, Shard::ALL),
        &mut renderer,
        &never,
        &mut |_| {},
    )
    .expect("repeat");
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

    // Resume: remove one frame's record and image; only that frame is rendered again.
    let record = tree(&single)
        .keys()
        .find(|p| p.starts_with("records"))
        .cloned()
        .expect("record");
    std::fs::remove_file(single.join(&record)).expect("remove");
    let s = generate(
        &config(&single, Shard::ALL),
        &mut renderer,
        &never,
        &mut |_| {},
    )
    .expect("resume");
    assert_eq!((s.written, s.skipped), (1, 7));
    assert!(tree(&single) == reference, "a resumed run differs");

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
    assert!(matches!(prepare(&unwritable), Err(RenderError::Io { .. })));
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
    std::fs::remove_dir_all(taken).expect("clean up");
}
