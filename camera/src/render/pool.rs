//! Several renderers at once, for throughput (the dataset generator, `lagoon bench render`).
//!
//! lavapipe runs all of one device's work on one queue thread, stage after stage (vertex
//! shading and binning, then rasterisation on its worker threads, then the copies), so one
//! renderer leaves part of a CPU machine idle. A pool gives each renderer its own device on
//! its own thread and keeps one frame in flight per renderer; frames come back in the order
//! they were asked for, byte-identical to what one renderer draws (the same snapshot and seed
//! give the same bytes on the same adapter).

use std::collections::VecDeque;
use std::sync::mpsc::{Receiver, SyncSender, sync_channel};
use std::thread::JoinHandle;

use super::error::RenderError;
use super::kinect::{KinectModel, Sensor};
use super::renderer::{Frame, Renderer};
use super::snapshot::WorldSnapshot;

/// Renderers a pool gets by default: two keep a 2-core CPU machine busy (see BENCHMARKS.md).
pub const DEFAULT_RENDERERS: usize = 2;

/// One frame to render: the arguments of [`Renderer::render`].
#[derive(Clone, Debug, PartialEq)]
pub struct RenderJob {
    /// The world to draw.
    pub snapshot: WorldSnapshot,
    /// Which camera.
    pub sensor: Sensor,
    /// Sensor-noise seed.
    pub noise_seed: u64,
    /// Whether to read back the id passes too.
    pub ground_truth: bool,
}

type Rendered = (RenderJob, Result<Frame, RenderError>);

struct Worker {
    jobs: Option<SyncSender<RenderJob>>,
    frames: Receiver<Rendered>,
    thread: Option<JoinHandle<()>>,
}

/// Renderers on their own threads; see the module doc.
pub struct RenderPool {
    workers: Vec<Worker>,
    kinect: KinectModel,
    adapter: String,
}

impl RenderPool {
    /// Starts `renderers` (≥ 1) renderers of `kinect`, each with its own device.
    pub fn new(kinect: KinectModel, renderers: usize) -> Result<Self, RenderError> {
        if renderers == 0 {
            return Err(RenderError::InvalidArgument(
                "a render pool needs at least one renderer".into(),
            ));
        }
        let mut workers = Vec::with_capacity(renderers);
        let mut adapter = String::new();
        for _ in 0..renderers {
            let (ready_tx, ready_rx) = sync_channel::<Result<String, RenderError>>(1);
            let (job_tx, job_rx) = sync_channel::<RenderJob>(1);
            let (frame_tx, frame_rx) = sync_channel::<Rendered>(1);
            let thread = std::thread::spawn(move || {
                let mut renderer = match Renderer::new(kinect) {
                    Ok(r) => r,
                    Err(e) => {
                        let _ = ready_tx.send(Err(e));
                        return;
                    }
                };
                if ready_tx.send(Ok(renderer.adapter_label())).is_err() {
                    return;
                }
                for job in job_rx {
                    let frame = renderer.render(
                        &job.snapshot,
                        job.sensor,
                        job.noise_seed,
                        job.ground_truth,
                    );
                    if frame_tx.send((job, frame)).is_err() {
                        return;
                    }
                }
            });
            let mut worker = Worker {
                jobs: Some(job_tx),
                frames: frame_rx,
                thread: Some(thread),
            };
            match ready_rx.recv() {
                Ok(Ok(label)) => adapter = label,
                Ok(Err(e)) => return Err(e),
                Err(_) => return Err(worker.died()),
            }
            workers.push(worker);
        }
        Ok(Self {
            workers,
            kinect,
            adapter,
        })
    }

    /// Number of renderers.
    pub fn renderers(&self) -> usize {
        self.workers.len()
    }

    /// The Kinect model in use.
    pub fn kinect(&self) -> &KinectModel {
        &self.kinect
    }

    /// Name, driver and backend of the adapter.
    pub fn adapter_label(&self) -> String {
        self.adapter.clone()
    }

    /// Renders every job of `items`, one in flight per renderer, and hands each frame with
    /// its tag and job to `sink` in the order of `items`. Stops at the first error, of a
    /// renderer or of `sink`, after collecting the frames still in flight.
    pub fn render_all<T>(
        &mut self,
        items: impl IntoIterator<Item = (T, RenderJob)>,
        mut sink: impl FnMut(T, RenderJob, Frame) -> Result<(), RenderError>,
    ) -> Result<(), RenderError> {
        let n = self.workers.len();
        let mut items = items.into_iter();
        let mut in_flight: VecDeque<(T, usize)> = VecDeque::with_capacity(n);
        let mut next = 0;
        let mut outcome = Ok(());
        loop {
            while outcome.is_ok() && in_flight.len() < n {
                let Some((tag, job)) = items.next() else {
                    break;
                };
                let w = next % n;
                next += 1;
                match self.workers[w].send(job) {
                    Ok(()) => in_flight.push_back((tag, w)),
                    Err(e) => outcome = Err(e),
                }
            }
            let Some((tag, w)) = in_flight.pop_front() else {
                return outcome;
            };
            let rendered = self.workers[w].receive();
            if outcome.is_ok() {
                outcome = rendered.and_then(|(job, frame)| sink(tag, job, frame?));
            }
        }
    }
}

impl Worker {
    fn died(&mut self) -> RenderError {
        let panicked = self.thread.take().is_some_and(|t| t.join().is_err());
        RenderError::Readback(format!(
            "a pool renderer's thread {}",
            if panicked { "panicked" } else { "stopped" }
        ))
    }

    fn send(&mut self, job: RenderJob) -> Result<(), RenderError> {
        let sent = self
            .jobs
            .as_ref()
            .is_some_and(|jobs| jobs.send(job).is_ok());
        if sent { Ok(()) } else { Err(self.died()) }
    }

    fn receive(&mut self) -> Result<Rendered, RenderError> {
        self.frames.recv().map_err(|_| self.died())
    }
}

impl Drop for RenderPool {
    fn drop(&mut self) {
        for w in &mut self.workers {
            w.jobs = None; // closes the job channel: the thread's loop ends
        }
        for w in &mut self.workers {
            if let Some(t) = w.thread.take() {
                let _ = t.join();
            }
        }
    }
}
