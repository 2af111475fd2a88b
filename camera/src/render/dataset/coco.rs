//! COCO detection JSON built from the frame records, as pycocotools reads it:
//! `coco/instances_{split}.json` (every visible cap, the training labels) and
//! `coco/evaluation.json` (the ground truth `lagoon eval-vision` scores against).
//!
//! Ids: an image's id is its frame index; annotation ids start at 1 (pycocotools takes a
//! detection matched to annotation id 0 for unmatched) and number every annotation of the
//! dataset in frame order, so they are unique across the split files and do not depend on
//! shards or on how many caps a frame shows. Boxes are `[x, y, width, height]` in raw-frame
//! pixels (x along the sensor's 640 px axis, y along its 480 px axis, origin at the top-left
//! corner of the top-left pixel); areas in px².

use serde::Serialize;

use super::manifest::FrameRecord;
use super::scene::Split;
use crate::vision::detection::BoxPx;
use crate::vision::truth::Truth;

/// The one category's id.
pub const CATEGORY_ID: u32 = 1;
/// The evaluation ground truth's path in a dataset directory.
pub const EVALUATION_FILE: &str = "coco/evaluation.json";
/// Id of the one licence entry, which every image refers to.
const LICENSE_ID: u32 = 1;

/// The `info` entry of every COCO file of a dataset. No creation date: a dataset's bytes
/// depend only on its scene, seed, frame count and generator.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Info {
    /// What the dataset is (scene, seed, frame count).
    pub description: String,
    /// Generator name and version.
    pub version: String,
    /// Who made it.
    pub contributor: String,
}

#[derive(Serialize)]
struct License {
    id: u32,
    name: &'static str,
    url: &'static str,
}

#[derive(Serialize)]
struct Image<'a> {
    id: u64,
    license: u32,
    file_name: &'a str,
    /// px.
    width: u32,
    /// px.
    height: u32,
    /// `rgb` or `ir`, an extension field (eval-vision scores IR thresholding on the IR
    /// frames and hue on the RGB ones).
    sensor: &'static str,
}

#[derive(Serialize)]
struct Annotation {
    id: u64,
    image_id: u64,
    category_id: u32,
    /// `[x, y, width, height]` (px).
    bbox: [f32; 4],
    /// px².
    area: f32,
    /// 1: an ignored cap's region, where detections count for nothing (pycocotools' crowd
    /// rule: a detection matching no counted cap that lies at least half inside it is
    /// ignored).
    iscrowd: u8,
    /// Visible fraction of the cap (0–1), an extension field (instances files only).
    #[serde(skip_serializing_if = "Option::is_none")]
    visible_fraction: Option<f32>,
    /// Whether the cap is cut by the frame's edge (instances files only).
    #[serde(skip_serializing_if = "Option::is_none")]
    truncated: Option<bool>,
    /// Whether the cap sits in glare (instances files only).
    #[serde(skip_serializing_if = "Option::is_none")]
    glare: Option<bool>,
}

impl Annotation {
    /// A plain annotation of box `[x0, y0, x1, y1]` (px).
    fn of_box(id: u64, image_id: u64, [x0, y0, x1, y1]: BoxPx, iscrowd: bool) -> Self {
        Self {
            id,
            image_id,
            category_id: CATEGORY_ID,
            bbox: [x0, y0, x1 - x0, y1 - y0],
            area: (x1 - x0) * (y1 - y0),
            iscrowd: u8::from(iscrowd),
            visible_fraction: None,
            truncated: None,
            glare: None,
        }
    }
}

#[derive(Serialize)]
struct Category<'a> {
    id: u32,
    name: &'a str,
    supercategory: &'a str,
}

#[derive(Serialize)]
struct Coco<'a> {
    info: &'a Info,
    licenses: [License; 1],
    images: Vec<Image<'a>>,
    annotations: Vec<Annotation>,
    categories: [Category<'a>; 1],
}

impl<'a> Coco<'a> {
    fn new(info: &'a Info, class: &'a str) -> Self {
        Self {
            info,
            licenses: [License {
                id: LICENSE_ID,
                name: env!("CARGO_PKG_LICENSE"),
                url: "",
            }],
            images: Vec::new(),
            annotations: Vec::new(),
            categories: [Category {
                id: CATEGORY_ID,
                name: class,
                supercategory: "robot",
            }],
        }
    }

    fn push_image(&mut self, r: &'a FrameRecord) {
        let k = &r.labels.intrinsics;
        self.images.push(Image {
            id: r.index,
            license: LICENSE_ID,
            file_name: &r.image,
            width: k.width,
            height: k.height,
            sensor: r.sensor.name(),
        });
    }
}

/// The instances JSON of `split`: every visible cap of its frames, `iscrowd` 0, with its
/// visible fraction, truncation and glare. `records` is the whole dataset in frame order
/// (the annotation ids count over all of it).
pub fn instances_json(
    records: &[FrameRecord],
    split: Split,
    info: &Info,
    class: &str,
) -> Result<Vec<u8>, serde_json::Error> {
    let mut coco = Coco::new(info, class);
    let mut id = 0;
    for r in records {
        let of_split = r.split == split;
        if of_split {
            coco.push_image(r);
        }
        for cap in r.labels.caps.iter().filter(|c| c.visible) {
            let Some(b) = cap.bbox_px else {
                continue;
            };
            id += 1;
            if of_split {
                coco.annotations.push(Annotation {
                    visible_fraction: Some(cap.visible_fraction),
                    truncated: Some(cap.truncated),
                    glare: Some(cap.glare),
                    ..Annotation::of_box(id, r.index, b, false)
                });
            }
        }
    }
    serde_json::to_vec(&coco)
}

/// The evaluation ground truth of every frame in `records`, as [`Truth::of`] makes it and
/// `lagoon eval-vision` scores it: the caps that count (inside the detector's region, the
/// shorter side at least 6 px, at least 30 % visible) as plain annotations clipped to the
/// region, every other cap touching the region as an `iscrowd` 1 annotation of its
/// [`Truth::ignore_regions`] region.
pub fn evaluation_json(
    records: &[FrameRecord],
    info: &Info,
    class: &str,
) -> Result<Vec<u8>, serde_json::Error> {
    let mut coco = Coco::new(info, class);
    let mut id = 0;
    for r in records {
        coco.push_image(r);
        let truth = Truth::of(&r.labels.caps);
        let counted = truth.boxes.iter().map(|b| (*b, false));
        let ignored = truth.ignore_regions().into_iter().map(|b| (b, true));
        for (b, crowd) in counted.chain(ignored) {
            id += 1;
            coco.annotations
                .push(Annotation::of_box(id, r.index, b, crowd));
        }
    }
    serde_json::to_vec(&coco)
}
