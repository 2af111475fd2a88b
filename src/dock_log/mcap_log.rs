//! The run as an MCAP log for Foxglove, written as the ticks arrive (LZ4 chunks of ≈ 1 MiB
//! buffered, then written) into a temporary file renamed into place by
//! [`McapLog::finish`]. JSON messages with JSON-schema channels, one message per channel per
//! camera tick, logged at the simulated time: Foxglove's well-known `CompressedImage` and
//! `PoseInFrame` where they fit, plain JSON for the rest.

use std::path::Path;

use base64::Engine;
use base64::engine::general_purpose::STANDARD as BASE64;
use image::RgbImage;
use image::codecs::jpeg::JpegEncoder;
use lagoon_camera::render::Sensor;
use lagoon_camera::render::kinect::Intrinsics;
use plotters::style::RGBColor;
use serde_json::{Value, json};

use super::{
    DETECTOR_COLOUR, DockLogError, TRACKED_COLOUR, normalised_to_thumbnail, phase_colour,
    phase_name, raw_to_thumbnail, threshold_colour,
};
use crate::closed_loop::LoopSample;
use crate::json_mcap::{Channel, JsonMcap, stamp};

/// Topics, one channel each.
pub mod topics {
    /// The upright half-size camera frame (foxglove.CompressedImage, JPEG).
    pub const IMAGE: &str = "/camera/image";
    /// The boxes, the tracked point, the time and the phase over the frame, in its pixels
    /// (foxglove.ImageAnnotations).
    pub const ANNOTATIONS: &str = "/camera/annotations";
    /// The aPad's pose in the world (foxglove.PoseInFrame; z = 0, yaw only).
    pub const APAD_POSE: &str = "/apad/pose";
    /// The nearest aMussel's position in the world, ground truth (foxglove.PoseInFrame).
    pub const AMUSSEL_POSE: &str = "/amussel/pose";
    /// The thresholder's and the detector's finds.
    pub const DETECTIONS: &str = "/vision/detections";
    /// The fused tracker's state.
    pub const TRACKER: &str = "/vision/tracker";
    /// The docking controller's commands.
    pub const COMMAND: &str = "/docking/command";
    /// The docking phase and the distance to the aMussel.
    pub const PHASE: &str = "/docking/phase";
    /// Every topic.
    pub const ALL: [&str; 8] = [
        IMAGE,
        ANNOTATIONS,
        APAD_POSE,
        AMUSSEL_POSE,
        DETECTIONS,
        TRACKER,
        COMMAND,
        PHASE,
    ];
}

/// JPEG quality of the logged frames (0–100).
const JPEG_QUALITY: u8 = 80;
/// Frame id of the world (ENU, m) and of the camera.
const WORLD: &str = "world";
const CAMERA: &str = "kinect";
/// foxglove.PointsAnnotationType of a closed outline.
const LINE_LOOP: u8 = 2;

/// An MCAP log being written.
pub struct McapLog {
    log: JsonMcap,
}

impl McapLog {
    /// Starts the log at `path` (its directory must exist); nothing appears under `path`
    /// until [`McapLog::finish`].
    pub fn create(path: &Path) -> Result<Self, DockLogError> {
        let channels: Vec<Channel> = topics::ALL
            .iter()
            .map(|&topic| {
                let (schema_name, schema) = schema(topic);
                Channel {
                    topic,
                    schema_name,
                    schema,
                }
            })
            .collect();
        Ok(Self {
            log: JsonMcap::create(path, &channels)?,
        })
    }

