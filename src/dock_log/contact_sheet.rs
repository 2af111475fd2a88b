//! A contact sheet of frames spread evenly over the run, the last frame always included:
//! upright half-size thumbnails with the thresholder's box, the detector's box and the
//! tracked point drawn, each over a strip in its phase's colour with the time and phase.
//!
//! Streaming with bounded memory: a thumbnail is kept every `stride` ticks; when twice the
//! sheet's cells are kept, every other one is dropped and the stride doubles.

use image::{Rgb, RgbImage, imageops};
use lagoon_camera::render::Sensor;
use lagoon_camera::render::kinect::Intrinsics;
use plotters::prelude::*;

use super::{
    DETECTOR_COLOUR, DockLogError, TRACKED_COLOUR, font, normalised_to_thumbnail, phase_colour,
    phase_name, raw_to_thumbnail, threshold_colour,
};
use crate::closed_loop::LoopSample;

/// The sheet's grid: 5 × 4 thumbnails.
pub const COLUMNS: usize = 5;
pub const ROWS: usize = 4;
/// Space between thumbnails, height of the label strip under each and of the legend at the
/// top (px).
const GAP_PX: u32 = 4;
const LABEL_PX: u32 = 22;
const HEADER_PX: u32 = 30;

/// One kept frame: its tick and its upright thumbnail, the detections drawn on the sheet.
struct Cell {
    sample: LoopSample,
    intrinsics: Intrinsics,
    thumbnail: RgbImage,
}

/// The frames kept so far.
pub struct ContactSheet {
    cells: usize,
    columns: usize,
    /// Keep a frame every `stride` ticks.
    stride: u64,
    ticks: u64,
    kept: Vec<Cell>,
    /// The newest frame, when not kept on the stride.
    latest: Option<Cell>,
}

impl ContactSheet {
    /// A sheet of `columns` × `rows` thumbnails.
    pub fn new(columns: usize, rows: usize) -> Self {
        Self {
            cells: (columns * rows).max(2),
            columns: columns.max(1),
            stride: 1,
            ticks: 0,
            kept: Vec::new(),
            latest: None,
        }
    }

    /// Takes one camera tick: its sample, the raw frame's intrinsics and its upright
    /// thumbnail (see [`super::upright_thumbnail`]).
    pub fn tick(&mut self, sample: &LoopSample, intrinsics: &Intrinsics, thumbnail: RgbImage) {
        let cell = Cell {
            sample: *sample,
            intrinsics: *intrinsics,
            thumbnail,
        };
        if self.ticks.is_multiple_of(self.stride) {
            self.kept.push(cell);
            self.latest = None;
            if self.kept.len() >= 2 * self.cells {
                let mut index = 0;
                self.kept.retain(|_| {
                    index += 1;
                    index % 2 == 1
                });
                self.stride *= 2;
            }
        } else {
            self.latest = Some(cell);
        }
        self.ticks += 1;
    }

    /// The times (s) of the frames the sheet shows, in order.
    pub fn times_s(&self) -> Vec<f64> {
        self.chosen().iter().map(|c| c.sample.time_s).collect()
    }

    /// The kept frames and the newest, thinned evenly to the sheet's cells.
    fn chosen(&self) -> Vec<&Cell> {
        let all: Vec<&Cell> = self.kept.iter().chain(&self.latest).collect();
        if all.len() <= self.cells {
            return all;
        }
        let last = (all.len() - 1) as f64;
        (0..self.cells)
            .map(|i| all[(i as f64 * last / (self.cells - 1) as f64).round() as usize])
            .collect()
    }

