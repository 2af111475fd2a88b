//! `lagoon eval-vision`: runs every source over a dataset written by `lagoon dataset` and
//! scores it against the ground truth — IR on IR frames, hue on RGB frames, the detector on
//! both — overall and split by condition, with the time per frame.
//!
//! Conditions: `rgb` / `ir`; `glare` (the sun within ±25° of the heading, or a cap in glare)
//! / `no_glare`; `calm` (Hs < 0.05 m), `moderate` (< 0.25 m), `rough`; and by the nearest
//! cap that counts: `near_0_1m`, `mid_1_2m`, `far_2m_plus`, `empty`.

pub mod coco;
pub mod metrics;
pub mod sequence;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::Instant;

use lagoon_vessels::cpu_time::thread_cpu_s;
use serde::Serialize;

use self::metrics::{FrameResult, Scores, score};
use super::detection::Detection;
use super::detector::Detector;
use super::error::VisionError;
use super::hue::{HueParams, HueThresholder};
use super::ir::IrThresholder;
use super::truth::Truth;
use crate::render::Sensor;
use crate::render::dataset::manifest::FrameRecord;
use crate::render::image_io::read_png;

/// Time per frame of a source (ms): wall time, and the time the thread spent on a core (what
/// one core costs, unaffected by waiting for one on a loaded machine).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Latency {
    /// Mean wall time.
    pub mean: f64,
    /// Median wall time.
    pub p50: f64,
    /// 95th-percentile wall time.
    pub p95: f64,
    /// Mean on-core time; `None` where the kernel does not report it.
    pub cpu_mean: Option<f64>,
    /// Median on-core time.
    pub cpu_p50: Option<f64>,
}

/// Mean, median and 95th percentile.
fn stats(mut ms: Vec<f64>) -> [f64; 3] {
    if ms.is_empty() {
        return [0.0; 3];
    }
    ms.sort_by(f64::total_cmp);
    let at = |q: f64| ms[((ms.len() - 1) as f64 * q).round() as usize];
    [ms.iter().sum::<f64>() / ms.len() as f64, at(0.5), at(0.95)]
}

impl Latency {
    fn of(ran: &[Ran]) -> Self {
        let [mean, p50, p95] = stats(ran.iter().map(|r| r.ms).collect());
        let cpu: Option<Vec<f64>> = ran.iter().map(|r| r.cpu_ms).collect();
        let cpu = cpu.filter(|c| !c.is_empty()).map(stats);
        Self {
            mean,
            p50,
            p95,
            cpu_mean: cpu.map(|c| c[0]),
            cpu_p50: cpu.map(|c| c[1]),
        }
    }
}

/// One source's report.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SourceReport {
    /// Scores over all the frames it ran on.
    #[serde(flatten)]
    pub overall: Scores,
    /// Time per frame.
    pub latency_ms: Latency,
    /// The same scores split by condition.
    pub by_condition: BTreeMap<String, Scores>,
}

/// The whole report: the last line `lagoon eval-vision --json` prints.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Report {
    /// The dataset scored.
    pub dataset: PathBuf,
    /// Frames in it.
    pub frames: usize,
    /// IR thresholding, on the IR frames.
    pub ir: SourceReport,
    /// Hue/CLAHE thresholding, on the RGB frames.
    pub hue: SourceReport,
    /// The detector as deployed, on all frames: the SSDLite, the cap-width prior, NMS and
    /// the verifier (when the model has one).
    pub ssd: SourceReport,
    /// Its first stage: the same boxes with the SSDLite's scores, before the verifier.
    pub ssd_first_stage: SourceReport,
    /// The detector's network alone: the same boxes without the cap-width prior.
    pub ssd_network: SourceReport,
}

/// One source's detections over the frames it ran on.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SourceDetections {
    /// Image ids (frame indices, as in the dataset's COCO files) of the frames it ran on, in
    /// order.
    pub image_ids: Vec<u64>,
    /// What it reported on them (down to [`AP_SCORE_FLOOR`] for the detector), each with
    /// its frame's image id.
    pub detections: Vec<(u64, Detection)>,
}

