//! Finding and loading the ONNX Runtime shared library that `ort` opens at run time, and
//! loading a model with the JSON config beside it.
//!
//! Order: an explicit path (a command-line flag), then `ORT_DYLIB_PATH`, then
//! `libonnxruntime.so*` beside the executable, then the `onnxruntime` wheel in the `.venv`
//! of Lagoon's home ([`crate::home`]) that `scripts/setup.sh` makes.

use std::path::{Path, PathBuf};
use std::sync::Mutex;

use ort::environment::Environment;
use ort::session::Session;
use serde::de::DeserializeOwned;

use super::error::VisionError;

/// The one ONNX Runtime environment of the process (ort allows one; it must stay alive).
static ENVIRONMENT: Mutex<Option<Environment>> = Mutex::new(None);

/// The source tree this crate was built from (the parent of its directory), where tests and
/// development tools find the repository's files. Commands find their data through
/// [`crate::home::Home`] instead.
pub fn repo_root() -> PathBuf {
    let camera = Path::new(env!("CARGO_MANIFEST_DIR"));
    camera.parent().unwrap_or(camera).to_path_buf()
}

/// Locates `libonnxruntime.so`: `explicit` (it must exist: it is never replaced by another),
/// else `ORT_DYLIB_PATH`, then beside the executable, then `<home>/.venv`.
pub fn find_library(explicit: Option<&Path>, home: &Path) -> Result<PathBuf, VisionError> {
    // A library asked for by name is used or refused, never silently replaced.
    if let Some(path) = explicit {
        return if path.is_file() {
            Ok(path.to_path_buf())
        } else {
            Err(VisionError::RuntimeNotFound {
                searched: vec![path.to_path_buf()],
            })
        };
    }
    let exe_dir = std::env::current_exe()
        .ok()
        .and_then(|exe| exe.parent().map(Path::to_path_buf));
    let candidates = std::env::var_os("ORT_DYLIB_PATH")
        .map(PathBuf::from)
        .into_iter()
        .chain(exe_dir.iter().flat_map(|dir| libraries_in(dir)))
        .chain(venv_libraries(&home.join(".venv")));
    let mut searched = Vec::new();
    for candidate in candidates {
        if candidate.is_file() {
            return Ok(candidate);
        }
        searched.push(candidate);
    }
    // What was looked for where nothing matched.
    searched.extend(exe_dir.map(|dir| dir.join("libonnxruntime.so*")));
    searched
        .push(home.join(".venv/lib/python3*/site-packages/onnxruntime/capi/libonnxruntime.so*"));
    Err(VisionError::RuntimeNotFound { searched })
}

/// `libonnxruntime.so*` files inside the venv's `onnxruntime/capi/`, sorted by name.
fn venv_libraries(venv: &Path) -> Vec<PathBuf> {
    let Ok(lib_dirs) = std::fs::read_dir(venv.join("lib")) else {
        return Vec::new();
    };
    let mut found: Vec<PathBuf> = lib_dirs
        .flatten()
        .flat_map(|python| libraries_in(&python.path().join("site-packages/onnxruntime/capi")))
        .collect();
    found.sort();
    found
}

/// `libonnxruntime.so*` files in `dir`, sorted by name.
fn libraries_in(dir: &Path) -> Vec<PathBuf> {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return Vec::new();
    };
    let mut found: Vec<PathBuf> = entries
        .flatten()
        .map(|e| e.path())
        .filter(|p| {
            p.file_name()
                .is_some_and(|n| n.to_string_lossy().starts_with("libonnxruntime.so"))
        })
        .collect();
    found.sort();
    found
}

/// The process's ONNX Runtime environment, loading `library` on first use. `library` must
/// exist; later calls return the same environment (ONNX Runtime is loaded once per process).
pub fn environment(library: &Path) -> Result<Environment, VisionError> {
    if !library.is_file() {
        return Err(VisionError::RuntimeNotFound {
            searched: vec![library.to_path_buf()],
        });
    }
    let mut slot = ENVIRONMENT
        .lock()
        .map_err(|_| VisionError::Inference("ONNX Runtime environment lock poisoned".into()))?;
    if let Some(env) = slot.as_ref() {
        return Ok(env.clone());
    }
    let load_error = |message: String| VisionError::RuntimeLoad {
        path: library.to_path_buf(),
        message,
    };
    let env = ort::init_from(library)
        .map_err(|e| load_error(e.to_string()))?
        .with_name("lagoon-vision")
        .build()
        .map_err(|e| load_error(e.to_string()))?;
    *slot = Some(env.clone());
    Ok(env)
}

/// Loads the ONNX model at `model` and its config (the `.json` beside it) with the ONNX
/// Runtime library at `library`, on `threads` intra-op threads, and checks that the graph
/// has every output in `outputs`.
pub fn load_model<C: DeserializeOwned>(
    model: &Path,
    library: &Path,
    threads: usize,
    outputs: &[&str],
) -> Result<(Session, C), VisionError> {
    if !model.is_file() {
        return Err(VisionError::ModelNotFound {
            path: model.to_path_buf(),
        });
    }
    let invalid = |message: String| VisionError::ModelInvalid {
        path: model.to_path_buf(),
        message,
    };
    let config_path = model.with_extension("json");
    let config_text = std::fs::read_to_string(&config_path)
        .map_err(|e| invalid(format!("its config {}: {e}", config_path.display())))?;
    let config: C = serde_json::from_str(&config_text)
        .map_err(|e| invalid(format!("its config {}: {e}", config_path.display())))?;
    let env = environment(library)?;
    let runtime_error = |e: ort::Error<_>| VisionError::Inference(e.to_string());
    let mut builder = Session::builder(&env)
        .map_err(|e| VisionError::Inference(e.to_string()))?
        .with_intra_threads(threads)
        .map_err(runtime_error)?
        .with_inter_threads(1)
        .map_err(runtime_error)?;
    let session = builder
        .commit_from_file(model)
        .map_err(|e| invalid(e.to_string()))?;
    for name in outputs {
        if !session.outputs().iter().any(|o| o.name() == *name) {
            return Err(invalid(format!("it has no output `{name}`")));
        }
    }
    Ok((session, config))
}
