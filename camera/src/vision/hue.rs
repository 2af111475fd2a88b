//! Hue thresholding (thesis §2.5.4): crop the region of interest, convert to HSV, apply
//! CLAHE to the value channel, threshold red hue, and take the bounding box of the largest
//! blob that passes the minimum-size, large-and-high, longest-side, edge and cap-width
//! ([`CapSizePrior`]) rejections.
//!
//! CLAHE is OpenCV's algorithm (tile histograms clipped and redistributed, per-tile lookup
//! tables, bilinear interpolation between tiles), evaluated only at the pixels whose hue and
//! saturation are red: the value threshold is the only use of its output, so the other
//! pixels need no equalised value.

use opencv::core::{self, Mat, Rect, Scalar, Vec3b};
use opencv::imgproc;
use opencv::prelude::*;

use super::blobs::{Blob, blobs};
use super::detection::{Detection, ROI_RAW};
use super::error::VisionError;
use super::size_prior::CapSizePrior;
use crate::render::Sensor;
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
    /// Blobs with a box side longer than this are not a cap (a low red sun tints whole
    /// regions; a cap at the grasp line is ≈ 130 px) (raw px). Default 240.
    pub max_side_px: f32,
    /// Blobs reaching within this of the near (upright bottom) edge are the aPad's own dock
    /// prongs, not a cap (raw px). Default 2.
    pub near_edge_px: f32,
    /// Blobs reaching within this of the far edge of the region of interest are cut by it:
    /// buoys and far clutter more often than a cap (raw px). Default 2.
    pub far_edge_px: f32,
    /// Blobs wider than this prior admits at their row are red buoys or other large red
    /// things, not a cap. Default: the Kinect's RGB camera; `None` turns the check off.
    pub size_prior: Option<CapSizePrior>,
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
            max_side_px: 240.0,
            near_edge_px: 2.0,
            far_edge_px: 2.0,
            size_prior: Some(CapSizePrior::kinect(Sensor::Rgb)),
        }
    }
}

/// Histogram bins of an 8-bit channel.
const BINS: usize = 256;

/// CLAHE of an 8-bit square image, as OpenCV's `createCLAHE(clip, (tiles, tiles))` computes
/// it, with its lookup tables built once per frame and values looked up per pixel
/// (`camera/tests/vision_parts.rs` checks it against OpenCV's on rendered frames).
pub struct Clahe {
    clip_limit: f64,
    tiles: usize,
    /// Tile side (px).
    tile: usize,
    /// One 256-entry lookup table per tile, row-major over the tiles.
    luts: Vec<u8>,
    /// Per column: left tile, right tile and the right tile's weight.
    columns: Vec<(usize, usize, f32)>,
}

impl Clahe {
    /// CLAHE with OpenCV's `clipLimit` (≤ 0: no clipping) and `tiles × tiles` tiles over a
    /// `side × side` image; `tiles` must divide `side`.
    pub fn new(clip_limit: f64, tiles: usize, side: usize) -> Result<Self, VisionError> {
        if tiles == 0 || !side.is_multiple_of(tiles) {
            return Err(VisionError::InvalidParams(format!(
                "clahe_tiles {tiles} must divide the {side}-px region of interest"
            )));
        }
        let tile = side / tiles;
        let columns = (0..side).map(|x| Self::weights(x, tile, tiles)).collect();
        Ok(Self {
            clip_limit,
            tiles,
            tile,
            luts: vec![0; tiles * tiles * BINS],
            columns,
        })
    }

    /// The two tiles around pixel `x` along one axis and the second one's weight.
    fn weights(x: usize, tile: usize, tiles: usize) -> (usize, usize, f32) {
        let f = x as f32 * (1.0 / tile as f32) - 0.5;
        let lo = f.floor();
        let w = f - lo;
        let lo = lo as i64;
        let clamp = |t: i64| t.clamp(0, tiles as i64 - 1) as usize;
        (clamp(lo), clamp(lo + 1), w)
    }

    /// Builds the lookup tables from the value channel: byte `2` of every 3-byte pixel of
    /// `hsv` (row-major, `side × side`).
    pub fn prepare(&mut self, hsv: &[u8]) {
        let (tiles, tile) = (self.tiles, self.tile);
        let side = tiles * tile;
        let mut hist = vec![0u32; tiles * tiles * BINS];
        for (y, row) in hsv.chunks_exact(3 * side).enumerate() {
            let base = (y / tile) * tiles * BINS;
            for (tx, run) in row.chunks_exact(3 * tile).enumerate() {
                let h = &mut hist[base + tx * BINS..base + (tx + 1) * BINS];
                for px in run.chunks_exact(3) {
                    h[usize::from(px[2])] += 1;
                }
            }
        }
        let area = (tile * tile) as u32;
        let clip = if self.clip_limit > 0.0 {
            ((self.clip_limit * f64::from(area) / BINS as f64) as u32).max(1)
        } else {
            u32::MAX
        };
        let scale = (BINS - 1) as f32 / area as f32;
        for (h, lut) in hist
            .chunks_exact_mut(BINS)
            .zip(self.luts.chunks_exact_mut(BINS))
        {
            let mut clipped = 0;
            for v in h.iter_mut() {
                if *v > clip {
                    clipped += *v - clip;
                    *v = clip;
                }
            }
            let batch = clipped / BINS as u32;
            let mut residual = clipped as usize - batch as usize * BINS;
            h.iter_mut().for_each(|v| *v += batch);
            if let Some(step) = BINS.checked_div(residual) {
                let step = step.max(1);
                let mut i = 0;
                while i < BINS && residual > 0 {
                    h[i] += 1;
                    i += step;
                    residual -= 1;
                }
            }
            let mut sum = 0u32;
            for (v, out) in h.iter().zip(lut.iter_mut()) {
                sum += v;
                *out = (sum as f32 * scale).round_ties_even().min(255.0) as u8;
            }
        }
    }

