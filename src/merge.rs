//! The record `lagoon merge` leaves beside a merged job's outputs (`merge-manifest.json`):
//! what kind of job, what every shard agreed on, and which shard directories were joined.
//! A single run writes none; every other file of a merge is the single run's.

use std::path::{Path, PathBuf};

use serde::Serialize;
use serde_json::Value;

use crate::output::write_atomic;

/// The merge manifest's file name in a merged directory.
pub const MERGE_MANIFEST: &str = "merge-manifest.json";

/// `merge-manifest.json`.
#[derive(Clone, Debug, Serialize)]
pub struct MergeManifest {
    /// `dataset`, `campaign` or `benchmark`.
    pub kind: &'static str,
    /// The `lagoon` version that merged.
    pub version: String,
    /// What every shard agreed on (seed, scenario and its fingerprint, version, size).
    pub job: Value,
    /// The directories joined, in the order given.
    pub shards: Vec<MergedShard>,
}

/// One joined directory.
#[derive(Clone, Debug, Serialize)]
pub struct MergedShard {
    pub dir: PathBuf,
    /// `i/N` where the directory records it.
    pub shard: Option<String>,
    /// Frames, trials or missions taken from it.
    pub items: u64,
}

impl MergeManifest {
    pub fn new(kind: &'static str, job: Value, shards: Vec<MergedShard>) -> Self {
        Self {
            kind,
            version: env!("CARGO_PKG_VERSION").into(),
            job,
            shards,
        }
    }

    /// Writes it (atomically) into `out`.
    pub fn write(&self, out: &Path) -> std::io::Result<()> {
        let json = serde_json::to_vec_pretty(self).map_err(std::io::Error::other)?;
        write_atomic(&out.join(MERGE_MANIFEST), &json)
    }
}
