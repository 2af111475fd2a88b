//! Errors of the vision pipeline.

use std::path::PathBuf;

use thiserror::Error;

/// The set-up command that installs ONNX Runtime into the repository's `.venv`.
pub const SETUP_COMMAND: &str = "bash scripts/setup.sh";

/// What went wrong in the vision pipeline.
#[derive(Debug, Error)]
pub enum VisionError {
    /// A frame of the wrong size or channel count.
    #[error("frame is {got}, expected {expected}")]
    InvalidFrame {
        /// What it should be.
        expected: String,
        /// What it is.
        got: String,
    },
    /// An OpenCV call failed.
    #[error("OpenCV: {0}")]
    OpenCv(#[from] opencv::Error),
    /// `LAGOON_HOME` names a directory without Lagoon's assets.
    #[error(
        "LAGOON_HOME is {}, which holds no {}; point it at a directory holding Lagoon's assets/ (the repository, or <prefix>/share/lagoon), or unset it",
        dir.display(), crate::vision::detector::DEFAULT_MODEL
    )]
    HomeInvalid {
        /// Its value.
        dir: PathBuf,
    },
    /// No directory holding Lagoon's assets was found.
    #[error(
        "Lagoon's assets/ (the model, the calibration, the scenarios) not found (looked in: {}); set LAGOON_HOME to the repository or to <prefix>/share/lagoon",
        list(searched)
    )]
    HomeNotFound {
        /// Directories tried.
        searched: Vec<PathBuf>,
    },
    /// ONNX Runtime's shared library was not found.
    #[error(
        "ONNX Runtime library not found (looked at: {}); run `{SETUP_COMMAND}` from the repository root, put libonnxruntime.so beside the executable, or pass its path with --onnxruntime or ORT_DYLIB_PATH",
        list(searched)
    )]
    RuntimeNotFound {
        /// Paths tried.
        searched: Vec<PathBuf>,
    },
    /// ONNX Runtime's shared library exists but could not be loaded.
    #[error(
        "cannot load ONNX Runtime from {}: {message}; reinstall it with `{SETUP_COMMAND}` or point ORT_DYLIB_PATH at a working libonnxruntime.so (API ≥ 1.31)",
        path.display()
    )]
    RuntimeLoad {
        /// The library.
        path: PathBuf,
        /// ONNX Runtime's message.
        message: String,
    },
    /// The model file does not exist.
    #[error(
        "model {} not found; use the committed one in assets/models/ or train it with training/train.py (the detector) or training/verifier.py (its verifier); see training/README.md",
        path.display()
    )]
    ModelNotFound {
        /// The path given.
        path: PathBuf,
    },
    /// The model file exists but ONNX Runtime cannot use it.
    #[error(
        "model {} is not a usable ONNX model ({message}); if it is the committed one, restore it with `git checkout -- assets/models/` in the repository, otherwise re-export it with training/train.py or training/verifier.py",
        path.display()
    )]
    ModelInvalid {
        /// The model.
        path: PathBuf,
        /// What is wrong.
        message: String,
    },
    /// A dataset file could not be read.
    #[error("dataset file {}: {message}", path.display())]
    Dataset {
        /// The file or directory.
        path: PathBuf,
        /// What went wrong.
        message: String,
    },
    /// Inference failed.
    #[error("detector inference: {0}")]
    Inference(String),
    /// A source's settings cannot be used.
    #[error("invalid settings: {0}")]
    InvalidParams(String),
    /// Rendering a scored sequence failed.
    #[error("rendering: {0}")]
    Render(String),
}

fn list(paths: &[PathBuf]) -> String {
    paths
        .iter()
        .map(|p| p.display().to_string())
        .collect::<Vec<_>>()
        .join(", ")
}
