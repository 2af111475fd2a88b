//! A rendered docking-like approach, scored: the aPad closes on one floating aMussel in an
//! irregular sea, turning towards it as visual servoing would, while the Kinect renders an RGB
//! frame every step. Hue, the detector and the fusion tracker run on every frame; each is
//! scored by its position error (normalised upright image units) against the ground-truth box
//! centre of the cap.

use lagoon_engine::SunSpec;
use lagoon_engine::rng::RngStreams;
use lagoon_engine::waves::{Spectrum, WaveSpec, Wavefield};
use serde::Serialize;

use super::super::detection::Detection;
use super::super::detector::Detector;
use super::super::error::VisionError;
use super::super::fusion::{detector_measurement, hue_measurement};
use super::super::hue::HueThresholder;
use super::super::tracker::{Tracker, TrackerInput, TrackerParams};
use super::super::truth::Truth;
use crate::render::scenes::{SCENE_DEPTH_M, floating_apad, floating_mussel};
use crate::render::snapshot::{CameraState, Environment, Pose, WaveState, WorldSnapshot};
use crate::render::{Renderer, Sensor, label_frame};

/// The approach.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ApproachParams {
    /// Seed of the sea and of the sensor noise.
    pub seed: u64,
    /// Steps (frames). Default 40.
    pub steps: usize,
    /// Time between frames (s); the thesis' tracker runs at 10 Hz. Default 0.1.
    pub dt_s: f64,
    /// The cap's start position ahead of and to the left of the aPad (m). Default (3.4, 0.5).
    pub start_m: [f32; 2],
    /// The aPad's surge speed (m/s). Default 0.5.
    pub speed_m_s: f32,
    /// Yaw-rate gain on the bearing error (rad/s per rad), eq. 2.7's shape. Default 0.8.
    pub yaw_gain: f32,
    /// Significant wave height (m). Default 0.2.
    pub hs_m: f32,
    /// The sun. Default azimuth 130°, elevation 35°.
    pub sun: SunSpec,
}

impl Default for ApproachParams {
    fn default() -> Self {
        Self {
            seed: 1,
            steps: 40,
            dt_s: 0.1,
            start_m: [3.4, 0.5],
            speed_m_s: 0.5,
            yaw_gain: 0.8,
            hs_m: 0.2,
            sun: SunSpec {
                azimuth_deg: 130.0,
                elevation_deg: 35.0,
            },
        }
    }
}

/// The sea of the approach: JONSWAP, Tp 2.5 s, from 40°, drawn from the seed.
pub fn approach_wavefield(p: &ApproachParams) -> Wavefield {
    let spec = WaveSpec::Irregular {
        hs_m: p.hs_m,
        tp_s: 2.5,
        direction_deg: 40.0,
        spreading_s: 10.0,
        components: 24,
        spectrum: Spectrum::Jonswap { gamma: 3.3 },
    };
    let streams = RngStreams::new(p.seed);
    Wavefield::from_spec(&spec, SCENE_DEPTH_M, &mut streams.stream("approach.waves"))
}

/// The snapshots of the approach, one per step (the aPad carries the camera on dock 0).
pub fn approach_snapshots(p: &ApproachParams) -> Vec<WorldSnapshot> {
    let field = approach_wavefield(p);
    let cap = p.start_m;
    let (mut xy, mut yaw) = ([0.0f32, 0.0], 0.0f32);
    (0..p.steps)
        .map(|k| {
            let t = 10.0 + k as f64 * p.dt_s;
            let clock = field.at_time(t);
            let mut apad = floating_apad(&clock, xy, yaw);
            // Roll and pitch from the local slope, as the dataset's scenes do.
            let d = 0.3;
            let sx = (clock.elevation_m(xy[0] + d, xy[1]) - clock.elevation_m(xy[0] - d, xy[1]))
                / (2.0 * d);
            let sy = (clock.elevation_m(xy[0], xy[1] + d) - clock.elevation_m(xy[0], xy[1] - d))
                / (2.0 * d);
            let (s, c) = yaw.sin_cos();
            let (along, across) = (sx * c + sy * s, -sx * s + sy * c);
            apad.world_from_body = Pose::from_position_rpy(
                apad.world_from_body.position_m,
                0.6 * across.atan(),
                -0.6 * along.atan(),
                yaw,
            );
            let mussel = floating_mussel(&clock, 0, cap, 0.0, 0.0);
            let snapshot = WorldSnapshot {
                time_s: t,
                camera: CameraState {
                    apad: 0,
                    pan_rad: 0.0,
                    angular_velocity_rad_s: [0.0; 3],
                },
                apads: vec![apad],
                mussels: vec![mussel],
                waves: WaveState::of(&field, t),
                sun: p.sun,
                environment: Environment {
                    droplets: 0.2,
                    tube_seed: p.seed,
                    ..Environment::default()
                },
                distractors: Vec::new(),
            };
            // Visual-servoing-like motion: turn towards the cap, surge along the heading.
            let bearing = (cap[1] - xy[1]).atan2(cap[0] - xy[0]) - yaw;
            let dt = p.dt_s as f32;
            yaw += dt * p.yaw_gain * bearing.tanh();
            xy = [
                xy[0] + dt * p.speed_m_s * yaw.cos(),
                xy[1] + dt * p.speed_m_s * yaw.sin(),
            ];
            snapshot
        })
        .collect()
}

