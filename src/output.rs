//! Atomic output files and CSV: the workspace's one writer, [`lagoon_output`], re-exported
//! under the root package's name. Everything is written to a hidden temporary file beside
//! its destination, synced and renamed into place only when complete, so an interrupted run
//! never leaves a half-written file under the final name.

pub use lagoon_output::{
    AtomicFile, CsvFile, fingerprint, is_temporary, prepare_dir, require_space, write_atomic,
};
