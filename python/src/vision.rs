//! The vision pipeline on frames from Python: the SSD detector, the hue/CLAHE thresholder
//! and the fusion tracker of `lagoon_camera::vision`.

use std::path::PathBuf;
use std::sync::Mutex;

use lagoon_camera::home::Home;
use lagoon_camera::vision::fusion::{detector_measurement, hue_measurement};
use lagoon_camera::vision::{
    Detection, Detector, HueParams, HueThresholder, Tracker, TrackerInput, TrackerParams, runtime,
};
use lagoon_vessels::docking::ParameterSet;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

use crate::{OrPy, lock};

/// A box `(x0, y0, x1, y1)` in raw-frame pixels, its score and its centre `(e_x, e_y)` in
/// normalised upright coordinates.
type PyDetection = ([f32; 4], f32, [f64; 2]);

fn detection(d: &Detection) -> PyDetection {
    (d.bbox_px, d.score, d.centre())
}

/// Parses a Table 2.2 parameter set name.
pub fn parameter_set(name: &str) -> PyResult<ParameterSet> {
    name.parse().map_err(PyValueError::new_err)
}

/// The ONNX SSDLite detector with its verifier, through ONNX Runtime.
#[pyclass(module = "lagoon._lagoon", name = "Detector")]
pub struct PyDetector {
    inner: Mutex<Detector>,
}

#[pymethods]
impl PyDetector {
    /// Loads `model` (default: the committed `assets/models/amussel_ssdlite.onnx`) with the
    /// ONNX Runtime library `library` (default: `ORT_DYLIB_PATH`, then the repository's
    /// `.venv`) on `threads` intra-op threads.
    #[new]
    #[pyo3(signature = (model = None, threads = 1, library = None))]
    fn new(
        py: Python<'_>,
        model: Option<PathBuf>,
        threads: usize,
        library: Option<PathBuf>,
    ) -> PyResult<Self> {
        let home = Home::locate().or_py()?;
        let library = runtime::find_library(library.as_deref(), &home.dir).or_py()?;
        let model = model.unwrap_or_else(|| Detector::default_model(&home.dir));
        let detector = py
            .detach(|| Detector::load(&model, &library, threads))
            .or_py()?;
        Ok(Self {
            inner: Mutex::new(detector),
        })
    }

    /// Caps in a raw 640 × 480 frame (`channels` 3: RGB8, 1: L8), best first.
    fn detect(&self, py: Python<'_>, pixels: &[u8], channels: usize) -> PyResult<Vec<PyDetection>> {
        let found = py
            .detach(|| lock(&self.inner).detect(pixels, channels))
            .or_py()?;
        Ok(found.iter().map(detection).collect())
    }

    /// Scores below this are dropped.
    #[getter]
    fn score_threshold(&self) -> f32 {
        lock(&self.inner).score_threshold()
    }
}

/// The hue/CLAHE thresholder of the RGB camera, with its default settings.
#[pyclass(module = "lagoon._lagoon", name = "HueThresholder")]
pub struct PyHueThresholder {
    inner: Mutex<HueThresholder>,
}

#[pymethods]
impl PyHueThresholder {
    #[new]
    fn new() -> PyResult<Self> {
        Ok(Self {
            inner: Mutex::new(HueThresholder::new(HueParams::default()).or_py()?),
        })
    }

    /// The cap in a raw 640 × 480 RGB8 frame, or `None`.
    fn detect(&self, py: Python<'_>, rgb: &[u8]) -> PyResult<Option<PyDetection>> {
        let found = py.detach(|| lock(&self.inner).detect(rgb)).or_py()?;
        Ok(found.as_ref().map(detection))
    }
}

/// Position, velocity and position variance of the tracked cap.
type PyTrack = ([f64; 2], [f64; 2], [f64; 2]);

/// The EKF fusion tracker with the heuristics of Table 2.2's `parameters`.
#[pyclass(module = "lagoon._lagoon", name = "Tracker")]
pub struct PyTracker {
    inner: Mutex<Tracker>,
}

#[pymethods]
impl PyTracker {
    #[new]
    #[pyo3(signature = (parameters = "calm"))]
    fn new(parameters: &str) -> PyResult<Self> {
        Ok(Self {
            inner: Mutex::new(Tracker::new(TrackerParams::for_set(parameter_set(
                parameters,
            )?))),
        })
    }

    /// One step at `time_s` with the thresholder's and the detector's finds (`(e_x, e_y)`
    /// or `None`); the estimate when the heuristics allow one.
    #[pyo3(signature = (time_s, hue = None, detector = None, pan_moving = false))]
    fn step(
        &self,
        time_s: f64,
        hue: Option<[f64; 2]>,
        detector: Option<[f64; 2]>,
        pan_moving: bool,
    ) -> Option<PyTrack> {
        lock(&self.inner)
            .step(&TrackerInput {
                time_s,
                pan_moving,
                hue: hue.map(hue_measurement),
                detector: detector.map(detector_measurement),
            })
            .map(|o| (o.position, o.velocity, o.variance))
    }

    /// Whether the filter holds a state.
    #[getter]
    fn tracking(&self) -> bool {
        lock(&self.inner).is_tracking()
    }

    /// Forgets the state.
    fn flush(&self) {
        lock(&self.inner).flush();
    }
}
