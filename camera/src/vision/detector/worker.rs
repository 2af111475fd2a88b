//! The detector on a thread of its own ([`Worker`]), as on the robot, where it runs beside
//! the camera: [`DetectorWorker::submit`] hands it a frame and returns at once,
//! [`DetectorWorker::wait`] collects the boxes. At most one frame is in flight.

use super::Detector;
use crate::vision::detection::Detection;
use crate::vision::error::VisionError;
use crate::vision::worker::Worker;

/// A frame to detect: raw pixels and their channel count (3 RGB8, 1 L8).
type Job = (Vec<u8>, usize);

/// A [`Detector`] running on its own thread, one frame at a time.
pub struct DetectorWorker {
    worker: Worker<Job, Vec<Detection>>,
    score_threshold: f32,
}

impl DetectorWorker {
    /// Moves `detector` onto a new thread.
    pub fn spawn(detector: Detector) -> Result<Self, VisionError> {
        let score_threshold = detector.score_threshold();
        let worker = Worker::spawn(
            "detector",
            move || Ok(detector),
            |detector: &mut Detector, (pixels, channels): Job| detector.detect(&pixels, channels),
        )?;
        Ok(Self {
            worker,
            score_threshold,
        })
    }

    /// The detector's operating threshold ([`Detector::score_threshold`]).
    pub fn score_threshold(&self) -> f32 {
        self.score_threshold
    }

    /// Whether a frame was submitted and its boxes not yet collected.
    pub fn busy(&self) -> bool {
        self.worker.in_flight() > 0
    }

    /// Starts detecting a raw frame (see [`Detector::detect`]). At most one frame is in
    /// flight: submitting while [`Self::busy`] is an error.
    pub fn submit(&mut self, pixels: Vec<u8>, channels: usize) -> Result<(), VisionError> {
        if self.busy() {
            return Err(VisionError::Inference(
                "the detector is still working on the previous frame".into(),
            ));
        }
        self.worker.submit((pixels, channels))
    }

    /// Waits for the boxes of the frame in flight (best first).
    pub fn wait(&mut self) -> Result<Vec<Detection>, VisionError> {
        self.worker.wait()
    }

    /// Detects one frame and waits for it.
    pub fn detect(
        &mut self,
        pixels: Vec<u8>,
        channels: usize,
    ) -> Result<Vec<Detection>, VisionError> {
        self.submit(pixels, channels)?;
        self.wait()
    }

    /// Drops a result still in flight (e.g. when an attempt ends while the detector works),
    /// so the next attempt starts with the worker idle.
    pub fn discard(&mut self) -> Result<(), VisionError> {
        self.worker.discard()
    }
}
