//! Hue thresholding (thesis §2.5.4): crop the region of interest, convert to HSV, apply
//! CLAHE to the value channel, threshold red hue, and take the bounding box of the largest
//! blob that passes the minimum-size and large-and-high rejections.

use opencv::core::{self, Mat, Rect, Scalar, Size, Vec3b, Vector};
use opencv::imgproc::{self, CLAHETrait};

use super::blobs::{Blob, blobs};
use super::detection::{Detection, ROI_RAW};
use super::error::VisionError;
use crate::render::kinect::{HEIGHT, WIDTH};

/// Settings of the hue thresholder. Hue is OpenCV's 8-bit hue (0–180); S and V are 0–255.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HueParams {
    /// CLAHE clip limit. Default 2.
    pub clahe_clip_limit: f64,
    /// CLAHE tiles along each axis. Default 8.
    pub clahe_tiles: i32,
    /// Red hues are `[0, hue_low_max] ∪ [hue_high_min, 180]`. Defaults 10 and 170.
    pub hue_low_max: f64,
    /// See [`Self::hue_low_max`].
    pub hue_high_min: f64,
    /// Minimum saturation. Default 90.
    pub saturation_min: f64,
    /// Minimum value after CLAHE. Default 50.
    pub value_min: f64,
    /// Blobs smaller than this are noise (px). Default 30.
    pub min_area_px: i32,
    /// Blobs larger than this (px)...
    pub large_area_px: i32,
    /// ...with their centre above this upright `e_y` (−1 top, +1 bottom) are rejected.
    /// Defaults 4000 px and −0.2.
    pub large_above_e_y: f64,
}

impl Default for HueParams {
    fn default() -> Self {
        Self {
            clahe_clip_limit: 2.0,
            clahe_tiles: 8,
            hue_low_max: 10.0,
            hue_high_min: 170.0,
            saturation_min: 90.0,
            value_min: 50.0,
            min_area_px: 30,
            large_area_px: 4000,
            large_above_e_y: -0.2,
        }
    }
}

/// The hue thresholder; holds its CLAHE instance, reuse it across frames.
pub struct HueThresholder {
    params: HueParams,
    clahe: core::Ptr<imgproc::CLAHE>,
}

impl HueThresholder {
    /// A thresholder with `params`.
    pub fn new(params: HueParams) -> Result<Self, VisionError> {
        let tiles = Size::new(params.clahe_tiles, params.clahe_tiles);
        Ok(Self {
            params,
            clahe: imgproc::create_clahe(params.clahe_clip_limit, tiles)?,
        })
    }

    /// The settings.
    pub fn params(&self) -> &HueParams {
        &self.params
    }

    /// Finds the cap in a raw 640 × 480 RGB8 frame (row-major, 3 bytes per pixel).
    pub fn detect(&mut self, rgb: &[u8]) -> Result<Option<Detection>, VisionError> {
        let mask = self.red_mask(rgb)?;
        let p = self.params;
        let best = blobs(&mask)?
            .into_iter()
            .filter(|b| b.area_px >= p.min_area_px)
            .filter(|b| !(b.area_px > p.large_area_px && b.centre()[1] < p.large_above_e_y))
            .max_by_key(|b| b.area_px);
        Ok(best.map(Blob::detection))
    }

    /// The binary red mask (255 = red) of the region of interest, 480 × 480.
    pub fn red_mask(&mut self, rgb: &[u8]) -> Result<Mat, VisionError> {
        let expected = (WIDTH * HEIGHT * 3) as usize;
        if rgb.len() != expected {
            return Err(VisionError::InvalidFrame {
                expected: format!("{WIDTH}×{HEIGHT} RGB8 ({expected} bytes)"),
                got: format!("{} bytes", rgb.len()),
            });
        }
        let frame = Mat::new_rows_cols_with_bytes::<Vec3b>(HEIGHT as i32, WIDTH as i32, rgb)?;
        let (x, y, w, h) = ROI_RAW;
        let roi = Mat::roi(&frame, Rect::new(x as i32, y as i32, w as i32, h as i32))?;
        let mut hsv = Mat::default();
        imgproc::cvt_color(&roi, &mut hsv, imgproc::COLOR_RGB2HSV, 0)?;
        let mut channels = Vector::<Mat>::new();
        core::split(&hsv, &mut channels)?;
        let mut value = Mat::default();
        self.clahe.apply(&channels.get(2)?, &mut value)?;
        channels.set(2, value)?;
        core::merge(&channels, &mut hsv)?;
        let p = self.params;
        let (mut low, mut high, mut mask) = (Mat::default(), Mat::default(), Mat::default());
        core::in_range(
            &hsv,
            &Scalar::new(0.0, p.saturation_min, p.value_min, 0.0),
            &Scalar::new(p.hue_low_max, 255.0, 255.0, 0.0),
            &mut low,
        )?;
        core::in_range(
            &hsv,
            &Scalar::new(p.hue_high_min, p.saturation_min, p.value_min, 0.0),
            &Scalar::new(180.0, 255.0, 255.0, 0.0),
            &mut high,
        )?;
        core::bitwise_or(&low, &high, &mut mask, &core::no_array())?;
        Ok(mask)
    }
}
