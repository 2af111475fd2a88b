//! Lagoon's synthetic Kinect and vision.
//!
//! - [`render`]: off-screen wgpu rendering of Kinect v1 RGB and IR frames from a
//!   [`render::WorldSnapshot`], pixel-exact ground-truth labels from an ID pass, and the
//!   labelled dataset generator (Pascal VOC, YOLO, COCO).
//!
//! A `vision` module (thresholding, detector, EKF) sits beside `render` and reads frames only.

pub mod home;
pub mod render;
pub mod vision;
