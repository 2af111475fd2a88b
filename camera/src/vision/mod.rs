//! The vision pipeline (thesis §2.5.2–2.5.6): it reads frames only.
//!
//! Coordinates handed on are normalised upright image coordinates: the raw sideways Kinect
//! frame turned upright ([`crate::render::kinect::raw_to_upright`]), scaled to [−1, 1] with
//! the origin at the image centre, x to the right and **y down** (−1 top, +1 bottom).
//!
//! - [`ekf`]: the constant-velocity Kalman filter over `[ê_x ê_y v_x v_y]`.
//! - [`fusion`]: the hue and detector variance models and their fusion.
//! - [`tracker`]: the filter with the four heuristics, stepped with explicit time.
//! - [`detection`]: detections, the shared region of interest, coordinate mapping, IoU.
//! - [`hue`], [`ir`]: the OpenCV thresholders; [`blobs`]: their connected components.
//! - [`detector`]: the ONNX SSDLite detector with Rust pre/post-processing; [`runtime`]:
//!   finding and loading ONNX Runtime.
//! - [`size_prior`]: how wide a cap can be at each image row; both hue and the detector
//!   drop wider candidates.
//! - [`truth`]: the ground truth inside the region of interest that sources are scored on.
//! - [`eval`]: scoring every source over a `lagoon dataset` directory.
//! - [`measurement`]: a measurement model of what the docking vision reports, fitted on
//!   rendered approaches, and [`measurement::ModelVision`], its drop-in for the docking loop
//!   without rendering.
//! - [`error`]: the error type, [`VisionError`].

pub mod blobs;
pub mod detection;
pub mod detector;
pub mod docking;
pub mod ekf;
pub mod error;
pub mod eval;
pub mod fusion;
pub mod hue;
pub mod ir;
pub mod measurement;
pub mod own_mask;
pub mod runtime;
pub mod size_prior;
pub mod tracker;
pub mod truth;
pub mod worker;

pub use detection::Detection;
pub use detector::Detector;
pub use detector::worker::DetectorWorker;
pub use ekf::{Ekf, EkfParams, Measurement};
pub use error::VisionError;
pub use hue::{Clahe, HueParams, HueThresholder};
pub use ir::{IrParams, IrThresholder};
pub use size_prior::CapSizePrior;
pub use tracker::{Tracker, TrackerInput, TrackerOutput, TrackerParams};
