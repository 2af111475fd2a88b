//! `lagoon calibrate-vision`: fits the docking vision's measurement model
//! (`lagoon_camera::vision::measurement`) from the real renderer and the real vision on
//! rendered docking-like approaches, and writes it as JSON (atomically).

use std::io::IsTerminal;
use std::path::PathBuf;
use std::time::Instant;

use anyhow::Context;
use clap::Args;
use lagoon::closed_loop::load_detector;
use lagoon::output::write_atomic;
use lagoon_camera::render::{KinectModel, Renderer};
use lagoon_camera::vision::measurement::CALIBRATION;
use lagoon_camera::vision::measurement::fit::{CalibrationPlan, calibrate};

#[derive(Args)]
pub struct CalibrateVisionArgs {
    /// The calibration file to write.
    #[arg(long, default_value = CALIBRATION)]
    out: PathBuf,
    /// Frames to render in all (whole approaches of 30 frames, cycling through the 15
    /// conditions).
    #[arg(long, default_value_t = CalibrationPlan::default().frames)]
    frames: usize,
    /// Seed of the approaches and the sensor noise.
    #[arg(long, default_value_t = 1)]
    seed: u64,
}

pub fn run(args: &CalibrateVisionArgs) -> anyhow::Result<()> {
    let command = format!(
        "lagoon calibrate-vision --out {} --frames {} --seed {}",
        args.out.display(),
        args.frames,
        args.seed
    );
    let plan = CalibrationPlan {
        frames: args.frames,
        seed: args.seed,
        command,
        ..CalibrationPlan::default()
    };
    let mut renderer = Renderer::new(KinectModel::default()).context("starting the renderer")?;
    let mut detector = load_detector().context("loading the detector")?;
    let start = Instant::now();
    let terminal = std::io::stderr().is_terminal();
    let mut progress = |done: usize, total: usize| {
        if done.is_multiple_of(100) || done == total || (terminal && done.is_multiple_of(10)) {
            let s = start.elapsed().as_secs_f64();
            eprintln!("calibrate-vision: {done}/{total} frames, {s:.0} s");
        }
    };
    let model = calibrate(&mut renderer, &mut detector, &plan, &mut progress)
        .context("fitting the measurement model")?;
    model
        .validate()
        .map_err(|e| anyhow::anyhow!("fitted model: field {e}"))?;
    if let Some(dir) = args.out.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    }
    let mut json = serde_json::to_string_pretty(&model)?;
    json.push('\n');
    write_atomic(&args.out, json.as_bytes())
        .with_context(|| format!("writing {}", args.out.display()))?;
    println!(
        "wrote {} ({} frames in {:.0} s)",
        args.out.display(),
        model.frames_rendered,
        start.elapsed().as_secs_f64()
    );
    Ok(())
}
