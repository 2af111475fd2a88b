//! Lagoon's orchestration library: scenario files, building a world from them, the
//! headless physics run, output files and benchmarks. The `lagoon` binary is a thin
//! command-line layer over this crate.

pub mod campaign;
pub mod closed_loop;
pub mod dock_log;
pub mod error_text;
pub mod foxglove_log;
pub mod invariants;
pub mod merge;
pub mod mission;
pub mod objects;
pub mod output;
pub mod physics_bench;
pub mod physics_run;
pub mod ros_dock;
pub mod ros_run;
pub mod scenario;
pub mod scene_base;
pub mod simulation;
pub mod stress;
pub mod timeline;
