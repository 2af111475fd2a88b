//! The vision pipeline's small parts against hand-computed values: the SSD anchors and box
//! decoding, NMS, the own-vessel mask, and the hand-written CLAHE against OpenCV's
//! `createCLAHE` on the committed golden frames (rendered by the renderer).

use lagoon_camera::render::image_io::read_png;
use lagoon_camera::render::kinect::{CameraPose, HEIGHT, WIDTH};
use lagoon_camera::render::meshes::object_id;
use lagoon_camera::render::renderer::IdPasses;
use lagoon_camera::render::{Frame, KinectModel, Sensor};
use lagoon_camera::vision::detection::{Detection, ROI_RAW};
use lagoon_camera::vision::detector::anchors::{Anchor, anchors, decode};
use lagoon_camera::vision::detector::config::{DetectorConfig, Level};
use lagoon_camera::vision::detector::nms::nms;
use lagoon_camera::vision::own_mask::OwnMask;
use lagoon_camera::vision::runtime::repo_root;
use lagoon_camera::vision::{Clahe, HueParams, HueThresholder};
use opencv::core::{Mat, Rect, Size, Vector};
use opencv::imgproc;
use opencv::prelude::*;

const W: usize = WIDTH as usize;
const H: usize = HEIGHT as usize;

fn committed_config() -> DetectorConfig {
    let path = repo_root().join("assets/models/amussel_ssdlite.json");
    serde_json::from_str(&std::fs::read_to_string(&path).expect("config")).expect("parse")
}

fn close(a: &Anchor, [cx, cy, w, h]: [f32; 4]) -> bool {
    let d = [a.cx - cx, a.cy - cy, a.w - w, a.h - h];
    d.iter().all(|d| d.abs() < 1e-4)
}

// ------------------------------------------------------------------------------- anchors

/// The committed config (384 px; strides 8, 16, 32 with two sizes each; ratios 0.45, 0.7, 1):
/// 48² + 24² + 12² cells × 6 anchors, in the order level, row, column, size, ratio, as
/// `training/train.py`'s `anchors` builds them.
#[test]
fn anchors_of_the_committed_config_are_in_the_models_order() {
    let config = committed_config();
    let all = anchors(&config);
    assert_eq!(all.len(), (48 * 48 + 24 * 24 + 12 * 12) * 6);
    let ratio = |z: f32, a: f32| [z * a.sqrt(), z / a.sqrt()];
    let at = |cx: f32, cy: f32, z: f32, a: f32| {
        let [w, h] = ratio(z, a);
        [cx, cy, w, h]
    };
    // Level 0 (stride 8): index ((row · 48 + col) · 2 + size) · 3 + ratio.
    let cases = [
        (0, at(4.0, 4.0, 8.0, 0.45)),
        (1, at(4.0, 4.0, 8.0, 0.7)),
        (2, at(4.0, 4.0, 8.0, 1.0)),
        (3, at(4.0, 4.0, 14.0, 0.45)),
        (6, at(12.0, 4.0, 8.0, 0.45)),
        (48 * 6, at(4.0, 12.0, 8.0, 0.45)),
        (((5 * 48 + 7) * 2 + 1) * 3 + 2, at(60.0, 44.0, 14.0, 1.0)),
        // Level 1 (stride 16) starts after 48² · 6.
        (13_824, at(8.0, 8.0, 24.0, 0.45)),
        (13_824 + 24 * 6 + 4, at(8.0, 24.0, 40.0, 0.7)),
        // Level 2 (stride 32) after 24² · 6 more; the last anchor is its last cell's.
        (17_280, at(16.0, 16.0, 64.0, 0.45)),
        (all.len() - 1, at(368.0, 368.0, 100.0, 1.0)),
    ];
    for (i, want) in cases {
        assert!(close(&all[i], want), "anchor {i}: {:?} != {want:?}", all[i]);
    }
}

