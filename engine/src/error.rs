//! Errors of the engine crate.

use lagoon_fields::FieldError;
use thiserror::Error;

use crate::grid::GridError;

/// Why the world could not be built or a request was refused.
#[derive(Debug, Error)]
pub enum EngineError {
    /// A configuration value is out of range; its path names the field.
    #[error(transparent)]
    Invalid(#[from] FieldError),
    /// A grid file (bathymetry, current) could not be used.
    #[error(transparent)]
    Grid(#[from] GridError),
    /// The body is not registered as a hydro body.
    #[error("the body is not a hydro body of this world")]
    NotHydro,
    /// A caller passed a NaN or infinite value.
    #[error("{0} must be finite")]
    NonFinite(&'static str),
}
