//! [`ModelVision`]: the docking vision without rendering. It draws what the thresholder and
//! the detector would report from a [`MeasurementModel`] and the [`CapView`]s of the frame
//! (`render::capture::cap_views`), delays the thresholder's finds and schedules the
//! detector's as [`crate::vision::docking::DockingVision`] does ([`DelayLine`],
//! [`DetectorSchedule`]) and steps the same
//! [`Tracker`] with the same measurements ([`track`]), so its [`Seen`] means the same.

use std::convert::Infallible;
use std::sync::Arc;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;

use super::{
    FALSE_GRID_X, FALSE_GRID_Y, MeasurementConditions, MeasurementModel, ROI_TOP_E_Y, Source, Table,
};
use crate::render::Sensor;
use crate::render::capture::CapView;
use crate::vision::Detection;
use crate::vision::Tracker;
use crate::vision::detection::normalised_to_raw;
use crate::vision::docking::{DetectorJob, DetectorSchedule, DockingVisionParams, Seen, track};
use crate::vision::worker::DelayLine;

/// The measurement model in place of the camera and vision of one docking attempt.
pub struct ModelVision {
    draws: Draws,
    /// The thresholder's finds in its pipeline.
    threshold_due: DelayLine<Option<Detection>>,
    schedule: DetectorSchedule,
    tracker: Tracker,
}

/// The model's draws of one sensor, from one stream.
struct Draws {
    sensor: Sensor,
    model: Arc<MeasurementModel>,
    rng: ChaCha8Rng,
    /// The detector's find on the frame it works on.
    in_flight: Option<Detection>,
    /// Per source and cap (aMussel id): when it was last drawn on and whether it was hit.
    last: Vec<(Source, u32, f64, bool)>,
}

impl ModelVision {
    /// The model vision of `sensor` with `params`' tracker and both latencies (its
    /// thresholder settings are what the model was fitted with), drawing from its own
    /// ChaCha8 stream seeded with `seed`.
    pub fn new(
        sensor: Sensor,
        params: &DockingVisionParams,
        model: Arc<MeasurementModel>,
        seed: u64,
    ) -> Self {
        Self {
            draws: Draws {
                sensor,
                model,
                rng: ChaCha8Rng::seed_from_u64(seed),
                in_flight: None,
                last: Vec::new(),
            },
            threshold_due: DelayLine::new(params.thresholder_latency_s),
            schedule: DetectorSchedule::new(params.detector_latency_s),
            tracker: Tracker::new(params.tracker),
        }
    }

    /// The sensor its draws are for.
    pub fn sensor(&self) -> Sensor {
        self.draws.sensor
    }

    /// Draws for `sensor` from now on (the camera switched, e.g. RGB to IR at dusk); the
    /// tracker keeps its estimate.
    pub fn set_sensor(&mut self, sensor: Sensor) {
        self.draws.sensor = sensor;
    }

    /// One camera tick at `time_s`: draws the thresholder's find on `caps` (the frame's
    /// [`CapView`]s, e.g. from `render::capture::cap_views`) now (it arrives
    /// `thresholder_latency_s` later), starts the detector on them
    /// when it is free (its find arrives `detector_latency_s` later), and steps the tracker.
    /// The table is chosen by the sensor, `conditions` and the views' sun offset.
    pub fn see(
        &mut self,
        caps: &[CapView],
        conditions: &MeasurementConditions,
        time_s: f64,
        pan_moving: bool,
    ) -> Seen {
        let find = self.draws.draw(Source::Threshold, caps, conditions, time_s);
        self.threshold_due.push(time_s, find);
        let threshold = self.threshold_due.due(time_s).last().flatten();
        let Ok(detector) = self.schedule.tick(
            time_s,
            &mut ModelJob {
                draws: &mut self.draws,
                caps,
                conditions,
                time_s,
            },
        );
        track(&mut self.tracker, time_s, pan_moving, threshold, detector)
    }
}

