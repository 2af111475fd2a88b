//! `DatasetStream`: the frames of `lagoon dataset` rendered on the fly, in index order, by a
//! render pool on a thread of its own (frames in flight while Python consumes the last).

use std::sync::Mutex;
use std::sync::mpsc::{Receiver, sync_channel};
use std::thread::JoinHandle;

use lagoon_camera::render::dataset::{MAX_FRAMES, frame_job, frame_record};
use lagoon_camera::render::{Frame, KinectModel, RenderError, RenderPool};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

use crate::sim::PyScenario;
use crate::{OrPy, PyFrame, frame_to_py, to_py};

/// A rendered frame and its record (`records/NNNNNN.json` of `lagoon dataset`) as JSON.
type Item = Result<(Frame, String), RenderError>;

/// Frames `start, start + step, …` (below `frames`) of the dataset of `seed`.
#[pyclass(module = "lagoon._lagoon")]
pub struct DatasetStream {
    frames: Mutex<Option<Receiver<Item>>>,
    thread: Mutex<Option<JoinHandle<()>>>,
}

#[pymethods]
impl DatasetStream {
    #[new]
    #[pyo3(signature = (seed, frames, scenario = None, start = 0, step = 1, renderers = 2))]
    fn new(
        seed: u64,
        frames: u64,
        scenario: Option<&PyScenario>,
        start: u64,
        step: u64,
        renderers: usize,
    ) -> PyResult<Self> {
        if !(1..=MAX_FRAMES).contains(&frames) {
            return Err(PyValueError::new_err(format!(
                "frames must be in 1..={MAX_FRAMES}, got {frames}"
            )));
        }
        if step == 0 || renderers == 0 {
            return Err(PyValueError::new_err(
                "step and renderers must be at least 1",
            ));
        }
        let base = scenario
            .map(|s| lagoon::scene_base::scene_base(&s.inner, &s.origin))
            .transpose()
            .or_py()?;
        let (tx, rx) = sync_channel::<Item>(renderers);
        let thread = std::thread::spawn(move || {
            let mut pool = match RenderPool::new(KinectModel::default(), renderers) {
                Ok(pool) => pool,
                Err(e) => {
                    let _ = tx.send(Err(e));
                    return;
                }
            };
            let kinect = *pool.kinect();
            let jobs = (start..frames)
                .step_by(step as usize)
                .map(|index| frame_job(base.as_ref(), seed, index, &kinect));
            let rendered = pool.render_all(jobs, |tag, job, frame| {
                let record = frame_record(tag, &job, &frame)?;
                let json = serde_json::to_string(&record)
                    .map_err(|e| RenderError::Readback(format!("record as JSON: {e}")))?;
                tx.send(Ok((frame, json)))
                    .map_err(|_| RenderError::Readback("the reader stopped".into()))
            });
            if let Err(e) = rendered {
                let _ = tx.send(Err(e)); // fails quietly when the reader has gone
            }
        });
        Ok(Self {
            frames: Mutex::new(Some(rx)),
            thread: Mutex::new(Some(thread)),
        })
    }

    fn __iter__(slf: PyRef<'_, Self>) -> PyRef<'_, Self> {
        slf
    }

    /// The next frame and its record, GIL released while it renders.
    fn __next__<'py>(&self, py: Python<'py>) -> PyResult<Option<(PyFrame<'py>, String)>> {
        let next = py.detach(|| {
            let guard = crate::lock(&self.frames);
            guard.as_ref().and_then(|rx| rx.recv().ok())
        });
        match next {
            None => {
                self.close(py);
                Ok(None)
            }
            Some(Ok((frame, record))) => Ok(Some((frame_to_py(py, &frame), record))),
            Some(Err(e)) => {
                self.close(py);
                Err(to_py(&e))
            }
        }
    }

    /// Stops rendering and joins the render thread.
    fn close(&self, py: Python<'_>) {
        py.detach(|| self.stop());
    }
}

impl DatasetStream {
    fn stop(&self) {
        // Dropping the receiver ends the pool's loop at its next frame.
        crate::lock(&self.frames).take();
        if let Some(t) = crate::lock(&self.thread).take() {
            let _ = t.join();
        }
    }
}

impl Drop for DatasetStream {
    fn drop(&mut self) {
        self.stop();
    }
}
