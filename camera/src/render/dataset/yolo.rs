//! YOLO txt labels in the layout Ultralytics documents: one label file per image, the image
//! path with its last `images/` replaced by `labels/` and its extension by `.txt`; one line
//! per visible cap, `class cx cy w h`, normalised to [0, 1] by the image's width and height;
//! and `data.yaml` naming the dataset root, the three splits' image directories and the
//! classes.

use std::fmt::Write;
use std::path::Path;

use super::scene::Split;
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

/// `data.yaml` for the dataset at the absolute path `root`: `path` (the root: Ultralytics
/// resolves a relative `path` against its working directory, so a moved dataset needs this
/// line edited), `train`, `val` and `test` (`images/{split}`, relative to `path`) and
/// `names` (class index → name).
pub fn data_yaml(root: &Path, classes: &[&str]) -> String {
    // A JSON string is a YAML double-quoted scalar: any path and name stay one value.
    let quote = |s: &str| serde_json::Value::from(s).to_string();
    let mut out = String::from(
        "# Ultralytics YOLO dataset written by `lagoon dataset` (images/{split}/*.png,\n\
         # labels/{split}/*.txt: class cx cy w h, normalised to the image size).\n",
    );
    // Writing to a String cannot fail.
    let _ = writeln!(out, "path: {}", quote(&root.to_string_lossy()));
    for split in Split::ALL.map(Split::name) {
        let _ = writeln!(out, "{split}: images/{split}");
    }
    let _ = writeln!(out, "names:");
    for (i, name) in classes.iter().enumerate() {
        let _ = writeln!(out, "  {i}: {}", quote(name));
    }
    out
}
