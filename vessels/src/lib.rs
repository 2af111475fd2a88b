//! Lagoon's robots as physical bodies in the engine's [`lagoon_engine::World`]: the aPad
//! surface vehicle (hull, X thrusters, allocation, speed controller, mission primitives,
//! docks with prongs and shutter, Kinect pan, battery) and the aMussel sensor node (buoyancy
//! engine, batteries, GPS, comms).
//!
//! Entry point: [`Fleet::spawn`] from the scenario's [`ApadSpec`], [`AmusselSpec`] and
//! [`FaultSpec`] lists, then [`Fleet::update`] once before every `world.step()`.

pub mod battery;
pub mod bench;
pub mod buoyancy_engine;
pub mod comms;
pub mod controller;
pub mod cpu_time;
pub mod docking;
pub mod docks;
mod error;
pub mod faults;
pub mod fleet;
pub mod geometry;
pub mod gps;
pub mod hulls;
pub mod ids;
pub mod navigation;
pub mod pan;
pub mod primitives;
pub mod scenario;
pub mod speed_log;
pub mod thrusters;

pub use error::VesselError;
pub use faults::{FaultKind, FaultSpec};
pub use fleet::{Amussel, Apad, Fleet};
pub use ids::{AmusselId, ApadId};
pub use scenario::{AmusselSpec, ApadSpec};
