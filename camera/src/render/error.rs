//! Errors of the renderer and the dataset generator.

use std::path::PathBuf;

/// Everything that can go wrong while rendering or writing a dataset.
#[derive(Debug, thiserror::Error)]
pub enum RenderError {
    /// No Vulkan or GL adapter could be opened.
    #[error("no graphics adapter found (tried Vulkan, then GL): {0}")]
    NoAdapter(String),
    /// The adapter refused to create a device.
    #[error("could not create a graphics device: {0}")]
    Device(#[from] wgpu::RequestDeviceError),
    /// Mapping a readback buffer failed.
    #[error("reading a frame back from the GPU failed: {0}")]
    Readback(String),
    /// A snapshot field is out of range.
    #[error("invalid snapshot: {field}: expected {expected}")]
    InvalidSnapshot {
        /// The offending field.
        field: &'static str,
        /// What was expected, with the value found.
        expected: String,
    },
    /// A dataset argument is out of range.
    #[error("invalid dataset argument: {0}")]
    InvalidArgument(String),
    /// The output directory cannot take the run: a file, unwritable, or on a file system
    /// with too little space (the message names it).
    #[error("{0}")]
    OutputDir(std::io::Error),
    /// A file could not be read or written.
    #[error("{}: {error}", path.display())]
    Io {
        /// The file or directory.
        path: PathBuf,
        /// The underlying error.
        error: std::io::Error,
    },
    /// PNG encoding or decoding failed.
    #[error("{}: {error}", path.display())]
    Image {
        /// The image file.
        path: PathBuf,
        /// The underlying error.
        error: image::ImageError,
    },
    /// A JSON record could not be (de)serialised.
    #[error("{}: {error}", path.display())]
    Json {
        /// The JSON file.
        path: PathBuf,
        /// The underlying error.
        error: serde_json::Error,
    },
    /// The run was interrupted (Ctrl-C) between frames; complete frames are kept.
    #[error("interrupted after {done} of {total} frames; rerun the same command to resume")]
    Interrupted {
        /// Frames complete on disk in this shard.
        done: usize,
        /// Frames of this shard.
        total: usize,
    },
}

impl RenderError {
    /// Wraps an I/O error with the path it concerns.
    pub fn io(path: impl Into<PathBuf>, error: std::io::Error) -> Self {
        Self::Io {
            path: path.into(),
            error,
        }
    }
}
