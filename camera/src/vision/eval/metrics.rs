//! Scores of one source over a set of frames: precision and recall at its operating point,
//! VOC-style AP at IoU 0.5 (all-point interpolation, ignored caps neither hits nor misses),
//! and the frame breakdown of the thesis' Table 2.4.
//!
//! Matching is pycocotools' for a dataset's `coco/evaluation.json` (ignored caps' regions,
//! [`Truth::ignore_regions`], as `iscrowd` annotations): detections best score first, each to
//! the unmatched cap of highest IoU ≥ 0.5, else ignored when at least half of it lies inside
//! an ignored cap's region, else a false positive. pycocotools' AP50 on the same detections
//! differs only by its 101-point interpolation, by less than 0.01.

use serde::Serialize;

use crate::vision::detection::{BoxPx, Detection, area, iou};
use crate::vision::truth::Truth;

/// IoU at which a detection matches a cap.
pub const MATCH_IOU: f32 = 0.5;
/// Fraction of a detection's area inside an ignored cap's region at which the detection is
/// neither a hit nor a false positive (COCO's crowd rule, at the match threshold).
pub const IGNORE_INSIDE_FRACTION: f32 = 0.5;

/// One frame as a source saw it.
#[derive(Clone, Debug, PartialEq)]
pub struct FrameResult {
    /// What the source reported, any order, down to the AP score floor: precision, recall and
    /// the frame breakdown count those at or above the operating threshold passed to
    /// [`score`], AP ranks them all (VOC ranks every detection).
    pub detections: Vec<Detection>,
    /// The ground truth.
    pub truth: Truth,
}

/// The scores of a set of frames.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Scores {
    /// Frames scored.
    pub frames: usize,
    /// Caps that count.
    pub caps: usize,
    /// Matched detections over all detections (not counting ignored ones); NaN-free: 0 with none.
    pub precision: f64,
    /// Matched caps over caps; 1 with no caps.
    pub recall: f64,
    /// VOC AP at IoU 0.5; 0 with no caps.
    pub map50: f64,
    /// Frames with no cap and no detection.
    pub correct_empty: usize,
    /// Frames with no cap and a detection.
    pub false_positive: usize,
    /// Frames with a cap and no detection matching one.
    pub missed: usize,
    /// Frames with a cap and a detection matching one.
    pub correct_detection: usize,
    /// `(correct_empty + correct_detection) / frames`.
    pub frame_accuracy: f64,
}

/// Whether each detection of a frame (best score first) is a hit (`Some(true)`), a false
/// positive (`Some(false)`) or on an ignored cap (`None`); greedy, each cap matched once.
fn match_frame(frame: &FrameResult) -> Vec<(f32, Option<bool>)> {
    let mut dets = frame.detections.clone();
    dets.sort_by(|a, b| b.score.total_cmp(&a.score));
    let mut used = vec![false; frame.truth.boxes.len()];
    let ignore = frame.truth.ignore_regions();
    dets.iter()
        .map(|d| {
            let best = frame
                .truth
                .boxes
                .iter()
                .enumerate()
                .map(|(i, t)| (i, iou(&d.bbox_px, t)))
                .filter(|(i, v)| *v >= MATCH_IOU && !used[*i])
                .max_by(|a, b| a.1.total_cmp(&b.1));
            if let Some((i, _)) = best {
                used[i] = true;
                return (d.score, Some(true));
            }
            // A duplicate on a cap already matched is a false positive, as in VOC.
            let on_ignored = ignore
                .iter()
                .any(|t| inside_fraction(&d.bbox_px, t) >= IGNORE_INSIDE_FRACTION);
            (d.score, if on_ignored { None } else { Some(false) })
        })
        .collect()
}

/// Fraction of `d`'s area inside `region` (0 for an empty `d`): pycocotools' IoU with a
/// crowd region.
fn inside_fraction(d: &BoxPx, region: &BoxPx) -> f32 {
    let inside = [
        d[0].max(region[0]),
        d[1].max(region[1]),
        d[2].min(region[2]),
        d[3].min(region[3]),
    ];
    let whole = area(d);
    if whole > 0.0 {
        area(&inside) / whole
    } else {
        0.0
    }
}

/// VOC all-point AP from `(score, hit)` pairs and the number of caps.
pub fn average_precision(mut scored: Vec<(f32, bool)>, caps: usize) -> f64 {
    if caps == 0 {
        return 0.0;
    }
    scored.sort_by(|a, b| b.0.total_cmp(&a.0));
    let (mut tp, mut fp) = (0usize, 0usize);
    let mut points = Vec::with_capacity(scored.len());
    for (_, hit) in &scored {
        if *hit {
            tp += 1;
        } else {
            fp += 1;
        }
        points.push((tp as f64 / caps as f64, tp as f64 / (tp + fp) as f64));
    }
    // Area under the recall steps of the precision envelope max_{j ≥ i} p_j.
    let mut ap = 0.0;
    let mut envelope = 0.0f64;
    for i in (0..points.len()).rev() {
        envelope = envelope.max(points[i].1);
        let recall_before = if i == 0 { 0.0 } else { points[i - 1].0 };
        ap += (points[i].0 - recall_before) * envelope;
    }
    ap
}

/// Scores `frames`; `operating` is the source's score threshold (0 for the thresholders).
pub fn score<'a>(frames: impl IntoIterator<Item = &'a FrameResult>, operating: f32) -> Scores {
    let mut s = Scores {
        frames: 0,
        caps: 0,
        precision: 0.0,
        recall: 0.0,
        map50: 0.0,
        correct_empty: 0,
        false_positive: 0,
        missed: 0,
        correct_detection: 0,
        frame_accuracy: 0.0,
    };
    let mut scored = Vec::new();
    for frame in frames {
        s.frames += 1;
        s.caps += frame.truth.boxes.len();
        let matched = match_frame(frame);
        let operating = || matched.iter().filter(|m| m.0 >= operating);
        let hit = operating().any(|m| m.1 == Some(true));
        let reported = operating().any(|m| m.1.is_some());
        match (frame.truth.boxes.is_empty(), reported) {
            (true, false) => s.correct_empty += 1,
            (true, true) => s.false_positive += 1,
            (false, _) if hit => s.correct_detection += 1,
            (false, _) => s.missed += 1,
        }
        scored.extend(matched.into_iter().filter_map(|(sc, m)| m.map(|h| (sc, h))));
    }
    let at_operating = || scored.iter().filter(|m| m.0 >= operating);
    let reported = at_operating().count();
    let tp = at_operating().filter(|m| m.1).count();
    s.precision = if reported == 0 {
        0.0
    } else {
        tp as f64 / reported as f64
    };
    s.recall = if s.caps == 0 {
        1.0
    } else {
        tp as f64 / s.caps as f64
    };
    s.map50 = average_precision(scored, s.caps);
    s.frame_accuracy = if s.frames == 0 {
        0.0
    } else {
        (s.correct_empty + s.correct_detection) as f64 / s.frames as f64
    };
    s
}