    /// The equalised value of pixel `(x, y)` (px, column and row) whose value is `v`, after
    /// [`Self::prepare`].
    pub fn at(&self, x: usize, y: usize, v: u8) -> u8 {
        let (t1, t2, wy) = Self::weights(y, self.tile, self.tiles);
        let (c1, c2, wx) = self.columns[x];
        let lut = |ty: usize, tx: usize| {
            f32::from(self.luts[(ty * self.tiles + tx) * BINS + usize::from(v)])
        };
        let top = lut(t1, c1) * (1.0 - wx) + lut(t1, c2) * wx;
        let bottom = lut(t2, c1) * (1.0 - wx) + lut(t2, c2) * wx;
        (top * (1.0 - wy) + bottom * wy)
            .round_ties_even()
            .clamp(0.0, 255.0) as u8
    }
}

/// The hue thresholder; holds its CLAHE tables and per-frame buffers, reuse it across frames.
pub struct HueThresholder {
    params: HueParams,
    clahe: Clahe,
    /// The region of interest in HSV.
    hsv: Mat,
    /// The red mask (255 = red), 480 × 480.
    mask: Mat,
}

impl HueThresholder {
    /// A thresholder with `params`; `clahe_tiles` must divide the 480-px region of interest.
    pub fn new(params: HueParams) -> Result<Self, VisionError> {
        let (w, h) = (ROI_RAW.2 as i32, ROI_RAW.3 as i32);
        let tiles = usize::try_from(params.clahe_tiles).unwrap_or(0);
        Ok(Self {
            params,
            clahe: Clahe::new(params.clahe_clip_limit, tiles, ROI_RAW.2 as usize)?,
            hsv: Mat::default(),
            mask: Mat::new_rows_cols_with_default(h, w, core::CV_8UC1, Scalar::all(0.0))?,
        })
    }

    /// The settings.
    pub fn params(&self) -> &HueParams {
        &self.params
    }

    /// Finds the cap in a raw 640 × 480 RGB8 frame (row-major, 3 bytes per pixel).
    pub fn detect(&mut self, rgb: &[u8]) -> Result<Option<Detection>, VisionError> {
        let p = self.params;
        let best = blobs(self.red_mask(rgb)?)?
            .into_iter()
            .filter(|b| b.area_px >= p.min_area_px)
            .filter(|b| !(b.area_px > p.large_area_px && b.centre()[1] < p.large_above_e_y))
            .filter(|b| {
                let [x0, y0, x1, y1] = b.bbox_px;
                let far = (ROI_RAW.0 + ROI_RAW.2) as f32 - p.far_edge_px;
                (x1 - x0).max(y1 - y0) <= p.max_side_px
                    && x0 > ROI_RAW.0 as f32 + p.near_edge_px
                    && x1 < far
            })
            .filter(|b| p.size_prior.is_none_or(|s| s.admits(&b.bbox_px)))
            .max_by_key(|b| b.area_px);
        Ok(best.map(Blob::detection))
    }

    /// The binary red mask (255 = red) of the region of interest, 480 × 480: red hue and
    /// enough saturation in HSV, and enough value after CLAHE. The CLAHE tables are built
    /// only when some pixel is red in hue and saturation; buffers are reused across frames.
    pub fn red_mask(&mut self, rgb: &[u8]) -> Result<&Mat, VisionError> {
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
        imgproc::cvt_color(&roi, &mut self.hsv, imgproc::COLOR_RGB2HSV, 0)?;
        let p = self.params;
        let hsv = self.hsv.data_bytes()?;
        let mask = self.mask.data_bytes_mut()?;
        let mut any = false;
        for (m, px) in mask.iter_mut().zip(hsv.chunks_exact(3)) {
            let (hue, sat) = (f64::from(px[0]), f64::from(px[1]));
            let red = (hue <= p.hue_low_max || hue >= p.hue_high_min) && sat >= p.saturation_min;
            *m = u8::from(red) * 255;
            any |= red;
        }
        if any {
            self.clahe.prepare(hsv);
            let side = w as usize;
            for (i, m) in mask.iter_mut().enumerate().filter(|(_, m)| **m != 0) {
                let v = self.clahe.at(i % side, i / side, hsv[3 * i + 2]);
                if f64::from(v) < p.value_min {
                    *m = 0;
                }
            }
        }
        Ok(&self.mask)
    }
}
