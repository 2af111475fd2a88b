//! The hue and IR thresholders: exact boxes and each rejection rule on painted frames; then
//! the thresholders and the committed detector (through ONNX Runtime) on frames rendered
//! during the test, against their ground truth.

use lagoon_camera::render::dataset::scene::sample_frame;
use lagoon_camera::render::kinect::{HEIGHT, WIDTH};
use lagoon_camera::render::labels::project_box;
use lagoon_camera::render::meshes::cap_rim_points;
use lagoon_camera::render::scenes::{FixedScene, floating_mussel};
use lagoon_camera::render::snapshot::{Distractor, DistractorKind, Pose};
use lagoon_camera::render::{KinectModel, Renderer, Sensor, label_frame};
use lagoon_camera::vision::detection::{ROI_RAW, iou};
use lagoon_camera::vision::detector::Detector;
use lagoon_camera::vision::runtime::{find_library, repo_root};
use lagoon_camera::vision::truth::Truth;
use lagoon_camera::vision::{HueParams, HueThresholder, IrThresholder};
use lagoon_engine::rapier3d::glamx::glam::Vec3;

const W: usize = WIDTH as usize;
const H: usize = HEIGHT as usize;

/// A greenish-blue RGB frame.
fn water() -> Vec<u8> {
    [30u8, 60, 70].repeat(W * H)
}

/// Paints a filled ellipse inscribed in the raw box `[x0, y0, x1, y1)`.
fn ellipse(pixels: &mut [u8], channels: usize, [x0, y0, x1, y1]: [usize; 4], value: &[u8]) {
    let (cx, cy) = ((x0 + x1) as f32 / 2.0, (y0 + y1) as f32 / 2.0);
    let (rx, ry) = ((x1 - x0) as f32 / 2.0, (y1 - y0) as f32 / 2.0);
    for y in y0..y1 {
        for x in x0..x1 {
            let (dx, dy) = ((x as f32 + 0.5 - cx) / rx, (y as f32 + 0.5 - cy) / ry);
            if dx * dx + dy * dy <= 1.0 {
                let p = (y * W + x) * channels;
                pixels[p..p + channels].copy_from_slice(value);
            }
        }
    }
}

fn rect(pixels: &mut [u8], channels: usize, [x0, y0, x1, y1]: [usize; 4], value: &[u8]) {
    for y in y0..y1 {
        for x in x0..x1 {
            let p = (y * W + x) * channels;
            pixels[p..p + channels].copy_from_slice(value);
        }
    }
}

const RED: [u8; 3] = [200, 30, 25];

#[test]
fn hue_boxes_the_largest_red_blob() {
    let mut hue = HueThresholder::new(HueParams::default()).expect("clahe");
    let mut frame = water();
    ellipse(&mut frame, 3, [200, 300, 240, 360], &RED);
    ellipse(&mut frame, 3, [100, 100, 115, 120], &RED);
    let d = hue.detect(&frame).expect("hue").expect("a cap");
    assert_eq!(d.bbox_px, [200.0, 300.0, 240.0, 360.0]);
    // Centre (220, 330) raw → upright (330, 420) → e = (2·330/480 − 1, 2·420/640 − 1).
    let [ex, ey] = d.centre();
    assert!(
        (ex - 0.375).abs() < 1e-9 && (ey - 0.3125).abs() < 1e-9,
        "{ex} {ey}"
    );
    assert!(
        hue.detect(&water()).expect("hue").is_none(),
        "no red, no cap"
    );
}

#[test]
fn hue_rejects_small_blobs_and_large_blobs_high_in_the_image() {
    let mut hue = HueThresholder::new(HueParams::default()).expect("clahe");
    let mut frame = water();
    // 4 × 4 px: under the minimum blob size.
    rect(&mut frame, 3, [100, 100, 104, 104], &RED);
    assert!(hue.detect(&frame).expect("hue").is_none());
    // A large red buoy high in the upright image (raw x near the ROI's far edge, 420–470).
    rect(&mut frame, 3, [400, 150, 470, 260], &RED);
    assert!(hue.detect(&frame).expect("hue").is_none(), "large and high");
    // The same blob low in the upright image (near) is a cap at docking range.
    let mut near = water();
    rect(&mut near, 3, [20, 150, 90, 260], &RED);
    assert!(hue.detect(&near).expect("hue").is_some(), "large and low");
    // A red tint over a large region (a low red sun), red at the near edge (the dock's
    // prongs) and red cut by the far edge of the region are not caps.
    let mut tint = water();
    rect(&mut tint, 3, [100, 50, 400, 400], &RED);
    assert!(
        hue.detect(&tint).expect("hue").is_none(),
        "longer than a cap"
    );
    let mut edges = water();
    rect(&mut edges, 3, [0, 200, 40, 230], &RED);
    rect(&mut edges, 3, [460, 100, 480, 120], &RED);
    assert!(hue.detect(&edges).expect("hue").is_none(), "at the edges");
    rect(&mut edges, 3, [300, 300, 320, 330], &RED);
    let d = hue
        .detect(&edges)
        .expect("hue")
        .expect("the cap between them");
    assert_eq!(d.bbox_px, [300.0, 300.0, 320.0, 330.0]);
    // Red beyond the region of interest (the far 25 % of the upright image) is not seen.
    let mut far = water();
    ellipse(&mut far, 3, [500, 200, 560, 260], &RED);
    assert!(hue.detect(&far).expect("hue").is_none());
}