impl SourceDetections {
    fn of(ran: &[Ran]) -> Self {
        Self {
            image_ids: ran.iter().map(|r| r.image_id).collect(),
            detections: ran
                .iter()
                .flat_map(|r| r.result.detections.iter().map(|d| (r.image_id, *d)))
                .collect(),
        }
    }
}

/// Every source's detections, named as in [`Report`].
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Detections {
    /// IR thresholding, on the IR frames.
    pub ir: SourceDetections,
    /// Hue/CLAHE thresholding, on the RGB frames.
    pub hue: SourceDetections,
    /// The detector as deployed.
    pub ssd: SourceDetections,
    /// Its first stage.
    pub ssd_first_stage: SourceDetections,
    /// Its network alone.
    pub ssd_network: SourceDetections,
}

impl Detections {
    /// The sources with their report names.
    pub fn sources(&self) -> [(&'static str, &SourceDetections); 5] {
        [
            ("ir", &self.ir),
            ("hue", &self.hue),
            ("ssd", &self.ssd),
            ("ssd_first_stage", &self.ssd_first_stage),
            ("ssd_network", &self.ssd_network),
        ]
    }
}

/// One frame of a dataset with its pixels.
struct Loaded {
    record: FrameRecord,
    pixels: Vec<u8>,
    channels: usize,
    truth: Truth,
}

/// What each source produced for one frame.
struct Ran {
    image_id: u64,
    conditions: Vec<&'static str>,
    result: FrameResult,
    ms: f64,
    cpu_ms: Option<f64>,
}

fn conditions(record: &FrameRecord, truth: &Truth) -> Vec<&'static str> {
    let sensor = match record.sensor {
        Sensor::Rgb => "rgb",
        Sensor::Ir => "ir",
    };
    let glare = if record.params.facing_sun || truth.glare {
        "glare"
    } else {
        "no_glare"
    };
    let waves = match record.params.hs_m {
        h if h < 0.05 => "calm",
        h if h < 0.25 => "moderate",
        _ => "rough",
    };
    let distance = match truth.nearest_m {
        None => "empty",
        Some(d) if d < 1.0 => "near_0_1m",
        Some(d) if d < 2.0 => "mid_1_2m",
        Some(_) => "far_2m_plus",
    };
    vec![sensor, glare, waves, distance]
}

fn dataset_error(path: &Path, message: impl ToString) -> VisionError {
    VisionError::Dataset {
        path: path.to_path_buf(),
        message: message.to_string(),
    }
}

/// The complete frames of a dataset directory (those with a `records/NNNNNN.json`), in order.
fn records(dataset: &Path) -> Result<Vec<(PathBuf, FrameRecord)>, VisionError> {
    let dir = dataset.join("records");
    let mut paths: Vec<PathBuf> = std::fs::read_dir(&dir)
        .map_err(|e| dataset_error(&dir, format!("{e}; is it a `lagoon dataset` directory?")))?
        .flatten()
        .map(|e| e.path())
        .filter(|p| p.extension().is_some_and(|x| x == "json"))
        .collect();
    paths.sort();
    paths
        .into_iter()
        .map(|p| {
            let text = std::fs::read_to_string(&p).map_err(|e| dataset_error(&p, e))?;
            let record = serde_json::from_str(&text).map_err(|e| dataset_error(&p, e))?;
            Ok((p, record))
        })
        .collect()
}

fn load(dataset: &Path, record: FrameRecord) -> Result<Loaded, VisionError> {
    let path = dataset.join(&record.image);
    let image = read_png(&path).map_err(|e| dataset_error(&path, e))?;
    let (pixels, channels) = match record.sensor {
        Sensor::Rgb => (image.to_rgb8().into_raw(), 3),
        Sensor::Ir => (image.to_luma8().into_raw(), 1),
    };
    let truth = Truth::of(&record.labels.caps);
    Ok(Loaded {
        record,
        pixels,
        channels,
        truth,
    })
}

/// `f`'s result, its wall time and its on-core time (ms).
fn timed<T>(
    f: impl FnOnce() -> Result<T, VisionError>,
) -> Result<(T, f64, Option<f64>), VisionError> {
    let cpu = thread_cpu_s();
    let start = Instant::now();
    let out = f()?;
    let ms = start.elapsed().as_secs_f64() * 1e3;
    let cpu = cpu.zip(thread_cpu_s()).map(|(a, b)| (b - a) * 1e3);
    Ok((out, ms, cpu))
}

