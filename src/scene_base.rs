//! A scenario's world as the base of a randomised detector dataset (`lagoon dataset
//! --scenario`, `lagoon.DetectorDataset(scenario=...)`): its sea state, sun, flat-seabed
//! depth, first aPad's position and heading (the camera's carrier), aMussel positions and
//! objects (as floating debris, pontoons or buoys) are kept.

use lagoon_camera::render::dataset::scene::{self as dataset_scene, SceneBase};
use lagoon_camera::render::snapshot::{Distractor, Pose};
use lagoon_engine::SeabedSpec;
use thiserror::Error;

use crate::scenario::Scenario;

/// Why a scenario cannot be a dataset's base.
#[derive(Debug, Error)]
#[error("{origin}: a dataset's camera rides the scenario's first aPad, and it has none")]
pub struct NoApad {
    pub origin: String,
}

/// `scenario` (read from `origin`, a path or name for messages) as a dataset's base.
pub fn scene_base(scenario: &Scenario, origin: &str) -> Result<SceneBase, NoApad> {
    let world = &scenario.world;
    let apad = scenario.apads.first().ok_or_else(|| NoApad {
        origin: origin.into(),
    })?;
    let depth_m = match world.seabed {
        SeabedSpec::Flat { depth_m } => depth_m,
        SeabedSpec::Bathymetry { .. } => dataset_scene::DEPTH_M,
    };
    let distractors = scenario
        .objects
        .iter()
        .map(|o| {
            let (kind, scale) = o.look();
            let (x, y, _) = o.position_m;
            Distractor {
                kind,
                world_from_body: Pose::from_position_rpy(
                    [x, y, 0.0],
                    0.0,
                    0.0,
                    o.rpy_deg.2.to_radians(),
                ),
                scale,
            }
        })
        .collect();
    Ok(SceneBase {
        name: format!("{} ({origin})", scenario.name),
        waves: world.waves.clone(),
        depth_m,
        sun: world.sun,
        apad_xy_m: [apad.position_m.0, apad.position_m.1],
        apad_yaw_rad: apad.heading_deg.to_radians(),
        mussels_xy_m: scenario
            .amussels
            .iter()
            .map(|m| [m.position_m.0, m.position_m.1])
            .collect(),
        distractors,
    })
}
