//! COCO detection JSON, one file per split, built from the frame records.

use serde::Serialize;

use super::manifest::FrameRecord;

#[derive(Serialize)]
struct Image<'a> {
    id: u64,
    file_name: &'a str,
    width: u32,
    height: u32,
}

#[derive(Serialize)]
struct Annotation {
    id: u64,
    image_id: u64,
    category_id: u32,
    /// `[x, y, width, height]` in pixels.
    bbox: [f32; 4],
    area: f32,
    iscrowd: u8,
    /// Visible fraction of the cap (0–1), an extension field.
    visible_fraction: f32,
    truncated: bool,
    glare: bool,
}

#[derive(Serialize)]
struct Category<'a> {
    id: u32,
    name: &'a str,
    supercategory: &'a str,
}

#[derive(Serialize)]
struct Coco<'a> {
    images: Vec<Image<'a>>,
    annotations: Vec<Annotation>,
    categories: [Category<'a>; 1],
}

/// The COCO JSON of `records` (already in frame order); image ids are frame indices and
/// annotation ids `index · 16 + cap number`.
pub fn to_json(records: &[&FrameRecord], class: &str) -> Result<Vec<u8>, serde_json::Error> {
    let mut coco = Coco {
        images: Vec::new(),
        annotations: Vec::new(),
        categories: [Category {
            id: 1,
            name: class,
            supercategory: "robot",
        }],
    };
    for r in records {
        let k = &r.labels.intrinsics;
        coco.images.push(Image {
            id: r.index,
            file_name: &r.image,
            width: k.width,
            height: k.height,
        });
        for (n, cap) in r.labels.caps.iter().filter(|c| c.visible).enumerate() {
            let Some([x0, y0, x1, y1]) = cap.bbox_px else {
                continue;
            };
            coco.annotations.push(Annotation {
                id: r.index * 16 + n as u64,
                image_id: r.index,
                category_id: 1,
                bbox: [x0, y0, x1 - x0, y1 - y0],
                area: (x1 - x0) * (y1 - y0),
                iscrowd: 0,
                visible_fraction: cap.visible_fraction,
                truncated: cap.truncated,
                glare: cap.glare,
            });
        }
    }
    serde_json::to_vec(&coco)
}
