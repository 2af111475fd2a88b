//! Exit statuses beyond 0 (done) and 1 (an error), as the README lists them: a command
//! returns one of these as its error and `main` exits with its status.

/// `lagoon dock` ran to the end but did not dock (its outputs are written).
pub const NOT_DOCKED: u8 = 3;
/// `lagoon stress` stopped at a broken invariant (its outputs are written).
pub const VIOLATED: u8 = 4;
/// Stopped by SIGINT or SIGTERM (128 + SIGINT, as shells report it).
pub const INTERRUPTED: u8 = 130;

/// An outcome that ends the process with `status`, `message` saying what happened.
#[derive(Debug)]
pub struct Exit {
    pub status: u8,
    pub message: String,
}

impl std::fmt::Display for Exit {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.message)
    }
}

impl std::error::Error for Exit {}

/// Stopped by SIGINT or SIGTERM; `kept` says what was kept.
pub fn interrupted(kept: impl std::fmt::Display) -> anyhow::Error {
    Exit {
        status: INTERRUPTED,
        message: format!("interrupted: {kept}"),
    }
    .into()
}

/// The docking ran but did not dock; `why` says how it ended.
pub fn not_docked(why: impl std::fmt::Display) -> anyhow::Error {
    Exit {
        status: NOT_DOCKED,
        message: format!("not docked: {why}"),
    }
    .into()
}

/// A stress run stopped at broken invariant `v`; its outputs are in `out`.
pub fn violated(v: &impl std::fmt::Display, out: &std::path::Path) -> anyhow::Error {
    Exit {
        status: VIOLATED,
        message: format!(
            "stopped: {v} (report.json, stress.mcap and last-30s.mcap in {})",
            out.display()
        ),
    }
    .into()
}

/// `error` and its causes as one line, each said once ([`lagoon::error_text::one_line`]).
pub fn describe(error: &anyhow::Error) -> String {
    let error: &(dyn std::error::Error + 'static) = error.as_ref();
    lagoon::error_text::one_line(error)
}
