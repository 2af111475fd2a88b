//! A loop tick as Lagoon's ROS outputs take it ([`lagoon_bridge::tick::TickState`]): the
//! ROS 2 bag of `lagoon dock --ros2-bag` and the live ROS 1 bridge of `lagoon dock --ros`.

use lagoon_bridge::tick::{CameraView, Find, PlanarPose, TickState};
use lagoon_camera::render::{Frame, Sensor};
use serde_json::json;

use super::phase_name;
use crate::closed_loop::LoopSample;
use crate::foxglove_log::sim_ns;

/// The thresholder's and the detector's finds of `sample`.
fn finds(sample: &LoopSample) -> Vec<Find> {
    let find = |source, b: Option<[f32; 4]>, score: f32| {
        b.map(|b| Find {
            source,
            box_raw_px: b.map(f64::from),
            score: f64::from(score),
        })
    };
    [
        find("threshold", sample.vision.threshold_box, 1.0),
        find(
            "detector",
            sample.vision.detector_box,
            sample.vision.detector_score.unwrap_or(f32::NAN),
        ),
    ]
    .into_iter()
    .flatten()
    .collect()
}

/// `sample` (and `frame`, on camera ticks) as the ROS outputs publish it.
pub fn tick_state<'a>(sample: &LoopSample, frame: Option<&'a Frame>) -> TickState<'a> {
    let planar = |[x, y]: [f32; 2], heading_rad: f32| PlanarPose {
        x_m: f64::from(x),
        y_m: f64::from(y),
        heading_rad: f64::from(heading_rad),
    };
    let camera = frame.map(|f| {
        let i = &f.intrinsics;
        CameraView {
            pixels: &f.pixels,
            mono: f.sensor == Sensor::Ir,
            width: i.width,
            height: i.height,
            fx: f64::from(i.fx),
            fy: f64::from(i.fy),
            cx: f64::from(i.cx),
            cy: f64::from(i.cy),
            position_m: f.camera.position_m.map(f64::from),
            world_from_optical: f.camera.world_from_optical.map(|c| c.map(f64::from)),
        }
    });
    let time_ns = sim_ns(sample.time_s);
    let vision = json!({
        "stamp_ns": time_ns,
        "sensor": match sample.sensor { Sensor::Rgb => "rgb", Sensor::Ir => "ir" },
        "threshold_box_raw_px": sample.vision.threshold_box,
        "detector_box_raw_px": sample.vision.detector_box,
        "detector_score": sample.vision.detector_score,
        "tracked": sample.vision.tracked,
        "tracked_velocity": sample.vision.tracked_velocity,
        "tracked_variance": sample.vision.tracked_variance,
    });
    TickState {
        time_ns,
        apad_truth: planar(sample.truth.apad_m, sample.truth.heading_rad),
        estimate: planar(sample.estimate_m, sample.estimate_heading_rad),
        amussel_truth_m: sample.truth.nearest_amussel_m.map(f64::from),
        camera,
        speed_reference: sample.command.nu_ref.map(|nu| nu.map(f64::from)),
        phase: phase_name(sample.phase),
        vision_json: vision.to_string(),
        finds: finds(sample),
        gauges: sample.gauges,
    }
}
