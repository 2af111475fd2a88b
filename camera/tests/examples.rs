//! The README's example frames: RGB and IR with their label boxes drawn, turned upright
//! (the raw frames are sideways). Kept in sync like golden images (`LAGOON_UPDATE_GOLDEN=1`).

use std::path::PathBuf;

use lagoon_camera::render::golden::{GoldenOutcome, Tolerance, compare};
use lagoon_camera::render::overlay::draw_labels;
use lagoon_camera::render::scenes::FixedScene;
use lagoon_camera::render::{KinectModel, Renderer, label_frame};

#[test]
fn example_frames_with_label_boxes() {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../assets/examples");
    let mut renderer = Renderer::new(KinectModel::default()).expect("renderer");
    let mut failures = Vec::new();
    for (scene, name) in [
        (FixedScene::Waves, "rgb-labelled"),
        (FixedScene::Glare, "rgb-glare-labelled"),
        (FixedScene::IrNight, "ir-labelled"),
    ] {
        let snapshot = scene.snapshot();
        let frame = renderer
            .render(&snapshot, scene.sensor(), 42, true)
            .expect("render");
        let labels = label_frame(&snapshot, &frame).expect("labels");
        assert!(
            labels.caps.iter().any(|c| c.visible),
            "{name}: a visible cap"
        );
        let upright = image::DynamicImage::ImageRgb8(image::imageops::rotate270(
            &draw_labels(&frame, &labels).expect("overlay"),
        ));
        let tol = Tolerance {
            channel_threshold: 12,
            max_outlier_fraction: 0.005,
        };
        if let GoldenOutcome::Mismatch(why) = compare(&dir, name, &upright, tol).expect("compare") {
            failures.push(why);
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}
