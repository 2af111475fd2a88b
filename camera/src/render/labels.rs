//! Ground truth per frame from the id passes: for each aMussel cap in the field of view its
//! pixel box, visible fraction (hull, other objects, wave crests and water occlude it),
//! truncation, distance, bearing and a glare flag; plus the camera's pose and intrinsics.
//!
//! A cap pixel counts as visible when nothing is in front of it and no more than
//! [`crate::render::renderer::VISIBLE_DEPTH_M`] of water lies above it: the id pass draws the
//! water surface that much lower, so a cap awash is still seen, a sunk one is not.

use lagoon_engine::angles::wrap_pi;
use lagoon_engine::rapier3d::glamx::glam::Vec3;
use serde::{Deserialize, Serialize};

use super::kinect::{CameraPose, Intrinsics, Sensor, raw_to_upright};
use super::meshes::{cap_centre, cap_rim_points, object_id};
use super::renderer::Frame;
use super::snapshot::WorldSnapshot;

/// A cap counts as visible with at least this many pixels showing...
pub const MIN_VISIBLE_PIXELS: u32 = 4;
/// ...and at least this fraction of its unoccluded pixels.
pub const MIN_VISIBLE_FRACTION: f32 = 0.05;
/// An 8-bit value at or above this is saturated.
pub const SATURATED: u8 = 250;
/// Fraction of saturated pixels around (RGB: or white-saturated on) a cap that sets its glare flag.
pub const GLARE_FRACTION: f32 = 0.3;

/// A pixel box `[x_min, y_min, x_max, y_max]` in raw-frame pixel-edge coordinates
/// (a single pixel `(u, v)` is `[u, v, u + 1, v + 1]`).
pub type BoxPx = [f32; 4];

/// One aMussel cap in the field of view.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CapLabel {
    /// The aMussel's id.
    pub mussel_id: u32,
    /// Tight box of the cap's visible pixels; `None` when no pixel shows.
    pub bbox_px: Option<BoxPx>,
    /// Box of the pinhole projection of the cap's rims, unclipped (may extend past the image).
    pub projected_bbox_px: BoxPx,
    /// Pixels of the cap that show in the frame.
    pub visible_pixels: u32,
    /// Pixels the cap covers inside the image with nothing in front of it.
    pub unoccluded_pixels: u32,
    /// `visible_pixels / unoccluded_pixels` (0 when it covers none).
    pub visible_fraction: f32,
    /// Whether the cap counts as visible (see [`MIN_VISIBLE_PIXELS`], [`MIN_VISIBLE_FRACTION`]).
    pub visible: bool,
    /// The cap's projection crosses the image edge.
    pub truncated: bool,
    /// Distance from the optical centre to the cap centre (m).
    pub distance_m: f32,
    /// Horizontal bearing of the cap centre from the camera's heading (rad, positive left / CCW).
    pub bearing_rad: f32,
    /// Cap-centre projection in the upright view, scaled to [−1, 1] (x right, y down).
    pub upright_centre: [f32; 2],
    /// The cap sits in a saturated glare region.
    pub glare: bool,
}

/// All ground truth of one frame.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FrameLabels {
    /// Which camera.
    pub sensor: Sensor,
    /// Its intrinsics (raw sideways frame).
    pub intrinsics: Intrinsics,
    /// Its pose.
    pub camera: CameraPose,
    /// Caps whose projection touches the image, in snapshot order.
    pub caps: Vec<CapLabel>,
}

#[derive(Clone, Copy, Default)]
struct Tally {
    visible: u32,
    unoccluded: u32,
    bbox: Option<[u32; 4]>,
}

fn grow(bbox: &mut Option<[u32; 4]>, x: u32, y: u32) {
    *bbox = Some(match *bbox {
        None => [x, y, x + 1, y + 1],
        Some([x0, y0, x1, y1]) => [x0.min(x), y0.min(y), x1.max(x + 1), y1.max(y + 1)],
    });
}

fn cap_index(id: u32, n: usize) -> Option<usize> {
    let i = id.checked_sub(object_id::CAP)? as usize;
    (i < n).then_some(i)
}

