//! Lagoon's water world: rapier rigid-body physics with one wavefield, currents, wind,
//! seabed, hydrostatics (buoyancy against the wavy surface) and hydrodynamics.
//!
//! Pure Rust: no GPU, OpenCV or ONNX. Frames: world ENU, still water at z = 0.
//! Entry point: [`World`], built from a [`WorldConfig`] and [`WorldParams`].

pub mod angles;
pub mod conditions;
pub mod config;
pub mod current;
mod error;
pub mod grid;
pub mod hydrodynamics;
pub mod hydrostatics;
pub mod potential_flow;
pub mod rng;
pub mod waves;
pub mod wind;
mod world;

pub use conditions::WorldChange;
pub use config::{SeabedSpec, SunSpec, WorldConfig};
pub use error::EngineError;
pub use rapier3d;
pub use world::{Ballast, HydroBody, HydroState, World, WorldParams};
