//! The run as a Foxglove log (`dock.mcap`, and live with `--live`), written as the ticks
//! arrive through [`crate::foxglove_log`]: typed protobuf messages of the Foxglove SDK, one
//! message per channel per camera tick, logged at the tick's UTC time (the scenario's
//! `start_utc` plus the simulated time). Foxglove's own schemas where they fit
//! (`foxglove.CompressedImage`, `ImageAnnotations`, `PoseInFrame`, `FrameTransforms`);
//! Lagoon's own for the rest, derived with `#[derive(foxglove::Encode)]` (schema names such
//! as `detections.Detections`).

use std::path::Path;

use foxglove::messages::{
    CircleAnnotation, Color, CompressedImage, FrameTransform, FrameTransforms, ImageAnnotations,
    Point2, PointsAnnotation, Pose, PoseInFrame, Quaternion, TextAnnotation, Timestamp, Vector3,
    points_annotation,
};
use foxglove::{Channel, Encode};
use image::RgbImage;
use image::codecs::jpeg::JpegEncoder;
use lagoon_camera::render::Sensor;
use lagoon_camera::render::kinect::Intrinsics;
use plotters::style::RGBColor;

use super::{
    DETECTOR_COLOUR, DockLogError, TRACKED_COLOUR, normalised_to_thumbnail, phase_colour,
    phase_name, raw_to_thumbnail, threshold_colour,
};
use crate::closed_loop::LoopSample;
use crate::foxglove_log::{FoxgloveLog, Live, LogClock};

/// Topics, one channel each.
pub mod topics {
    /// The upright half-size camera frame (foxglove.CompressedImage, JPEG).
    pub const IMAGE: &str = "/camera/image";
    /// The boxes, the tracked point, the time and the phase over the frame, in its pixels
    /// (foxglove.ImageAnnotations).
    pub const ANNOTATIONS: &str = "/camera/annotations";
    /// The aPad's true pose in the world (foxglove.PoseInFrame; z = 0, yaw only): ground
    /// truth, for scoring.
    pub const APAD_POSE: &str = "/apad/pose";
    /// The aPad's navigation estimate, what its controller acts on (foxglove.PoseInFrame).
    pub const APAD_ESTIMATE: &str = "/apad/pose_estimate";
    /// The nearest aMussel's position in the world, ground truth (foxglove.PoseInFrame).
    pub const AMUSSEL_POSE: &str = "/amussel/pose";
    /// Ground-truth frames for the 3D panel: `world` → `apad`, `world` → `amussel`
    /// (foxglove.FrameTransforms).
    pub const TF: &str = "/tf";
    /// The thresholder's and the detector's finds (`detections.Detections`).
    pub const DETECTIONS: &str = "/vision/detections";
    /// The fused tracker's state (`trackerstate.TrackerState`).
    pub const TRACKER: &str = "/vision/tracker";
    /// The docking controller's commands (`dockingcommand.DockingCommand`).
    pub const COMMAND: &str = "/docking/command";
    /// The docking phase and the distance to the aMussel (`dockingphase.DockingPhase`).
    pub const PHASE: &str = "/docking/phase";
    /// Every topic.
    pub const ALL: [&str; 10] = [
        IMAGE,
        ANNOTATIONS,
        APAD_POSE,
        APAD_ESTIMATE,
        AMUSSEL_POSE,
        TF,
        DETECTIONS,
        TRACKER,
        COMMAND,
        PHASE,
    ];
}

/// JPEG quality of the logged frames (0–100).
const JPEG_QUALITY: u8 = 80;
/// Frame ids: the world (ENU, m), the aPad, the nearest aMussel and the camera.
const WORLD: &str = "world";
const APAD: &str = "apad";
const AMUSSEL: &str = "amussel";
const CAMERA: &str = "kinect";

/// A find of the thresholder or the detector.
#[derive(Encode)]
pub struct Find {
    /// x0, y0, x1, y1 in the raw sideways 640 × 480 frame (px).
    pub box_raw_px: [f32; 4],
    /// The box centre, normalised upright `[e_x, e_y]` in [-1, 1], y down.
    pub e: Point2,
    /// Confidence in [0, 1] (1 for the thresholder, which decides yes or no).
    pub score: f32,
}

/// What the vision saw this tick.
#[derive(Encode)]
pub struct Detections {
    pub timestamp: Timestamp,
    /// `rgb` or `ir`.
    pub sensor: String,
    /// The thresholder's find (hue/CLAHE by day, IR at night), if any.
    pub threshold: Option<Find>,
    /// The detector's best find, if a detector runs and found one.
    pub detector: Option<Find>,
}

/// The fused tracker's state, normalised upright image coordinates; absent when nothing is
/// tracked.
#[derive(Encode)]
pub struct TrackerState {
    pub timestamp: Timestamp,
    pub position: Option<Point2>,
    /// Units per second.
    pub velocity: Option<Point2>,
    /// Position variances (units²).
    pub variance: Option<Point2>,
}

