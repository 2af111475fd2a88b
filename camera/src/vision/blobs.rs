//! Connected blobs of a binary mask of the region of interest (8-connectivity).

use opencv::core::{self, Mat};
use opencv::imgproc;
use opencv::prelude::*;

use super::detection::{BoxPx, Detection, ROI_RAW, raw_to_normalised};
use super::error::VisionError;

/// One connected blob.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Blob {
    /// Its box in raw-frame pixels.
    pub bbox_px: BoxPx,
    /// Its pixel count.
    pub area_px: i32,
}

impl Blob {
    /// The box centre as normalised upright `[e_x, e_y]`.
    pub fn centre(&self) -> [f64; 2] {
        let [x0, y0, x1, y1] = self.bbox_px;
        raw_to_normalised([(x0 + x1) / 2.0, (y0 + y1) / 2.0])
    }

    /// As a detection with score 1.
    pub fn detection(self) -> Detection {
        Detection {
            bbox_px: self.bbox_px,
            score: 1.0,
        }
    }
}

/// The blobs of a non-zero mask of the region of interest, background excluded, in label order.
/// Labelling runs only on the bounding rectangle of the non-zero pixels (the same blobs, at a
/// fraction of the cost when little of the mask is set).
pub fn blobs(mask: &Mat) -> Result<Vec<Blob>, VisionError> {
    let rect = imgproc::bounding_rect(mask)?;
    if rect.area() == 0 {
        return Ok(Vec::new());
    }
    let set = Mat::roi(mask, rect)?;
    let (mut labels, mut stats, mut centroids) = (Mat::default(), Mat::default(), Mat::default());
    let n = imgproc::connected_components_with_stats(
        &set,
        &mut labels,
        &mut stats,
        &mut centroids,
        8,
        core::CV_32S,
    )?;
    let (ox, oy) = (
        (ROI_RAW.0 as i32 + rect.x) as f32,
        (ROI_RAW.1 as i32 + rect.y) as f32,
    );
    (1..n)
        .map(|i| {
            let stat = |c: i32| stats.at_2d::<i32>(i, c).copied();
            let (x, y) = (stat(imgproc::CC_STAT_LEFT)?, stat(imgproc::CC_STAT_TOP)?);
            let (w, h) = (
                stat(imgproc::CC_STAT_WIDTH)?,
                stat(imgproc::CC_STAT_HEIGHT)?,
            );
            Ok(Blob {
                bbox_px: [
                    ox + x as f32,
                    oy + y as f32,
                    ox + (x + w) as f32,
                    oy + (y + h) as f32,
                ],
                area_px: stat(imgproc::CC_STAT_AREA)?,
            })
        })
        .collect()
}
