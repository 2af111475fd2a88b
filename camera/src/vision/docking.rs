//! The docking vision on one Kinect frame: the thresholder (hue/CLAHE by day, IR at
//! night) and the SSD detector, with the own-vessel mask keeping the aPad's lit prongs and
//! hull out of both, then the fusion tracker (EKF) on what they found.
//!
//! Both sources take simulated time, as on the robot. The thresholder works on every frame
//! as a pipeline: each frame's find reaches the tracker `thresholder_latency_s` later (the
//! original's thresholder put out 10 frames/s, one camera period). The detector, when free,
//! starts on the newest frame, and its find reaches the tracker `detector_latency_s` later
//! (on the first camera tick at or after that time, when the detector is free again);
//! frames that come while it works are not detected. Each source runs on its own thread
//! ([`Worker`], [`DetectorWorker`]) while the loop renders the next frames; which frames
//! they see and when their finds are used depend on simulated time only.

use std::sync::Arc;

use crate::render::{Frame, Sensor};
use crate::vision::fusion::{detector_measurement, hue_measurement};
use crate::vision::worker::{DelayLine, TIME_EPS_S, Worker};
use crate::vision::{
    Detection, DetectorWorker, HueParams, HueThresholder, IrParams, IrThresholder, Tracker,
    TrackerInput, TrackerOutput, TrackerParams, VisionError,
};

use lagoon_vessels::docking::ParameterSet;

use crate::vision::own_mask::OwnMask;

/// What the vision made of one frame.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Seen {
    /// The thresholder's box (hue/CLAHE, or IR at night), off the own vessel.
    pub threshold: Option<Detection>,
    /// The detector's best box off the own vessel.
    pub detector: Option<Detection>,
    /// The tracker's estimate, when its heuristics allow one.
    pub tracked: Option<TrackerOutput>,
}

/// Settings of the docking vision.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DockingVisionParams {
    pub hue: HueParams,
    pub ir: IrParams,
    pub tracker: TrackerParams,
    /// Simulated compute time of the detector per frame (s).
    pub detector_latency_s: f64,
    /// Simulated time from a frame to its thresholder find reaching the tracker (s); the
    /// thresholder works on every frame, as a pipeline.
    pub thresholder_latency_s: f64,
}

impl DockingVisionParams {
    /// Table 2.2's `set` for the tracker, the default hue thresholder, the IR thresholder
    /// as the own-vessel mask allows, and both sources without latency.
    pub fn for_set(set: ParameterSet) -> Self {
        Self {
            hue: HueParams::default(),
            // The own-vessel mask removes the lit prongs that the area and near-edge limits
            // guard against; a cap near the slot under the illuminator blooms past
            // 12 000 px, its glow on the water reaching the bottom edge.
            ir: IrParams {
                max_area_px: 60_000,
                near_edge_px: -1.0,
                ..IrParams::default()
            },
            tracker: TrackerParams::for_set(set),
            detector_latency_s: 0.0,
            thresholder_latency_s: 0.0,
        }
    }
}

/// Thresholder, detector, own-vessel mask and tracker of one docking attempt.
pub struct DockingVision<'a> {
    sensor: Sensor,
    thresholder: Worker<ThresholdJob, Option<Detection>>,
    /// The frames in the thresholder's pipeline, by when their finds are due.
    threshold_due: DelayLine<()>,
    detector: Option<&'a mut DetectorWorker>,
    schedule: DetectorSchedule,
    own: Option<Arc<OwnMask>>,
    tracker: Tracker,
}

/// The thresholders of both sensors, on the thresholder's thread.
struct Thresholders {
    hue: HueThresholder,
    ir: IrThresholder,
}

/// One frame for the thresholder: its raw pixels, sensor and the own-vessel mask then.
struct ThresholdJob {
    pixels: Vec<u8>,
    sensor: Sensor,
    own: Option<Arc<OwnMask>>,
}

impl Thresholders {
    /// The thresholder's box on one frame (hue/CLAHE by day, IR at night with the own
    /// vessel blanked), off the own vessel.
    fn threshold(&mut self, job: ThresholdJob) -> Result<Option<Detection>, VisionError> {
        let ThresholdJob {
            mut pixels,
            sensor,
            own,
        } = job;
        let find = match sensor {
            Sensor::Rgb => self.hue.detect(&pixels)?,
            Sensor::Ir => {
                if let Some(m) = &own {
                    m.blank(&mut pixels);
                }
                self.ir.detect(&pixels)?
            }
        };
        Ok(find.filter(|d| !own.as_ref().is_some_and(|m| m.covers(d))))
    }
}

impl<'a> DockingVision<'a> {
    /// The vision for frames of `sensor`, with `params`' thresholds and tracker settings;
    /// without a detector only the thresholder feeds the tracker.
    pub fn new(
        sensor: Sensor,
        params: &DockingVisionParams,
        detector: Option<&'a mut DetectorWorker>,
    ) -> Result<Self, VisionError> {
        let thresholders = Thresholders {
            hue: HueThresholder::new(params.hue)?,
            ir: IrThresholder { params: params.ir },
        };
        Ok(Self {
            sensor,
            thresholder: Worker::spawn(
                "thresholder",
                move || Ok(thresholders),
                Thresholders::threshold,
            )?,
            threshold_due: DelayLine::new(params.thresholder_latency_s),
            detector,
            schedule: DetectorSchedule::new(params.detector_latency_s),
            own: None,
            tracker: Tracker::new(params.tracker),
        })
    }

    /// The sensor whose frames it sees.
    pub fn sensor(&self) -> Sensor {
        self.sensor
    }