/// A body-frame speed reference.
#[derive(Encode)]
pub struct SpeedReference {
    pub u_m_s: f64,
    pub v_m_s: f64,
    pub r_rad_s: f64,
}

/// The docking controller's command this tick.
#[derive(Encode)]
pub struct DockingCommand {
    pub timestamp: Timestamp,
    /// Absent = hold position.
    pub nu_ref: Option<SpeedReference>,
    pub shutter_closing: bool,
}

/// The docking phase.
#[derive(Encode)]
pub struct DockingPhase {
    pub timestamp: Timestamp,
    /// e.g. `Approach` or `Failed(Timeout)`.
    pub phase: String,
    /// True horizontal distance to the nearest aMussel (m), for scoring.
    pub amussel_distance_m: f64,
}

/// The log's channels.
struct Channels {
    image: Channel<CompressedImage>,
    annotations: Channel<ImageAnnotations>,
    apad: Channel<PoseInFrame>,
    estimate: Channel<PoseInFrame>,
    amussel: Channel<PoseInFrame>,
    tf: Channel<FrameTransforms>,
    detections: Channel<Detections>,
    tracker: Channel<TrackerState>,
    command: Channel<DockingCommand>,
    phase: Channel<DockingPhase>,
}

/// A Foxglove log of a docking run being written.
pub struct McapLog {
    log: FoxgloveLog,
    channels: Channels,
}

impl McapLog {
    /// Starts the log at `path` (its directory must exist) on `clock`, served live with
    /// `live`; nothing appears under `path` until [`McapLog::finish`].
    pub fn create(path: &Path, clock: LogClock, live: Option<&Live>) -> Result<Self, DockLogError> {
        let log = FoxgloveLog::create(path, clock, live)?;
        let channels = Channels {
            image: log.channel(topics::IMAGE),
            annotations: log.channel(topics::ANNOTATIONS),
            apad: log.channel(topics::APAD_POSE),
            estimate: log.channel(topics::APAD_ESTIMATE),
            amussel: log.channel(topics::AMUSSEL_POSE),
            tf: log.channel(topics::TF),
            detections: log.channel(topics::DETECTIONS),
            tracker: log.channel(topics::TRACKER),
            command: log.channel(topics::COMMAND),
            phase: log.channel(topics::PHASE),
        };
        Ok(Self { log, channels })
    }

    /// The underlying log (its clock and live server).
    pub fn log(&self) -> &FoxgloveLog {
        &self.log
    }

    /// Logs one camera tick: `thumbnail` is the upright frame to log (see
    /// [`super::upright_thumbnail`]), `intrinsics` those of the raw frame.
    pub fn tick(
        &mut self,
        sample: &LoopSample,
        view: Option<(&Intrinsics, &RgbImage)>,
    ) -> Result<(), DockLogError> {
        let t = sample.time_s;
        let stamp = self.log.clock().timestamp(t);
        let (log, c) = (&self.log, &self.channels);
        // The camera and its annotations only on ticks that rendered.
        if let Some((intrinsics, thumbnail)) = view {
            let mut jpeg = Vec::new();
            JpegEncoder::new_with_quality(&mut jpeg, JPEG_QUALITY).encode_image(thumbnail)?;
            let image = CompressedImage {
                timestamp: Some(stamp),
                frame_id: CAMERA.into(),
                data: jpeg.into(),
                format: "jpeg".into(),
            };
            log.log(&c.image, t, &image)?;
            log.log(&c.annotations, t, &annotations(stamp, sample, intrinsics))?;
        }
        let truth = &sample.truth;
        let apad = pose(truth.apad_m, truth.heading_rad);
        let amussel = pose(truth.nearest_amussel_m, 0.0);
        let in_world = |pose: Pose| PoseInFrame {
            timestamp: Some(stamp),
            frame_id: WORLD.into(),
            pose: Some(pose),
        };
        log.log(&c.apad, t, &in_world(apad))?;
        let estimate = pose(sample.estimate_m, sample.estimate_heading_rad);
        log.log(&c.estimate, t, &in_world(estimate))?;
        log.log(&c.amussel, t, &in_world(amussel))?;
        let transform = |child: &str, pose: Pose| FrameTransform {
            timestamp: Some(stamp),
            parent_frame_id: WORLD.into(),
            child_frame_id: child.into(),
            translation: pose.position,
            rotation: pose.orientation,
        };
        let tf = FrameTransforms {
            transforms: vec![transform(APAD, apad), transform(AMUSSEL, amussel)],
        };
        log.log(&c.tf, t, &tf)?;
        let find = |b: Option<[f32; 4]>, e: Option<[f64; 2]>, score: f32| {
            b.zip(e).map(|(box_raw_px, [x, y])| Find {
                box_raw_px,
                e: Point2 { x, y },
                score,
            })
        };
        let detections = Detections {
            timestamp: stamp,
            sensor: match sample.sensor {
                Sensor::Rgb => "rgb",
                Sensor::Ir => "ir",
            }
            .into(),
            threshold: find(sample.vision.threshold_box, sample.vision.threshold, 1.0),
            detector: find(
                sample.vision.detector_box,
                sample.vision.detector,
                sample.vision.detector_score.unwrap_or(f32::NAN),
            ),
        };
        log.log(&c.detections, t, &detections)?;
        let point = |p: Option<[f64; 2]>| p.map(|[x, y]| Point2 { x, y });
        let tracker = TrackerState {
            timestamp: stamp,
            position: point(sample.vision.tracked),
            velocity: point(sample.vision.tracked_velocity),
            variance: point(sample.vision.tracked_variance),
        };
        log.log(&c.tracker, t, &tracker)?;
        let command = DockingCommand {
            timestamp: stamp,
            nu_ref: sample.command.nu_ref.map(|[u, v, r]| SpeedReference {
                u_m_s: f64::from(u),
                v_m_s: f64::from(v),
                r_rad_s: f64::from(r),
            }),
            shutter_closing: sample.command.shutter_closing,
        };
        log.log(&c.command, t, &command)?;
        let phase = DockingPhase {
            timestamp: stamp,
            phase: phase_name(sample.phase),
            amussel_distance_m: f64::from(truth.nearest_amussel_distance_m),
        };
        log.log(&c.phase, t, &phase)?;
        self.log.tick(t);
        Ok(())
    }

