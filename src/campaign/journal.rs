//! A campaign's files in its output directory, written so that nothing is lost:
//!
//! - `campaign-manifest.json`: which campaign (base scenario, settings, ranges, trial
//!   count, seed) and which shard of it the directory holds;
//! - `trials.jsonl`: one finished trial per line, appended and synced as each finishes, so
//!   an interrupted or crashed campaign resumes where it stopped (a torn last line is
//!   dropped and its trial runs again);
//! - `failed-trial-NNN.ron` (written by the command): each failed trial's scenario.
//!
//! [`merge`] joins the directories of a campaign's shards into the trials of the whole.

use std::collections::BTreeMap;
use std::fs;
use std::io::{self, Write};
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};
use thiserror::Error;

use super::{Campaign, Trial};
use crate::output::write_atomic;

/// Version of the files' layout; a directory of another version is refused.
pub const LAYOUT_VERSION: u32 = 1;
pub const MANIFEST: &str = "campaign-manifest.json";
pub const TRIALS: &str = "trials.jsonl";
pub const REPORT: &str = "campaign.json";

/// Which of `count` shards this is: it runs the trials whose index is `index` modulo
/// `count`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Shard {
    pub index: u32,
    pub count: u32,
}

impl Shard {
    /// The whole campaign.
    pub const ALL: Self = Self { index: 0, count: 1 };

    /// Whether trial `trial` belongs to this shard.
    pub fn owns(&self, trial: u32) -> bool {
        trial % self.count == self.index
    }
}

impl std::fmt::Display for Shard {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

impl std::str::FromStr for Shard {
    type Err = String;

    /// `i/N` with `0 ≤ i < N`.
    fn from_str(s: &str) -> Result<Self, String> {
        let expected = || format!("expected i/N with 0 ≤ i < N, got `{s}`");
        let (i, n) = s.split_once('/').ok_or_else(expected)?;
        let (index, count) = (
            i.trim().parse::<u32>().map_err(|_| expected())?,
            n.trim().parse::<u32>().map_err(|_| expected())?,
        );
        if index >= count {
            return Err(expected());
        }
        Ok(Self { index, count })
    }
}

/// What a campaign directory holds.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Manifest {
    pub layout: u32,
    /// The `lagoon` version that started it.
    pub version: String,
    pub campaign: Campaign,
    pub shard: Shard,
}

impl Manifest {
    pub fn new(campaign: Campaign, shard: Shard) -> Self {
        Self {
            layout: LAYOUT_VERSION,
            version: env!("CARGO_PKG_VERSION").to_string(),
            campaign,
            shard,
        }
    }
}

/// Why a campaign directory cannot be used.
#[derive(Debug, Error)]
pub enum JournalError {
    #[error("{}", path.display())]
    Io { path: PathBuf, source: io::Error },
    #[error("{}:{line}: {message}", path.display())]
    Parse {
        path: PathBuf,
        line: usize,
        message: String,
    },
    #[error(
        "{} holds another campaign ({what} differs): resume it with the same arguments, \
         start it over with --restart, or choose another --out",
        dir.display()
    )]
    Mismatch { dir: PathBuf, what: &'static str },
    #[error("cannot merge: {0}")]
    Merge(String),
}

fn io_error(path: &Path) -> impl FnOnce(io::Error) -> JournalError + '_ {
    move |source| JournalError::Io {
        path: path.to_path_buf(),
        source,
    }
}

/// The journal of one campaign directory: its finished trials and the file new ones are
/// appended to.
pub struct Journal {
    path: PathBuf,
    file: fs::File,
    finished: BTreeMap<u32, Trial>,
}

