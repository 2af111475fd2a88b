//! The labelled dataset generator: renders frames of the randomised docking scene (embedded,
//! or randomised around a [`SceneBase`] such as a scenario's world) and writes
//! PNG images with Pascal VOC XML (LabelImg layout), YOLO txt (Ultralytics layout) and COCO
//! JSON labels, a train/val/test split and a manifest with every frame's seed and
//! parameters.
//!
//! Layout under the output directory (`{split}` is `train`, `val` or `test`):
//!
//! ```text
//! dataset.json                         layout, version, seed, frame count, scene and its
//!                                      contents' fingerprint: fixed at the first run
//! images/{split}/NNNNNN_{rgb,ir}.png   raw sideways Kinect frames
//! labels/{split}/NNNNNN_{rgb,ir}.txt   YOLO, class 0 = amussel
//! voc/NNNNNN_{rgb,ir}.xml              Pascal VOC, LabelImg layout
//! records/NNNNNN.json                  per-frame record, with each of the frame's files and
//!                                      its fingerprint (written last: marks the frame complete)
//!
//! written once every frame is complete:
//! coco/instances_{split}.json          COCO training labels (every visible cap)
//! coco/evaluation.json                 COCO ground truth of `lagoon eval-vision`, all frames
//! data.yaml                            Ultralytics' dataset file
//! splits/{split}.txt                   image paths per split
//! manifest.json                        seed, settings and all records
//! ```
//!
//! Frame `i` depends only on `(seed, i)`: shard `k/N` renders the frames with `i mod N = k`,
//! and the shards' outputs together are byte-identical to a single run's (`data.yaml` names
//! the directory it is in). Every file is written atomically; a rerun skips complete frames
//! (their record and every file it lists there and unchanged) and renders the others again;
//! the aggregate files are (re)written by whichever run finds all frames complete. Shards
//! run into separate directories are joined by [`merge::merge`] (`lagoon merge dataset`).

pub mod coco;
pub mod manifest;
pub mod merge;
pub mod scene;
pub mod voc;
pub mod yolo;

use std::fs;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc;

use serde::{Deserialize, Serialize};

use self::manifest::{FrameFile, FrameRecord, MANIFEST_FILE, Manifest};
use self::scene::{SceneBase, SceneParams, Split, sample_frame_on};
use super::error::RenderError;
use super::image_io::{encode_png, frame_image, write_atomic};
use super::kinect::{KinectModel, Sensor};
use super::labels::label_frame;
use super::pool::{RenderJob, RenderPool};
use super::renderer::Frame;

/// The one class.
pub const CLASS: &str = "amussel";
/// Most frames per dataset.
pub const MAX_FRAMES: u64 = 10_000_000;
/// About what one frame writes, with a margin: its PNG, VOC, YOLO and record files took
/// 414 kB on average over the embedded scene's first 24 frames (seed 5).
const FRAME_BYTES: u64 = 600_000;
const SCENE: &str = "embedded randomised docking scene";
/// The directory layout written (see the module's documentation); `dataset.json` records it,
/// and a directory of another layout is refused. 1: images, `yolo/` labels and COCO ids
/// of `frame·16 + n` before issue 19; 2: Ultralytics' `images/{split}` and `labels/{split}`,
/// COCO ids from 1 and `coco/evaluation.json`; 3: each record lists its frame's files with
/// their fingerprints, and a rerun renders again a frame whose file is missing or differs.
pub const LAYOUT: u32 = 3;
/// Ultralytics' dataset file in a dataset directory.
pub const DATA_YAML: &str = "data.yaml";
const SUBDIRS: [&str; 10] = [
    "images/train",
    "images/val",
    "images/test",
    "labels/train",
    "labels/val",
    "labels/test",
    "voc",
    "records",
    "coco",
    "splits",
];

/// A slice `index/count` of the frames.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Shard {
    /// This shard, `0..count`.
    pub index: u64,
    /// Number of shards.
    pub count: u64,
}

impl Shard {
    /// The whole dataset.
    pub const ALL: Shard = Shard { index: 0, count: 1 };

