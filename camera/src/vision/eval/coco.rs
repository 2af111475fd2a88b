//! Detections as COCO results JSON, the format pycocotools' `COCO.loadRes` reads: a list of
//! `{image_id, category_id, bbox: [x, y, width, height], score}`, boxes in raw-frame pixels,
//! to be scored against a dataset's `coco/evaluation.json`.

use serde::Serialize;

use super::SourceDetections;
use crate::render::dataset::coco::CATEGORY_ID;

#[derive(Serialize)]
struct CocoResult {
    image_id: u64,
    category_id: u32,
    /// `[x, y, width, height]` (px), each the exact value of the detector's `f32`.
    bbox: [f64; 4],
    /// Confidence in [0, 1] (1 for the thresholders).
    score: f64,
}

/// The COCO results JSON of one source's detections.
pub fn results_json(source: &SourceDetections) -> Result<Vec<u8>, serde_json::Error> {
    let results: Vec<CocoResult> = source
        .detections
        .iter()
        .map(|(image_id, d)| {
            let [x0, y0, x1, y1] = d.bbox_px.map(f64::from);
            CocoResult {
                image_id: *image_id,
                category_id: CATEGORY_ID,
                bbox: [x0, y0, x1 - x0, y1 - y0],
                score: f64::from(d.score),
            }
        })
        .collect();
    serde_json::to_vec(&results)
}