/// Lowest detector score ranked for AP (the training script's held-out AP uses the same).
pub const AP_SCORE_FLOOR: f32 = 0.05;

/// Scores of a source whose operating score threshold is `operating`.
fn report(ran: &[Ran], operating: f32) -> SourceReport {
    let mut by_condition: BTreeMap<String, Vec<&FrameResult>> = BTreeMap::new();
    for r in ran {
        for c in &r.conditions {
            by_condition
                .entry((*c).to_string())
                .or_default()
                .push(&r.result);
        }
    }
    SourceReport {
        overall: score(ran.iter().map(|r| &r.result), operating),
        latency_ms: Latency::of(ran),
        by_condition: by_condition
            .into_iter()
            .map(|(k, v)| (k, score(v, operating)))
            .collect(),
    }
}

/// Runs IR, hue and the detector over every complete frame of `dataset` (at most `limit`).
/// OpenCV is set to one thread; load the detector with one thread for one-core timings.
pub fn evaluate(
    dataset: &Path,
    detector: &mut Detector,
    limit: Option<usize>,
) -> Result<Report, VisionError> {
    Ok(evaluate_with_detections(dataset, detector, limit)?.0)
}

/// [`evaluate`], also returning what every source reported on every frame.
pub fn evaluate_with_detections(
    dataset: &Path,
    detector: &mut Detector,
    limit: Option<usize>,
) -> Result<(Report, Detections), VisionError> {
    opencv::core::set_num_threads(1)?;
    let mut hue = HueThresholder::new(HueParams::default())?;
    let ir = IrThresholder::default();
    let (mut ir_ran, mut hue_ran) = (Vec::new(), Vec::new());
    let (mut ssd_ran, mut first_ran, mut network_ran) = (Vec::new(), Vec::new(), Vec::new());
    let all = records(dataset)?;
    let take = limit.unwrap_or(all.len()).min(all.len());
    for (_, record) in all.into_iter().take(take) {
        let frame = load(dataset, record)?;
        let conds = conditions(&frame.record, &frame.truth);
        let ran = |detections: Vec<Detection>, ms: f64, cpu_ms: Option<f64>| Ran {
            image_id: frame.record.index,
            conditions: conds.clone(),
            result: FrameResult {
                detections,
                truth: frame.truth.clone(),
            },
            ms,
            cpu_ms,
        };
        let (found, ms, cpu) = match frame.record.sensor {
            Sensor::Rgb => timed(|| hue.detect(&frame.pixels))?,
            Sensor::Ir => timed(|| ir.detect(&frame.pixels))?,
        };
        let thresholded = ran(found.into_iter().collect(), ms, cpu);
        match frame.record.sensor {
            Sensor::Rgb => hue_ran.push(thresholded),
            Sensor::Ir => ir_ran.push(thresholded),
        }
        let sensor = Some(frame.record.sensor);
        let ((found, first, candidates), ms, cpu) = timed(|| {
            let candidates = detector.candidates(&frame.pixels, frame.channels, AP_SCORE_FLOOR)?;
            let first = detector.select(candidates.clone(), sensor);
            let found = detector.verify(&frame.pixels, frame.channels, first.clone())?;
            Ok((found, first, candidates))
        })?;
        ssd_ran.push(ran(found, ms, cpu));
        first_ran.push(ran(first, ms, cpu));
        network_ran.push(ran(detector.select(candidates, None), ms, cpu));
    }
    let report = Report {
        dataset: dataset.to_path_buf(),
        frames: take,
        ir: report(&ir_ran, 0.0),
        hue: report(&hue_ran, 0.0),
        ssd: report(&ssd_ran, detector.score_threshold()),
        ssd_first_stage: report(&first_ran, detector.config().score_threshold),
        ssd_network: report(&network_ran, detector.config().score_threshold),
    };
    let detections = Detections {
        ir: SourceDetections::of(&ir_ran),
        hue: SourceDetections::of(&hue_ran),
        ssd: SourceDetections::of(&ssd_ran),
        ssd_first_stage: SourceDetections::of(&first_ran),
        ssd_network: SourceDetections::of(&network_ran),
    };
    Ok((report, detections))
}