#[test]
fn ir_boxes_the_brightest_cluster_and_rejects_the_hull() {
    let ir = IrThresholder::default();
    let mut frame = vec![40u8; W * H];
    // The aPad's hull, saturated, along the raw left edge (upright bottom).
    rect(&mut frame, 1, [0, 0, 150, 480], &[255]);
    ellipse(&mut frame, 1, [300, 200, 330, 250], &[250]);
    ellipse(&mut frame, 1, [380, 100, 386, 106], &[255]);
    let d = ir.detect(&frame).expect("ir").expect("a cap");
    let truth = [300.0, 200.0, 330.0, 250.0];
    assert!(iou(&d.bbox_px, &truth) > 0.85, "{:?}", d.bbox_px);
    assert!(
        ir.detect(&vec![40u8; W * H]).expect("ir").is_none(),
        "nothing lit"
    );
    assert!(ir.detect(&[0u8; 10]).is_err(), "wrong size");
}

/// Frames of seed `seed` whose sensor is `sensor` and that have a cap within `max_m` whose
/// projection lies in the region of interest, rendered with their ground truth.
/// `count` frames of seed `seed` and `sensor` with a cap within `max_m` projected into the
/// region of interest and 1 to `max_caps` caps that count, rendered with their ground truth.
fn rendered(
    sensor: Sensor,
    seed: u64,
    count: usize,
    max_m: f32,
    max_caps: usize,
) -> Vec<(Vec<u8>, Truth)> {
    let kinect = KinectModel::default();
    let mut renderer = Renderer::new(kinect).expect("renderer");
    let k = kinect.intrinsics(sensor);
    let mut out = Vec::new();
    for index in 0..400 {
        let scene = sample_frame(seed, index, &kinect);
        if scene.sensor != sensor {
            continue;
        }
        let camera = kinect.camera_pose(&scene.snapshot, sensor);
        let in_roi = scene.snapshot.mussels.iter().any(|m| {
            let pos = m.world_from_body.position();
            let d = (pos - Vec3::from_array(camera.position_m)).length();
            project_box(&camera, &k, &cap_rim_points(m, 16)).is_some_and(|b| {
                d < max_m && b[2] < ROI_RAW.2 as f32 && b[0] > 0.0 && b[1] > 0.0 && b[3] < H as f32
            })
        });
        if !in_roi {
            continue;
        }
        let frame = renderer
            .render(&scene.snapshot, sensor, scene.noise_seed, true)
            .expect("render");
        let labels = label_frame(&scene.snapshot, &frame).expect("labels");
        let truth = Truth::of(&labels.caps);
        if (1..=max_caps).contains(&truth.boxes.len()) {
            out.push((frame.pixels, truth));
        }
        if out.len() == count {
            break;
        }
    }
    assert_eq!(out.len(), count, "not enough frames with a cap in view");
    out
}

#[test]
fn hue_finds_rendered_caps() {
    let mut hue = HueThresholder::new(HueParams::default()).expect("clahe");
    let frames = rendered(Sensor::Rgb, 4242, 6, 2.2, 1);
    let hits = frames
        .iter()
        .filter(|(pixels, truth)| {
            hue.detect(pixels)
                .expect("hue")
                .is_some_and(|d| iou(&d.bbox_px, &truth.boxes[0]) >= 0.5)
        })
        .count();
    assert!(
        hits >= 5,
        "hue found {hits} of {} rendered caps",
        frames.len()
    );
}

/// A red buoy (Ø 0.3 m) floating 2.5 m ahead in the calm scene is as red as a cap: hue
/// without the cap-width prior boxes it. With the prior it is too wide for a cap at that
/// range and hue reports nothing, while a cap at the same spot is found.
#[test]
fn hue_tells_a_rendered_buoy_from_a_cap_by_its_width() {
    let mut renderer = Renderer::new(KinectModel::default()).expect("renderer");
    let (field, t) = FixedScene::Calm.sea();
    let clock = field.at_time(t);
    let xy = [2.5, 0.0];
    let mut buoy = FixedScene::Calm.snapshot();
    buoy.mussels.clear();
    buoy.distractors = vec![Distractor {
        kind: DistractorKind::RedBuoy,
        world_from_body: Pose::from_position_rpy(
            [xy[0], xy[1], clock.elevation_m(xy[0], xy[1])],
            0.0,
            0.0,
            0.0,
        ),
        scale: 1.0,
    }];
    let mut cap = buoy.clone();
    cap.distractors.clear();
    cap.mussels = vec![floating_mussel(&clock, 0, xy, 0.0, 0.0)];
    let mut render = |snapshot| {
        renderer
            .render(snapshot, Sensor::Rgb, 1, false)
            .expect("render")
            .pixels
    };
    let (buoy, cap) = (render(&buoy), render(&cap));
    let mut hue = HueThresholder::new(HueParams::default()).expect("clahe");
    let mut no_prior = HueThresholder::new(HueParams {
        size_prior: None,
        ..HueParams::default()
    })
    .expect("clahe");
    assert!(
        no_prior.detect(&buoy).expect("hue").is_some(),
        "the buoy is red"
    );
    assert_eq!(hue.detect(&buoy).expect("hue"), None, "too wide for a cap");
    assert!(hue.detect(&cap).expect("hue").is_some(), "the cap");
}