    /// Parses `"i/N"` with `0 ≤ i < N`.
    pub fn parse(s: &str) -> Result<Self, RenderError> {
        let bad = || {
            RenderError::InvalidArgument(format!("--shard expects i/N with 0 <= i < N, got {s:?}"))
        };
        let (i, n) = s.split_once('/').ok_or_else(bad)?;
        let (index, count) = (
            i.trim().parse().map_err(|_| bad())?,
            n.trim().parse().map_err(|_| bad())?,
        );
        if count == 0 || index >= count {
            return Err(bad());
        }
        Ok(Self { index, count })
    }

    fn frames(self, total: u64) -> impl Iterator<Item = u64> {
        (self.index..total).step_by(self.count as usize)
    }
}

/// What to generate.
#[derive(Clone, Debug, PartialEq)]
pub struct DatasetConfig {
    /// Number of frames of the whole dataset.
    pub frames: u64,
    /// Master seed.
    pub seed: u64,
    /// Output directory.
    pub out: PathBuf,
    /// Which part this run renders.
    pub shard: Shard,
}

/// `dataset.json`: what the directory holds.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct DatasetId {
    /// [`LAYOUT`]; directories written before the field existed are layout 1.
    #[serde(default = "first_layout")]
    pub layout: u32,
    /// The generator's version (`lagoon-camera`'s); empty before it was recorded.
    #[serde(default)]
    pub version: String,
    pub scene: String,
    /// [`lagoon_output::fingerprint`] of the scene's contents (the [`SceneBase`] as JSON,
    /// or the embedded scene's name); empty before it was recorded.
    #[serde(default)]
    pub scene_hash: String,
    pub seed: u64,
    pub frames: u64,
}

impl DatasetId {
    fn new(config: &DatasetConfig, base: Option<&SceneBase>) -> Self {
        let contents = base.map_or_else(
            || SCENE.as_bytes().to_vec(),
            |b| serde_json::to_vec(b).unwrap_or_default(),
        );
        Self {
            layout: LAYOUT,
            version: env!("CARGO_PKG_VERSION").into(),
            scene: scene_name(base),
            scene_hash: lagoon_output::fingerprint(&contents),
            seed: config.seed,
            frames: config.frames,
        }
    }

    /// Reads `dir/dataset.json`; `None` when there is none. A frame count outside
    /// `1..=MAX_FRAMES` is refused.
    pub fn load(dir: &Path) -> Result<Option<Self>, RenderError> {
        let path = dir.join(ID_FILE);
        match fs::read(&path) {
            Ok(bytes) => {
                let id: Self = serde_json::from_slice(&bytes).map_err(json_err(&path))?;
                if !(1..=MAX_FRAMES).contains(&id.frames) {
                    return Err(RenderError::InvalidArgument(format!(
                        "{}: `frames` must be in 1..={MAX_FRAMES}, got {}",
                        path.display(),
                        id.frames
                    )));
                }
                Ok(Some(id))
            }
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(None),
            Err(e) => Err(RenderError::io(&path, e)),
        }
    }

    /// One line naming what the directory holds, for refusals.
    fn describe(&self) -> String {
        format!(
            "layout {}, lagoon {}, the {} (contents {}), seed {}, {} frames",
            self.layout,
            if self.version.is_empty() {
                "?"
            } else {
                &self.version
            },
            self.scene,
            if self.scene_hash.is_empty() {
                "?"
            } else {
                &self.scene_hash
            },
            self.seed,
            self.frames
        )
    }

    /// What differs from `other`, first found; `None` when they are the same dataset.
    fn difference(&self, other: &Self) -> Option<&'static str> {
        if self.layout != other.layout {
            Some("layout")
        } else if self.version != other.version {
            Some("version")
        } else if self.seed != other.seed {
            Some("seed")
        } else if self.frames != other.frames {
            Some("frame count")
        } else if self.scene != other.scene || self.scene_hash != other.scene_hash {
            Some("scene contents")
        } else {
            None
        }
    }
}

/// The dataset's identity file in its directory.
pub const ID_FILE: &str = "dataset.json";

fn first_layout() -> u32 {
    1
}

/// Progress of a run.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Progress {
    /// Frames of this shard complete on disk (written now or before).
    pub done: u64,
    /// Frames of this shard.
    pub total: u64,
}

