//! Lagoon's bridges to robots and ROS.
//!
//! - [`feed`]: the original system's simulated-aMussel UDP/JSON feed, for real aPads.
//! - [`bag2`]: ROS 2 bags (MCAP storage, CDR-encoded standard messages).
//! - [`ros1`]: the live ROS 1 bridge (roslibrust), publishing a docking run and taking an
//!   external controller's commands.
//! - [`tick`]: a docking tick as the ROS outputs publish it: frames, topics, the state.

pub mod bag2;
pub mod feed;
pub mod ros1;
pub mod tick;
