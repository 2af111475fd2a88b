//! The one-class SSDLite detector (MobileNetV2 backbone, trained by `training/train.py`),
//! run through ONNX Runtime loaded at run time. Pre-processing ([`preprocess`]), anchor
//! decoding ([`anchors`]), the score threshold, the cap-width prior ([`CapSizePrior`]) and
//! [`nms`] are done here in Rust; the graph returns only per-anchor scores and box offsets.

pub mod anchors;
pub mod config;
pub mod latest;
pub mod nms;
pub mod preprocess;

use std::path::{Path, PathBuf};

use ort::session::Session;
use ort::value::TensorRef;

use self::anchors::{Anchor, anchors, decode};
use self::config::DetectorConfig;
use super::detection::Detection;
use super::error::VisionError;
use super::runtime;
use super::size_prior::CapSizePrior;
use crate::render::Sensor;

/// The committed model, relative to the repository root.
pub const DEFAULT_MODEL: &str = "assets/models/amussel_ssdlite.onnx";

/// A loaded detector. Not shareable across threads at once; one per worker.
pub struct Detector {
    session: Session,
    config: DetectorConfig,
    anchors: Vec<Anchor>,
    input: Vec<f32>,
}

impl Detector {
    /// Loads the ONNX model at `model` (its config is the `.json` beside it) with the ONNX
    /// Runtime library at `library` (see [`runtime::find_library`]), on `threads` intra-op
    /// threads.
    pub fn load(model: &Path, library: &Path, threads: usize) -> Result<Self, VisionError> {
        if !model.is_file() {
            return Err(VisionError::ModelNotFound {
                path: model.to_path_buf(),
            });
        }
        let invalid = |message: String| VisionError::ModelInvalid {
            path: model.to_path_buf(),
            message,
        };
        let config_path = model.with_extension("json");
        let config_text = std::fs::read_to_string(&config_path)
            .map_err(|e| invalid(format!("its config {}: {e}", config_path.display())))?;
        let config: DetectorConfig = serde_json::from_str(&config_text)
            .map_err(|e| invalid(format!("its config {}: {e}", config_path.display())))?;
        let env = runtime::environment(library)?;
        let runtime_error = |e: ort::Error<_>| VisionError::Inference(e.to_string());
        let mut builder = Session::builder(&env)
            .map_err(|e| VisionError::Inference(e.to_string()))?
            .with_intra_threads(threads)
            .map_err(runtime_error)?
            .with_inter_threads(1)
            .map_err(runtime_error)?;
        let session = builder
            .commit_from_file(model)
            .map_err(|e| invalid(e.to_string()))?;
        let anchors = anchors(&config);
        let expect = |name: &str| {
            session
                .outputs()
                .iter()
                .any(|o| o.name() == name)
                .then_some(())
                .ok_or_else(|| invalid(format!("it has no output `{name}`")))
        };
        expect("scores")?;
        expect("deltas")?;
        Ok(Self {
            session,
            config,
            anchors,
            input: Vec::new(),
        })
    }

    /// The committed model's path under `repo_root`.
    pub fn default_model(repo_root: &Path) -> PathBuf {
        repo_root.join(DEFAULT_MODEL)
    }

    /// The model's config.
    pub fn config(&self) -> &DetectorConfig {
        &self.config
    }

    /// Detects caps in a raw 640 × 480 frame (`channels` 3: RGB8, 1: L8 IR). Boxes are in
    /// raw-frame pixels, best first, after the config's score threshold, the cap-width prior
    /// ([`CapSizePrior::kinect`]: boxes wider than a cap at their row are dropped) and NMS.
    pub fn detect(
        &mut self,
        pixels: &[u8],
        channels: usize,
    ) -> Result<Vec<Detection>, VisionError> {
        self.detect_above(pixels, channels, self.config.score_threshold)
    }

    /// As [`Self::detect`] with the score threshold `min_score` instead of the config's
    /// (evaluation ranks detections below the operating threshold for AP). Greedy NMS keeps
    /// the same boxes above any higher threshold.
    pub fn detect_above(
        &mut self,
        pixels: &[u8],
        channels: usize,
        min_score: f32,
    ) -> Result<Vec<Detection>, VisionError> {
        let candidates = self.candidates(pixels, channels, min_score)?;
        Ok(self.select(candidates, Some(sensor_of(channels))))
    }

    /// Every anchor's box (raw px) scoring at least `min_score`, before the prior and NMS.
    pub fn candidates(
        &mut self,
        pixels: &[u8],
        channels: usize,
        min_score: f32,
    ) -> Result<Vec<Detection>, VisionError> {
        preprocess::preprocess(pixels, channels, &self.config, &mut self.input)?;
        let s = self.config.input_size as usize;
        let failed = |e: ort::Error| VisionError::Inference(e.to_string());
        let tensor = TensorRef::from_array_view(([1usize, 3, s, s], self.input.as_slice()))
            .map_err(failed)?;
        let outputs = self
            .session
            .run(ort::inputs!["image" => tensor])
            .map_err(failed)?;
        let (_, scores) = outputs["scores"]
            .try_extract_tensor::<f32>()
            .map_err(failed)?;
        let (_, deltas) = outputs["deltas"]
            .try_extract_tensor::<f32>()
            .map_err(failed)?;
        if scores.len() != self.anchors.len() || deltas.len() != 4 * self.anchors.len() {
            return Err(VisionError::Inference(format!(
                "model returned {} scores for {} anchors: its config does not match it",
                scores.len(),
                self.anchors.len()
            )));
        }
        let c = &self.config;
        let [rx, ry, rw, rh] = c.roi_raw.map(|v| v as f32);
        let (kx, ky) = (rw / s as f32, rh / s as f32);
        Ok(scores
            .iter()
            .zip(deltas.chunks_exact(4))
            .zip(&self.anchors)
            .filter(|((score, _), _)| **score >= min_score)
            .map(|((score, d), anchor)| {
                let [x0, y0, x1, y1] = decode([d[0], d[1], d[2], d[3]], anchor, c.box_variance);
                Detection {
                    bbox_px: [rx + x0 * kx, ry + y0 * ky, rx + x1 * kx, ry + y1 * ky],
                    score: *score,
                }
            })
            .collect())
    }

    /// The detections among `candidates`: those the cap-width prior of `prior_sensor`
    /// admits (all with `None`), then NMS.
    pub fn select(
        &self,
        mut candidates: Vec<Detection>,
        prior_sensor: Option<Sensor>,
    ) -> Vec<Detection> {
        if let Some(sensor) = prior_sensor {
            let prior = CapSizePrior::kinect(sensor);
            candidates.retain(|d| prior.admits(&d.bbox_px));
        }
        nms::nms(candidates, self.config.nms_iou, self.config.max_detections)
    }
}

/// The Kinect camera a frame of `channels` channels comes from.
fn sensor_of(channels: usize) -> Sensor {
    if channels == 1 {
        Sensor::Ir
    } else {
        Sensor::Rgb
    }
}