/// Computes the labels of a frame rendered with ground truth. Returns `None` if the frame
/// has no id passes.
pub fn label_frame(snapshot: &WorldSnapshot, frame: &Frame) -> Option<FrameLabels> {
    let gt = frame.ground_truth.as_ref()?;
    let k = &frame.intrinsics;
    let (w, h) = (k.width, k.height);
    let n = snapshot.mussels.len();
    let mut tally = vec![Tally::default(); n];
    for y in 0..h {
        for x in 0..w {
            let p = (y * w + x) as usize;
            if let Some(i) = cap_index(gt.scene[p], n) {
                tally[i].visible += 1;
                grow(&mut tally[i].bbox, x, y);
            }
            if let Some(i) = cap_index(gt.caps_unoccluded[p], n) {
                tally[i].unoccluded += 1;
            }
        }
    }
    let cam_pos = Vec3::from_array(frame.camera.position_m);
    let axis = frame.camera.rotation().z_axis;
    let heading = axis.y.atan2(axis.x);
    let caps = snapshot
        .mussels
        .iter()
        .zip(&tally)
        .enumerate()
        .filter_map(|(i, (m, t))| {
            let projected = project_box(&frame.camera, k, &cap_rim_points(m, 64))?;
            let on_image = projected[2] > 0.0
                && projected[0] < w as f32
                && projected[3] > 0.0
                && projected[1] < h as f32;
            if !on_image && t.unoccluded == 0 {
                return None;
            }
            let centre = cap_centre(m);
            let rel = centre - cam_pos;
            let bearing = wrap_pi(rel.y.atan2(rel.x) - heading);
            let c = k
                .project(frame.camera.optical_from_world(centre))
                .unwrap_or([k.cx, k.cy]);
            let fraction = if t.unoccluded > 0 {
                t.visible as f32 / t.unoccluded as f32
            } else {
                0.0
            };
            let bbox = t.bbox.map(|b| b.map(|v| v as f32));
            Some(CapLabel {
                mussel_id: m.id,
                bbox_px: bbox,
                projected_bbox_px: projected,
                visible_pixels: t.visible,
                unoccluded_pixels: t.unoccluded,
                visible_fraction: fraction.min(1.0),
                visible: t.visible >= MIN_VISIBLE_PIXELS && fraction >= MIN_VISIBLE_FRACTION,
                truncated: projected[0] < 0.0
                    || projected[1] < 0.0
                    || projected[2] > w as f32
                    || projected[3] > h as f32,
                distance_m: rel.length(),
                bearing_rad: bearing,
                upright_centre: upright_normalised(c, k),
                glare: t.bbox.is_some_and(|b| {
                    in_glare(frame, gt.scene.as_slice(), b, object_id::CAP + i as u32)
                }),
            })
        })
        .collect();
    Some(FrameLabels {
        sensor: frame.sensor,
        intrinsics: *k,
        camera: frame.camera,
        caps,
    })
}

/// A raw-frame pixel position (px) in the upright view, scaled to [−1, 1] (x right, y down):
/// the coordinates of [`CapLabel::upright_centre`] and of the tracker.
pub fn upright_normalised(raw_px: [f32; 2], k: &Intrinsics) -> [f32; 2] {
    let [ux, uy] = raw_to_upright(raw_px, k);
    [
        2.0 * ux / k.height as f32 - 1.0,
        2.0 * uy / k.width as f32 - 1.0,
    ]
}

/// Box of the pinhole projections of world points; `None` if any is behind the camera.
pub fn project_box(camera: &CameraPose, k: &Intrinsics, points: &[Vec3]) -> Option<BoxPx> {
    let mut b = [
        f32::INFINITY,
        f32::INFINITY,
        f32::NEG_INFINITY,
        f32::NEG_INFINITY,
    ];
    for &p in points {
        let [u, v] = k.project(camera.optical_from_world(p))?;
        b = [b[0].min(u), b[1].min(v), b[2].max(u), b[3].max(v)];
    }
    Some(b)
}

/// Saturated pixels around the cap (box grown by half its size, at least 8 px), or for RGB
/// white-saturated pixels on the cap itself.
fn in_glare(frame: &Frame, ids: &[u32], [x0, y0, x1, y1]: [u32; 4], cap_id: u32) -> bool {
    let (w, h) = (frame.intrinsics.width, frame.intrinsics.height);
    let mx = ((x1 - x0) / 2).max(8);
    let my = ((y1 - y0) / 2).max(8);
    let (gx0, gy0, gx1, gy1) = (
        x0.saturating_sub(mx),
        y0.saturating_sub(my),
        (x1 + mx).min(w),
        (y1 + my).min(h),
    );
    let channels = if frame.sensor == Sensor::Rgb { 3 } else { 1 };
    let (mut around, mut around_sat, mut on, mut on_white) = (0u32, 0u32, 0u32, 0u32);
    for y in gy0..gy1 {
        for x in gx0..gx1 {
            let p = (y * w + x) as usize;
            let px = &frame.pixels[p * channels..(p + 1) * channels];
            let saturated = px.iter().all(|&c| c >= SATURATED);
            if ids[p] == cap_id {
                on += 1;
                on_white += u32::from(saturated);
            } else {
                around += 1;
                around_sat += u32::from(saturated);
            }
        }
    }
    let frac = |a: u32, b: u32| if b == 0 { 0.0 } else { a as f32 / b as f32 };
    frac(around_sat, around) >= GLARE_FRACTION
        || (channels == 3 && frac(on_white, on) >= GLARE_FRACTION)
}
