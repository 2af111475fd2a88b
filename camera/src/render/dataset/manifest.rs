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
    /// The image and label files the frame wrote into its dataset directory, each with its
    /// fingerprint: a rerun renders again a frame whose file is missing or differs. Empty
    /// (and not written) for a frame kept in memory.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub files: Vec<FrameFile>,
}

/// One file of a frame, as its record lists it.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct FrameFile {
    /// Path relative to the dataset root.
    pub path: String,
    /// [`lagoon_output::fingerprint`] of its bytes.
    pub fingerprint: String,
}

impl FrameFile {
    /// `path` (relative to the dataset root) holding `bytes`.
    pub fn of(path: String, bytes: &[u8]) -> Self {
        Self {
            path,
            fingerprint: lagoon_output::fingerprint(bytes),
        }
    }

    /// Whether the file under `root` is there and holds what was written.
    pub fn is_intact(&self, root: &Path) -> bool {
        std::fs::read(root.join(&self.path))
            .is_ok_and(|bytes| lagoon_output::fingerprint(&bytes) == self.fingerprint)
    }
}

impl FrameRecord {
    /// The record of frame `index` in the dataset directory `root`, if it is complete: its
    /// record reads and every file it lists is there, unchanged. `None` otherwise (never
    /// written, interrupted, truncated, deleted or edited), so the frame is rendered again.
    pub fn load_intact(root: &Path, record_path: &Path) -> Option<Self> {
        let bytes = std::fs::read(record_path).ok()?;
        let record: Self = serde_json::from_slice(&bytes).ok()?;
        (!record.files.is_empty() && record.files.iter().all(|f| f.is_intact(root)))
            .then_some(record)
    }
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