    /// Logs one camera tick: `thumbnail` is the upright frame to log (see
    /// [`super::upright_thumbnail`]), `intrinsics` those of the raw frame.
    pub fn tick(
        &mut self,
        sample: &LoopSample,
        view: Option<(&Intrinsics, &RgbImage)>,
    ) -> Result<(), DockLogError> {
        let stamp = stamp(sample.time_s);
        let find = |b: Option<[f32; 4]>, e: Option<[f64; 2]>| {
            b.zip(e).map(|(b, e)| json!({ "box_raw_px": b, "e": e }))
        };
        let (heading_sin, heading_cos) = (sample.truth.heading_rad / 2.0).sin_cos();
        // The camera and its annotations (channels 0 and 1) only on ticks that rendered.
        let mut messages: Vec<(usize, Value)> = Vec::with_capacity(8);
        if let Some((intrinsics, thumbnail)) = view {
            let mut jpeg = Vec::new();
            JpegEncoder::new_with_quality(&mut jpeg, JPEG_QUALITY).encode_image(thumbnail)?;
            messages.push((
                0,
                json!({
                    "timestamp": stamp,
                    "frame_id": CAMERA,
                    "format": "jpeg",
                    "data": BASE64.encode(&jpeg),
                }),
            ));
            messages.push((1, annotations(&stamp, sample, intrinsics)));
        }
        let rest: [Value; 6] = [
            pose(
                &stamp,
                sample.truth.apad_m,
                json!({ "x": 0.0, "y": 0.0, "z": heading_sin, "w": heading_cos }),
            ),
            pose(
                &stamp,
                sample.truth.nearest_amussel_m,
                json!({ "x": 0.0, "y": 0.0, "z": 0.0, "w": 1.0 }),
            ),
            json!({
                "sensor": match sample.sensor { Sensor::Rgb => "rgb", Sensor::Ir => "ir" },
                "threshold": find(sample.threshold_box, sample.threshold),
                "detector": find(sample.detector_box, sample.detector),
            }),
            json!({
                "position": sample.tracked,
                "velocity": sample.tracked_velocity,
                "variance": sample.tracked_variance,
            }),
            json!({
                "nu_ref": sample.nu_ref.map(|[u, v, r]| json!({
                    "u_m_s": u, "v_m_s": v, "r_rad_s": r,
                })),
                "shutter_closing": sample.shutter_closing,
            }),
            json!({
                "phase": phase_name(sample.phase),
                "amussel_distance_m": sample.truth.nearest_amussel_distance_m,
            }),
        ];
        messages.extend(rest.into_iter().enumerate().map(|(i, m)| (i + 2, m)));
        Ok(self.log.write(sample.time_s, messages)?)
    }

    /// Writes the summary and renames the file into place.
    pub fn finish(self) -> Result<(), DockLogError> {
        Ok(self.log.finish()?)
    }
}

/// A colour as foxglove.Color (components in [0, 1]) with opacity `alpha`.
fn rgba(RGBColor(r, g, b): RGBColor, alpha: f64) -> Value {
    let c = |v: u8| f64::from(v) / 255.0;
    json!({ "r": c(r), "g": c(g), "b": c(b), "a": alpha })
}

/// A foxglove.ImageAnnotations over the upright thumbnail: the thresholder's and the
/// detector's boxes as line loops, the tracked point as a circle, the time and phase as text.
fn annotations(stamp: &Value, sample: &LoopSample, intrinsics: &Intrinsics) -> Value {
    let clear = rgba(RGBColor(0, 0, 0), 0.0);
    let outline = |found: Option<[f32; 4]>, colour: RGBColor| {
        found.map(|[u0, v0, u1, v1]| {
            let corners = [[u0, v0], [u1, v0], [u1, v1], [u0, v1]].map(|p| {
                let (x, y) = raw_to_thumbnail(p, intrinsics);
                json!({ "x": x, "y": y })
            });
            json!({
                "timestamp": stamp,
                "type": LINE_LOOP,
                "points": corners,
                "outline_color": rgba(colour, 1.0),
                "outline_colors": [],
                "fill_color": clear,
                "thickness": 2.0,
            })
        })
    };
    let boxes: Vec<Value> = [
        outline(sample.threshold_box, threshold_colour(sample.sensor)),
        outline(sample.detector_box, DETECTOR_COLOUR),
    ]
    .into_iter()
    .flatten()
    .collect();
    let circles: Vec<Value> = sample
        .tracked
        .map(|e| {
            let (x, y) = normalised_to_thumbnail(e, intrinsics);
            json!({
                "timestamp": stamp,
                "position": { "x": x, "y": y },
                "diameter": 12.0,
                "thickness": 2.0,
                "fill_color": clear,
                "outline_color": rgba(TRACKED_COLOUR, 1.0),
            })
        })
        .into_iter()
        .collect();
    json!({
        "circles": circles,
        "points": boxes,
        "texts": [{
            "timestamp": stamp,
            "position": { "x": 4.0, "y": 16.0 },
            "text": format!("{:.1} s  {}", sample.time_s, phase_name(sample.phase)),
            "font_size": 14.0,
            "text_color": rgba(RGBColor(255, 255, 255), 1.0),
            "background_color": rgba(phase_colour(sample.phase), 0.8),
        }],
    })
}