impl Draws {
    /// What `source` reports on the frame of `time_s`: the largest cap it finds (each
    /// findable cap with its bin's `p_detect`, leaning towards the outcome of the last draw
    /// on that cap by the table's [`super::Memory`]), its centre displaced by the bin's bias
    /// and σ; else a false find with `p_false`.
    fn draw(
        &mut self,
        source: Source,
        caps: &[CapView],
        conditions: &MeasurementConditions,
        time_s: f64,
    ) -> Option<Detection> {
        if conditions.dark {
            return None;
        }
        let model = Arc::clone(&self.model);
        let hs = model.hs_class(conditions.hs_m);
        // Every view of a frame carries the same offset; with no cap at all, the sun is
        // taken as behind the camera.
        let sun_offset = caps
            .first()
            .map_or(std::f32::consts::PI, |c| c.sun_offset_rad);
        let sun = model.sun_class(self.sensor, conditions.sun_elevation_deg, sun_offset);
        let table = model.table(self.sensor, source, sun, hs)?;
        let mut best: Option<(f32, Detection)> = None;
        for cap in caps {
            // One uniform draw per cap, findable or not, keeps the stream aligned.
            let u: f64 = self.rng.random();
            let (Some(centre), Some(bbox)) = (cap.centre, cap.projected_bbox_px) else {
                continue;
            };
            let Some(bin) = model.range_bin(cap.range_m).map(|b| &table.bins[b]) else {
                continue;
            };
            if !MeasurementModel::findable(cap) {
                continue;
            }
            let last = self
                .last
                .iter()
                .position(|&(s, id, ..)| s == source && id == cap.mussel_id);
            let before = last.map(|i| (time_s - self.last[i].2, self.last[i].3));
            let hit = u < table.memory.p_hit(bin.p_detect, before);
            let record = (source, cap.mussel_id, time_s, hit);
            match last {
                Some(i) => self.last[i] = record,
                None => self.last.push(record),
            }
            if !hit {
                continue;
            }
            let e = [0, 1].map(|i| {
                let z: f64 = self.rng.sample(StandardNormal);
                f64::from(centre[i]) + bin.bias[i] + bin.sigma[i] * z
            });
            let size = [bbox[2] - bbox[0], bbox[3] - bbox[1]];
            let area = size[0] * size[1];
            if best.is_none_or(|(a, _)| area > a) {
                best = Some((area, detection_at(e, size, table.score)));
            }
        }
        if let Some((_, d)) = best {
            return Some(d);
        }
        self.false_find(table)
    }

    /// A false find with the table's `p_false`, in a grid cell drawn by its counts.
    fn false_find(&mut self, table: &Table) -> Option<Detection> {
        let ff = &table.false_finds;
        let u: f64 = self.rng.random();
        let total: u32 = ff.cells.iter().sum();
        if u >= ff.p_false || total == 0 {
            return None;
        }
        let mut pick = self.rng.random_range(0..total);
        let cell = ff
            .cells
            .iter()
            .position(|&c| {
                if pick < c {
                    true
                } else {
                    pick -= c;
                    false
                }
            })
            .unwrap_or(0);
        let (col, row) = (cell % FALSE_GRID_X, cell / FALSE_GRID_X);
        let (w, h) = (
            2.0 / FALSE_GRID_X as f64,
            (1.0 - ROI_TOP_E_Y) / FALSE_GRID_Y as f64,
        );
        let e = [
            -1.0 + w * (col as f64 + self.rng.random::<f64>()),
            ROI_TOP_E_Y + h * (row as f64 + self.rng.random::<f64>()),
        ];
        Some(detection_at(e, ff.box_px, table.score))
    }
}

/// A box of `size` (raw px, `[width, height]`) centred at normalised upright `e`.
fn detection_at(e: [f64; 2], size: [f32; 2], score: f32) -> Detection {
    let [u, v] = normalised_to_raw(e);
    Detection {
        bbox_px: [
            u - size[0] / 2.0,
            v - size[1] / 2.0,
            u + size[0] / 2.0,
            v + size[1] / 2.0,
        ],
        score,
    }
}

/// The detector's draw on one frame, as the schedule starts and finishes it.
struct ModelJob<'v, 'c> {
    draws: &'v mut Draws,
    caps: &'c [CapView],
    conditions: &'c MeasurementConditions,
    /// The frame's time (s).
    time_s: f64,
}

impl DetectorJob for ModelJob<'_, '_> {
    type Error = Infallible;

    fn start(&mut self) -> Result<(), Infallible> {
        self.draws.in_flight =
            self.draws
                .draw(Source::Detector, self.caps, self.conditions, self.time_s);
        Ok(())
    }

    fn finish(&mut self) -> Result<Option<Detection>, Infallible> {
        Ok(self.draws.in_flight.take())
    }
}
