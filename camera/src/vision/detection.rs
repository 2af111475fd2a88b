//! What a detector reports, the region of interest every source shares, and the mapping
//! from raw sideways pixels to normalised upright coordinates.
//!
//! The raw Kinect frame is 640 × 480 with scene-up along raw +x
//! ([`crate::render::kinect::raw_to_upright`]). The upright view is 480 wide and 640 high;
//! its far (upper) 25 % is the raw frame's right-most 160 columns, so the region of interest
//! is raw columns `[0, 480)`, all rows: a 480 × 480 square.

use crate::render::kinect::{HEIGHT, WIDTH};

/// A pixel box `[x_min, y_min, x_max, y_max]` in raw-frame pixel-edge coordinates.
pub type BoxPx = [f32; 4];

/// Fraction of the upright image height kept by the region of interest (the near part).
pub const ROI_KEEP_FRACTION: f32 = 0.75;

/// The region of interest in raw pixels: `(x, y, width, height)`.
pub const ROI_RAW: (u32, u32, u32, u32) = (0, 0, (WIDTH as f32 * ROI_KEEP_FRACTION) as u32, HEIGHT);

/// One cap found in a frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Detection {
    /// Box in raw-frame pixels.
    pub bbox_px: BoxPx,
    /// Confidence in [0, 1] (1 for the thresholders).
    pub score: f32,
}

impl Detection {
    /// The box centre in normalised upright coordinates `[e_x, e_y]` ([−1, 1], y down).
    pub fn centre(&self) -> [f64; 2] {
        let [x0, y0, x1, y1] = self.bbox_px;
        raw_to_normalised([(x0 + x1) / 2.0, (y0 + y1) / 2.0])
    }
}

/// A raw-frame pixel position `(u, v)` as normalised upright coordinates `[e_x, e_y]`:
/// upright `(x, y) = (v, 640 − u)`, then `e = 2 (x, y) / (480, 640) − 1`.
pub fn raw_to_normalised([u, v]: [f32; 2]) -> [f64; 2] {
    let (w, h) = (f64::from(WIDTH), f64::from(HEIGHT));
    let (x, y) = (f64::from(v), w - f64::from(u));
    [2.0 * x / h - 1.0, 2.0 * y / w - 1.0]
}

/// The inverse of [`raw_to_normalised`]: normalised upright `[e_x, e_y]` to a raw-frame pixel
/// position `(u, v)`.
pub fn normalised_to_raw([ex, ey]: [f64; 2]) -> [f32; 2] {
    let (w, h) = (f64::from(WIDTH), f64::from(HEIGHT));
    let (x, y) = ((ex + 1.0) * h / 2.0, (ey + 1.0) * w / 2.0);
    [(w - y) as f32, x as f32]
}

/// Intersection over union of two boxes (0 when either is empty).
pub fn iou(a: &BoxPx, b: &BoxPx) -> f32 {
    let iw = (a[2].min(b[2]) - a[0].max(b[0])).max(0.0);
    let ih = (a[3].min(b[3]) - a[1].max(b[1])).max(0.0);
    let inter = iw * ih;
    let union = area(a) + area(b) - inter;
    if union > 0.0 { inter / union } else { 0.0 }
}

/// Area of a box (px²); 0 when inverted.
pub fn area(b: &BoxPx) -> f32 {
    (b[2] - b[0]).max(0.0) * (b[3] - b[1]).max(0.0)
}
