//! `lagoon eval-vision`: scores the IR, hue and detector sources on a `lagoon dataset`
//! directory and, with `--approaches N`, the fusion tracker on N rendered docking-like
//! approaches; with `--json` the last line printed is the report as JSON; with
//! `--detections-out DIR` every source's detections are written as COCO results.

use std::path::{Path, PathBuf};

use anyhow::Context;
use clap::Args;
use lagoon::output::{prepare_dir, write_atomic};
use lagoon_camera::home::Home;
use lagoon_camera::render::dataset::coco::EVALUATION_FILE;
use lagoon_camera::render::{KinectModel, Renderer};
use lagoon_camera::vision::detector::Detector;
use lagoon_camera::vision::eval::coco::results_json;
use lagoon_camera::vision::eval::sequence::{ApproachParams, SequenceReport, score_approach};
use lagoon_camera::vision::eval::{self, Detections, SourceReport};
use lagoon_camera::vision::runtime::find_library;
use lagoon_camera::vision::{HueParams, HueThresholder};

#[derive(Args)]
pub struct EvalVisionArgs {
    /// Dataset directory written by `lagoon dataset` (use a seed never used for training).
    #[arg(long)]
    dataset: PathBuf,
    /// Detector model (.onnx with its .json config beside it).
    #[arg(long)]
    model: Option<PathBuf>,
    /// ONNX Runtime shared library (default: ORT_DYLIB_PATH, then the repository's .venv).
    #[arg(long)]
    onnxruntime: Option<PathBuf>,
    /// Score at most this many frames.
    #[arg(long)]
    limit: Option<usize>,
    /// Also render this many docking-like approaches (seeds 1..=N) and score the fusion
    /// tracker against hue and the detector on them (JSON key `fused`).
    #[arg(long, default_value_t = 0)]
    approaches: u64,
    /// Print the report as one JSON object on the last line.
    #[arg(long)]
    json: bool,
    /// Write each source's detections (the detector's down to score 0.05, all that its
    /// mAP50 ranks) to DIR/<source>.json as COCO results (image_id = frame index,
    /// category_id 1, bbox [x, y, width, height] in raw-frame pixels, score), and
    /// DIR/sources.json: the ground truth file and the frames each source ran on.
    /// pycocotools' AP50 of a source against the dataset's coco/evaluation.json on those
    /// images is its mAP50 here within 0.01 (101-point against all-point interpolation).
    #[arg(long, value_name = "DIR")]
    detections_out: Option<PathBuf>,
}

pub fn run(args: &EvalVisionArgs) -> anyhow::Result<()> {
    anyhow::ensure!(
        args.limit != Some(0),
        "--limit: expected at least 1 frame to score"
    );
    let home = Home::locate()?;
    let library = find_library(args.onnxruntime.as_deref(), &home.dir)?;
    let model = args
        .model
        .clone()
        .unwrap_or_else(|| Detector::default_model(&home.dir));
    let mut detector = Detector::load(&model, &library, 1)?;
    if let Some(dir) = &args.detections_out {
        prepare_dir(dir)?;
    }
    let (report, detections) =
        eval::evaluate_with_detections(&args.dataset, &mut detector, args.limit)
            .with_context(|| format!("cannot evaluate on {}", args.dataset.display()))?;
    if let Some(dir) = &args.detections_out {
        write_detections(dir, &args.dataset, &detections)?;
    }
    println!(
        "{} frames of {}; one thread per source",
        report.frames,
        report.dataset.display()
    );
    println!(
        "{:<15} {:>6} {:>6} {:>9} {:>7} {:>7} {:>8} {:>6} {:>6} {:>6} {:>6} {:>9} {:>9}",
        "src",
        "frames",
        "caps",
        "precision",
        "recall",
        "mAP50",
        "frameacc",
        "empty",
        "fp",
        "miss",
        "hit",
        "ms/frame",
        "cpu ms"
    );
    for (name, s) in [
        ("ir", &report.ir),
        ("hue", &report.hue),
        ("ssd", &report.ssd),
        ("ssd_first_stage", &report.ssd_first_stage),
        ("ssd_network", &report.ssd_network),
    ] {
        print_row(name, s);
    }
    let mut fused: Vec<SequenceReport> = Vec::new();
    if args.approaches > 0 {
        let mut renderer = Renderer::new(KinectModel::default())?;
        let mut hue = HueThresholder::new(HueParams::default())?;
        println!("approach  joint  rms_hue  rms_ssd  rms_fused");
        for seed in 1..=args.approaches {
            let params = ApproachParams {
                seed,
                ..ApproachParams::default()
            };
            let r = score_approach(&mut renderer, &mut hue, &mut detector, &params)?;
            println!(
                "{seed:>8} {:>6} {:>8.4} {:>8.4} {:>10.4}",
                r.joint_frames, r.rms_hue, r.rms_detector, r.rms_fused
            );
            fused.push(r);
        }
        let all = SequenceReport::pooled(&fused);
        println!(
            "{:>8} {:>6} {:>8.4} {:>8.4} {:>10.4}",
            "all", all.joint_frames, all.rms_hue, all.rms_detector, all.rms_fused
        );
    }
    if args.json {
        let mut json = serde_json::to_value(&report)?;
        if !fused.is_empty() {
            json["fused"] = serde_json::to_value(&fused)?;
            json["fused_pooled"] = serde_json::to_value(SequenceReport::pooled(&fused))?;
        }
        println!("{json}");
    }
    Ok(())
}

/// Writes `DIR/<source>.json` (COCO results) and `DIR/sources.json` (the ground truth file's
/// absolute path and, per source, the image ids it ran on).
fn write_detections(dir: &Path, dataset: &Path, detections: &Detections) -> anyhow::Result<()> {
    let truth = std::fs::canonicalize(dataset)
        .with_context(|| format!("cannot find {}", dataset.display()))?
        .join(EVALUATION_FILE);
    let mut image_ids = serde_json::Map::new();
    for (name, source) in detections.sources() {
        let path = dir.join(format!("{name}.json"));
        write_atomic(&path, &results_json(source)?)
            .with_context(|| format!("cannot write {}", path.display()))?;
        image_ids.insert(name.into(), serde_json::to_value(&source.image_ids)?);
    }
    let index = serde_json::json!({
        "ground_truth": truth,
        "image_ids": image_ids,
    });
    let path = dir.join("sources.json");
    write_atomic(&path, &serde_json::to_vec(&index)?)
        .with_context(|| format!("cannot write {}", path.display()))?;
    println!(
        "detections as COCO results in {} (ground truth {})",
        dir.display(),
        truth.display()
    );
    Ok(())
}

fn print_row(name: &str, s: &SourceReport) {
    let o = &s.overall;
    println!(
        "{name:<15} {:>6} {:>6} {:>9.3} {:>7.3} {:>7.3} {:>8.3} {:>6} {:>6} {:>6} {:>6} {:>9.2} {:>9}",
        o.frames,
        o.caps,
        o.precision,
        o.recall,
        o.map50,
        o.frame_accuracy,
        o.correct_empty,
        o.false_positive,
        o.missed,
        o.correct_detection,
        s.latency_ms.mean,
        s.latency_ms
            .cpu_mean
            .map_or_else(|| "n/a".to_string(), |c| format!("{c:.2}"))
    );
}
