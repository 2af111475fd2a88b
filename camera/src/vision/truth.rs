//! Ground truth as every vision source sees it: the caps inside the shared region of
//! interest. A cap counts when it is visible (≥ 30 % of it showing, VOC's `difficult`
//! cut), at least [`MIN_BOX_PX`] on its shorter side and at least [`MIN_INSIDE_FRACTION`]
//! inside the region; other caps touching the region are *ignored* (neither a hit nor a
//! miss, VOC's difficult objects). A cap in frame whose every pixel is hidden (by water or
//! the hull) is ignored over its projected box: a cap a few centimetres under the surface
//! still shows through the water in the image, so a source finding it is not wrong.
//!
//! A detection on an ignored cap is one that lies at least half inside its region
//! ([`Truth::ignore_regions`]: the box with a margin of a quarter of its size, so the
//! detector's few-pixel-wider box on a far cap counts too): pycocotools' rule for `iscrowd`
//! regions, which is how a dataset's `coco/evaluation.json` carries them.

use super::detection::{BoxPx, ROI_RAW, area};
use crate::render::labels::CapLabel;

/// Shorter box side below which a cap is too small to count (raw px).
pub const MIN_BOX_PX: f32 = 6.0;
/// Fraction of a cap's box that must lie inside the region of interest.
pub const MIN_INSIDE_FRACTION: f32 = 0.6;
/// Visible fraction below which a cap is `difficult`.
pub const MIN_VISIBLE_FRACTION: f32 = 0.3;
/// Margin of an ignored cap's region on each side, as a fraction of its box's width (left
/// and right) and height (top and bottom).
pub const IGNORE_MARGIN_FRACTION: f32 = 0.25;

/// The region of interest `[x0, y0, x1, y1]` (raw px).
fn roi() -> BoxPx {
    let (x, y, w, h) = ROI_RAW;
    [x as f32, y as f32, (x + w) as f32, (y + h) as f32]
}

/// `b` clipped to `region`.
fn clip(b: &BoxPx, region: &BoxPx) -> BoxPx {
    [
        b[0].max(region[0]),
        b[1].max(region[1]),
        b[2].min(region[2]),
        b[3].min(region[3]),
    ]
}

/// The caps of one frame that count, and those to ignore, clipped to the region (raw px).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Truth {
    /// Caps a source should find.
    pub boxes: Vec<BoxPx>,
    /// Caps a source may find or not (their boxes; see [`Truth::ignore_regions`]).
    pub ignore: Vec<BoxPx>,
    /// Distance of the nearest cap that counts (m).
    pub nearest_m: Option<f32>,
    /// Whether a cap that counts sits in glare.
    pub glare: bool,
}

impl Truth {
    /// The ground truth of a frame's cap labels.
    pub fn of(caps: &[CapLabel]) -> Self {
        let roi = roi();
        let mut truth = Self::default();
        for cap in caps {
            let hidden = (cap.unoccluded_pixels > 0).then_some(cap.projected_bbox_px);
            let Some(b) = cap.bbox_px.or(hidden) else {
                continue;
            };
            let clipped = clip(&b, &roi);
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

    /// The regions of the ignored caps, where a detection that matches no cap that counts
    /// and lies at least half inside one counts for nothing: each box grown by
    /// [`IGNORE_MARGIN_FRACTION`] of its width and height on every side, clipped to the
    /// region of interest (raw px).
    pub fn ignore_regions(&self) -> Vec<BoxPx> {
        let roi = roi();
        self.ignore
            .iter()
            .map(|b| {
                let mx = IGNORE_MARGIN_FRACTION * (b[2] - b[0]);
                let my = IGNORE_MARGIN_FRACTION * (b[3] - b[1]);
                clip(&[b[0] - mx, b[1] - my, b[2] + mx, b[3] + my], &roi)
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cap(bbox: Option<BoxPx>, visible: u32, unoccluded: u32) -> CapLabel {
        let fraction = if unoccluded > 0 {
            visible as f32 / unoccluded as f32
        } else {
            0.0
        };
        CapLabel {
            mussel_id: 0,
            bbox_px: bbox,
            projected_bbox_px: [100.0, 100.0, 120.0, 140.0],
            visible_pixels: visible,
            unoccluded_pixels: unoccluded,
            visible_fraction: fraction,
            visible: visible >= 4 && fraction >= 0.05,
            truncated: false,
            distance_m: 2.0,
            bearing_rad: 0.0,
            upright_centre: [0.0, 0.0],
            glare: false,
        }
    }

    #[test]
    fn visible_caps_count_and_hidden_caps_in_frame_are_ignored() {
        let shown = cap(Some([100.0, 100.0, 120.0, 140.0]), 600, 600);
        let under_water = cap(None, 0, 600);
        let outside = cap(None, 0, 0);
        let truth = Truth::of(&[shown, under_water, outside]);
        assert_eq!(truth.boxes, vec![[100.0, 100.0, 120.0, 140.0]]);
        assert_eq!(truth.ignore, vec![[100.0, 100.0, 120.0, 140.0]]);
        assert_eq!(truth.nearest_m, Some(2.0));
        // A quarter of the box's width and height on each side.
        assert_eq!(truth.ignore_regions(), vec![[95.0, 90.0, 125.0, 150.0]]);
    }

    #[test]
    fn ignore_regions_stay_inside_the_region_of_interest() {
        let truth = Truth {
            ignore: vec![[0.0, 460.0, 40.0, 480.0]],
            ..Truth::default()
        };
        let [x0, _, _, y1] = roi();
        assert_eq!((x0, y1), (0.0, 480.0));
        assert_eq!(truth.ignore_regions(), vec![[0.0, 455.0, 50.0, 480.0]]);
    }

    #[test]
    fn small_or_mostly_hidden_caps_are_ignored() {
        let tiny = cap(Some([100.0, 100.0, 104.0, 140.0]), 100, 100);
        let mostly_hidden = cap(Some([100.0, 100.0, 120.0, 140.0]), 100, 600);
        let truth = Truth::of(&[tiny, mostly_hidden]);
        assert!(truth.boxes.is_empty());
        assert_eq!(truth.ignore.len(), 2);
        assert_eq!(truth.nearest_m, None);
    }
}
