//! The one-class SSDLite detector (MobileNetV2 backbone, trained by `training/train.py`),
//! run through ONNX Runtime loaded at run time, with its second stage, the crop
//! [`verifier`] (`training/verifier.py`). Pre-processing ([`preprocess`]), anchor
//! decoding ([`anchors`]), the score threshold, the cap-width prior ([`CapSizePrior`]),
//! [`nms`] and the verifier's crops are done here in Rust; the graphs return only
//! per-anchor scores and box offsets, and per-crop probabilities.

pub mod anchors;
pub mod config;
pub mod latest;
pub mod nms;
pub mod preprocess;
pub mod verifier;
pub mod worker;

use std::path::{Path, PathBuf};

use ort::session::Session;
use ort::value::TensorRef;

use self::anchors::{Anchor, anchors, decode};
use self::config::DetectorConfig;
use self::verifier::Verifier;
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
    /// The second stage, when the model has one beside it ([`verifier_path`]).
    verifier: Option<Verifier>,
}

impl Detector {
    /// Loads the ONNX model at `model` (its config is the `.json` beside it), and its
    /// verifier when there is one beside it ([`verifier_path`]), with the ONNX Runtime
    /// library at `library` (see [`runtime::find_library`]), on `threads` intra-op threads.
    pub fn load(model: &Path, library: &Path, threads: usize) -> Result<Self, VisionError> {
        let (session, config) =
            runtime::load_model::<DetectorConfig>(model, library, threads, &["scores", "deltas"])?;
        let verifier_path = verifier_path(model);
        let verifier = verifier_path
            .is_file()
            .then(|| Verifier::load(&verifier_path, library, threads))
            .transpose()?;
        Ok(Self {
            session,
            anchors: anchors(&config),
            config,
            input: Vec::new(),
            verifier,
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

    /// Whether the model has a verifier (second stage).
    pub fn has_verifier(&self) -> bool {
        self.verifier.is_some()
    }

    /// The operating threshold on a detection's final score: the verifier's on the fused
    /// score, or the config's on the SSD's.
    pub fn score_threshold(&self) -> f32 {
        self.verifier
            .as_ref()
            .map_or(self.config.score_threshold, |v| v.config().score_threshold)
    }

    /// Detects caps in a raw 640 × 480 frame (`channels` 3: RGB8, 1: L8 IR). Boxes are in
    /// raw-frame pixels, best first, scoring at least [`Self::score_threshold`], after the
    /// cap-width prior ([`CapSizePrior::kinect`]: boxes wider than a cap at their row are
    /// dropped), NMS and the verifier.
    pub fn detect(
        &mut self,
        pixels: &[u8],
        channels: usize,
    ) -> Result<Vec<Detection>, VisionError> {
        let first = self
            .verifier
            .as_ref()
            .map_or(self.config.score_threshold, |v| v.config().candidate_score);
        let candidates = self.candidates(pixels, channels, first)?;
        let selected = self.select(candidates, Some(sensor_of(channels)));
        let mut found = self.verify(pixels, channels, selected)?;
        let threshold = self.score_threshold();
        found.retain(|d| d.score >= threshold);
        Ok(found)
    }

    /// `detections` of a raw frame rescored by the verifier, best first (as they are
    /// without one).
    pub fn verify(
        &mut self,
        pixels: &[u8],
        channels: usize,
        mut detections: Vec<Detection>,
    ) -> Result<Vec<Detection>, VisionError> {
        if let Some(verifier) = self.verifier.as_mut() {
            verifier.rescore(pixels, channels, &self.config, &mut detections)?;
        }
        Ok(detections)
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

/// Where the verifier of the detector at `model` lives: `<stem>.verifier.onnx` beside it.
pub fn verifier_path(model: &Path) -> PathBuf {
    let stem = model.file_stem().unwrap_or_default().to_string_lossy();
    model.with_file_name(format!("{stem}.verifier.onnx"))
}

/// The Kinect camera a frame of `channels` channels comes from.
fn sensor_of(channels: usize) -> Sensor {
    if channels == 1 {
        Sensor::Ir
    } else {
        Sensor::Rgb
    }
}