impl Journal {
    /// Opens `dir` (which must exist) for `manifest`. A directory without a manifest, or
    /// any with `restart`, starts afresh: stale campaign files (trials, report, failed-trial
    /// scenarios) are removed first. One holding the same campaign and shard resumes; one
    /// holding another is refused.
    pub fn open(dir: &Path, manifest: &Manifest, restart: bool) -> Result<Self, JournalError> {
        let manifest_path = dir.join(MANIFEST);
        let path = dir.join(TRIALS);
        // With `restart` an unreadable manifest is replaced, not read.
        let existing = if restart {
            None
        } else {
            read_manifest(&manifest_path)?
        };
        match existing {
            Some(existing) => check_same(dir, &existing, manifest)?,
            None => {
                remove_campaign_files(dir)?;
                let json =
                    serde_json::to_vec_pretty(manifest).map_err(|e| JournalError::Parse {
                        path: manifest_path.clone(),
                        line: 0,
                        message: e.to_string(),
                    })?;
                write_atomic(&manifest_path, &json).map_err(io_error(&manifest_path))?;
            }
        }
        let finished = read_trials(&path, true)?;
        let file = fs::OpenOptions::new()
            .create(true)
            .append(true)
            .open(&path)
            .map_err(io_error(&path))?;
        Ok(Self {
            path,
            file,
            finished,
        })
    }

    /// Trials finished so far, by index.
    pub fn finished(&self) -> &BTreeMap<u32, Trial> {
        &self.finished
    }

    /// Appends `trial` as one line and syncs it to disk.
    pub fn append(&mut self, trial: &Trial) -> Result<(), JournalError> {
        let mut line = serde_json::to_vec(trial).map_err(|e| JournalError::Parse {
            path: self.path.clone(),
            line: self.finished.len() + 1,
            message: e.to_string(),
        })?;
        line.push(b'\n');
        self.file
            .write_all(&line)
            .and_then(|()| self.file.sync_data())
            .map_err(io_error(&self.path))?;
        self.finished.insert(trial.index, trial.clone());
        Ok(())
    }
}

/// Reads a manifest, checked as a campaign and shard from the command line are.
fn read_manifest(path: &Path) -> Result<Option<Manifest>, JournalError> {
    let invalid = |line: usize, message: String| JournalError::Parse {
        path: path.to_path_buf(),
        line,
        message: format!("{message} (start the campaign over with --restart)"),
    };
    match fs::read(path) {
        Ok(bytes) => {
            let manifest: Manifest =
                serde_json::from_slice(&bytes).map_err(|e| invalid(e.line(), e.to_string()))?;
            let Shard { index, count } = manifest.shard;
            if index >= count {
                return Err(invalid(
                    0,
                    format!("shard {index}/{count}: expected i/N with 0 ≤ i < N"),
                ));
            }
            manifest
                .campaign
                .validate()
                .map_err(|e| invalid(0, e.to_string()))?;
            Ok(Some(manifest))
        }
        Err(e) if e.kind() == io::ErrorKind::NotFound => Ok(None),
        Err(e) => Err(io_error(path)(e)),
    }
}

/// What differs between the campaigns of `a` and `b` (not their shards), first found.
fn difference(a: &Manifest, b: &Manifest) -> Option<&'static str> {
    let (x, y) = (&a.campaign, &b.campaign);
    if a.layout != b.layout {
        Some("the file layout")
    } else if x.base != y.base {
        Some("the base scenario's contents")
    } else if x.seed != y.seed {
        Some("the seed")
    } else if x.trials != y.trials {
        Some("the trial count")
    } else if x != y {
        Some("a setting or range")
    } else {
        None
    }
}

fn check_same(dir: &Path, existing: &Manifest, wanted: &Manifest) -> Result<(), JournalError> {
    let what = match difference(existing, wanted) {
        Some(what) => what,
        None if existing.shard != wanted.shard => "the shard",
        None => return Ok(()),
    };
    Err(JournalError::Mismatch {
        dir: dir.to_path_buf(),
        what,
    })
}

/// Removes what a campaign writes in `dir`, so that none of an earlier run is kept.
fn remove_campaign_files(dir: &Path) -> Result<(), JournalError> {
    for entry in fs::read_dir(dir).map_err(io_error(dir))? {
        let path = entry.map_err(io_error(dir))?.path();
        let name = path.file_name().unwrap_or_default().to_string_lossy();
        let ours = name == MANIFEST
            || name == TRIALS
            || name == REPORT
            || (name.starts_with("failed-trial-") && name.ends_with(".ron"));
        if ours {
            fs::remove_file(&path).map_err(io_error(&path))?;
        }
    }
    Ok(())
}

