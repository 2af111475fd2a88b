//! The aPad's own docks and hull in the Kinect's view, as a fixed pixel mask of the raw
//! frame. The camera is rigid on its pan mount, so once panned over a dock the prongs sit
//! in the same pixels every frame; under its own IR illuminator the delrin is the brightest
//! thing in view and would outshine a cap. A real system draws this mask once; Lagoon takes
//! it from one ground-truth ID pass after the pan stops (calibration of the vessel itself,
//! never of the target).

use crate::render::Frame;
use crate::render::meshes::object_id;
use crate::vision::Detection;

/// Margin around the own parts (px): the IR blur and the hull's motion blur spread them.
const DILATE_PX: usize = 6;

/// Raw-frame pixels that show the aPad itself.
#[derive(Clone, Debug, PartialEq)]
pub struct OwnMask {
    masked: Vec<bool>,
    width: usize,
}

impl OwnMask {
    /// The mask from a frame rendered with its ground-truth passes; `None` without them.
    pub fn from_frame(frame: &Frame) -> Option<Self> {
        let ids = &frame.ground_truth.as_ref()?.scene;
        let (w, h) = (
            frame.intrinsics.width as usize,
            frame.intrinsics.height as usize,
        );
        let mut masked = vec![false; w * h];
        for y in 0..h {
            for x in 0..w {
                if ids[y * w + x] == object_id::APAD {
                    for yy in y.saturating_sub(DILATE_PX)..(y + DILATE_PX + 1).min(h) {
                        let row = yy * w;
                        masked[row + x.saturating_sub(DILATE_PX)..row + (x + DILATE_PX + 1).min(w)]
                            .fill(true);
                    }
                }
            }
        }
        Some(Self { masked, width: w })
    }

    /// Blanks the masked pixels of a one-byte-per-pixel frame (IR).
    pub fn blank(&self, pixels: &mut [u8]) {
        for (p, &m) in pixels.iter_mut().zip(&self.masked) {
            if m {
                *p = 0;
            }
        }
    }

    /// Whether a detection's box centre lies on the aPad itself.
    pub fn covers(&self, d: &Detection) -> bool {
        let [x0, y0, x1, y1] = d.bbox_px;
        let (x, y) = (((x0 + x1) / 2.0) as usize, ((y0 + y1) / 2.0) as usize);
        self.masked
            .get(y * self.width + x.min(self.width - 1))
            .copied()
            .unwrap_or(false)
    }
}
