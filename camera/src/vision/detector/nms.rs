//! Greedy non-maximum suppression.

use crate::vision::detection::{Detection, iou};

/// Keeps the highest-scoring detections, dropping any whose IoU with a kept one exceeds
/// `iou_threshold`; at most `max_kept`, best first. Ties keep the earlier detection.
pub fn nms(mut candidates: Vec<Detection>, iou_threshold: f32, max_kept: usize) -> Vec<Detection> {
    candidates.sort_by(|a, b| b.score.total_cmp(&a.score));
    let mut kept: Vec<Detection> = Vec::new();
    for c in candidates {
        if kept.len() == max_kept {
            break;
        }
        if kept
            .iter()
            .all(|k| iou(&k.bbox_px, &c.bbox_px) <= iou_threshold)
        {
            kept.push(c);
        }
    }
    kept
}
