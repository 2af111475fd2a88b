//! The detector's second stage (trained by `training/verifier.py`): a small CNN that looks
//! again at each box left after the cap-width prior and NMS, in a full-resolution crop of
//! the frame with `context` box sizes of surroundings, and returns the probability that it
//! is a cap. The box's score becomes `ssd^(1 − weight) · verifier^weight`.

use std::path::Path;

use ort::session::Session;
use ort::value::TensorRef;
use serde::Deserialize;

use super::config::DetectorConfig;
use crate::render::kinect::WIDTH;
use crate::vision::detection::Detection;
use crate::vision::error::VisionError;
use crate::vision::runtime;

/// The verifier's settings: the JSON written beside it by `training/verifier.py`.
#[derive(Clone, Debug, PartialEq, Deserialize)]
pub struct VerifierConfig {
    /// Side of the square crop fed to the network (px).
    pub size: u32,
    /// Crop side in units of the box's longer side.
    pub context: f32,
    /// Smallest crop side (raw px).
    pub min_side_px: f32,
    /// Exponent of the verifier's probability in the fused score (the SSD's is `1 − weight`).
    pub weight: f32,
    /// Lowest SSD score passed to the verifier.
    pub candidate_score: f32,
    /// Operating threshold on the fused score.
    pub score_threshold: f32,
}

/// A loaded verifier.
pub struct Verifier {
    session: Session,
    config: VerifierConfig,
    input: Vec<f32>,
}

impl Verifier {
    /// Loads the verifier at `model` (its config is the `.json` beside it).
    pub fn load(model: &Path, library: &Path, threads: usize) -> Result<Self, VisionError> {
        let (session, config) = runtime::load_model(model, library, threads, &["probability"])?;
        Ok(Self {
            session,
            config,
            input: Vec::new(),
        })
    }

    /// The verifier's config.
    pub fn config(&self) -> &VerifierConfig {
        &self.config
    }

    /// Rescores `detections` (raw px) of a raw 640 × 480 frame (`channels` 3 or 1) whose
    /// region of interest and normalisation are the detector's, and sorts them best first.
    pub fn rescore(
        &mut self,
        pixels: &[u8],
        channels: usize,
        detector: &DetectorConfig,
        detections: &mut [Detection],
    ) -> Result<(), VisionError> {
        if detections.is_empty() {
            return Ok(());
        }
        let s = self.config.size as usize;
        self.input.clear();
        self.input.resize(detections.len() * 3 * s * s, 0.0);
        for (d, out) in detections
            .iter()
            .zip(self.input.chunks_exact_mut(3 * s * s))
        {
            crop(pixels, channels, detector, &self.config, &d.bbox_px, out);
        }
        let failed = |e: ort::Error| VisionError::Inference(e.to_string());
        let tensor =
            TensorRef::from_array_view(([detections.len(), 3, s, s], self.input.as_slice()))
                .map_err(failed)?;
        let outputs = self
            .session
            .run(ort::inputs!["crops" => tensor])
            .map_err(failed)?;
        let (_, probability) = outputs["probability"]
            .try_extract_tensor::<f32>()
            .map_err(failed)?;
        if probability.len() != detections.len() {
            return Err(VisionError::Inference(format!(
                "verifier returned {} probabilities for {} crops",
                probability.len(),
                detections.len()
            )));
        }
        let w = self.config.weight;
        for (d, p) in detections.iter_mut().zip(probability) {
            d.score = d.score.powf(1.0 - w) * p.max(0.0).powf(w);
        }
        detections.sort_by(|a, b| b.score.total_cmp(&a.score));
        Ok(())
    }
}