/// RMS position error of one source over the joint steps.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct SequenceReport {
    /// Frames rendered.
    pub frames: usize,
    /// Frames where the cap counts (inside the region of interest, visible).
    pub frames_with_cap: usize,
    /// Frames where each source reported a position.
    pub hue_frames: usize,
    /// See [`Self::hue_frames`].
    pub detector_frames: usize,
    /// Steps where the tracker output a position.
    pub tracker_frames: usize,
    /// Steps where the cap counts and all three report: the steps scored below.
    pub joint_frames: usize,
    /// RMS error of the hue thresholder's box centre (normalised units).
    pub rms_hue: f64,
    /// RMS error of the detector's best box centre.
    pub rms_detector: f64,
    /// RMS error of the tracker's fused estimate.
    pub rms_fused: f64,
}

impl SequenceReport {
    /// The report of several approaches together (RMS over all their joint steps).
    pub fn pooled(reports: &[SequenceReport]) -> Self {
        let mut all = Self::default();
        let mut sums = [0.0f64; 3];
        for r in reports {
            all.frames += r.frames;
            all.frames_with_cap += r.frames_with_cap;
            all.hue_frames += r.hue_frames;
            all.detector_frames += r.detector_frames;
            all.tracker_frames += r.tracker_frames;
            all.joint_frames += r.joint_frames;
            let n = r.joint_frames as f64;
            for (sum, rms) in sums
                .iter_mut()
                .zip([r.rms_hue, r.rms_detector, r.rms_fused])
            {
                *sum += rms * rms * n;
            }
        }
        let n = all.joint_frames.max(1) as f64;
        [all.rms_hue, all.rms_detector, all.rms_fused] = sums.map(|s| (s / n).sqrt());
        all
    }
}

/// Renders the approach and scores hue, the detector and the tracker (Table 2.2's turbulent
/// setting, 3 consecutive detections) on it.
pub fn score_approach(
    renderer: &mut Renderer,
    hue: &mut HueThresholder,
    detector: &mut Detector,
    params: &ApproachParams,
) -> Result<SequenceReport, VisionError> {
    let mut tracker = Tracker::new(TrackerParams::turbulent());
    let snapshots = approach_snapshots(params);
    let mut report = SequenceReport {
        frames: snapshots.len(),
        ..SequenceReport::default()
    };
    let mut sums = [0.0f64; 3];
    let render = |e: crate::render::RenderError| VisionError::Render(e.to_string());
    for (k, snapshot) in snapshots.iter().enumerate() {
        let frame = renderer
            .render(snapshot, Sensor::Rgb, params.seed ^ k as u64, true)
            .map_err(render)?;
        let truth = label_frame(snapshot, &frame)
            .map(|labels| Truth::of(&labels.caps))
            .unwrap_or_default();
        let found_hue = hue.detect(&frame.pixels)?;
        let found_nn = detector.detect(&frame.pixels, 3)?.first().copied();
        let output = tracker.step(&TrackerInput {
            time_s: snapshot.time_s,
            pan_moving: false,
            hue: found_hue.map(|d| hue_measurement(d.centre())),
            detector: found_nn.map(|d| detector_measurement(d.centre())),
        });
        report.hue_frames += usize::from(found_hue.is_some());
        report.detector_frames += usize::from(found_nn.is_some());
        report.tracker_frames += usize::from(output.is_some());
        let Some(&truth_box) = truth.boxes.first() else {
            continue;
        };
        report.frames_with_cap += 1;
        let (Some(h), Some(n), Some(o)) = (found_hue, found_nn, output) else {
            continue;
        };
        let e = Detection {
            bbox_px: truth_box,
            score: 1.0,
        }
        .centre();
        let sq = |p: [f64; 2]| (p[0] - e[0]).powi(2) + (p[1] - e[1]).powi(2);
        sums[0] += sq(h.centre());
        sums[1] += sq(n.centre());
        sums[2] += sq(o.position);
        report.joint_frames += 1;
    }
    let n = report.joint_frames.max(1) as f64;
    [report.rms_hue, report.rms_detector, report.rms_fused] = sums.map(|s| (s / n).sqrt());
    Ok(report)
}
