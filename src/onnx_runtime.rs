//! Finding the ONNX Runtime shared library that `ort` loads at run time.
//!
//! Order: an explicit path (command-line flag), then `ORT_DYLIB_PATH`, then the
//! `onnxruntime` wheel in the repository's `.venv` made by `scripts/setup.sh`.

use std::path::{Path, PathBuf};

use thiserror::Error;

/// The set-up command that installs ONNX Runtime.
pub const SETUP_COMMAND: &str = "bash scripts/setup.sh";

/// ONNX Runtime could not be found.
#[derive(Debug, Error)]
#[error("ONNX Runtime library not found (looked at: {}); run `{SETUP_COMMAND}` from the repository root, or pass its path with --onnxruntime or ORT_DYLIB_PATH", .searched.iter().map(|p| p.display().to_string()).collect::<Vec<_>>().join(", "))]
pub struct OnnxRuntimeNotFound {
    pub searched: Vec<PathBuf>,
}

/// Locates `libonnxruntime.so`; `explicit` wins, then `ORT_DYLIB_PATH`, then `<repo>/.venv`.
pub fn find_library(
    explicit: Option<&Path>,
    repo_root: &Path,
) -> Result<PathBuf, OnnxRuntimeNotFound> {
    let mut searched = Vec::new();
    let candidates = explicit
        .map(Path::to_path_buf)
        .into_iter()
        .chain(std::env::var_os("ORT_DYLIB_PATH").map(PathBuf::from))
        .chain(venv_libraries(&repo_root.join(".venv")));
    for candidate in candidates {
        if candidate.is_file() {
            return Ok(candidate);
        }
        searched.push(candidate);
    }
    if searched.is_empty() {
        searched.push(
            repo_root.join(".venv/lib/python3*/site-packages/onnxruntime/capi/libonnxruntime.so*"),
        );
    }
    Err(OnnxRuntimeNotFound { searched })
}

/// `libonnxruntime.so*` files inside the venv's `onnxruntime/capi/`, sorted by name.
fn venv_libraries(venv: &Path) -> Vec<PathBuf> {
    let Ok(lib_dirs) = std::fs::read_dir(venv.join("lib")) else {
        return Vec::new();
    };
    let mut found: Vec<PathBuf> = lib_dirs
        .flatten()
        .map(|python| python.path().join("site-packages/onnxruntime/capi"))
        .filter_map(|capi| std::fs::read_dir(capi).ok())
        .flat_map(|entries| entries.flatten().map(|e| e.path()))
        .filter(|p| {
            p.file_name()
                .is_some_and(|n| n.to_string_lossy().starts_with("libonnxruntime.so"))
        })
        .collect();
    found.sort();
    found
}

/// The repository root this binary was built from (where `.venv` lives).
pub fn repo_root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn missing_library_names_the_setup_command() {
        let err = find_library(
            Some(Path::new("/nonexistent/libonnxruntime.so")),
            Path::new("/nonexistent-repo"),
        )
        .unwrap_err()
        .to_string();
        assert!(
            err.contains(SETUP_COMMAND) && err.contains("/nonexistent/libonnxruntime.so"),
            "{err}"
        );
    }

    #[test]
    fn finds_the_library_installed_by_setup() {
        // scripts/setup.sh (run by the README's commands and CI) installs it into .venv.
        let found = find_library(None, &repo_root()).expect("run scripts/setup.sh first");
        assert!(found.to_string_lossy().contains("libonnxruntime.so"));
    }
}
