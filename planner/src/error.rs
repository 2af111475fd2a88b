//! Errors of the decision-stack algorithms.

use thiserror::Error;

/// What went wrong in a planner algorithm.
#[derive(Debug, Error, PartialEq)]
pub enum PlannerError {
    /// k-means asked for an impossible number of clusters.
    #[error("k-means needs 1 <= k <= number of points, got k = {k} for {points} points")]
    ClusterCount {
        /// Requested clusters.
        k: usize,
        /// Points given.
        points: usize,
    },
    /// A 0-delimited route vector has the wrong number of delimiters.
    #[error("route vector {vector:?} has {zeros} zero delimiters, expected {expected}")]
    Delimiters {
        /// The vector.
        vector: Vec<u32>,
        /// Zeros found.
        zeros: usize,
        /// Zeros expected (routes − 1).
        expected: usize,
    },
    /// A DE problem without vehicles.
    #[error("a routing problem needs at least one vehicle")]
    NoVehicles,
    /// A route names an aMussel outside the zone.
    #[error("aMussel {0} is not in this patrol zone")]
    UnknownAmussel(u32),
    /// A consensus message could not be read.
    #[error("consensus payload {payload:?}: {reason}")]
    Payload {
        /// The text received.
        payload: String,
        /// What was expected.
        reason: String,
    },
}