/// What a run did.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Summary {
    /// Frames rendered and written by this run.
    pub written: u64,
    /// Frames found complete and skipped.
    pub skipped: u64,
    /// Of the frames written, those whose record was there but a file it lists was missing
    /// or changed (a truncated image, a deleted label): rendered and written again.
    pub restored: u64,
    /// Whether every frame of the dataset is complete and the aggregates were written.
    pub finalised: bool,
}

/// A frame ready to be written.
struct Pending {
    index: u64,
    frame: Frame,
    record: FrameRecord,
}

fn image_name(index: u64, sensor: Sensor) -> String {
    format!("{index:06}_{}", sensor.name())
}

fn record_path(out: &Path, index: u64) -> PathBuf {
    out.join("records").join(format!("{index:06}.json"))
}

/// Checks the arguments and the output directory, creating it; fails before any rendering.
pub fn prepare(config: &DatasetConfig) -> Result<(), RenderError> {
    prepare_from(config, None)
}

/// [`prepare`] for a dataset of `base` (`None`: the embedded scene); a directory holding
/// another scene's dataset is refused, and so is a file system without room for the frames
/// still to write.
pub fn prepare_from(config: &DatasetConfig, base: Option<&SceneBase>) -> Result<(), RenderError> {
    if !(1..=MAX_FRAMES).contains(&config.frames) {
        return Err(RenderError::InvalidArgument(format!(
            "--frames must be in 1..={MAX_FRAMES}, got {}",
            config.frames
        )));
    }
    let out = &config.out;
    let missing = config
        .shard
        .frames(config.frames)
        .filter(|&index| !record_path(out, index).exists())
        .count() as u64;
    lagoon_output::require_space(
        out,
        FRAME_BYTES.saturating_mul(missing),
        &format!("{missing} frames"),
    )
    .map_err(RenderError::OutputDir)?;
    create_layout(out)?;
    let id = DatasetId::new(config, base);
    match DatasetId::load(out)? {
        Some(found) if found != id => {
            return Err(RenderError::InvalidArgument(format!(
                "{} holds a dataset ({}), not ({}); choose another --out",
                out.display(),
                found.describe(),
                id.describe()
            )));
        }
        Some(_) => {}
        None => write_id(out, &id)?,
    }
    Ok(())
}

/// Creates the dataset's directories under `out`, removing an interrupted write's leftovers.
fn create_layout(out: &Path) -> Result<(), RenderError> {
    lagoon_output::prepare_dir(out).map_err(RenderError::OutputDir)?;
    for sub in SUBDIRS {
        let dir = out.join(sub);
        fs::create_dir_all(&dir).map_err(|e| RenderError::io(&dir, e))?;
        // Leftovers of an interrupted write are never part of the dataset.
        let entries = fs::read_dir(&dir).map_err(|e| RenderError::io(&dir, e))?;
        for entry in entries.flatten() {
            if lagoon_output::is_temporary(&entry.file_name()) {
                let p = entry.path();
                fs::remove_file(&p).map_err(|e| RenderError::io(&p, e))?;
            }
        }
    }
    Ok(())
}

fn write_id(out: &Path, id: &DatasetId) -> Result<(), RenderError> {
    let path = out.join(ID_FILE);
    let bytes = serde_json::to_vec_pretty(id).map_err(json_err(&path))?;
    write_atomic(&path, &bytes)
}

/// The scene name recorded in `dataset.json` and the manifest.
fn scene_name(base: Option<&SceneBase>) -> String {
    base.map_or(SCENE.into(), |b| format!("scene {}", b.name))
}

/// Generates this run's shard of the dataset, then the aggregates if every frame is
/// complete. `cancel` is polled between frames (frames in flight are finished);
/// `progress` is called after each frame.
pub fn generate(
    config: &DatasetConfig,
    pool: &mut RenderPool,
    cancel: &AtomicBool,
    progress: &mut dyn FnMut(Progress),
) -> Result<Summary, RenderError> {
    generate_from(config, None, pool, cancel, progress)
}

