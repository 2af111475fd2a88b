//! Output files for every Lagoon crate that writes any: each file is written to a hidden
//! temporary file beside its destination, synced to disk and renamed into place only when
//! complete, so an interrupted or failed run never leaves a half-written file under the
//! final name. CSV goes through the `csv` crate ([`CsvFile`]), so a field holding a comma,
//! a quote or a line break is quoted as RFC 4180 says.
//!
//! The crate depends on nothing of Lagoon's, so any crate (the planner included) can use it
//! without breaking the dependency direction. Errors are [`std::io::Error`]s (CSV errors
//! convert into them); callers add the path.

use std::ffi::OsStr;
use std::fs;
use std::io::{self, BufWriter, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

/// Suffix of every temporary file; with the leading dot, [`is_temporary`] tells them apart.
const TEMP_SUFFIX: &str = ".partial";

/// A file being written; it appears under its final name only on [`AtomicFile::commit`].
/// Dropped without commit, it removes its temporary file.
pub struct AtomicFile {
    final_path: PathBuf,
    temp_path: PathBuf,
    writer: Option<BufWriter<fs::File>>,
}

impl AtomicFile {
    /// Starts writing `path` (its directory must exist). The temporary file is
    /// `.<name>.<pid>-<n>.partial` in the same directory: hidden, on the same file system
    /// (so the rename is atomic), and distinct for every writer, so two processes or
    /// threads writing the same path never share one.
    pub fn create(path: &Path) -> io::Result<Self> {
        static NEXT: AtomicU64 = AtomicU64::new(0);
        let name = path
            .file_name()
            .ok_or_else(|| io::Error::other(format!("{} is not a file path", path.display())))?;
        let temp_path = path.with_file_name(format!(
            ".{}.{}-{}{TEMP_SUFFIX}",
            name.to_string_lossy(),
            std::process::id(),
            NEXT.fetch_add(1, Ordering::Relaxed)
        ));
        let file = fs::File::create(&temp_path)?;
        Ok(Self {
            final_path: path.to_path_buf(),
            temp_path,
            writer: Some(BufWriter::new(file)),
        })
    }

    /// Flushes, syncs to disk and renames the file into place.
    pub fn commit(mut self) -> io::Result<()> {
        if let Some(writer) = self.writer.take() {
            let result = writer
                .into_inner()
                .map_err(|e| e.into_error())
                .and_then(|file| file.sync_all())
                .and_then(|()| fs::rename(&self.temp_path, &self.final_path));
            if result.is_err() {
                let _ = fs::remove_file(&self.temp_path);
            }
            return result;
        }
        Ok(())
    }
}

impl Write for AtomicFile {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        self.writer.as_mut().map_or(Ok(0), |w| w.write(buf))
    }

    fn flush(&mut self) -> io::Result<()> {
        self.writer.as_mut().map_or(Ok(()), |w| w.flush())
    }
}

impl Drop for AtomicFile {
    fn drop(&mut self) {
        if self.writer.take().is_some() {
            let _ = fs::remove_file(&self.temp_path);
        }
    }
}

/// Whether `file_name` is one of [`AtomicFile`]'s temporary files (the leftover of a
/// killed process: never part of an output).
pub fn is_temporary(file_name: &OsStr) -> bool {
    let name = file_name.to_string_lossy();
    name.starts_with('.') && name.ends_with(TEMP_SUFFIX)
}

/// Writes `bytes` to `path` atomically.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> io::Result<()> {
    let mut file = AtomicFile::create(path)?;
    file.write_all(bytes)?;
    file.commit()
}

/// A CSV file being written atomically: comma-separated, `\n`-terminated records, a field
/// quoted only where it holds a comma, a quote or a line break (quotes doubled). Every
/// record must have the header's number of fields. It appears under its final name only
/// on [`CsvFile::commit`]; dropped without commit, or after a record failed, it leaves
/// nothing.
pub struct CsvFile {
    writer: csv::Writer<AtomicFile>,
    /// Whether a record failed (its fields may be half written): the file is never committed.
    failed: bool,
}

impl CsvFile {
    /// Starts writing `path` (its directory must exist) with the `header` row.
    pub fn create<I>(path: &Path, header: I) -> io::Result<Self>
    where
        I: IntoIterator,
        I::Item: AsRef<[u8]>,
    {
        let mut file = Self {
            writer: csv::WriterBuilder::new()
                .flexible(false)
                .from_writer(AtomicFile::create(path)?),
            failed: false,
        };
        file.record(header)?;
        Ok(file)
    }