    /// The sheet: a legend of the box colours at the top, then the thumbnails row by row.
    pub fn image(&self) -> Result<RgbImage, DockLogError> {
        let cells = self.chosen();
        let (w, h) = cells
            .first()
            .map_or((240, 320), |c| c.thumbnail.dimensions());
        let rows = cells.len().div_ceil(self.columns).max(1) as u32;
        let size = (
            self.columns as u32 * (w + GAP_PX) + GAP_PX,
            HEADER_PX + rows * (h + LABEL_PX + GAP_PX),
        );
        let mut canvas = RgbImage::from_pixel(size.0, size.1, Rgb([255, 255, 255]));
        let origin = |i: usize| {
            (
                GAP_PX + (i % self.columns) as u32 * (w + GAP_PX),
                HEADER_PX + (i / self.columns) as u32 * (h + LABEL_PX + GAP_PX),
            )
        };
        for (i, cell) in cells.iter().enumerate() {
            let (x, y) = origin(i);
            let image = annotate(&cell.sample, &cell.intrinsics, cell.thumbnail.clone())?;
            imageops::replace(&mut canvas, &image, i64::from(x), i64::from(y));
        }
        {
            let area = BitMapBackend::with_buffer(&mut canvas, size).into_drawing_area();
            let text = font::available();
            let sensor = cells.first().map_or(Sensor::Rgb, |c| c.sample.sensor);
            let threshold = match sensor {
                Sensor::Rgb => "hue/CLAHE box",
                Sensor::Ir => "IR threshold box",
            };
            let legend = [
                (threshold, threshold_colour(sensor)),
                ("detector box", DETECTOR_COLOUR),
                ("tracked point", TRACKED_COLOUR),
            ];
            for (k, (label, colour)) in legend.into_iter().enumerate() {
                let x = GAP_PX as i32 + 200 * k as i32;
                area.draw(&Rectangle::new([(x, 8), (x + 14, 22)], colour.filled()))
                    .map_err(DockLogError::plot)?;
                if text {
                    area.draw(&Text::new(label, (x + 20, 7), (font::FAMILY, 15)))
                        .map_err(DockLogError::plot)?;
                }
            }
            for (i, cell) in cells.iter().enumerate() {
                let (x, y) = origin(i);
                let (x, y) = (x as i32, (y + h) as i32);
                area.draw(&Rectangle::new(
                    [(x, y), (x + w as i32, y + LABEL_PX as i32)],
                    phase_colour(cell.sample.phase).filled(),
                ))
                .map_err(DockLogError::plot)?;
                if text {
                    let (t, phase) = (cell.sample.time_s, cell.sample.phase);
                    let label = format!("{t:.1} s  {}", phase_name(phase));
                    let style = (font::FAMILY, 15).into_font().color(&WHITE);
                    area.draw(&Text::new(label, (x + 5, y + 3), style))
                        .map_err(DockLogError::plot)?;
                }
            }
            area.present().map_err(DockLogError::plot)?;
        }
        Ok(canvas)
    }
}

/// The thumbnail with the sample's boxes (raw-frame pixels) and tracked point (normalised)
/// drawn over it.
fn annotate(
    sample: &LoopSample,
    intrinsics: &Intrinsics,
    mut thumbnail: RgbImage,
) -> Result<RgbImage, DockLogError> {
    let size = thumbnail.dimensions();
    {
        let area = BitMapBackend::with_buffer(&mut thumbnail, size).into_drawing_area();
        let boxes = [
            (sample.vision.threshold_box, threshold_colour(sample.sensor)),
            (sample.vision.detector_box, DETECTOR_COLOUR),
        ];
        for (found, colour) in boxes {
            if let Some([u0, v0, u1, v1]) = found {
                let (ax, ay) = raw_to_thumbnail([u0, v0], intrinsics);
                let (bx, by) = raw_to_thumbnail([u1, v1], intrinsics);
                let corners = [(ax.min(bx), ay.min(by)), (ax.max(bx), ay.max(by))];
                area.draw(&Rectangle::new(corners, colour.stroke_width(2)))
                    .map_err(DockLogError::plot)?;
            }
        }
        if let Some(e) = sample.vision.tracked {
            let at = normalised_to_thumbnail(e, intrinsics);
            area.draw(&Circle::new(at, 6, TRACKED_COLOUR.stroke_width(2)))
                .map_err(DockLogError::plot)?;
            area.draw(&Cross::new(at, 3, TRACKED_COLOUR.stroke_width(2)))
                .map_err(DockLogError::plot)?;
        }
        area.present().map_err(DockLogError::plot)?;
    }
    Ok(thumbnail)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dock_log::tests::{sample, thumbnail};

    #[test]
    fn keeps_frames_spread_over_the_run_and_the_last_one() {
        let mut sheet = ContactSheet::new(5, 4);
        let intrinsics = thumbnail_intrinsics();
        for i in 0..1003 {
            let s = sample(f64::from(i) * 0.1);
            sheet.tick(&s, &intrinsics, thumbnail());
            assert!(sheet.kept.len() < 40, "memory stays bounded");
        }
        let times = sheet.times_s();
        assert_eq!(times.len(), 20);
        assert_eq!(times[0], 0.0);
        assert!(
            (times[19] - 100.2).abs() < 1e-9,
            "the last frame: {times:?}"
        );
        for pair in times.windows(2) {
            let gap = pair[1] - pair[0];
            assert!((2.0..9.0).contains(&gap), "spread evenly: {times:?}");
        }
        let img = sheet.image().unwrap();
        assert_eq!(img.width(), 5 * (240 + GAP_PX) + GAP_PX);
        assert_eq!(img.height(), HEADER_PX + 4 * (320 + LABEL_PX + GAP_PX));
    }

    #[test]
    fn a_short_run_shows_every_frame() {
        let mut sheet = ContactSheet::new(5, 4);
        for i in 0..7 {
            let s = sample(f64::from(i));
            sheet.tick(&s, &thumbnail_intrinsics(), thumbnail());
        }
        assert_eq!(sheet.times_s(), [0.0, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0]);
        assert_eq!(sheet.image().unwrap().height(), HEADER_PX + 2 * (320 + 26));
    }

    fn thumbnail_intrinsics() -> Intrinsics {
        lagoon_camera::render::KinectModel::default().intrinsics(Sensor::Rgb)
    }
}