/// [`generate`] for a dataset randomised around `base` (`None`: the embedded scene).
pub fn generate_from(
    config: &DatasetConfig,
    base: Option<&SceneBase>,
    pool: &mut RenderPool,
    cancel: &AtomicBool,
    progress: &mut dyn FnMut(Progress),
) -> Result<Summary, RenderError> {
    prepare_from(config, base)?;
    let out = config.out.as_path();
    let kinect = *pool.kinect();
    let (todo, complete): (Vec<u64>, Vec<u64>) = config
        .shard
        .frames(config.frames)
        .partition(|&index| FrameRecord::load_intact(out, &record_path(out, index)).is_none());
    let skipped = complete.len() as u64;
    let restored = todo
        .iter()
        .filter(|&&index| record_path(out, index).exists())
        .count() as u64;
    let total = skipped + todo.len() as u64;
    let mut done = skipped;
    progress(Progress { done, total });
    let (tx, rx) = mpsc::sync_channel::<Pending>(2);
    let written = std::thread::scope(|scope| -> Result<u64, RenderError> {
        let writer = scope.spawn(move || -> Result<u64, RenderError> {
            let mut n = 0;
            for p in rx {
                write_frame(out, p)?;
                n += 1;
            }
            Ok(n)
        });
        let jobs = todo
            .iter()
            .take_while(|_| !cancel.load(Ordering::SeqCst))
            .map(|&index| frame_job(base, config.seed, index, &kinect));
        let rendered = pool.render_all(jobs, |tag, job, frame| {
            let index = tag.index;
            let record = frame_record(tag, &job, &frame)?;
            tx.send(Pending {
                index,
                frame,
                record,
            })
            .map_err(|_| RenderError::Readback("the writer thread stopped".into()))?;
            done += 1;
            progress(Progress { done, total });
            Ok(())
        });
        drop(tx);
        let written = writer
            .join()
            .map_err(|_| RenderError::Readback("the writer thread panicked".into()))??;
        rendered?;
        if skipped + written < total {
            return Err(RenderError::Interrupted {
                done: (skipped + written) as usize,
                total: total as usize,
            });
        }
        Ok(written)
    })?;
    let finalised = finalise(config, base, &kinect)?;
    Ok(Summary {
        written,
        skipped,
        restored,
        finalised,
    })
}

/// What a frame's record needs besides its render job and the frame.
#[derive(Clone, Debug, PartialEq)]
pub struct FrameTag {
    pub index: u64,
    pub split: Split,
    pub params: SceneParams,
}

/// Frame `index` of the dataset of `seed` (around `base`; `None`: the embedded scene): what
/// to render (with the id passes) and the tag its record needs. Depends only on the
/// arguments, so a dataset can be rendered in any order or split between processes.
pub fn frame_job(
    base: Option<&SceneBase>,
    seed: u64,
    index: u64,
    kinect: &KinectModel,
) -> (FrameTag, RenderJob) {
    let scene = sample_frame_on(base, seed, index, kinect);
    let job = RenderJob {
        snapshot: scene.snapshot,
        sensor: scene.sensor,
        noise_seed: scene.noise_seed,
        ground_truth: true,
    };
    let tag = FrameTag {
        index,
        split: scene.split,
        params: scene.params,
    };
    (tag, job)
}

/// The record (`records/NNNNNN.json`) of the frame `job` rendered: its labels from the id
/// passes, and the image path the dataset writes it to.
pub fn frame_record(
    tag: FrameTag,
    job: &RenderJob,
    frame: &Frame,
) -> Result<FrameRecord, RenderError> {
    let labels = label_frame(&job.snapshot, frame)
        .ok_or_else(|| RenderError::Readback("the frame came back without its id passes".into()))?;
    Ok(FrameRecord {
        index: tag.index,
        image: format!(
            "images/{}/{}.png",
            tag.split.name(),
            image_name(tag.index, job.sensor)
        ),
        split: tag.split,
        sensor: job.sensor,
        noise_seed: job.noise_seed,
        params: tag.params,
        labels,
        files: Vec::new(),
    })
}

fn json_err(path: &Path) -> impl FnOnce(serde_json::Error) -> RenderError + '_ {
    move |error| RenderError::Json {
        path: path.to_path_buf(),
        error,
    }
}

