//! Lagoon's robots as physical bodies in the engine's [`lagoon_engine::World`]: the aPad
//! surface vehicle (hull, X thrusters, allocation, speed controller, mission primitives,
//! docks with prongs and shutter, Kinect pan, battery) and the aMussel sensor node (buoyancy
//! engine, batteries, GPS, comms).

pub mod geometry;
