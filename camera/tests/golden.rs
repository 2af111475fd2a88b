//! Golden images of the fixed scenes on the local adapter (lavapipe on CPU-only machines).

use std::path::PathBuf;

use lagoon_camera::render::golden::{GoldenOutcome, Tolerance, compare};
use lagoon_camera::render::image_io::frame_image;
use lagoon_camera::render::scenes::FixedScene;
use lagoon_camera::render::{KinectModel, Renderer};

fn golden_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../assets/golden")
}

#[test]
fn fixed_scenes_match_their_golden_images() {
    let mut renderer = Renderer::new(KinectModel::default()).expect("renderer");
    let mut failures = Vec::new();
    for scene in FixedScene::ALL {
        let tol = match scene {
            FixedScene::Calm => Tolerance {
                channel_threshold: 8,
                max_outlier_fraction: 0.002,
            },
            _ => Tolerance {
                channel_threshold: 12,
                max_outlier_fraction: 0.005,
            },
        };
        let frame = renderer
            .render(&scene.snapshot(), scene.sensor(), 42, false)
            .expect("render");
        match compare(
            &golden_dir(),
            scene.name(),
            &frame_image(&frame).expect("image"),
            tol,
        )
        .expect("compare")
        {
            GoldenOutcome::Match(_) | GoldenOutcome::Updated => {}
            GoldenOutcome::Mismatch(why) => failures.push(why),
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}
