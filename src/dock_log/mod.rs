//! The outputs of `lagoon dock`: the report (`report.json`, [`report`]), the samples
//! (`samples.csv`, [`samples`]), a trajectory plot, an offsets plot, a contact sheet of
//! frames with the detections drawn, an MCAP log for Foxglove and a progress bar.
//! [`DockLog`] is the loop's observer: the MCAP log and the contact sheet take each camera
//! tick as it comes (memory stays bounded however long the run); the plots are drawn from
//! the samples at the end. Every file is written atomically.

pub mod contact_sheet;
pub mod font;
pub mod mcap_log;
pub mod plots;
pub mod progress;
pub mod report;
pub mod ros_tick;
pub mod samples;

use std::io;
use std::path::{Path, PathBuf};

use image::RgbImage;
use lagoon_camera::render::image_io::encode_png;
use lagoon_camera::render::kinect::{Intrinsics, raw_to_upright};
use lagoon_camera::render::{Frame, RenderError, Sensor};
use plotters::style::RGBColor;
use thiserror::Error;

use crate::closed_loop::{LoopObserver, LoopSample, ObserverError};
use crate::foxglove_log::{Live, LiveServer, LogClock};
use crate::output::write_atomic;
use contact_sheet::ContactSheet;
use lagoon_bridge::bag2::dock::DockBag;
use lagoon_vessels::docking::Phase;
use mcap_log::McapLog;
use progress::Progress;

