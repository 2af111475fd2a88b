//! PNG encoding of frames and atomic file writes (temp file + rename).

use std::fs;
use std::io::Write;
use std::path::{Path, PathBuf};

use image::ImageEncoder;
use image::codecs::png::{CompressionType, FilterType, PngEncoder};

use super::error::RenderError;
use super::kinect::Sensor;
use super::renderer::Frame;

/// Prefix of temporary files; a file with it is never part of a dataset.
pub const TEMP_PREFIX: &str = ".partial-";

/// The frame as an `image` buffer: RGB8 or L8.
pub fn frame_image(frame: &Frame) -> Result<image::DynamicImage, RenderError> {
    let (w, h) = (frame.intrinsics.width, frame.intrinsics.height);
    let pixels = frame.pixels.clone();
    let len = pixels.len();
    match frame.sensor {
        Sensor::Rgb => image::RgbImage::from_raw(w, h, pixels).map(image::DynamicImage::ImageRgb8),
        Sensor::Ir => image::GrayImage::from_raw(w, h, pixels).map(image::DynamicImage::ImageLuma8),
    }
    .ok_or_else(|| {
        RenderError::Readback(format!(
            "a {w} × {h} {:?} frame with {len} bytes",
            frame.sensor
        ))
    })
}

/// Encodes an image as PNG with fast compression (deterministic bytes).
pub fn encode_png(
    img: &image::DynamicImage,
    path_for_errors: &Path,
) -> Result<Vec<u8>, RenderError> {
    let mut out = Vec::new();
    PngEncoder::new_with_quality(&mut out, CompressionType::Fast, FilterType::Sub)
        .write_image(
            img.as_bytes(),
            img.width(),
            img.height(),
            img.color().into(),
        )
        .map_err(|error| RenderError::Image {
            path: path_for_errors.to_path_buf(),
            error,
        })?;
    Ok(out)
}

/// Reads a PNG file.
pub fn read_png(path: &Path) -> Result<image::DynamicImage, RenderError> {
    image::open(path).map_err(|error| RenderError::Image {
        path: path.to_path_buf(),
        error,
    })
}

/// The temporary sibling of `path` used by [`write_atomic`].
pub fn temp_path(path: &Path) -> PathBuf {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    path.with_file_name(format!("{TEMP_PREFIX}{name}"))
}

/// Writes `bytes` to `path` atomically: a temporary sibling is written and renamed over
/// `path`, so a killed process leaves `path` with its old content or the new one, never a
/// part (not synced to disk: a power cut may still lose recent files).
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), RenderError> {
    let tmp = temp_path(path);
    let mut f = fs::File::create(&tmp).map_err(|e| RenderError::io(&tmp, e))?;
    f.write_all(bytes).map_err(|e| RenderError::io(&tmp, e))?;
    drop(f);
    fs::rename(&tmp, path).map_err(|e| RenderError::io(path, e))
}
