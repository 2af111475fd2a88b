//! Errors of the vessels crate.

use lagoon_engine::EngineError;
use lagoon_fields::FieldError;

use crate::ids::{AmusselId, ApadId};

/// What can go wrong building or driving the fleet.
#[derive(Debug, thiserror::Error)]
pub enum VesselError {
    /// A specification is out of range: the field path and what was expected.
    #[error("invalid vessel specification at {0}")]
    Invalid(#[from] FieldError),
    /// The engine refused a body or force.
    #[error(transparent)]
    Engine(#[from] EngineError),
    /// A rigid body the fleet relies on is gone from the world.
    #[error("the {0} rigid body is missing from the world")]
    MissingBody(&'static str),
    /// No aPad with this id.
    #[error("no aPad with id {0}")]
    UnknownApad(ApadId),
    /// No aMussel with this id.
    #[error("no aMussel with id {0}")]
    UnknownAmussel(AmusselId),
    /// A dock index outside 0..3.
    #[error("dock index {0} is outside 0..3")]
    BadDock(usize),
}
