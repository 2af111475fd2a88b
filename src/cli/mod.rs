//! Command implementations; each module holds one command family.

pub mod bench;
pub mod calibrate_vision;
pub mod camera;
pub mod dock;
pub mod dock_campaign;
pub mod exit;
pub mod feed;
pub mod interrupt;
pub mod live;
pub mod merge;
pub mod mission;
pub mod paths;
pub mod planner;
pub mod run;
pub mod stress;
pub mod vessels;
pub mod vision;