/// A level whose stride does not divide the input still covers it: ⌈20 / 8⌉ = 3 cells.
#[test]
fn anchor_cells_cover_an_input_the_stride_does_not_divide() {
    let config = DetectorConfig {
        input_size: 20,
        levels: vec![Level {
            stride: 8,
            sizes: vec![10.0],
        }],
        aspect_ratios: vec![4.0],
        ..committed_config()
    };
    let all = anchors(&config);
    assert_eq!(all.len(), 9);
    assert!(close(&all[0], [4.0, 4.0, 20.0, 5.0]), "{:?}", all[0]);
    assert!(close(&all[8], [20.0, 20.0, 20.0, 5.0]), "{:?}", all[8]);
}

/// `training/train.py`'s `encode` (centre offset over anchor size over `v₀`, log size
/// ratio over `v₁`), which the model learnt to output.
fn encode(b: [f32; 4], a: &Anchor, v: [f32; 2]) -> [f32; 4] {
    let (cx, cy) = ((b[0] + b[2]) / 2.0, (b[1] + b[3]) / 2.0);
    let (w, h) = (b[2] - b[0], b[3] - b[1]);
    [
        (cx - a.cx) / a.w / v[0],
        (cy - a.cy) / a.h / v[0],
        (w / a.w).ln() / v[1],
        (h / a.h).ln() / v[1],
    ]
}

#[test]
fn decode_inverts_the_training_encoding_and_caps_the_size() {
    let a = Anchor {
        cx: 100.0,
        cy: 60.0,
        w: 20.0,
        h: 40.0,
    };
    let v = [0.1, 0.2];
    assert_eq!(decode([0.0; 4], &a, v), [90.0, 40.0, 110.0, 80.0]);
    // Centre +0.1 w and −0.1 h; width × 2, height × ½.
    let d = [1.0, -1.0, 2f32.ln() / 0.2, -(2f32.ln()) / 0.2];
    let b = decode(d, &a, v);
    let want = [82.0, 46.0, 122.0, 66.0];
    assert!(
        b.iter().zip(want).all(|(b, w)| (b - w).abs() < 1e-4),
        "{b:?}"
    );
    for gt in [[70.0, 10.0, 95.0, 90.0], [101.0, 61.0, 103.0, 62.0]] {
        let b = decode(encode(gt, &a, v), &a, v);
        assert!(
            b.iter().zip(gt).all(|(b, g)| (b - g).abs() < 1e-3),
            "{b:?} {gt:?}"
        );
    }
    // The size exponent is capped at 6: width 20 e⁶ whatever the offset above 30.
    let b = decode([0.0, 0.0, 100.0, 0.0], &a, v);
    assert!(((b[2] - b[0]) - 20.0 * 6f32.exp()).abs() < 1e-2, "{b:?}");
}

// ----------------------------------------------------------------------------------- NMS

fn det(bbox_px: [f32; 4], score: f32) -> Detection {
    Detection { bbox_px, score }
}

#[test]
fn nms_keeps_the_best_and_drops_only_what_overlaps_a_kept_box() {
    // b overlaps a (IoU 0.67); c overlaps b (IoU 0.54) but not a (IoU 0.33 ≤ 0.45).
    let a = det([0.0, 0.0, 10.0, 10.0], 0.9);
    let b = det([2.0, 0.0, 12.0, 10.0], 0.8);
    let c = det([5.0, 0.0, 15.0, 10.0], 0.7);
    let far = det([50.0, 50.0, 60.0, 60.0], 0.3);
    let kept = nms(vec![far, c, b, a], 0.45, 8);
    assert_eq!(kept, vec![a, c, far]);
}