    /// Writes one record; a record with another number of fields than the header is an
    /// error, after which [`CsvFile::commit`] refuses (the record may be half written).
    pub fn record<I>(&mut self, fields: I) -> io::Result<()>
    where
        I: IntoIterator,
        I::Item: AsRef<[u8]>,
    {
        let result = self.writer.write_record(fields);
        self.failed |= result.is_err();
        Ok(result?)
    }

    /// Flushes, syncs and renames the file into place; an error, leaving nothing, if a
    /// record failed.
    pub fn commit(self) -> io::Result<()> {
        if self.failed {
            return Err(io::Error::other(
                "a CSV record failed; the file is not committed",
            ));
        }
        self.writer
            .into_inner()
            .map_err(|e| e.into_error())?
            .commit()
    }
}

/// Creates `dir` if needed and checks that a file can be written in it, before any work.
pub fn prepare_dir(dir: &Path) -> io::Result<()> {
    if dir.exists() && !dir.is_dir() {
        return Err(io::Error::new(
            io::ErrorKind::AlreadyExists,
            format!(
                "{} is a file, not a directory: choose another --out",
                dir.display()
            ),
        ));
    }
    fs::create_dir_all(dir).map_err(|e| {
        io::Error::new(
            e.kind(),
            format!("cannot create output directory {}: {e}", dir.display()),
        )
    })?;
    let probe = dir.join(".lagoon-write-probe");
    fs::write(&probe, b"")
        .and_then(|_| fs::remove_file(&probe))
        .map_err(|e| {
            io::Error::new(
                e.kind(),
                format!("output directory {} is not writable: {e}", dir.display()),
            )
        })
}

/// Refuses `dir` when its file system (that of its nearest existing ancestor, so it can be
/// called before `dir` is made) has less than `bytes` free for this user, so that a run
/// which would fill the disk stops before its work instead of failing at its end; `what`
/// names what needs the space (e.g. `a docking run's outputs`).
pub fn require_space(dir: &Path, bytes: u64, what: &str) -> io::Result<()> {
    let existing = dir
        .ancestors()
        .find(|a| a.exists())
        .unwrap_or(Path::new("."));
    let stat = nix::sys::statvfs::statvfs(existing).map_err(|e| {
        io::Error::new(
            io::Error::from(e).kind(),
            format!("cannot read the free space of {}: {e}", dir.display()),
        )
    })?;
    let free = stat.blocks_available().saturating_mul(stat.fragment_size());
    if free >= bytes {
        return Ok(());
    }
    let mb = |b: u64| b as f64 / 1e6;
    Err(io::Error::new(
        io::ErrorKind::StorageFull,
        format!(
            "{} has {:.1} MB free; {what} need about {:.1} MB: free some space or choose another --out",
            dir.display(),
            mb(free),
            mb(bytes)
        ),
    ))
}

/// A stable fingerprint of `bytes` (64-bit FNV-1a, 16 hex digits): recorded in shard
/// manifests so that `lagoon merge` can tell shards of other contents apart. Not
/// cryptographic.
pub fn fingerprint(bytes: &[u8]) -> String {
    let hash = bytes.iter().fold(0xcbf2_9ce4_8422_2325_u64, |h, &b| {
        (h ^ u64::from(b)).wrapping_mul(0x0000_0100_0000_01b3)
    });
    format!("{hash:016x}")
}

#[cfg(test)]
mod tests {
    #[test]
    fn fingerprint_is_fnv1a() {
        // The published FNV-1a 64 test vectors.
        assert_eq!(super::fingerprint(b""), "cbf29ce484222325");
        assert_eq!(super::fingerprint(b"a"), "af63dc4c8601ec8c");
        assert_ne!(super::fingerprint(b"ab"), super::fingerprint(b"ba"));
    }

    use super::*;

