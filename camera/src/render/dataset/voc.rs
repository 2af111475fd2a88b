//! Pascal VOC XML in the LabelImg layout, one file per image. Boxes are 1-based inclusive
//! pixel indices, as LabelImg and the VOC devkit use.

use std::fmt::Write;

use crate::render::labels::FrameLabels;

/// Objects whose visible fraction is below this are marked `difficult`.
pub const DIFFICULT_BELOW: f32 = 0.3;

fn escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

/// The XML for an image `folder/filename` of `depth` channels.
pub fn annotation(
    folder: &str,
    filename: &str,
    depth: u32,
    labels: &FrameLabels,
    class: &str,
) -> String {
    let k = &labels.intrinsics;
    let mut x = String::new();
    // Writing to a String cannot fail.
    let _ = writeln!(x, "<annotation>");
    let _ = writeln!(x, "\t<folder>{}</folder>", escape(folder));
    let _ = writeln!(x, "\t<filename>{}</filename>", escape(filename));
    let _ = writeln!(x, "\t<path>{}/{}</path>", escape(folder), escape(filename));
    let _ = writeln!(
        x,
        "\t<source>\n\t\t<database>Lagoon synthetic Kinect</database>\n\t</source>"
    );
    let _ = writeln!(
        x,
        "\t<size>\n\t\t<width>{}</width>\n\t\t<height>{}</height>\n\t\t<depth>{depth}</depth>\n\t</size>",
        k.width, k.height
    );
    let _ = writeln!(x, "\t<segmented>0</segmented>");
    for cap in labels.caps.iter().filter(|c| c.visible) {
        let Some([x0, y0, x1, y1]) = cap.bbox_px else {
            continue;
        };
        let difficult = cap.visible_fraction < DIFFICULT_BELOW || cap.glare;
        let _ = writeln!(x, "\t<object>");
        let _ = writeln!(x, "\t\t<name>{}</name>", escape(class));
        let _ = writeln!(x, "\t\t<pose>Unspecified</pose>");
        let _ = writeln!(x, "\t\t<truncated>{}</truncated>", u8::from(cap.truncated));
        let _ = writeln!(x, "\t\t<difficult>{}</difficult>", u8::from(difficult));
        let _ = writeln!(
            x,
            "\t\t<bndbox>\n\t\t\t<xmin>{}</xmin>\n\t\t\t<ymin>{}</ymin>\n\t\t\t<xmax>{}</xmax>\n\t\t\t<ymax>{}</ymax>\n\t\t</bndbox>",
            x0 as u32 + 1,
            y0 as u32 + 1,
            x1 as u32,
            y1 as u32
        );
        let _ = writeln!(x, "\t</object>");
    }
    let _ = writeln!(x, "</annotation>");
    x
}