#[test]
fn ir_finds_rendered_caps() {
    let ir = IrThresholder::default();
    let frames = rendered(Sensor::Ir, 4243, 4, 2.2, 1);
    let hits = frames
        .iter()
        .filter(|(pixels, truth)| {
            ir.detect(pixels)
                .expect("ir")
                .is_some_and(|d| iou(&d.bbox_px, &truth.boxes[0]) >= 0.3)
        })
        .count();
    assert!(
        hits >= 3,
        "IR found {hits} of {} rendered caps",
        frames.len()
    );
}

/// The committed detector (with its verifier), on one thread.
fn committed_detector() -> Detector {
    let root = repo_root();
    let library = find_library(None, &root).expect("run scripts/setup.sh first");
    Detector::load(&Detector::default_model(&root), &library, 1).expect("detector")
}

/// The committed model finds caps (recall ≥ 0.9 at IoU 0.5) in RGB and IR frames rendered
/// now, from a seed never used for training.
#[test]
fn committed_detector_finds_rendered_caps() {
    let mut detector = committed_detector();
    let mut frames = rendered(Sensor::Rgb, 5150, 6, 2.2, 4);
    frames.extend(rendered(Sensor::Ir, 5151, 3, 2.2, 4));
    let (mut caps, mut found) = (0, 0);
    for (pixels, truth) in &frames {
        let channels = pixels.len() / (W * H);
        let detections = detector.detect(pixels, channels).expect("inference");
        caps += truth.boxes.len();
        found += truth
            .boxes
            .iter()
            .filter(|t| detections.iter().any(|d| iou(&d.bbox_px, t) >= 0.5))
            .count();
    }
    let recall = found as f64 / caps as f64;
    println!("recall {recall:.3}: {found} of {caps} caps");
    assert!(recall >= 0.9, "recall {recall:.3}: {found} of {caps} caps");
}

/// The verifier keeps the caps the first stage finds and drops most of its false boxes: on
/// frames rendered now (RGB and IR, with and without caps, from a seed never used for
/// training), boxes above the operating threshold before and after rescoring.
#[test]
fn verifier_drops_false_boxes_and_keeps_caps() {
    let mut detector = committed_detector();
    assert!(
        detector.has_verifier(),
        "the committed model has a verifier"
    );
    let kinect = KinectModel::default();
    let mut renderer = Renderer::new(kinect).expect("renderer");
    let (first_threshold, threshold) = (
        detector.config().score_threshold,
        detector.score_threshold(),
    );
    let [
        mut caps_first,
        mut caps_verified,
        mut false_first,
        mut false_verified,
    ] = [0; 4];
    for index in 0..60 {
        let scene = sample_frame(5160, index, &kinect);
        let frame = renderer
            .render(&scene.snapshot, scene.sensor, scene.noise_seed, true)
            .expect("render");
        let truth = Truth::of(&label_frame(&scene.snapshot, &frame).expect("labels").caps);
        let channels = frame.pixels.len() / (W * H);
        let candidates = detector
            .candidates(&frame.pixels, channels, 0.05)
            .expect("inference");
        for first in detector.select(candidates, Some(scene.sensor)) {
            let verified = detector
                .verify(&frame.pixels, channels, vec![first])
                .expect("verifier")[0];
            let near =
                |boxes: &[[f32; 4]], at: f32| boxes.iter().any(|t| iou(&first.bbox_px, t) >= at);
            let (count_first, count_verified) = if near(&truth.boxes, 0.5) {
                (&mut caps_first, &mut caps_verified)
            } else if near(&truth.boxes, 0.1) || near(&truth.ignore, 0.1) {
                continue;
            } else {
                (&mut false_first, &mut false_verified)
            };
            *count_first += usize::from(first.score >= first_threshold);
            *count_verified += usize::from(verified.score >= threshold);
        }
    }
    println!("caps {caps_first} -> {caps_verified}, false boxes {false_first} -> {false_verified}");
    assert!(
        caps_first >= 10,
        "too few caps found to judge: {caps_first}"
    );
    assert!(
        caps_verified as f64 >= 0.95 * caps_first as f64,
        "caps above the threshold {caps_first} -> {caps_verified}"
    );
    assert!(
        2 * false_verified <= false_first,
        "false boxes above the threshold {false_first} -> {false_verified}"
    );
}
