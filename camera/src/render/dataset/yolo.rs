//! YOLO txt labels: one line per visible cap, `class cx cy w h`, normalised to [0, 1].

use std::fmt::Write;

use crate::render::labels::FrameLabels;

/// The label file's text (empty for a frame without visible caps).
pub fn labels_txt(labels: &FrameLabels, class_index: u32) -> String {
    let (w, h) = (
        labels.intrinsics.width as f32,
        labels.intrinsics.height as f32,
    );
    let mut out = String::new();
    for cap in labels.caps.iter().filter(|c| c.visible) {
        let Some([x0, y0, x1, y1]) = cap.bbox_px else {
            continue;
        };
        // Writing to a String cannot fail.
        let _ = writeln!(
            out,
            "{class_index} {:.6} {:.6} {:.6} {:.6}",
            (x0 + x1) / 2.0 / w,
            (y0 + y1) / 2.0 / h,
            (x1 - x0) / w,
            (y1 - y0) / h
        );
    }
    out
}
