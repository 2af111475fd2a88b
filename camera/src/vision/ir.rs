//! IR intensity thresholding (thesis §2.5.3): blur the greyscale IR frame mildly, take its
//! maximum, keep the pixels within a fraction of it, and take the bounding box of the
//! largest bright blob. The same region of interest as the other sources; blobs larger than
//! a cap can be at docking range (the aPad's own hull, lit by the projector) and blobs at the
//! near edge of the image (the dock's prongs) are rejected.

use opencv::core::{self, Mat, Rect, Scalar, Size};
use opencv::imgproc;
use opencv::prelude::*;

use super::blobs::blobs;
use super::detection::{Detection, ROI_RAW};
use super::error::VisionError;
use crate::render::kinect::{HEIGHT, WIDTH};

/// Thresholding passes before giving up (each blanks the blobs too large to be a cap).
const MAX_PASSES: usize = 3;

/// Settings of the IR thresholder.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct IrParams {
    /// Gaussian blur kernel size (px, odd). Default 5.
    pub blur_kernel_px: i32,
    /// Pixels at or above `threshold_fraction × max` are bright. Default 0.8.
    pub threshold_fraction: f64,
    /// No detection when the maximum is below this (0–255): nothing lit. Default 60.
    pub min_peak: f64,
    /// Blobs smaller than this are noise (px). Default 20.
    pub min_area_px: i32,
    /// Blobs larger than this are not a cap (px). Default 12000.
    pub max_area_px: i32,
    /// Blobs reaching within this of the near (upright bottom) edge are the aPad's own dock
    /// prongs, lit by the projector, not a cap (raw px). Default 2.
    pub near_edge_px: f32,
}

impl Default for IrParams {
    fn default() -> Self {
        Self {
            blur_kernel_px: 5,
            threshold_fraction: 0.8,
            min_peak: 60.0,
            min_area_px: 20,
            max_area_px: 12000,
            near_edge_px: 2.0,
        }
    }
}

/// The IR thresholder.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct IrThresholder {
    /// Its settings.
    pub params: IrParams,
}

impl IrThresholder {
    /// Finds the cap in a raw 640 × 480 L8 IR frame (row-major, one byte per pixel).
    pub fn detect(&self, ir: &[u8]) -> Result<Option<Detection>, VisionError> {
        let expected = (WIDTH * HEIGHT) as usize;
        if ir.len() != expected {
            return Err(VisionError::InvalidFrame {
                expected: format!("{WIDTH}×{HEIGHT} L8 ({expected} bytes)"),
                got: format!("{} bytes", ir.len()),
            });
        }
        let p = self.params;
        let frame = Mat::new_rows_cols_with_bytes::<u8>(HEIGHT as i32, WIDTH as i32, ir)?;
        let (x, y, w, h) = ROI_RAW;
        let (ox, oy) = (x as i32, y as i32);
        let roi = Mat::roi(&frame, Rect::new(ox, oy, w as i32, h as i32))?;
        let mut blurred = Mat::default();
        let k = Size::new(p.blur_kernel_px, p.blur_kernel_px);
        imgproc::gaussian_blur(&roi, &mut blurred, k, 0.0, 0.0, core::BORDER_DEFAULT)?;
        // The aPad's own hull can be the brightest thing in view: when every bright blob is
        // too large, blank those blobs' boxes and threshold again against the next maximum.
        for _ in 0..MAX_PASSES {
            let mut peak = 0.0;
            core::min_max_loc(
                &blurred,
                None,
                Some(&mut peak),
                None,
                None,
                &core::no_array(),
            )?;
            if peak < p.min_peak {
                return Ok(None);
            }
            let mut mask = Mat::default();
            let t = p.threshold_fraction * peak;
            imgproc::threshold(&blurred, &mut mask, t - 0.5, 255.0, imgproc::THRESH_BINARY)?;
            let found = blobs(&mask)?;
            let best = found
                .iter()
                .filter(|b| (p.min_area_px..=p.max_area_px).contains(&b.area_px))
                .filter(|b| b.bbox_px[0] > ROI_RAW.0 as f32 + p.near_edge_px)
                .max_by_key(|b| b.area_px);
            if let Some(b) = best {
                return Ok(Some(b.detection()));
            }
            for b in found.iter().filter(|b| b.area_px > p.max_area_px) {
                let [x0, y0, x1, y1] = b.bbox_px.map(|v| v as i32);
                let r = Rect::new(x0 - ox, y0 - oy, x1 - x0, y1 - y0);
                Mat::roi_mut(&mut blurred, r)?.set_to(&Scalar::all(0.0), &core::no_array())?;
            }
        }
        Ok(None)
    }
}