    /// Sees frames of `sensor` from now on (the camera switched, e.g. RGB to IR at dusk):
    /// the thresholder follows it and the own-vessel mask is taken again from the next
    /// still frame; the tracker keeps its estimate.
    pub fn set_sensor(&mut self, sensor: Sensor) {
        if sensor != self.sensor {
            self.sensor = sensor;
            self.own = None;
        }
    }

    /// Whether the next frame must carry its id passes: the own-vessel mask is taken from
    /// the first frame after the pan has stopped.
    pub fn wants_id_passes(&self, pan_moving: bool) -> bool {
        self.own.is_none() && !pan_moving
    }

    /// Hands `frame` (taken at `time_s`) to both sources and steps the tracker with the
    /// finds that have arrived by now.
    pub fn see(
        &mut self,
        frame: &Frame,
        time_s: f64,
        pan_moving: bool,
    ) -> Result<Seen, VisionError> {
        if self.wants_id_passes(pan_moving) {
            self.own = OwnMask::from_frame(frame).map(Arc::new);
        }
        self.thresholder.submit(ThresholdJob {
            pixels: frame.pixels.clone(),
            sensor: self.sensor,
            own: self.own.clone(),
        })?;
        self.threshold_due.push(time_s, ());
        // The newest find due by now (one a tick, once the pipeline is full).
        let mut threshold = None;
        for () in self.threshold_due.due(time_s) {
            threshold = self.thresholder.wait()?;
        }
        let own = &self.own;
        let channels = match self.sensor {
            Sensor::Rgb => 3,
            Sensor::Ir => 1,
        };
        let detector = match self.detector.as_deref_mut() {
            Some(worker) => self.schedule.tick(
                time_s,
                &mut WorkerJob {
                    worker,
                    pixels: &frame.pixels,
                    channels,
                    own: own.as_deref(),
                },
            )?,
            None => None,
        };
        Ok(track(
            &mut self.tracker,
            time_s,
            pan_moving,
            threshold,
            detector,
        ))
    }
}

/// The detector's timing in simulated time, for every vision that has one ([`DockingVision`],
/// the measurement model's `ModelVision`): when free it starts on the current frame; its
/// find is handed on at the first tick at or after `start + latency`, when it is free again.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DetectorSchedule {
    /// Simulated compute time of the detector per frame (s).
    latency_s: f64,
    /// When the frame the detector works on is done (s, simulated); `None` when free.
    ready_s: Option<f64>,
}

/// A detector as [`DetectorSchedule`] drives it.
pub trait DetectorJob {
    /// What can go wrong.
    type Error;
    /// Starts on the current frame.
    fn start(&mut self) -> Result<(), Self::Error>;
    /// Waits for the frame started last and gives its best find.
    fn finish(&mut self) -> Result<Option<Detection>, Self::Error>;
}

impl DetectorSchedule {
    /// A free detector taking `latency_s` of simulated time per frame.
    pub fn new(latency_s: f64) -> Self {
        Self {
            latency_s,
            ready_s: None,
        }
    }

    /// One camera tick at `time_s`: the find of the frame in flight when it is done by now,
    /// and `job` started on this frame when the detector is free (with no latency its find
    /// is handed on at once).
    pub fn tick<J: DetectorJob>(
        &mut self,
        time_s: f64,
        job: &mut J,
    ) -> Result<Option<Detection>, J::Error> {
        let due = |ready_s: Option<f64>| ready_s.is_some_and(|r| r <= time_s + TIME_EPS_S);
        let mut find = None;
        // The frame in flight is done by now: its find arrives, the detector is free.
        if due(self.ready_s) {
            self.ready_s = None;
            find = job.finish()?;
        }
        // Free: it starts on this frame.
        if self.ready_s.is_none() {
            job.start()?;
            self.ready_s = Some(time_s + self.latency_s);
            if due(self.ready_s) {
                self.ready_s = None;
                find = job.finish()?;
            }
        }
        Ok(find)
    }
}

/// The detector worker on one frame, its finds on the own vessel dropped.
struct WorkerJob<'w, 'f> {
    worker: &'w mut DetectorWorker,
    pixels: &'f [u8],
    channels: usize,
    own: Option<&'f OwnMask>,
}

impl DetectorJob for WorkerJob<'_, '_> {
    type Error = VisionError;

    fn start(&mut self) -> Result<(), VisionError> {
        self.worker.submit(self.pixels.to_vec(), self.channels)
    }

    fn finish(&mut self) -> Result<Option<Detection>, VisionError> {
        let own = self.own;
        Ok(self
            .worker
            .wait()?
            .into_iter()
            .find(|d| !own.is_some_and(|m| m.covers(d))))
    }
}

/// Steps `tracker` with the two sources' finds of one frame (at `time_s`), as every docking
/// vision does, and gives what was seen.
pub fn track(
    tracker: &mut Tracker,
    time_s: f64,
    pan_moving: bool,
    threshold: Option<Detection>,
    detector: Option<Detection>,
) -> Seen {
    let tracked = tracker.step(&TrackerInput {
        time_s,
        pan_moving,
        hue: threshold.map(|d| hue_measurement(d.centre())),
        detector: detector.map(|d| detector_measurement(d.centre())),
    });
    Seen {
        threshold,
        detector,
        tracked,
    }
}

impl<'a> DockingVision<'a> {
    /// Ends the attempt, giving the detector back idle for the next one.
    pub fn into_detector(mut self) -> Option<&'a mut DetectorWorker> {
        let mut detector = self.detector.take();
        if let Some(worker) = detector.as_deref_mut() {
            let _ = worker.discard();
        }
        detector
    }
}

impl Drop for DockingVision<'_> {
    /// An attempt that ends while the detector works leaves it idle for the next one.
    fn drop(&mut self) {
        if let Some(worker) = self.detector.as_deref_mut() {
            let _ = worker.discard();
        }
    }
}
