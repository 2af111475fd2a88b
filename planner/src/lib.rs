//! Lagoon's decision stack (thesis §3–§4), pure Rust and independent of the physics crates:
//! it sees only ids, positions, batteries, charging states, aPad positions, thruster health,
//! a current vector and costs (the *domain barrier*).
//!
//! * [`kmeans`], [`de`], [`partition`], [`consensus`]: patrol zones and their assignment.
//! * [`heuristics`], [`hyper`]: low-level heuristics and the selectors over them.
//! * [`battery`], [`mission`], [`indices`]: the discrete-event mission model and its indices.
//! * [`ranking`], [`benchmark`], [`protocol`], [`stats`], [`plots`]: comparing methods (the
//!   `lagoon` and `thesis` protocols), [`sweep`]: sensitivity sweeps of the regime.
//! * [`scenario`]: `PlannerScenario` files.

pub mod battery;
pub mod benchmark;
pub mod consensus;
pub mod de;
mod error;
pub mod geometry;
pub mod heuristics;
pub mod hyper;
pub mod indices;
pub mod kmeans;
pub mod mission;
pub mod partition;
pub mod plots;
pub mod protocol;
pub mod ranking;
pub mod scenario;
pub mod stats;
pub mod sweep;

pub use error::PlannerError;