/// Writes a frame's image and labels, then its record listing them with their fingerprints.
fn write_frame(out: &Path, p: Pending) -> Result<(), RenderError> {
    let Pending {
        index,
        frame,
        mut record,
    } = p;
    let name = image_name(index, frame.sensor);
    let image_path = out.join(&record.image);
    let png = encode_png(&frame_image(&frame)?, &image_path)?;
    let depth = if frame.sensor == Sensor::Rgb { 3 } else { 1 };
    let split = record.split.name();
    let voc = voc::annotation(
        &format!("images/{split}"),
        &format!("{name}.png"),
        depth,
        &record.labels,
        CLASS,
    );
    let yolo = yolo::labels_txt(&record.labels, 0);
    record.files = vec![
        FrameFile::of(record.image.clone(), &png),
        FrameFile::of(format!("voc/{name}.xml"), voc.as_bytes()),
        FrameFile::of(format!("labels/{split}/{name}.txt"), yolo.as_bytes()),
    ];
    for (file, bytes) in record
        .files
        .iter()
        .zip([&png[..], voc.as_bytes(), yolo.as_bytes()])
    {
        write_atomic(&out.join(&file.path), bytes)?;
    }
    let path = record_path(out, index);
    let bytes = serde_json::to_vec(&record).map_err(json_err(&path))?;
    write_atomic(&path, &bytes)
}

/// Writes COCO, splits and the manifest when every frame's record exists; `Ok(false)` when
/// some are still missing (other shards still running).
pub fn finalise(
    config: &DatasetConfig,
    base: Option<&SceneBase>,
    kinect: &KinectModel,
) -> Result<bool, RenderError> {
    finalise_scene(config, &scene_name(base), kinect)
}

/// [`finalise`] for the scene named `scene`.
fn finalise_scene(
    config: &DatasetConfig,
    scene: &str,
    kinect: &KinectModel,
) -> Result<bool, RenderError> {
    let out = &config.out;
    if !(0..config.frames).all(|i| record_path(out, i).exists()) {
        return Ok(false);
    }
    let mut records = Vec::with_capacity(config.frames as usize);
    for i in 0..config.frames {
        let path = record_path(out, i);
        let bytes = fs::read(&path).map_err(|e| RenderError::io(&path, e))?;
        records.push(serde_json::from_slice::<FrameRecord>(&bytes).map_err(json_err(&path))?);
    }
    let generator = format!("lagoon-camera {}", env!("CARGO_PKG_VERSION"));
    let info = coco::Info {
        description: format!(
            "Lagoon synthetic Kinect frames of the {scene}, seed {}, {} frames",
            config.seed, config.frames
        ),
        version: generator.clone(),
        contributor: "Lagoon".into(),
    };
    for split in Split::ALL {
        let path = out
            .join("coco")
            .join(format!("instances_{}.json", split.name()));
        write_atomic(
            &path,
            &coco::instances_json(&records, split, &info, CLASS).map_err(json_err(&path))?,
        )?;
        let list: String = records
            .iter()
            .filter(|r| r.split == split)
            .map(|r| format!("{}\n", r.image))
            .collect();
        write_atomic(
            &out.join("splits").join(format!("{}.txt", split.name())),
            list.as_bytes(),
        )?;
    }
    let path = out.join(coco::EVALUATION_FILE);
    write_atomic(
        &path,
        &coco::evaluation_json(&records, &info, CLASS).map_err(json_err(&path))?,
    )?;
    let root = fs::canonicalize(out).map_err(|e| RenderError::io(out, e))?;
    write_atomic(
        &out.join(DATA_YAML),
        yolo::data_yaml(&root, &[CLASS]).as_bytes(),
    )?;
    let manifest = Manifest {
        generator,
        scene: scene.into(),
        seed: config.seed,
        frames: config.frames,
        classes: vec![CLASS.into()],
        intrinsics: [Sensor::Rgb, Sensor::Ir].map(|s| (s, kinect.intrinsics(s))),
        records,
    };
    let path = out.join(MANIFEST_FILE);
    write_atomic(
        &path,
        &serde_json::to_vec_pretty(&manifest).map_err(json_err(&path))?,
    )?;
    Ok(true)
}
