//! `lagoon._lagoon`: the Rust half of the `lagoon` Python package (built with maturin).
//! Everything here is a thin layer over the workspace's library crates; the Python half
//! (`python/lagoon/`) turns what it returns into NumPy arrays and Gymnasium spaces.
//! Stepping, rendering and the vision run with the GIL released.

mod dataset;
mod env;
mod sim;
mod vision;

use pyo3::prelude::*;

pyo3::create_exception!(
    _lagoon,
    LagoonError,
    pyo3::exceptions::PyRuntimeError,
    "An error of the Lagoon library; its message is the one the `lagoon` command prints."
);

/// `error` as a [`LagoonError`] whose message is the line the `lagoon` command prints: the
/// error and its causes, each once ([`lagoon::error_text::one_line`]).
pub(crate) fn to_py(error: &(dyn std::error::Error + 'static)) -> PyErr {
    LagoonError::new_err(lagoon::error_text::one_line(error))
}

/// Locks `m`, also after a panic elsewhere (the data is whole: every change is one call).
pub(crate) fn lock<T>(m: &std::sync::Mutex<T>) -> std::sync::MutexGuard<'_, T> {
    m.lock().unwrap_or_else(|p| p.into_inner())
}

/// `Result` into `PyResult` through [`to_py`].
pub(crate) trait OrPy<T> {
    fn or_py(self) -> PyResult<T>;
}

impl<T, E: std::error::Error + 'static> OrPy<T> for Result<T, E> {
    fn or_py(self) -> PyResult<T> {
        self.map_err(|e| to_py(&e))
    }
}

/// A frame's pixels as `(bytearray, height, width, channels)`.
pub(crate) type PyFrame<'py> = (Bound<'py, pyo3::types::PyByteArray>, u32, u32, u32);

/// `frame` for Python: its row-major pixels (RGB8 or L8) and shape.
pub(crate) fn frame_to_py<'py>(
    py: Python<'py>,
    frame: &lagoon_camera::render::Frame,
) -> PyFrame<'py> {
    let channels = match frame.sensor {
        lagoon_camera::render::Sensor::Rgb => 3,
        lagoon_camera::render::Sensor::Ir => 1,
    };
    (
        pyo3::types::PyByteArray::new(py, &frame.pixels),
        frame.intrinsics.height,
        frame.intrinsics.width,
        channels,
    )
}

/// Reads an 8-bit RGB or grey PNG (as `lagoon dataset` writes them) as `(pixels, height,
/// width, channels)`.
#[pyfunction]
fn read_png(py: Python<'_>, path: std::path::PathBuf) -> PyResult<PyFrame<'_>> {
    let image = py
        .detach(|| lagoon_camera::render::image_io::read_png(&path))
        .or_py()?;
    let (width, height) = (image.width(), image.height());
    let (pixels, channels) = match image {
        image::DynamicImage::ImageLuma8(i) => (i.into_raw(), 1),
        other => (other.into_rgb8().into_raw(), 3),
    };
    Ok((
        pyo3::types::PyByteArray::new(py, &pixels),
        height,
        width,
        channels,
    ))
}

#[pymodule]
fn _lagoon(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("LagoonError", m.py().get_type::<LagoonError>())?;
    m.add_function(wrap_pyfunction!(read_png, m)?)?;
    m.add_class::<sim::PyScenario>()?;
    m.add_class::<sim::PySimulation>()?;
    m.add_class::<dataset::DatasetStream>()?;
    m.add_class::<vision::PyDetector>()?;
    m.add_class::<vision::PyHueThresholder>()?;
    m.add_class::<vision::PyTracker>()?;
    m.add_class::<env::DockingCore>()?;
    Ok(())
}
