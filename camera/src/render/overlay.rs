//! Label boxes drawn over a frame, for inspection and the README examples.

use image::{Rgb, RgbImage};

use super::error::RenderError;
use super::image_io::frame_image;
use super::labels::FrameLabels;
use super::renderer::Frame;

/// Box colour of a visible cap.
pub const VISIBLE: Rgb<u8> = Rgb([40, 255, 60]);
/// Box colour of a visible cap in glare.
pub const GLARE: Rgb<u8> = Rgb([255, 220, 0]);
/// Box colour (projection) of a cap in view but hidden (under water or occluded).
pub const HIDDEN: Rgb<u8> = Rgb([0, 160, 255]);

fn rect(img: &mut RgbImage, [x0, y0, x1, y1]: [f32; 4], colour: Rgb<u8>) {
    let (w, h) = (img.width() as i64, img.height() as i64);
    let (x0, y0, x1, y1) = (
        x0.floor() as i64,
        y0.floor() as i64,
        x1.ceil() as i64 - 1,
        y1.ceil() as i64 - 1,
    );
    let mut put = |x: i64, y: i64| {
        if (0..w).contains(&x) && (0..h).contains(&y) {
            img.put_pixel(x as u32, y as u32, colour);
        }
    };
    for t in 0..2 {
        for x in x0..=x1 {
            put(x, y0 + t);
            put(x, y1 - t);
        }
        for y in y0..=y1 {
            put(x0 + t, y);
            put(x1 - t, y);
        }
    }
}

/// The frame as RGB with each cap's box: green visible, yellow visible in glare, blue the
/// projection of a cap that is in view but hidden.
pub fn draw_labels(frame: &Frame, labels: &FrameLabels) -> Result<RgbImage, RenderError> {
    let mut img = frame_image(frame)?.to_rgb8();
    for cap in &labels.caps {
        match cap.bbox_px {
            Some(b) if cap.visible => rect(&mut img, b, if cap.glare { GLARE } else { VISIBLE }),
            _ => rect(&mut img, cap.projected_bbox_px, HIDDEN),
        }
    }
    Ok(img)
}
