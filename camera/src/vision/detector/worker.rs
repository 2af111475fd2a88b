//! The detector on a thread of its own, as on the robot, where it runs beside the camera:
//! [`DetectorWorker::submit`] hands it a frame and returns at once, [`DetectorWorker::wait`]
//! collects the boxes. The caller decides, in simulated time, which frames are detected and
//! when their boxes are used, so the results do not depend on wall-clock timing; the thread
//! only lets the detection of one frame overlap the rendering of the next ones.

use std::sync::mpsc::{self, Receiver, Sender};
use std::thread::JoinHandle;

use super::Detector;
use crate::vision::detection::Detection;
use crate::vision::error::VisionError;

/// A frame to detect: raw pixels and their channel count (3 RGB8, 1 L8).
type Job = (Vec<u8>, usize);

/// A [`Detector`] running on its own thread, one frame at a time.
pub struct DetectorWorker {
    jobs: Option<Sender<Job>>,
    results: Receiver<Result<Vec<Detection>, VisionError>>,
    thread: Option<JoinHandle<()>>,
    in_flight: bool,
    score_threshold: f32,
}

impl DetectorWorker {
    /// Moves `detector` onto a new thread.
    pub fn spawn(mut detector: Detector) -> Result<Self, VisionError> {
        let score_threshold = detector.score_threshold();
        let (jobs, inbox) = mpsc::channel::<Job>();
        let (outbox, results) = mpsc::channel();
        let thread = std::thread::Builder::new()
            .name("detector".into())
            .spawn(move || {
                for (pixels, channels) in inbox {
                    if outbox.send(detector.detect(&pixels, channels)).is_err() {
                        break;
                    }
                }
            })
            .map_err(|e| VisionError::Inference(format!("starting the detector thread: {e}")))?;
        Ok(Self {
            jobs: Some(jobs),
            results,
            thread: Some(thread),
            in_flight: false,
            score_threshold,
        })
    }

    /// The detector's operating threshold ([`Detector::score_threshold`]).
    pub fn score_threshold(&self) -> f32 {
        self.score_threshold
    }

    /// Whether a frame was submitted and its boxes not yet collected.
    pub fn busy(&self) -> bool {
        self.in_flight
    }

    /// Starts detecting a raw frame (see [`Detector::detect`]). At most one frame is in
    /// flight: submitting while [`Self::busy`] is an error.
    pub fn submit(&mut self, pixels: Vec<u8>, channels: usize) -> Result<(), VisionError> {
        if self.in_flight {
            return Err(VisionError::Inference(
                "the detector is still working on the previous frame".into(),
            ));
        }
        self.jobs
            .as_ref()
            .and_then(|jobs| jobs.send((pixels, channels)).ok())
            .ok_or_else(|| VisionError::Inference("the detector thread has stopped".into()))?;
        self.in_flight = true;
        Ok(())
    }

    /// Waits for the boxes of the frame in flight (best first).
    pub fn wait(&mut self) -> Result<Vec<Detection>, VisionError> {
        if !self.in_flight {
            return Err(VisionError::Inference("no frame was submitted".into()));
        }
        self.in_flight = false;
        self.results
            .recv()
            .map_err(|_| VisionError::Inference("the detector thread has stopped".into()))?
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
        if self.in_flight {
            self.wait()?;
        }
        Ok(())
    }
}

impl Drop for DetectorWorker {
    fn drop(&mut self) {
        self.jobs = None;
        if let Some(thread) = self.thread.take() {
            let _ = thread.join();
        }
    }
}
