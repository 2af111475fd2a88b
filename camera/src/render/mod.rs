//! Off-screen rendering of synthetic Kinect v1 frames with ground truth.
//!
//! - [`snapshot`]: the [`WorldSnapshot`] the world hands over each camera tick.
//! - [`kinect`]: resolution, fields of view, sideways mount, pinhole projection.
//! - [`context`], [`renderer`]: the headless wgpu device and the [`Renderer`].
//! - [`meshes`], [`water`], [`lighting`]: procedural geometry, the wave-displaced water grid,
//!   sun/sky/sensor figures; WGSL in `shaders/`.
//! - [`labels`]: per-cap ground truth from the id passes.
//! - [`golden`], [`overlay`], [`image_io`]: golden-image comparison, label boxes drawn over
//!   frames, PNG and atomic writes.
//! - [`dataset`]: the randomised docking scene and the dataset writers.

pub mod capture;
pub mod context;
pub mod dataset;
pub mod error;
pub mod golden;
pub mod image_io;
pub mod kinect;
pub mod labels;
pub mod lighting;
pub mod meshes;
pub mod overlay;
pub mod pool;
pub mod renderer;
pub mod scenes;
pub mod snapshot;
pub mod water;

pub use error::RenderError;
pub use kinect::{KinectModel, Sensor};
pub use labels::{CapLabel, FrameLabels, label_frame};
pub use pool::{RenderJob, RenderPool};
pub use renderer::{Frame, Renderer};
pub use snapshot::WorldSnapshot;
