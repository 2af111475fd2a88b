//! Camera commands: `lagoon dataset` and `lagoon bench render`.

use std::io::{IsTerminal, Write};
use std::path::PathBuf;
use std::sync::atomic::AtomicBool;
use std::time::Instant;

use anyhow::{Context, bail};
use clap::{Args, Subcommand};
use lagoon_camera::render::dataset::{self, DatasetConfig, Progress, Shard};
use lagoon_camera::render::scenes::FixedScene;
use lagoon_camera::render::{KinectModel, Renderer, Sensor};

#[derive(Subcommand)]
pub enum CameraCommand {
    /// Renders a labelled synthetic Kinect dataset: PNG frames with Pascal VOC, YOLO and
    /// COCO labels, a train/val/test split and a manifest.
    Dataset(DatasetArgs),
}

#[derive(Args)]
pub struct DatasetArgs {
    /// Scenario file to randomise around (not supported yet: the embedded docking scene is used).
    #[arg(long)]
    scenario: Option<PathBuf>,
    /// Number of frames of the whole dataset.
    #[arg(long)]
    frames: u64,
    /// Master seed.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Output directory (created if missing; a rerun resumes).
    #[arg(long)]
    out: PathBuf,
    /// Render only shard i of N (frames with index mod N = i), e.g. 0/4.
    #[arg(long, default_value = "0/1")]
    shard: String,
}

pub fn run(command: CameraCommand) -> anyhow::Result<()> {
    match command {
        CameraCommand::Dataset(args) => run_dataset(&args),
    }
}

fn run_dataset(args: &DatasetArgs) -> anyhow::Result<()> {
    if let Some(path) = &args.scenario {
        bail!(
            "--scenario {}: scenario-driven datasets are not supported yet; omit --scenario to use the embedded randomised docking scene",
            path.display()
        );
    }
    let config = DatasetConfig {
        frames: args.frames,
        seed: args.seed,
        out: args.out.clone(),
        shard: Shard::parse(&args.shard)?,
    };
    dataset::prepare(&config)?;
    let cancel = dataset::cancel_on_ctrl_c()?;
    let mut renderer = Renderer::new(KinectModel::default())?;
    let show = std::io::stderr().is_terminal();
    let start = Instant::now();
    let mut last_draw = 0.0;
    let mut bar = |p: Progress| {
        let t = start.elapsed().as_secs_f64();
        if show && (t - last_draw > 0.2 || p.done == p.total) {
            last_draw = t;
            let width = 30;
            let filled = (p.done * width / p.total.max(1)) as usize;
            let rate = p.done as f64 / t.max(1e-9);
            eprint!(
                "\r[{}{}] {}/{} frames, {rate:.1} frames/s   ",
                "#".repeat(filled),
                "-".repeat(width as usize - filled),
                p.done,
                p.total
            );
            let _ = std::io::stderr().flush();
        }
    };
    let summary = dataset::generate(&config, &mut renderer, &cancel, &mut bar);
    if show {
        eprintln!();
    }
    let summary = summary?;
    println!(
        "dataset: {} frames written, {} already complete, shard {}/{} of {} frames in {}{}",
        summary.written,
        summary.skipped,
        config.shard.index,
        config.shard.count,
        config.frames,
        args.out.display(),
        if summary.finalised {
            "; manifest, COCO and splits written"
        } else {
            "; other shards still missing"
        }
    );
    Ok(())
}

/// CPU time of this process, all threads (the CPU rasteriser's included), in seconds;
/// `None` where `/proc/self/stat` is unavailable.
fn process_cpu_s() -> Option<f64> {
    let stat = std::fs::read_to_string("/proc/self/stat").ok()?;
    let fields: Vec<&str> = stat.rsplit(')').next()?.split_whitespace().collect();
    let ticks: f64 = fields.get(11)?.parse::<f64>().ok()? + fields.get(12)?.parse::<f64>().ok()?;
    Some(ticks / 100.0)
}