/// Fills `out` (`3 × S × S`, NCHW, normalised as the detector's input) with the crop of
/// `bbox` (raw px): a square of side `max(context · longer side, min_side_px)` centred on
/// the box, sampled bilinearly at `S × S` pixel centres, clamped to the region of interest.
/// The same sampling as `crop` in `training/verifier.py`.
fn crop(
    pixels: &[u8],
    channels: usize,
    detector: &DetectorConfig,
    config: &VerifierConfig,
    bbox: &[f32; 4],
    out: &mut [f32],
) {
    let s = config.size as usize;
    let [rx, ry, rw, rh] = detector.roi_raw.map(|v| v as usize);
    let (cx, cy) = (
        (bbox[0] + bbox[2]) / 2.0 - rx as f32,
        (bbox[1] + bbox[3]) / 2.0 - ry as f32,
    );
    let side =
        (config.context * (bbox[2] - bbox[0]).max(bbox[3] - bbox[1])).max(config.min_side_px);
    let taps = |c: f32, len: usize| -> Vec<(usize, usize, f32)> {
        (0..s)
            .map(|i| {
                let t = ((i as f32 + 0.5) * (side / s as f32) - side / 2.0 - 0.5 + c)
                    .clamp(0.0, (len - 1) as f32);
                let i0 = t.floor() as usize;
                (i0, (i0 + 1).min(len - 1), t - i0 as f32)
            })
            .collect()
    };
    let (xs, ys) = (taps(cx, rw), taps(cy, rh));
    let stride = WIDTH as usize * channels;
    let at = |x: usize, y: usize, c: usize| {
        let ch = if channels == 3 { c } else { 0 };
        f32::from(pixels[(ry + y) * stride + (rx + x) * channels + ch])
    };
    let plane = s * s;
    let (scale, offset) = (1.0 / (255.0 * detector.std), detector.mean / detector.std);
    for (row, &(y0, y1, fy)) in ys.iter().enumerate() {
        for (col, &(x0, x1, fx)) in xs.iter().enumerate() {
            for c in 0..3 {
                let top = at(x0, y0, c) * (1.0 - fx) + at(x1, y0, c) * fx;
                let bottom = at(x0, y1, c) * (1.0 - fx) + at(x1, y1, c) * fx;
                out[c * plane + row * s + col] = (top * (1.0 - fy) + bottom * fy) * scale - offset;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::render::kinect::HEIGHT;

    fn configs() -> (DetectorConfig, VerifierConfig) {
        let detector = serde_json::from_str(
            r#"{"input_size": 384, "roi_raw": [0, 0, 480, 480], "mean": 0.5, "std": 0.25,
                "levels": [], "aspect_ratios": [1.0], "box_variance": [0.1, 0.2],
                "score_threshold": 0.35, "nms_iou": 0.45, "max_detections": 8}"#,
        )
        .expect("detector config");
        let verifier = VerifierConfig {
            size: 32,
            context: 2.0,
            min_side_px: 16.0,
            weight: 0.5,
            candidate_score: 0.05,
            score_threshold: 0.35,
        };
        (detector, verifier)
    }

    /// An L8 frame whose value is half the column index: bilinear sampling is exact on it.
    fn ramp() -> Vec<u8> {
        (0..HEIGHT)
            .flat_map(|_| (0..WIDTH).map(|x| (x / 2).min(255) as u8))
            .collect()
    }

    fn value(normalised: f32, d: &DetectorConfig) -> f32 {
        (normalised * d.std + d.mean) * 255.0
    }

    #[test]
    fn crop_samples_a_square_of_context_box_sizes_at_pixel_centres() {
        let (d, v) = configs();
        let mut out = vec![0.0; 3 * 32 * 32];
        // A 10 × 6 px box centred on (101, 200): the crop is 20 px wide.
        crop(&ramp(), 1, &d, &v, &[96.0, 197.0, 106.0, 203.0], &mut out);
        for col in [0usize, 7, 31] {
            let x = (col as f32 + 0.5) * 20.0 / 32.0 - 10.0 - 0.5 + 101.0;
            // The ramp steps every second column: half of floor(x) interpolated linearly.
            let (x0, f) = (x.floor(), x - x.floor());
            let expect = (x0 / 2.0).floor() * (1.0 - f) + ((x0 + 1.0) / 2.0).floor() * f;
            for c in 0..3 {
                let got = value(out[c * 1024 + 5 * 32 + col], &d);
                assert!(
                    (got - expect).abs() < 1e-3,
                    "col {col} c {c}: {got} vs {expect}"
                );
            }
        }
    }

    #[test]
    fn crop_has_a_floor_on_its_side_and_clamps_to_the_region() {
        let (d, v) = configs();
        let mut out = vec![0.0; 3 * 32 * 32];
        // A 2 px box at the left edge: side 16 px (the floor), half of it outside the frame.
        crop(&ramp(), 1, &d, &v, &[0.0, 100.0, 2.0, 102.0], &mut out);
        assert!(value(out[0], &d).abs() < 1e-3, "clamped to column 0");
        let last = (31.5 * 16.0 / 32.0 - 8.0 - 0.5 + 1.0_f32).floor();
        assert!((value(out[31], &d) - (last / 2.0).floor()).abs() < 0.6);
        // At the region's right edge (column 479) the frame beyond it is not read.
        crop(&ramp(), 1, &d, &v, &[470.0, 100.0, 479.0, 109.0], &mut out);
        assert!((value(out[31], &d) - 239.0).abs() < 1e-3);
    }
}
