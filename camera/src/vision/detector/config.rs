//! The detector's config: the JSON written next to the model by `training/train.py`
//! (a copy of `training/config.json`).

use serde::Deserialize;

/// One feature level of the SSD head.
#[derive(Clone, Debug, PartialEq, Deserialize)]
pub struct Level {
    /// Feature stride (input px per cell).
    pub stride: u32,
    /// Anchor sizes (input px).
    pub sizes: Vec<f32>,
}

/// What the Rust side needs to feed the model and decode its outputs.
#[derive(Clone, Debug, PartialEq, Deserialize)]
pub struct DetectorConfig {
    /// Side of the square model input (px).
    pub input_size: u32,
    /// Region of interest of the raw frame fed to the model: `[x, y, width, height]` (px).
    pub roi_raw: [u32; 4],
    /// Normalisation: `(x / 255 − mean) / std`, all channels.
    pub mean: f32,
    /// See [`Self::mean`].
    pub std: f32,
    /// Feature levels, in output order.
    pub levels: Vec<Level>,
    /// Anchor aspect ratios `w / h`.
    pub aspect_ratios: Vec<f32>,
    /// SSD box-encoding variances (centre, size).
    pub box_variance: [f32; 2],
    /// Minimum score of a detection.
    pub score_threshold: f32,
    /// NMS IoU threshold.
    pub nms_iou: f32,
    /// Most detections kept per frame.
    pub max_detections: usize,
}