/// Frames per second and CPU milliseconds per frame of `frames` calls of `work`.
fn measure(
    frames: u64,
    mut work: impl FnMut(u64) -> anyhow::Result<()>,
) -> anyhow::Result<(f64, Option<f64>)> {
    let (cpu0, t) = (process_cpu_s(), Instant::now());
    for i in 0..frames {
        work(i)?;
    }
    let wall = t.elapsed().as_secs_f64();
    let cpu_ms = process_cpu_s()
        .zip(cpu0)
        .map(|(b, a)| (b - a) * 1000.0 / frames as f64);
    Ok((frames as f64 / wall, cpu_ms))
}

/// `lagoon bench render`: prints the renderer figures; with `json` the last line is JSON.
pub fn bench(json: bool) -> anyhow::Result<()> {
    let mut renderer = Renderer::new(KinectModel::default())?;
    let scene = FixedScene::Glare.snapshot();
    let frames = 60u64;
    let mut fps = |sensor: Sensor| -> anyhow::Result<(f64, Option<f64>)> {
        for seed in 0..3 {
            renderer.render(&scene, sensor, seed, false)?;
        }
        measure(frames, |seed| {
            renderer
                .render(&scene, sensor, seed, false)
                .map(drop)
                .map_err(Into::into)
        })
    };
    let (rgb_fps, rgb_cpu_ms) = fps(Sensor::Rgb)?;
    let (ir_fps, ir_cpu_ms) = fps(Sensor::Ir)?;
    // Warm-up: the CPU rasteriser compiles the id pipelines' shaders on first use.
    let warm_dir = std::env::temp_dir().join(format!("lagoon-bench-warm-{}", std::process::id()));
    let warm = DatasetConfig {
        frames: 3,
        seed: 2,
        out: warm_dir.clone(),
        shard: Shard::ALL,
    };
    dataset::generate(&warm, &mut renderer, &AtomicBool::new(false), &mut |_| {})?;
    std::fs::remove_dir_all(&warm_dir)
        .with_context(|| format!("removing {}", warm_dir.display()))?;
    let dir = std::env::temp_dir().join(format!("lagoon-bench-dataset-{}", std::process::id()));
    let dataset_frames = 60u64;
    let config = DatasetConfig {
        frames: dataset_frames,
        seed: 1,
        out: dir.clone(),
        shard: Shard::ALL,
    };
    let (cpu0, t) = (process_cpu_s(), Instant::now());
    let summary = dataset::generate(&config, &mut renderer, &AtomicBool::new(false), &mut |_| {});
    let dataset_fps = dataset_frames as f64 / t.elapsed().as_secs_f64();
    let dataset_cpu_ms = process_cpu_s()
        .zip(cpu0)
        .map(|(b, a)| (b - a) * 1000.0 / dataset_frames as f64);
    std::fs::remove_dir_all(&dir).with_context(|| format!("removing {}", dir.display()))?;
    summary?;
    let adapter = renderer.adapter_label();
    let ms = |v: Option<f64>| v.map_or("n/a".to_string(), |v| format!("{v:.1} ms CPU/frame"));
    println!("adapter: {adapter}");
    println!(
        "rgb: {rgb_fps:.1} frames/s, {} (640x480 glare scene with waves, rendered and read back)",
        ms(rgb_cpu_ms)
    );
    println!("ir: {ir_fps:.1} frames/s, {}", ms(ir_cpu_ms));
    println!(
        "dataset: {dataset_fps:.1} labelled frames/s written, {} (PNG + VOC + YOLO + record; COCO, splits and manifest at the end)",
        ms(dataset_cpu_ms)
    );
    if json {
        println!(
            "{}",
            serde_json::json!({
                "adapter": adapter,
                "width": 640, "height": 480,
                "rgb_fps": rgb_fps, "ir_fps": ir_fps, "dataset_fps": dataset_fps,
                "rgb_cpu_ms_per_frame": rgb_cpu_ms, "ir_cpu_ms_per_frame": ir_cpu_ms,
                "dataset_cpu_ms_per_frame": dataset_cpu_ms,
                "frames": frames, "dataset_frames": dataset_frames,
            })
        );
    }
    Ok(())
}
