//! Ground truth as every vision source sees it: the caps inside the shared region of
//! interest. A cap counts when it is visible (≥ 30 % of it showing, VOC's `difficult`
//! cut), at least [`MIN_BOX_PX`] on its shorter side and at least [`MIN_INSIDE_FRACTION`]
//! inside the region; other caps touching the region are *ignored* (neither a hit nor a
//! miss, VOC's difficult objects).

use super::detection::{BoxPx, ROI_RAW, area};
use crate::render::labels::CapLabel;

/// Shorter box side below which a cap is too small to count (raw px).
pub const MIN_BOX_PX: f32 = 6.0;
/// Fraction of a cap's box that must lie inside the region of interest.
pub const MIN_INSIDE_FRACTION: f32 = 0.6;
/// Visible fraction below which a cap is `difficult`.
pub const MIN_VISIBLE_FRACTION: f32 = 0.3;

/// The caps of one frame that count, and those to ignore, clipped to the region (raw px).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Truth {
    /// Caps a source should find.
    pub boxes: Vec<BoxPx>,
    /// Caps a source may find or not.
    pub ignore: Vec<BoxPx>,
    /// Distance of the nearest cap that counts (m).
    pub nearest_m: Option<f32>,
    /// Whether a cap that counts sits in glare.
    pub glare: bool,
}

impl Truth {
    /// The ground truth of a frame's cap labels.
    pub fn of(caps: &[CapLabel]) -> Self {
        let (x, y, w, h) = ROI_RAW;
        let roi = [x as f32, y as f32, (x + w) as f32, (y + h) as f32];
        let mut truth = Self::default();
        for cap in caps {
            let Some(b) = cap.bbox_px else { continue };
            let clipped = [
                b[0].max(roi[0]),
                b[1].max(roi[1]),
                b[2].min(roi[2]),
                b[3].min(roi[3]),
            ];
            let inside = area(&clipped);
            if inside <= 0.0 {
                continue;
            }
            let counts = cap.visible
                && cap.visible_fraction >= MIN_VISIBLE_FRACTION
                && (b[2] - b[0]).min(b[3] - b[1]) >= MIN_BOX_PX
                && inside >= MIN_INSIDE_FRACTION * area(&b);
            if counts {
                truth.boxes.push(clipped);
                truth.glare |= cap.glare;
                truth.nearest_m = Some(
                    truth
                        .nearest_m
                        .map_or(cap.distance_m, |d| d.min(cap.distance_m)),
                );
            } else {
                truth.ignore.push(clipped);
            }
        }
        truth
    }
}