/// A foxglove.PoseInFrame in the world at `xy_m` (z = 0).
fn pose(stamp: &Value, [x, y]: [f32; 2], orientation: Value) -> Value {
    json!({
        "timestamp": stamp,
        "frame_id": WORLD,
        "pose": {
            "position": { "x": x, "y": y, "z": 0.0 },
            "orientation": orientation,
        },
    })
}

/// The schema name and JSON schema of `topic`.
fn schema(topic: &str) -> (&'static str, Value) {
    let number = json!({ "type": "number" });
    let pair = json!({ "type": ["array", "null"], "items": number, "minItems": 2, "maxItems": 2 });
    let time = json!({
        "type": "object",
        "properties": {
            "sec": { "type": "integer", "minimum": 0 },
            "nsec": { "type": "integer", "minimum": 0, "maximum": 999_999_999 },
        },
    });
    let xyz = |keys: &[&str]| {
        let properties: serde_json::Map<String, Value> = keys
            .iter()
            .map(|k| (k.to_string(), number.clone()))
            .collect();
        json!({ "type": "object", "properties": properties })
    };
    let object = |properties: Value| json!({ "type": "object", "properties": properties });
    let find = json!({
        "type": ["object", "null"],
        "properties": {
            "box_raw_px": { "type": "array", "items": number, "description": "x0, y0, x1, y1 in the raw sideways 640 × 480 frame (px)" },
            "e": { "type": "array", "items": number, "description": "box centre, normalised upright [e_x, e_y] in [-1, 1], y down" },
        },
    });
    let point = xyz(&["x", "y"]);
    let colour = xyz(&["r", "g", "b", "a"]);
    let array = |items: Value| json!({ "type": "array", "items": items });
    match topic {
        topics::ANNOTATIONS => (
            "foxglove.ImageAnnotations",
            object(json!({
                "circles": array(object(json!({
                    "timestamp": time,
                    "position": point,
                    "diameter": number,
                    "thickness": number,
                    "fill_color": colour,
                    "outline_color": colour,
                }))),
                "points": array(object(json!({
                    "timestamp": time,
                    "type": { "type": "integer", "description": "2 = LINE_LOOP" },
                    "points": array(point.clone()),
                    "outline_color": colour,
                    "outline_colors": array(colour.clone()),
                    "fill_color": colour,
                    "thickness": number,
                }))),
                "texts": array(object(json!({
                    "timestamp": time,
                    "position": point,
                    "text": { "type": "string" },
                    "font_size": number,
                    "text_color": colour,
                    "background_color": colour,
                }))),
            })),
        ),
        topics::IMAGE => (
            "foxglove.CompressedImage",
            object(json!({
                "timestamp": time,
                "frame_id": { "type": "string" },
                "data": { "type": "string", "contentEncoding": "base64" },
                "format": { "type": "string" },
            })),
        ),
        topics::APAD_POSE | topics::AMUSSEL_POSE => (
            "foxglove.PoseInFrame",
            object(json!({
                "timestamp": time,
                "frame_id": { "type": "string" },
                "pose": object(json!({
                    "position": xyz(&["x", "y", "z"]),
                    "orientation": xyz(&["x", "y", "z", "w"]),
                })),
            })),
        ),
        topics::DETECTIONS => (
            "lagoon.Detections",
            object(json!({
                "sensor": { "type": "string", "enum": ["rgb", "ir"] },
                "threshold": find,
                "detector": find,
            })),
        ),
        topics::TRACKER => (
            "lagoon.TrackerState",
            object(json!({
                "position": pair,
                "velocity": pair,
                "variance": pair,
            })),
        ),
        topics::COMMAND => (
            "lagoon.DockingCommand",
            object(json!({
                "nu_ref": {
                    "type": ["object", "null"],
                    "description": "body-frame speed reference; null = hold position",
                    "properties": xyz(&["u_m_s", "v_m_s", "r_rad_s"])["properties"],
                },
                "shutter_closing": { "type": "boolean" },
            })),
        ),
        _ => (
            "lagoon.DockingPhase",
            object(json!({
                "phase": { "type": "string" },
                "amussel_distance_m": number,
            })),
        ),
    }
}
