//! `lagoon merge dataset`: the directories of a dataset's shards (`--shard i/N` runs into
//! separate directories) joined into one, the same as a single run's: every frame's files
//! copied, then the aggregates written as [`super::finalise`] writes them.

use std::fs;
use std::path::{Path, PathBuf};

use super::manifest::FrameRecord;
use super::{
    DatasetConfig, DatasetId, ID_FILE, Shard, finalise_scene, json_err, record_path, write_id,
};
use crate::render::error::RenderError;
use crate::render::image_io::write_atomic;
use crate::render::kinect::KinectModel;

/// What one merged directory contributed.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct MergedDir {
    pub dir: PathBuf,
    /// Frames taken from it.
    pub frames: u64,
}

fn refuse(message: String) -> RenderError {
    RenderError::InvalidArgument(format!("cannot merge: {message}"))
}

/// Joins the shard directories `dirs` into `out`: their `dataset.json` must agree (layout,
/// version, seed, frame count, scene and its contents' fingerprint), and together they
/// must hold every frame once. Checked before anything is written; `out` is refused when
/// it holds another dataset. Returns the identity and what each directory gave.
pub fn merge(
    dirs: &[PathBuf],
    out: &Path,
    kinect: &KinectModel,
) -> Result<(DatasetId, Vec<MergedDir>), RenderError> {
    let Some(first_dir) = dirs.first() else {
        return Err(refuse("no directories given".into()));
    };
    let mut ids = Vec::with_capacity(dirs.len());
    for dir in dirs {
        let id = DatasetId::load(dir)?
            .ok_or_else(|| refuse(format!("{} holds no dataset ({ID_FILE})", dir.display())))?;
        ids.push(id);
    }
    let id = ids[0].clone();
    for (dir, other) in dirs.iter().zip(&ids).skip(1) {
        if let Some(what) = id.difference(other) {
            return Err(refuse(format!(
                "{} is another dataset than {} (its {what} differs): {} against {}",
                dir.display(),
                first_dir.display(),
                other.describe(),
                id.describe()
            )));
        }
    }
    // Which directory holds each frame: exactly one.
    let mut owner: Vec<Option<usize>> = vec![None; id.frames as usize];
    for (d, dir) in dirs.iter().enumerate() {
        for i in 0..id.frames {
            if !record_path(dir, i).exists() {
                continue;
            }
            if let Some(o) = owner[i as usize].replace(d) {
                return Err(refuse(format!(
                    "frame {i} is in both {} and {}: give each shard's directory once",
                    dirs[o].display(),
                    dir.display()
                )));
            }
        }
    }
    let missing: Vec<u64> = (0..id.frames)
        .filter(|&i| owner[i as usize].is_none())
        .collect();
    if let Some(first) = missing.first() {
        return Err(refuse(format!(
            "{} of {} frames are in none of the directories (the first: {first}): finish \
             their shards first (rerun their commands) or add their directories",
            missing.len(),
            id.frames
        )));
    }
    let canonical = |p: &Path| fs::canonicalize(p).ok();
    if let Some(dir) = dirs
        .iter()
        .find(|d| canonical(d).is_some() && canonical(d) == canonical(out))
    {
        return Err(refuse(format!(
            "--out {} is one of the shards' directories",
            dir.display()
        )));
    }
    let config = DatasetConfig {
        frames: id.frames,
        seed: id.seed,
        out: out.to_path_buf(),
        shard: Shard::ALL,
    };
    super::create_layout(out)?;
    match DatasetId::load(out)? {
        Some(found) if found != id => {
            return Err(refuse(format!(
                "--out {} holds another dataset ({}); choose another --out",
                out.display(),
                found.describe()
            )));
        }
        Some(_) => {}
        None => write_id(out, &id)?,
    }
    let mut taken = vec![0; dirs.len()];
    for (i, d) in owner.iter().enumerate() {
        let d = d.unwrap_or_default();
        copy_frame(&dirs[d], out, i as u64)?;
        taken[d] += 1;
    }
    finalise_scene(&config, &id.scene, kinect)?;
    let merged = dirs
        .iter()
        .zip(taken)
        .map(|(dir, frames)| MergedDir {
            dir: dir.clone(),
            frames,
        })
        .collect();
    Ok((id, merged))
}

/// Copies frame `index`'s image and labels from `from` to `to`, its record last (the
/// record marks the frame complete); a file missing or changed since its record was
/// written is refused, naming the shard to rerun.
fn copy_frame(from: &Path, to: &Path, index: u64) -> Result<(), RenderError> {
    let path = record_path(from, index);
    let bytes = fs::read(&path).map_err(|e| RenderError::io(&path, e))?;
    let record: FrameRecord = serde_json::from_slice(&bytes).map_err(json_err(&path))?;
    for file in &record.files {
        let source = from.join(&file.path);
        let data = fs::read(&source)
            .ok()
            .filter(|data| lagoon_output::fingerprint(data) == file.fingerprint)
            .ok_or_else(|| {
                refuse(format!(
                    "frame {index}'s {} is missing or has changed since it was written: \
                     rerun that shard's command into {} to render it again",
                    source.display(),
                    from.display()
                ))
            })?;
        write_atomic(&to.join(&file.path), &data)?;
    }
    write_atomic(&record_path(to, index), &bytes)
}