    /// A fresh empty directory for one test.
    fn scratch(name: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("lagoon-output-{name}-{}", std::process::id()));
        let _ = fs::remove_dir_all(&dir);
        prepare_dir(&dir).unwrap();
        dir
    }

    fn names(dir: &Path) -> Vec<String> {
        let mut names: Vec<String> = fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        names.sort();
        names
    }

    #[test]
    fn a_file_appears_only_when_committed_and_its_temporary_is_hidden() {
        let dir = scratch("atomic");
        let path = dir.join("a.csv");
        {
            let mut f = AtomicFile::create(&path).unwrap();
            f.write_all(b"half").unwrap();
            f.flush().unwrap();
            let found = names(&dir);
            assert_eq!(found.len(), 1, "{found:?}");
            assert!(
                is_temporary(OsStr::new(&found[0])) && found[0].starts_with(".a.csv."),
                "{found:?}"
            );
            assert!(!path.exists());
        }
        assert!(
            names(&dir).is_empty(),
            "dropped without commit: nothing left"
        );
        write_atomic(&path, b"whole").unwrap();
        assert_eq!(fs::read(&path).unwrap(), b"whole");
        write_atomic(&path, b"again").unwrap();
        assert_eq!(fs::read(&path).unwrap(), b"again");
        assert_eq!(names(&dir), ["a.csv"]);
        assert!(!is_temporary(OsStr::new("a.csv")));
        assert!(!is_temporary(OsStr::new("a.partial")));
        fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn two_writers_of_one_path_do_not_share_a_temporary_file() {
        let dir = scratch("two");
        let path = dir.join("b.txt");
        let mut first = AtomicFile::create(&path).unwrap();
        let mut second = AtomicFile::create(&path).unwrap();
        first.write_all(b"first").unwrap();
        second.write_all(b"second").unwrap();
        first.commit().unwrap();
        assert_eq!(fs::read(&path).unwrap(), b"first");
        second.commit().unwrap();
        assert_eq!(fs::read(&path).unwrap(), b"second");
        assert_eq!(names(&dir), ["b.txt"]);
        fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn csv_fields_are_quoted_where_needed_and_records_keep_the_header_width() {
        let dir = scratch("csv");
        let path = dir.join("c.csv");
        let mut csv = CsvFile::create(&path, ["name", "x_m"]).unwrap();
        csv.record(["buoy, red", "1.50"]).unwrap();
        csv.record(["say \"hi\"", ""]).unwrap();
        csv.record(["plain", "2"]).unwrap();
        assert!(!path.exists(), "not before commit");
        csv.commit().unwrap();
        assert_eq!(
            fs::read_to_string(&path).unwrap(),
            "name,x_m\n\"buoy, red\",1.50\n\"say \"\"hi\"\"\",\nplain,2\n"
        );
        {
            let mut dropped = CsvFile::create(&dir.join("d.csv"), ["a"]).unwrap();
            dropped.record(["1"]).unwrap();
        }
        let mut short = CsvFile::create(&dir.join("e.csv"), ["name", "x_m"]).unwrap();
        short.record(["a", "1"]).unwrap();
        assert!(short.record(["no x_m"]).is_err(), "a record without x_m");
        assert!(short.commit().is_err(), "a file with a failed record");
        assert_eq!(names(&dir), ["c.csv"], "nothing but the committed file");
        fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn too_little_space_is_refused_with_what_is_free() {
        let dir = scratch("space");
        require_space(&dir, 0, "nothing").expect("no space needed");
        require_space(&dir.join("not/yet"), 1, "a byte").expect("its ancestor's space");
        let err = require_space(&dir, u64::MAX, "the test's outputs").expect_err("refused");
        assert_eq!(err.kind(), io::ErrorKind::StorageFull);
        let text = err.to_string();
        assert!(
            text.contains(&dir.display().to_string()) && text.contains("the test's outputs"),
            "{text}"
        );
        fs::remove_dir_all(dir).expect("clean up");
    }

    #[test]
    fn unwritable_directories_are_refused_with_their_path() {
        let err = prepare_dir(Path::new("/proc/lagoon-no-such-dir")).unwrap_err();
        assert!(
            err.to_string().contains("/proc/lagoon-no-such-dir"),
            "{err}"
        );
        assert!(AtomicFile::create(Path::new("/")).is_err(), "no file name");
        let dir = scratch("a-file");
        let file = dir.join("out");
        fs::write(&file, b"").expect("file");
        let err = prepare_dir(&file).unwrap_err().to_string();
        assert!(err.contains("is a file, not a directory"), "{err}");
        fs::remove_dir_all(dir).expect("clean up");
    }
}
