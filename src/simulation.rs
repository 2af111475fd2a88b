//! A running scenario: the water world, the fleet of vessels acting in it, and the bodies
//! that are logged.

use lagoon_camera::render::capture::floating_distractor;
use lagoon_camera::render::snapshot::{Distractor, DistractorKind, Environment};
use lagoon_engine::World;
use lagoon_engine::rapier3d::prelude::RigidBodyHandle;
use lagoon_vessels::primitives::Primitive;
use lagoon_vessels::{ApadId, Fleet, VesselError};

use crate::invariants::{Bounds, Invariants, Violation};
use crate::timeline::Timeline;

/// Why a step could not be taken.
#[derive(Debug, thiserror::Error)]
pub enum StepError {
    #[error(transparent)]
    Vessel(#[from] VesselError),
    /// A watched invariant broke ([`Simulation::watch`]).
    #[error("{0}")]
    Violation(Box<Violation>),
}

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
    /// aPads (`apad<id>`), aMussels (`amussel<id>`) and objects (by name), in that order;
    /// debris from the timeline joins as it appears.
    pub tracked: Vec<Tracked>,
    /// The docking camera's conditions now: the scenario's, as its timeline changes them.
    pub camera: Environment,
    /// The passive objects the camera draws (objects and the timeline's debris): body,
    /// look and scale.
    pub drawn: Vec<(RigidBodyHandle, DistractorKind, f32)>,
    timeline: Timeline,
    invariants: Option<Invariants>,
}

impl Simulation {
    /// A simulation of `world` and `fleet`, logging `tracked`, its camera in `camera`, with
    /// `timeline` to play.
    pub fn new(
        world: World,
        fleet: Fleet,
        tracked: Vec<Tracked>,
        camera: Environment,
        timeline: Timeline,
    ) -> Self {
        Self {
            world,
            fleet,
            tracked,
            camera,
            drawn: Vec::new(),
            timeline,
            invariants: None,
        }
    }

    /// The passive objects as the renderer draws them now: those afloat or near the surface,
    /// on the water there ([`floating_distractor`]).
    pub fn distractors(&self) -> Vec<Distractor> {
        (self.drawn.iter())
            .filter_map(|&(handle, kind, scale)| {
                floating_distractor(&self.world, handle, kind, scale)
            })
            .collect()
    }

    /// Checks the invariants ([`crate::invariants`]) within `bounds` after every step from
    /// now on; the first one broken makes [`Simulation::step`] fail.
    pub fn watch(&mut self, bounds: Bounds) {
        self.invariants = Some(Invariants::new(bounds, &self.world, &self.tracked));
    }

    /// The invariant checker, once watched.
    pub fn invariants(&self) -> Option<&Invariants> {
        self.invariants.as_ref()
    }

    /// The invariant checker, to report an aMussel lost.
    pub fn invariants_mut(&mut self) -> Option<&mut Invariants> {
        self.invariants.as_mut()
    }

    /// The scenario's timeline and how far it has got.
    pub fn timeline(&self) -> &Timeline {
        &self.timeline
    }

    /// One fixed step: the timeline's due changes, then vessels (sensors, controllers,
    /// thrusters, buoyancy engines, batteries, faults) act, then the world integrates.
    pub fn step(&mut self) -> Result<(), StepError> {
        self.timeline.apply_due(
            &mut self.world,
            &mut self.camera,
            (&mut self.tracked, &mut self.drawn),
        )?;
        self.fleet.update(&mut self.world)?;
        self.world.step();
        if let Some(invariants) = &mut self.invariants
            && let Some(v) = invariants.check(&self.world, &self.fleet, &self.tracked)
        {
            return Err(StepError::Violation(Box::new(v)));
        }
        Ok(())
    }

    /// Commands every aPad to hold the position and heading it believes it has (its
    /// navigation estimate; dynamic positioning).
    pub fn hold_station(&mut self) -> Result<(), VesselError> {
        let holds: Vec<(ApadId, Primitive)> = self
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
