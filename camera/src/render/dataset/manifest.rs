//! The per-frame record (parameters, seed, labels) and the dataset manifest.

use std::path::Path;

use serde::{Deserialize, Serialize};

use super::scene::{SceneParams, Split};
use crate::render::error::RenderError;
use crate::render::kinect::{Intrinsics, Sensor};
use crate::render::labels::FrameLabels;

/// The manifest's file name in a dataset directory.
pub const MANIFEST_FILE: &str = "manifest.json";

/// Everything about one written frame; stored as `records/NNNNNN.json`, written last, so its
/// presence marks the frame complete.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FrameRecord {
    /// Frame index.
    pub index: u64,
    /// Image path relative to the dataset root.
    pub image: String,
    /// Split.
    pub split: Split,
    /// Camera.
    pub sensor: Sensor,
    /// Sensor-noise seed.
    pub noise_seed: u64,
    /// Randomised scene parameters.
    pub params: SceneParams,
    /// Ground truth.
    pub labels: FrameLabels,
}

/// `manifest.json`: the run's seed and settings and every frame's record, in index order.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Manifest {
    /// Generator name and version.
    pub generator: String,
    /// Scene source: `embedded randomised docking scene`, or `scene NAME (FILE)` of a
    /// scenario.
    pub scene: String,
    /// Master seed.
    pub seed: u64,
    /// Number of frames.
    pub frames: u64,
    /// Class names, in YOLO index order.
    pub classes: Vec<String>,
    /// Intrinsics of the RGB and IR cameras (raw sideways frames).
    pub intrinsics: [(Sensor, Intrinsics); 2],
    /// Frame records.
    pub records: Vec<FrameRecord>,
}

impl Manifest {
    /// Reads the manifest of the dataset directory `dir`.
    pub fn load(dir: &Path) -> Result<Self, RenderError> {
        let path = dir.join(MANIFEST_FILE);
        let bytes = std::fs::read(&path).map_err(|e| RenderError::io(&path, e))?;
        serde_json::from_slice(&bytes).map_err(|error| RenderError::Json { path, error })
    }
}