    /// Writes the summary and renames the file into place.
    pub fn finish(self) -> Result<(), DockLogError> {
        Ok(self.log.finish()?)
    }
}

/// A planar pose at `[x, y]` (m, z = 0) turned `heading_rad` about z.
fn pose([x, y]: [f32; 2], heading_rad: f32) -> Pose {
    let (sin, cos) = (f64::from(heading_rad) / 2.0).sin_cos();
    Pose {
        position: Some(Vector3 {
            x: f64::from(x),
            y: f64::from(y),
            z: 0.0,
        }),
        orientation: Some(Quaternion {
            x: 0.0,
            y: 0.0,
            z: sin,
            w: cos,
        }),
    }
}

/// A colour as foxglove.Color (components in [0, 1]) with opacity `alpha`.
fn rgba(RGBColor(r, g, b): RGBColor, alpha: f64) -> Color {
    let c = |v: u8| f64::from(v) / 255.0;
    Color {
        r: c(r),
        g: c(g),
        b: c(b),
        a: alpha,
    }
}

/// A foxglove.ImageAnnotations over the upright thumbnail: the thresholder's and the
/// detector's boxes as line loops, the tracked point as a circle, the time and phase as text.
fn annotations(stamp: Timestamp, sample: &LoopSample, intrinsics: &Intrinsics) -> ImageAnnotations {
    let clear = rgba(RGBColor(0, 0, 0), 0.0);
    let outline = |found: Option<[f32; 4]>, colour: RGBColor| {
        found.map(|[u0, v0, u1, v1]| {
            let points = [[u0, v0], [u1, v0], [u1, v1], [u0, v1]]
                .map(|p| {
                    let (x, y) = raw_to_thumbnail(p, intrinsics);
                    Point2 {
                        x: f64::from(x),
                        y: f64::from(y),
                    }
                })
                .to_vec();
            PointsAnnotation {
                timestamp: Some(stamp),
                r#type: points_annotation::Type::LineLoop as i32,
                points,
                outline_color: Some(rgba(colour, 1.0)),
                outline_colors: Vec::new(),
                fill_color: Some(clear),
                thickness: 2.0,
                metadata: Vec::new(),
            }
        })
    };
    let points = [
        outline(sample.vision.threshold_box, threshold_colour(sample.sensor)),
        outline(sample.vision.detector_box, DETECTOR_COLOUR),
    ]
    .into_iter()
    .flatten()
    .collect();
    let circles = sample
        .vision
        .tracked
        .map(|e| {
            let (x, y) = normalised_to_thumbnail(e, intrinsics);
            CircleAnnotation {
                timestamp: Some(stamp),
                position: Some(Point2 {
                    x: f64::from(x),
                    y: f64::from(y),
                }),
                diameter: 12.0,
                thickness: 2.0,
                fill_color: Some(clear),
                outline_color: Some(rgba(TRACKED_COLOUR, 1.0)),
                metadata: Vec::new(),
            }
        })
        .into_iter()
        .collect();
    ImageAnnotations {
        timestamp: Some(stamp),
        circles,
        points,
        texts: vec![TextAnnotation {
            timestamp: Some(stamp),
            position: Some(Point2 { x: 4.0, y: 16.0 }),
            text: format!("{:.1} s  {}", sample.time_s, phase_name(sample.phase)),
            font_size: 14.0,
            text_color: Some(rgba(RGBColor(255, 255, 255), 1.0)),
            background_color: Some(rgba(phase_colour(sample.phase), 0.8)),
            metadata: Vec::new(),
        }],
        metadata: Vec::new(),
    }
}
