//! The process's one interrupt flag: set by SIGINT (Ctrl-C) or SIGTERM, polled by every
//! long command between its units of work, so that an interrupted run leaves only complete
//! files (and, where the command resumes, continues where it stopped).

use std::sync::Arc;
use std::sync::OnceLock;
use std::sync::atomic::{AtomicBool, Ordering};

use anyhow::Context;

static FLAG: OnceLock<Arc<AtomicBool>> = OnceLock::new();

/// The flag, with the handler installed on first use.
pub fn flag() -> anyhow::Result<Arc<AtomicBool>> {
    if let Some(flag) = FLAG.get() {
        return Ok(Arc::clone(flag));
    }
    let flag = Arc::new(AtomicBool::new(false));
    let set = Arc::clone(&flag);
    ctrlc::set_handler(move || set.store(true, Ordering::SeqCst))
        .context("installing the SIGINT/SIGTERM handler")?;
    Ok(Arc::clone(FLAG.get_or_init(|| flag)))
}
