//! Camera commands: `lagoon dataset` and `lagoon bench render`.

use std::io::{IsTerminal, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;
use std::time::Instant;

use anyhow::{Context, anyhow};
use clap::{Args, Subcommand};
use lagoon::merge::{MergeManifest, MergedShard};
use lagoon::scenario::Scenario;
use lagoon_camera::render::dataset::scene::SceneBase;
use lagoon_camera::render::dataset::{self, DatasetConfig, Progress, Shard};
use lagoon_camera::render::pool::DEFAULT_RENDERERS;
use lagoon_camera::render::scenes::FixedScene;
use lagoon_camera::render::{KinectModel, RenderJob, RenderPool, Sensor, WorldSnapshot};
use lagoon_vessels::cpu_time::process_cpu_s;

#[derive(Subcommand)]
pub enum CameraCommand {
    /// Renders a labelled synthetic Kinect dataset: PNG frames with Pascal VOC, YOLO and
    /// COCO labels, a train/val/test split and a manifest.
    Dataset(DatasetArgs),
}

#[derive(Args)]
pub struct DatasetArgs {
    /// Scenario file whose world the frames are randomised around. Kept from it: the sea
    /// state (waves spec), the sun, the flat seabed's depth (5 m for bathymetry files), the
    /// first aPad's position and heading (it carries the camera), the aMussels' positions
    /// (all floating at their waterline) and the objects as floating distractors (boxes with
    /// half-extents up to 1 m: debris, larger: pontoons, cylinders: buoys; scaled to their
    /// size). Current and wind are not drawn. Still
    /// randomised per frame: wave phases and time, the dock looked over and pan jitter, the
    /// aPad's roll, pitch and motion, RGB or IR, clouds, turbidity, water colour, glare,
    /// droplets, splash, vignetting, exposure, and each aMussel's sink and tilt. Without it:
    /// the embedded randomised docking scene.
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
    /// Render only shard i of N (frames with index mod N = i), e.g. 0/4; shards share one
    /// --out, or run into their own and are joined by `lagoon merge dataset`.
    #[arg(long, default_value = "0/1")]
    shard: String,
    /// Renderers working at once, each with its own device (the output does not depend on
    /// it; two keep a 2-core CPU machine busy).
    #[arg(long, default_value_t = DEFAULT_RENDERERS)]
    renderers: usize,
}

pub fn run(command: CameraCommand) -> anyhow::Result<()> {
    match command {
        CameraCommand::Dataset(args) => run_dataset(&args),
    }
}

/// The world of the scenario at `path` as the base of a randomised dataset (see
/// [`DatasetArgs::scenario`] for what is kept).
fn scene_base(path: &Path) -> anyhow::Result<SceneBase> {
    let scenario = Scenario::load(path)?;
    scenario.check_renderable(&path.display().to_string())?;
    Ok(lagoon::scene_base::scene_base(
        &scenario,
        &path.display().to_string(),
    )?)
}

/// Most renderers a dataset may run at once.
const MAX_RENDERERS: usize = 16;

fn run_dataset(args: &DatasetArgs) -> anyhow::Result<()> {
    if !(1..=MAX_RENDERERS).contains(&args.renderers) {
        return Err(anyhow!(
            "--renderers: expected 1 to {MAX_RENDERERS} (each is a device with its own \
             memory; two keep a 2-core machine busy), got {}",
            args.renderers
        ));
    }
    let base = args.scenario.as_deref().map(scene_base).transpose()?;
    let config = DatasetConfig {
        frames: args.frames,
        seed: args.seed,
        out: args.out.clone(),
        shard: Shard::parse(&args.shard)?,
    };
    dataset::prepare_from(&config, base.as_ref())?;
    let cancel = super::interrupt::flag()?;
    let mut pool = RenderPool::new(KinectModel::default(), args.renderers)?;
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
    let summary = dataset::generate_from(&config, base.as_ref(), &mut pool, &cancel, &mut bar);
    if show {
        eprintln!();
    }
    let summary = summary?;
    if cancel.load(std::sync::atomic::Ordering::SeqCst) && !summary.finalised {
        return Err(super::exit::interrupted(format!(
            "{} frames written; run the same command to resume",
            summary.written + summary.skipped
        )));
    }
    println!(
        "dataset: {} frames written{}, {} already complete, shard {}/{} of {} frames in {}{}",
        summary.written,
        if summary.restored > 0 {
            format!(
                " ({} of them again: a file was missing or had changed)",
                summary.restored
            )
        } else {
            String::new()
        },
        summary.skipped,
        config.shard.index,
        config.shard.count,
        config.frames,
        args.out.display(),
        if summary.finalised {
            "; manifest, COCO, data.yaml and splits written"
        } else {
            "; other shards still missing"
        }
    );
    Ok(())
}

/// `lagoon merge dataset`: the shards' directories `dirs` joined into `out`.
pub fn merge(dirs: &[PathBuf], out: &Path, json: bool) -> anyhow::Result<()> {
    let (id, merged) = dataset::merge::merge(dirs, out, &KinectModel::default())?;
    let shards = merged
        .into_iter()
        .map(|m| MergedShard {
            dir: m.dir,
            shard: None,
            items: m.frames,
        })
        .collect();
    let job = serde_json::to_value(&id)?;
    MergeManifest::new("dataset", job, shards).write(out)?;
    println!(
        "merged {} directories: {} frames of seed {} into {}",
        dirs.len(),
        id.frames,
        id.seed,
        out.display()
    );
    if json {
        println!(
            "{}",
            serde_json::json!({"frames": id.frames, "seed": id.seed, "shards": dirs.len()})
        );
    }
    Ok(())
}

/// Frames per second and CPU milliseconds per frame of `work`, which makes `frames` frames.
fn measure(
    frames: u64,
    work: impl FnOnce() -> anyhow::Result<()>,
) -> anyhow::Result<(f64, Option<f64>)> {
    let (cpu0, t) = (process_cpu_s(), Instant::now());
    work()?;
    let wall = t.elapsed().as_secs_f64();
    let cpu_ms = process_cpu_s()
        .zip(cpu0)
        .map(|(b, a)| (b - a) * 1000.0 / frames as f64);
    Ok((frames as f64 / wall, cpu_ms))
}

/// Frames of each timed stream of `lagoon bench render`.
const BENCH_FRAMES: u64 = 150;

/// Frames per second and CPU ms per frame of `pool` streaming `frames` frames of `scene`
/// (after a warm-up frame per renderer).
fn stream_rate(
    pool: &mut RenderPool,
    scene: &WorldSnapshot,
    sensor: Sensor,
    frames: u64,
) -> anyhow::Result<(f64, Option<f64>)> {
    let jobs = |n: u64| {
        (0..n).map(move |seed| {
            let job = RenderJob {
                snapshot: scene.clone(),
                sensor,
                noise_seed: seed,
                ground_truth: false,
            };
            ((), job)
        })
    };
    pool.render_all(jobs(pool.renderers() as u64), |_, _, _| Ok(()))?;
    measure(frames, || {
        pool.render_all(jobs(frames), |_, _, _| Ok(()))
            .map_err(Into::into)
    })
}

/// `lagoon bench render`: prints the renderer figures; with `json` the last line is JSON.
pub fn bench(json: bool) -> anyhow::Result<()> {
    let scene = FixedScene::Glare.snapshot();
    let mut pool = RenderPool::new(KinectModel::default(), DEFAULT_RENDERERS)?;
    let (rgb_fps, rgb_cpu_ms) = stream_rate(&mut pool, &scene, Sensor::Rgb, BENCH_FRAMES)?;
    let (ir_fps, ir_cpu_ms) = stream_rate(&mut pool, &scene, Sensor::Ir, BENCH_FRAMES)?;
    // Warm-up: the CPU rasteriser compiles the id pipelines' shaders on first use.
    let warm_dir = std::env::temp_dir().join(format!("lagoon-bench-warm-{}", std::process::id()));
    let warm = DatasetConfig {
        frames: 2 * pool.renderers() as u64,
        seed: 2,
        out: warm_dir.clone(),
        shard: Shard::ALL,
    };
    dataset::generate(&warm, &mut pool, &AtomicBool::new(false), &mut |_| {})?;
    std::fs::remove_dir_all(&warm_dir)
        .with_context(|| format!("removing {}", warm_dir.display()))?;
    let dir = std::env::temp_dir().join(format!("lagoon-bench-dataset-{}", std::process::id()));
    let dataset_frames = 100u64;
    let config = DatasetConfig {
        frames: dataset_frames,
        seed: 1,
        out: dir.clone(),
        shard: Shard::ALL,
    };
    let timed = measure(dataset_frames, || {
        dataset::generate(&config, &mut pool, &AtomicBool::new(false), &mut |_| {})
            .map(drop)
            .map_err(Into::into)
    });
    std::fs::remove_dir_all(&dir).with_context(|| format!("removing {}", dir.display()))?;
    let (dataset_fps, dataset_cpu_ms) = timed?;
    let renderers = pool.renderers();
    drop(pool);
    // One renderer: the rate of a single stream, as the closed loop renders.
    let mut one = RenderPool::new(KinectModel::default(), 1)?;
    let (rgb_fps_one, rgb_cpu_ms_one) = stream_rate(&mut one, &scene, Sensor::Rgb, BENCH_FRAMES)?;
    let adapter = one.adapter_label();
    let ms = |v: Option<f64>| v.map_or("n/a".to_string(), |v| format!("{v:.1} ms CPU/frame"));
    println!("adapter: {adapter}; {renderers} renderers at once, {BENCH_FRAMES} frames a stream");
    println!(
        "rgb: {rgb_fps:.1} frames/s, {} (640x480 glare scene with waves, rendered and read back)",
        ms(rgb_cpu_ms)
    );
    println!("ir: {ir_fps:.1} frames/s, {}", ms(ir_cpu_ms));
    println!(
        "rgb, one renderer: {rgb_fps_one:.1} frames/s, {}",
        ms(rgb_cpu_ms_one)
    );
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
                "renderers": renderers,
                "rgb_fps": rgb_fps, "ir_fps": ir_fps, "dataset_fps": dataset_fps,
                "rgb_fps_one_renderer": rgb_fps_one,
                "rgb_cpu_ms_per_frame": rgb_cpu_ms, "ir_cpu_ms_per_frame": ir_cpu_ms,
                "dataset_cpu_ms_per_frame": dataset_cpu_ms,
                "rgb_cpu_ms_per_frame_one_renderer": rgb_cpu_ms_one,
                "frames": BENCH_FRAMES, "dataset_frames": dataset_frames,
            })
        );
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    use lagoon_camera::render::dataset::manifest::Manifest;

    fn scenario_path(name: &str) -> PathBuf {
        PathBuf::from(env!("CARGO_MANIFEST_DIR"))
            .join("assets/scenarios")
            .join(name)
    }

    #[test]
    fn a_scenario_dataset_keeps_its_sea_state_and_sun() {
        let path = scenario_path("dock-rough.ron");
        let scenario = Scenario::load(&path).expect("scenario");
        let base = scene_base(&path).expect("base");
        let out = std::env::temp_dir().join(format!("lagoon-cli-dataset-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&out);
        let config = DatasetConfig {
            frames: 3,
            seed: 4,
            out: out.clone(),
            shard: Shard::ALL,
        };
        let mut pool = RenderPool::new(KinectModel::default(), 1).expect("renderer");
        dataset::generate_from(
            &config,
            Some(&base),
            &mut pool,
            &AtomicBool::new(false),
            &mut |_| {},
        )
        .expect("dataset");
        let manifest = Manifest::load(&out).expect("manifest");
        assert!(manifest.scene.contains("dock-rough"), "{}", manifest.scene);
        let lagoon_engine::waves::WaveSpec::Irregular {
            hs_m,
            tp_s,
            direction_deg,
            ..
        } = scenario.world.waves
        else {
            panic!("dock-rough has an irregular sea");
        };
        for r in &manifest.records {
            assert_eq!(
                (r.params.hs_m, r.params.tp_s, r.params.wave_direction_deg),
                (hs_m, tp_s, direction_deg)
            );
            assert_eq!(r.params.sun, scenario.world.sun);
            assert_eq!(r.params.mussels, scenario.amussels.len());
        }
        // The directory now belongs to this scene: the embedded scene is refused there.
        assert!(dataset::prepare(&config).is_err());
        std::fs::remove_dir_all(&out).expect("cleanup");
    }

    #[test]
    fn a_bad_scenario_fails_before_any_work() {
        let out = std::env::temp_dir().join(format!("lagoon-cli-bad-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&out);
        let missing = scenario_path("no-such-scenario.ron");
        let args = |scenario: Option<PathBuf>, renderers| DatasetArgs {
            scenario,
            frames: 2,
            seed: 0,
            out: out.clone(),
            shard: "0/1".into(),
            renderers,
        };
        let error = run_dataset(&args(None, 0))
            .expect_err("no renderer")
            .to_string();
        assert!(error.contains("--renderers"), "{error}");
        let args = args(Some(missing.clone()), 1);
        let error = run_dataset(&args)
            .expect_err("missing scenario")
            .to_string();
        assert!(error.contains("no-such-scenario.ron"), "{error}");
        assert!(
            !out.exists(),
            "nothing may be written before the scenario loads"
        );

        let broken =
            std::env::temp_dir().join(format!("lagoon-cli-broken-{}.ron", std::process::id()));
        std::fs::write(&broken, "Scenario(\n    name: \"x\",\n    seed: oops,\n)\n")
            .expect("write");
        let error = format!("{:#}", scene_base(&broken).expect_err("syntax error"));
        assert!(
            error.contains(&format!("{}:3:", broken.display())),
            "{error}"
        );
        std::fs::remove_file(&broken).expect("cleanup");
    }
}
