//! Pre-processing: crop the region of interest of a raw frame, resize it to the model's
//! square input (bilinear, OpenCV's `INTER_LINEAR`, as `torch.nn.functional.interpolate`
//! with `align_corners=False` in training), replicate IR to three channels, and normalise
//! into an NCHW `f32` tensor.

use opencv::core::{Mat, Rect, Size, Vec3b};
use opencv::imgproc;
use opencv::prelude::*;

use super::config::DetectorConfig;
use crate::render::kinect::{HEIGHT, WIDTH};
use crate::vision::error::VisionError;

/// Fills `out` (`3 × S × S`, NCHW) from a raw 640 × 480 frame with `channels` 3 (RGB8) or
/// 1 (L8).
pub fn preprocess(
    pixels: &[u8],
    channels: usize,
    config: &DetectorConfig,
    out: &mut Vec<f32>,
) -> Result<(), VisionError> {
    let expected = (WIDTH * HEIGHT) as usize * channels;
    if !matches!(channels, 1 | 3) || pixels.len() != expected {
        return Err(VisionError::InvalidFrame {
            expected: format!("{WIDTH}×{HEIGHT} RGB8 or L8"),
            got: format!("{} bytes with {channels} channels", pixels.len()),
        });
    }
    let (rows, cols) = (HEIGHT as i32, WIDTH as i32);
    let frame = if channels == 3 {
        Mat::new_rows_cols_with_bytes::<Vec3b>(rows, cols, pixels)?
    } else {
        Mat::new_rows_cols_with_bytes::<u8>(rows, cols, pixels)?
    };
    let [x, y, w, h] = config.roi_raw.map(|v| v as i32);
    let roi = Mat::roi(&frame, Rect::new(x, y, w, h))?;
    let s = config.input_size as i32;
    let mut resized = Mat::default();
    imgproc::resize(
        &roi,
        &mut resized,
        Size::new(s, s),
        0.0,
        0.0,
        imgproc::INTER_LINEAR,
    )?;
    let bytes = resized.data_bytes()?;
    let plane = (s * s) as usize;
    out.clear();
    out.resize(3 * plane, 0.0);
    let (scale, offset) = (1.0 / (255.0 * config.std), config.mean / config.std);
    for (i, px) in bytes.chunks_exact(channels).enumerate() {
        for c in 0..3 {
            let v = px[if channels == 3 { c } else { 0 }];
            out[c * plane + i] = f32::from(v) * scale - offset;
        }
    }
    Ok(())
}
