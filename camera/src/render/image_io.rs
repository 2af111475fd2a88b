//! PNG encoding of frames, and the workspace's atomic file writes with the renderer's error.

use std::path::Path;

use image::ImageEncoder;
use image::codecs::png::{CompressionType, FilterType, PngEncoder};

use super::error::RenderError;
use super::kinect::Sensor;
use super::renderer::Frame;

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

/// [`lagoon_output::write_atomic`] (hidden temporary file beside `path`, fsync, rename) with
/// its error as a [`RenderError`] naming `path`.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), RenderError> {
    lagoon_output::write_atomic(path, bytes).map_err(|e| RenderError::io(path, e))
}