/// The trials of a journal, by index. With `drop_torn`, a last line without its newline
/// (a write cut short) is cut off the file and ignored.
fn read_trials(path: &Path, drop_torn: bool) -> Result<BTreeMap<u32, Trial>, JournalError> {
    let mut text = match fs::read_to_string(path) {
        Ok(text) => text,
        Err(e) if e.kind() == io::ErrorKind::NotFound => return Ok(BTreeMap::new()),
        Err(e) => return Err(io_error(path)(e)),
    };
    if !text.is_empty() && !text.ends_with('\n') {
        if !drop_torn {
            return Err(JournalError::Parse {
                path: path.to_path_buf(),
                line: text.lines().count(),
                message: "the last trial was cut short".into(),
            });
        }
        text.truncate(text.rfind('\n').map_or(0, |i| i + 1));
        let file = fs::OpenOptions::new()
            .write(true)
            .open(path)
            .map_err(io_error(path))?;
        file.set_len(text.len() as u64).map_err(io_error(path))?;
    }
    let mut trials = BTreeMap::new();
    for (i, line) in text.lines().enumerate() {
        let trial: Trial = serde_json::from_str(line).map_err(|e| JournalError::Parse {
            path: path.to_path_buf(),
            line: i + 1,
            message: e.to_string(),
        })?;
        trials.insert(trial.index, trial);
    }
    Ok(trials)
}

/// The whole campaign from the directories of its shards: their manifests must agree on
/// the campaign and the `lagoon` version, name distinct shards of one split that together
/// cover it, and hold every trial of their shard. Also returns each directory's shard and
/// trial count, in the order given.
#[allow(clippy::type_complexity)]
pub fn merge(dirs: &[PathBuf]) -> Result<(Manifest, Vec<Trial>, Vec<(Shard, u64)>), JournalError> {
    let mut manifests = Vec::with_capacity(dirs.len());
    for dir in dirs {
        let path = dir.join(MANIFEST);
        let manifest = read_manifest(&path)?.ok_or_else(|| {
            JournalError::Merge(format!("{} holds no campaign ({MANIFEST})", dir.display()))
        })?;
        manifests.push(manifest);
    }
    let first = manifests
        .first()
        .ok_or_else(|| JournalError::Merge("no directories given".into()))?
        .clone();
    let count = first.shard.count;
    let mut seen = vec![false; count as usize];
    let mut trials = Vec::new();
    let mut taken = Vec::with_capacity(dirs.len());
    for (dir, manifest) in dirs.iter().zip(&manifests) {
        let what = difference(manifest, &first)
            .or((manifest.version != first.version).then_some("the lagoon version"));
        if let Some(what) = what {
            return Err(JournalError::Merge(format!(
                "{} holds another campaign than {} ({what} differs: seed {} against {}, \
                 lagoon {} against {})",
                dir.display(),
                dirs[0].display(),
                manifest.campaign.seed,
                first.campaign.seed,
                manifest.version,
                first.version
            )));
        }
        let shard = manifest.shard;
        if shard.count != count || std::mem::replace(&mut seen[shard.index as usize], true) {
            return Err(JournalError::Merge(format!(
                "{} is shard {}/{}: the shards must be distinct parts of one split into {count}",
                dir.display(),
                shard.index,
                shard.count
            )));
        }
        let finished = read_trials(&dir.join(TRIALS), false)?;
        let missing = (0..first.campaign.trials)
            .filter(|i| shard.owns(*i) && !finished.contains_key(i))
            .count();
        if missing > 0 {
            return Err(JournalError::Merge(format!(
                "{} is missing {missing} of its trials: finish it first (rerun its command)",
                dir.display()
            )));
        }
        let before = trials.len();
        trials.extend(finished.into_values().filter(|t| shard.owns(t.index)));
        taken.push((shard, (trials.len() - before) as u64));
    }
    if let Some(i) = seen.iter().position(|s| !s) {
        return Err(JournalError::Merge(format!("shard {i}/{count} is missing")));
    }
    Ok((Manifest::new(first.campaign, Shard::ALL), trials, taken))
}
