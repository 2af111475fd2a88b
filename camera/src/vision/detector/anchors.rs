//! SSD anchors and the box encoding, rebuilt from the model's config exactly as
//! `training/train.py` builds them: order level, row, column, size, aspect ratio.

use super::config::DetectorConfig;

/// One anchor `(cx, cy, w, h)` in detector-input pixels.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Anchor {
    /// Centre x (px).
    pub cx: f32,
    /// Centre y (px).
    pub cy: f32,
    /// Width (px).
    pub w: f32,
    /// Height (px).
    pub h: f32,
}

/// All anchors of the config, in the model's output order. Each cell of a level with
/// stride `s` is centred at `((col + ½) s, (row + ½) s)`; an anchor of size `z` and aspect
/// ratio `a = w / h` is `z √a` wide and `z / √a` high.
pub fn anchors(config: &DetectorConfig) -> Vec<Anchor> {
    let size = config.input_size as f32;
    let mut out = Vec::new();
    for level in &config.levels {
        let stride = level.stride as f32;
        let cells = (size / stride).ceil() as u32;
        for row in 0..cells {
            for col in 0..cells {
                let (cx, cy) = ((col as f32 + 0.5) * stride, (row as f32 + 0.5) * stride);
                for &z in &level.sizes {
                    for &a in &config.aspect_ratios {
                        out.push(Anchor {
                            cx,
                            cy,
                            w: z * a.sqrt(),
                            h: z / a.sqrt(),
                        });
                    }
                }
            }
        }
    }
    out
}

/// Decodes SSD offsets `(dx, dy, dw, dh)` against an anchor into a corner box
/// `[x0, y0, x1, y1]` (input px): centre `c + d·v₀·size`, size `size · exp(d·v₁)`
/// (`v` = the config's box variances; the exponent is capped at 6 as in training).
pub fn decode(delta: [f32; 4], anchor: &Anchor, variance: [f32; 2]) -> [f32; 4] {
    let cx = anchor.cx + delta[0] * variance[0] * anchor.w;
    let cy = anchor.cy + delta[1] * variance[0] * anchor.h;
    let w = anchor.w * (delta[2] * variance[1]).min(6.0).exp();
    let h = anchor.h * (delta[3] * variance[1]).min(6.0).exp();
    [cx - w / 2.0, cy - h / 2.0, cx + w / 2.0, cy + h / 2.0]
}
