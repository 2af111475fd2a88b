//! A running scenario: the water world, the fleet of vessels acting in it, and the bodies
//! that are logged.

use lagoon_engine::World;
use lagoon_engine::rapier3d::prelude::RigidBodyHandle;
use lagoon_vessels::primitives::Primitive;
use lagoon_vessels::{Fleet, VesselError};

/// A logged body: its name in logs and its rapier handle.
#[derive(Clone, Debug)]
pub struct Tracked {
    pub name: String,
    pub handle: RigidBodyHandle,
}

/// World, fleet and logged bodies of one run.
pub struct Simulation {
    pub world: World,
    pub fleet: Fleet,
    /// aPads (`apad<id>`), aMussels (`amussel<id>`) and objects (by name), in that order.
    pub tracked: Vec<Tracked>,
}

impl Simulation {
    /// One fixed step: vessels (sensors, controllers, thrusters, buoyancy engines,
    /// batteries, faults) act, then the world integrates.
    pub fn step(&mut self) -> Result<(), VesselError> {
        self.fleet.update(&mut self.world)?;
        self.world.step();
        Ok(())
    }

    /// Commands every aPad to hold the position and heading it believes it has (its
    /// navigation estimate; dynamic positioning).
    pub fn hold_station(&mut self) -> Result<(), VesselError> {
        let holds: Vec<(u32, Primitive)> = self
            .fleet
            .apads()
            .iter()
            .map(|a| {
                let nav = a.estimate();
                (
                    a.id(),
                    Primitive::Hold {
                        target_m: nav.position_m,
                        heading_rad: nav.heading_rad,
                    },
                )
            })
            .collect();
        for (id, hold) in holds {
            self.fleet.command(id, hold)?;
        }
        Ok(())
    }
}