#[test]
fn nms_threshold_is_inclusive_and_max_kept_counts_the_best() {
    // IoU exactly 0.5: kept at a threshold of 0.5, dropped below it.
    let a = det([0.0, 0.0, 10.0, 10.0], 0.9);
    let half = det([0.0, 0.0, 10.0, 5.0], 0.6);
    assert_eq!(nms(vec![half, a], 0.5, 8), vec![a, half]);
    assert_eq!(nms(vec![half, a], 0.49, 8), vec![a]);
    let disjoint: Vec<Detection> = (0..5)
        .map(|i| {
            det(
                [20.0 * i as f32, 0.0, 20.0 * i as f32 + 10.0, 10.0],
                0.1 * i as f32,
            )
        })
        .collect();
    let kept = nms(disjoint.clone(), 0.45, 3);
    assert_eq!(kept, vec![disjoint[4], disjoint[3], disjoint[2]]);
    // Equal scores: the earlier one stays.
    let first = det([0.0, 0.0, 10.0, 10.0], 0.5);
    let second = det([1.0, 1.0, 11.0, 11.0], 0.5);
    assert_eq!(nms(vec![first, second], 0.45, 8), vec![first]);
}

// ------------------------------------------------------------------------- own-vessel mask

/// An IR frame whose id pass shows the aPad at `apad` pixels `(x, y)` and nothing else.
fn frame_with_apad_at(apad: &[(usize, usize)]) -> Frame {
    let mut scene = vec![0u32; W * H];
    for &(x, y) in apad {
        scene[y * W + x] = object_id::APAD;
    }
    Frame {
        sensor: Sensor::Ir,
        intrinsics: KinectModel::default().intrinsics(Sensor::Ir),
        camera: CameraPose {
            position_m: [0.0; 3],
            world_from_optical: [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
        },
        pixels: vec![200; W * H],
        ground_truth: Some(IdPasses {
            caps_unoccluded: vec![0; W * H],
            scene,
        }),
    }
}

fn blanked(mask: &OwnMask) -> Vec<bool> {
    let mut pixels = vec![200u8; W * H];
    mask.blank(&mut pixels);
    pixels.iter().map(|&p| p == 0).collect()
}

#[test]
fn own_mask_is_the_apad_grown_by_six_pixels_and_clipped_at_the_edges() {
    let mask = OwnMask::from_frame(&frame_with_apad_at(&[(100, 200), (0, 0), (639, 479)]))
        .expect("ground truth");
    let masked = blanked(&mask);
    let inside = |x: usize, y: usize| {
        (94..=106).contains(&x) && (194..=206).contains(&y)
            || x <= 6 && y <= 6
            || x >= 633 && y >= 473
    };
    for y in 0..H {
        for x in 0..W {
            assert_eq!(masked[y * W + x], inside(x, y), "pixel ({x}, {y})");
        }
    }
    assert_eq!(masked.iter().filter(|m| **m).count(), 13 * 13 + 2 * 7 * 7);
    // A frame without ground-truth passes gives no mask.
    let mut bare = frame_with_apad_at(&[]);
    bare.ground_truth = None;
    assert!(OwnMask::from_frame(&bare).is_none());
}

#[test]
fn own_mask_covers_a_detection_by_its_box_centre() {
    let mask = OwnMask::from_frame(&frame_with_apad_at(&[(100, 200)])).expect("ground truth");
    // Centre (106.5, 206.5) is on the mask's last pixel; (107, 200) just beside it.
    assert!(mask.covers(&det([100.0, 200.0, 113.0, 213.0], 1.0)));
    assert!(!mask.covers(&det([100.0, 190.0, 114.0, 210.0], 1.0)));
    // A box far from it, one hanging off the right edge (its centre column clamps to the
    // last) and one below the frame.
    assert!(!mask.covers(&det([300.0, 300.0, 320.0, 320.0], 1.0)));
    let edge = OwnMask::from_frame(&frame_with_apad_at(&[(639, 240)])).expect("ground truth");
    assert!(edge.covers(&det([630.0, 235.0, 700.0, 245.0], 1.0)));
    assert!(!edge.covers(&det([630.0, 470.0, 640.0, 500.0], 1.0)));
}

// ---------------------------------------------------------------------------------- CLAHE

/// The committed RGB goldens: frames of the renderer (`camera/tests/golden.rs`).
const GOLDENS: [&str; 3] = ["calm", "glare", "waves"];

/// The region of interest of a golden frame in HSV (OpenCV's 8-bit HSV, 480 × 480).
fn golden_hsv(name: &str) -> Mat {
    let path = repo_root().join(format!("assets/golden/{name}.png"));
    let rgb = read_png(&path).expect("golden").to_rgb8().into_raw();
    assert_eq!(rgb.len(), W * H * 3);
    let frame = Mat::new_rows_cols_with_bytes::<opencv::core::Vec3b>(H as i32, W as i32, &rgb)
        .expect("mat");
    let (x, y, w, h) = ROI_RAW;
    let roi = Mat::roi(&frame, Rect::new(x as i32, y as i32, w as i32, h as i32)).expect("roi");
    let mut hsv = Mat::default();
    imgproc::cvt_color(&roi, &mut hsv, imgproc::COLOR_RGB2HSV, 0).expect("hsv");
    hsv
}

/// OpenCV's CLAHE of the value channel of `hsv`.
fn opencv_clahe(hsv: &Mat, clip_limit: f64, tiles: i32) -> Vec<u8> {
    let mut channels = Vector::<Mat>::new();
    opencv::core::split(hsv, &mut channels).expect("split");
    let mut clahe = imgproc::create_clahe(clip_limit, Size::new(tiles, tiles)).expect("clahe");
    let mut out = Mat::default();
    clahe
        .apply(&channels.get(2).expect("value"), &mut out)
        .expect("apply");
    out.data_bytes().expect("bytes").to_vec()
}

/// Every pixel of the region of interest of each golden frame, at the thresholder's
/// settings and two others (no clipping; coarser tiles with a higher clip).
#[test]
fn clahe_equals_opencvs_on_rendered_frames() {
    let side = ROI_RAW.2 as usize;
    for name in GOLDENS {
        let hsv = golden_hsv(name);
        let bytes = hsv.data_bytes().expect("bytes");
        for (clip, tiles) in [(2.0, 8), (0.0, 8), (4.0, 6)] {
            let reference = opencv_clahe(&hsv, clip, tiles);
            let mut ours = Clahe::new(clip, tiles as usize, side).expect("tiles divide 480");
            ours.prepare(bytes);
            let differing = (0..side * side)
                .filter(|&i| ours.at(i % side, i / side, bytes[3 * i + 2]) != reference[i])
                .count();
            assert_eq!(differing, 0, "{name}, clip {clip}, {tiles} tiles");
        }
    }
}

/// The thresholder's red mask (CLAHE evaluated at red pixels only) equals the mask with
/// OpenCV's CLAHE over the whole region, at the default value threshold and a higher one.
#[test]
fn red_mask_equals_the_mask_with_opencvs_clahe() {
    let mut red_pixels = 0;
    for name in GOLDENS {
        let hsv = golden_hsv(name);
        let rgb = read_png(&repo_root().join(format!("assets/golden/{name}.png")))
            .expect("golden")
            .to_rgb8()
            .into_raw();
        let bytes = hsv.data_bytes().expect("bytes");
        for value_min in [50.0, 150.0] {
            let p = HueParams {
                value_min,
                ..HueParams::default()
            };
            let equalised = opencv_clahe(&hsv, p.clahe_clip_limit, p.clahe_tiles);
            let reference: Vec<u8> = bytes
                .chunks_exact(3)
                .zip(&equalised)
                .map(|(px, &v)| {
                    let (hue, sat) = (f64::from(px[0]), f64::from(px[1]));
                    let red = (hue <= p.hue_low_max || hue >= p.hue_high_min)
                        && sat >= p.saturation_min
                        && f64::from(v) >= p.value_min;
                    u8::from(red) * 255
                })
                .collect();
            let mut hue = HueThresholder::new(p).expect("thresholder");
            let mask = hue
                .red_mask(&rgb)
                .expect("mask")
                .data_bytes()
                .expect("bytes");
            assert!(mask == reference.as_slice(), "{name}, value ≥ {value_min}");
            red_pixels += reference.iter().filter(|m| **m != 0).count();
        }
    }
    assert!(
        red_pixels > 1000,
        "only {red_pixels} red pixels: the test checks little"
    );
}