/// Why an output of `lagoon dock` could not be written.
#[derive(Debug, Error)]
pub enum DockLogError {
    #[error("{}", path.display())]
    Io { path: PathBuf, source: io::Error },
    #[error(transparent)]
    Foxglove(#[from] crate::foxglove_log::FoxgloveLogError),
    #[error("plot: {0}")]
    Plot(String),
    #[error(transparent)]
    Render(#[from] RenderError),
    #[error("encoding a frame: {0}")]
    Image(#[from] image::ImageError),
    #[error("encoding a log message: {0}")]
    Json(#[from] serde_json::Error),
    #[error(transparent)]
    Ros2Bag(#[from] lagoon_bridge::bag2::BagError),
    #[error(transparent)]
    Ros1(#[from] lagoon_bridge::ros1::Ros1Error),
}

impl DockLogError {
    pub(crate) fn plot(error: impl std::fmt::Display) -> Self {
        Self::Plot(error.to_string())
    }

    pub(crate) fn io(path: &Path) -> impl FnOnce(io::Error) -> Self + '_ {
        move |source| Self::Io {
            path: path.to_path_buf(),
            source,
        }
    }
}

/// Colour of a phase in the plots and on the contact sheet.
pub fn phase_colour(phase: Phase) -> RGBColor {
    match phase {
        Phase::Idle => RGBColor(150, 150, 150),
        Phase::Transit => RGBColor(0, 170, 190),
        Phase::Pan => RGBColor(152, 78, 163),
        Phase::Search => RGBColor(255, 127, 0),
        Phase::Approach => RGBColor(55, 126, 184),
        Phase::Grasp => RGBColor(77, 175, 74),
        Phase::Docked => RGBColor(0, 90, 40),
        Phase::Undock => RGBColor(166, 86, 40),
        Phase::Failed(_) => RGBColor(228, 26, 28),
    }
}

/// Colour of the thresholder's finds: hue/CLAHE by day, IR at night.
pub fn threshold_colour(sensor: Sensor) -> RGBColor {
    match sensor {
        Sensor::Rgb => RGBColor(255, 110, 0),
        Sensor::Ir => RGBColor(220, 0, 220),
    }
}

/// Colour of the detector's finds.
pub const DETECTOR_COLOUR: RGBColor = RGBColor(0, 170, 255);
/// Colour of the fused tracker's position.
pub const TRACKED_COLOUR: RGBColor = RGBColor(0, 190, 0);

/// A phase's name, e.g. `Approach` or `Failed(Timeout)`.
pub fn phase_name(phase: Phase) -> String {
    format!("{phase:?}")
}

/// The frame turned upright (scene up at the top) and halved by 2 × 2 averages in one pass,
/// as RGB (IR as grey): 240 × 320 px for the Kinect's 640 × 480 raw sideways frame.
pub fn upright_thumbnail(frame: &Frame) -> Result<RgbImage, DockLogError> {
    let (w, h) = (
        frame.intrinsics.width as usize,
        frame.intrinsics.height as usize,
    );
    let channels = match frame.sensor {
        Sensor::Rgb => 3,
        Sensor::Ir => 1,
    };
    if frame.pixels.len() != w * h * channels || w < 2 || h < 2 {
        return Err(RenderError::Readback(format!(
            "a {w} × {h} {:?} frame with {} bytes",
            frame.sensor,
            frame.pixels.len()
        ))
        .into());
    }
    let width = h / 2;
    let mut thumbnail = RgbImage::new(width as u32, (w / 2) as u32);
    for (i, pixel) in thumbnail.pixels_mut().enumerate() {
        // Upright (x, y) = raw (v, w − 1 − u): this pixel averages raw u ∈ {u0, u0 + 1},
        // v ∈ {v0, v0 + 1}.
        let (u0, v0) = (w - 2 - 2 * (i / width), 2 * (i % width));
        let mut sum = [0u32; 3];
        for (du, dv) in [(0, 0), (1, 0), (0, 1), (1, 1)] {
            let at = ((v0 + dv) * w + u0 + du) * channels;
            for (c, s) in sum.iter_mut().enumerate() {
                *s += u32::from(frame.pixels[at + c % channels]);
            }
        }
        pixel.0 = sum.map(|s| ((s + 2) / 4) as u8);
    }
    Ok(thumbnail)
}

/// A raw-frame pixel position `(u, v)` in [`upright_thumbnail`] pixels.
pub fn raw_to_thumbnail(raw_px: [f32; 2], intrinsics: &Intrinsics) -> (i32, i32) {
    let [x, y] = raw_to_upright(raw_px, intrinsics);
    ((x / 2.0).round() as i32, (y / 2.0).round() as i32)
}

/// A normalised upright position `[e_x, e_y]` ([−1, 1], y down) in [`upright_thumbnail`]
/// pixels.
pub fn normalised_to_thumbnail(e: [f64; 2], intrinsics: &Intrinsics) -> (i32, i32) {
    let (w, h) = (
        f64::from(intrinsics.height) / 2.0,
        f64::from(intrinsics.width) / 2.0,
    );
    (
        ((e[0] + 1.0) / 2.0 * w).round() as i32,
        ((e[1] + 1.0) / 2.0 * h).round() as i32,
    )
}

/// Writes `img` as a PNG at `path`, atomically.
pub(crate) fn write_png(path: &Path, img: RgbImage) -> Result<(), DockLogError> {
    let bytes = encode_png(&image::DynamicImage::ImageRgb8(img), path)?;
    write_atomic(path, &bytes).map_err(DockLogError::io(path))
}

/// Where [`DockLog::finish`] put the outputs.
#[derive(Clone, Debug, PartialEq)]
pub struct DockLogPaths {
    pub trajectory: PathBuf,
    pub offsets: PathBuf,
    pub contact_sheet: PathBuf,
    pub mcap: PathBuf,
    /// The ROS 2 bag directory, when one was asked for ([`DockLog::with_ros2_bag`]).
    pub ros2_bag: Option<PathBuf>,
}

impl DockLogPaths {
    /// The outputs' paths in `dir`.
    pub fn in_dir(dir: &Path) -> Self {
        Self {
            trajectory: dir.join("trajectory.png"),
            offsets: dir.join("offsets.png"),
            contact_sheet: dir.join("contact_sheet.png"),
            mcap: dir.join("dock.mcap"),
            ros2_bag: None,
        }
    }
}

/// The loop's observer behind `lagoon dock`: the MCAP log, the contact sheet and the
/// progress bar. Dropped without [`DockLog::finish`] (an error, an abort), it leaves no file.
pub struct DockLog {
    paths: DockLogPaths,
    mcap: McapLog,
    sheet: ContactSheet,
    progress: Progress,
    ros2_bag: Option<DockBag>,
}

impl DockLog {
    /// Starts the outputs in `dir` (which must exist) for a run of at most `max_time_s` of
    /// simulated time (the progress bar's length), the MCAP log on `clock` and served with
    /// `live`.
    pub fn create(
        dir: &Path,
        max_time_s: f64,
        clock: LogClock,
        live: Option<&Live>,
    ) -> Result<Self, DockLogError> {
        let paths = DockLogPaths::in_dir(dir);
        Ok(Self {
            mcap: McapLog::create(&paths.mcap, clock, live)?,
            sheet: ContactSheet::new(contact_sheet::COLUMNS, contact_sheet::ROWS),
            progress: Progress::new(max_time_s),
            ros2_bag: None,
            paths,
        })
    }

    /// The live server, when the run is served.
    pub fn live(&self) -> Option<&LiveServer> {
        self.mcap.log().live()
    }

    /// Also writes the run as a ROS 2 bag, the directory `dock_ros2` beside the other
    /// outputs (see [`lagoon_bridge::bag2::dock`]).
    pub fn with_ros2_bag(mut self, dir: &Path) -> Result<Self, DockLogError> {
        let path = dir.join("dock_ros2");
        self.ros2_bag = Some(DockBag::create(&path)?);
        self.paths.ros2_bag = Some(path);
        Ok(self)
    }

    /// Completes the MCAP log and writes the contact sheet and, from the run's `samples`,
    /// the trajectory and offsets plots.
    pub fn finish(self, samples: &[LoopSample]) -> Result<DockLogPaths, DockLogError> {
        self.progress.finish();
        self.mcap.finish()?;
        if let Some(bag) = self.ros2_bag {
            bag.finish()?;
        }
        write_png(&self.paths.contact_sheet, self.sheet.image()?)?;
        write_png(&self.paths.trajectory, plots::trajectory(samples)?.image)?;
        write_png(&self.paths.offsets, plots::offsets(samples)?.image)?;
        Ok(self.paths)
    }
}

impl LoopObserver for DockLog {
    fn tick(&mut self, sample: &LoopSample, frame: Option<&Frame>) -> Result<(), ObserverError> {
        self.progress.tick(sample);
        let failed = |e: DockLogError| ObserverError::Other(e.to_string());
        if let Some(bag) = &mut self.ros2_bag {
            bag.tick(&ros_tick::tick_state(sample, frame))
                .map_err(|e| failed(e.into()))?;
        }
        match frame {
            Some(frame) => {
                let thumbnail = upright_thumbnail(frame).map_err(failed)?;
                self.mcap
                    .tick(sample, Some((&frame.intrinsics, &thumbnail)))
                    .map_err(failed)?;
                self.sheet.tick(sample, &frame.intrinsics, thumbnail);
            }
            None => self.mcap.tick(sample, None).map_err(failed)?,
        }
        Ok(())
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::closed_loop::{SampleCommand, SampleTruth, SampleVision};

    /// A tick at `time_s` in Approach with both boxes and a tracked point.
    pub fn sample(time_s: f64) -> LoopSample {
        LoopSample {
            time_s,
            phase: Phase::Approach,
            estimate_m: [time_s as f32 * 0.1, 0.0],
            estimate_heading_rad: 0.3,
            sensor: Sensor::Rgb,
            vision: SampleVision {
                threshold_box: Some([300.0, 200.0, 340.0, 240.0]),
                threshold: Some([-0.1, 0.0]),
                detector_box: Some([302.0, 204.0, 338.0, 242.0]),
                detector: Some([-0.09, 0.01]),
                detector_score: Some(0.8),
                tracked: Some([-0.095, 0.005]),
                tracked_velocity: Some([0.01, 0.0]),
                tracked_variance: Some([0.02, 0.02]),
            },
            command: SampleCommand {
                nu_ref: Some([0.2, 0.0, 0.05]),
                shutter_closing: false,
            },
            gauges: Default::default(),
            truth: SampleTruth {
                apad_m: [time_s as f32 * 0.1, 0.0],
                heading_rad: 0.3,
                nearest_amussel_m: [2.0, 1.0],
                nearest_amussel_distance_m: 2.0 - time_s as f32 * 0.1,
                charging: false,
                cap: None,
            },
        }
    }

    /// A grey 240 × 320 upright thumbnail.
    pub fn thumbnail() -> RgbImage {
        RgbImage::from_pixel(240, 320, image::Rgb([90, 110, 130]))
    }

    #[test]
    fn thumbnails_are_upright_halves_and_boxes_land_on_them() {
        let intrinsics = lagoon_camera::render::KinectModel::default().intrinsics(Sensor::Rgb);
        let (w, h) = (intrinsics.width as usize, intrinsics.height as usize);
        let mut pixels = vec![0u8; w * h * 3];
        // A bright raw pixel block near raw (u, v) = (600, 10): scene top-left when upright.
        for v in 8..12 {
            for u in 598..602 {
                pixels[(v * w + u) * 3..][..3].copy_from_slice(&[255, 255, 255]);
            }
        }
        let frame = Frame {
            sensor: Sensor::Rgb,
            intrinsics,
            camera: lagoon_camera::render::kinect::CameraPose {
                position_m: [0.0; 3],
                world_from_optical: [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
            },
            pixels,
            ground_truth: None,
        };
        let thumb = upright_thumbnail(&frame).unwrap();
        assert_eq!(thumb.dimensions(), (240, 320));
        let (x, y) = raw_to_thumbnail([600.0, 10.0], &intrinsics);
        assert_eq!((x, y), (5, 20));
        assert!(thumb.get_pixel(x as u32, y as u32).0[0] > 100);
        assert_eq!(thumb.get_pixel(200, 300).0, [0, 0, 0]);
        assert_eq!(normalised_to_thumbnail([-1.0, 1.0], &intrinsics), (0, 320));
        let ir = Frame {
            sensor: Sensor::Ir,
            pixels: (0..w * h)
                .map(|i| if i % w >= 598 { 200 } else { 0 })
                .collect(),
            ..frame
        };
        let thumb = upright_thumbnail(&ir).unwrap();
        assert_eq!(
            thumb.get_pixel(100, 0).0,
            [200; 3],
            "raw right edge at the top"
        );
        assert_eq!(thumb.get_pixel(100, 21).0, [0; 3]);
        let short = Frame {
            pixels: vec![0; 10],
            ..ir
        };
        assert!(upright_thumbnail(&short).is_err());
    }
}
