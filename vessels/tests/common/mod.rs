//! Shared scene builders for the vessels tests: real engine worlds, no mocks.
#![allow(dead_code)]

use std::path::Path;

use lagoon_engine::current::{CurrentField, CurrentSpec};
use lagoon_engine::waves::WaveSpec;
use lagoon_engine::wind::WindSpec;
use lagoon_engine::{SeabedSpec, SunSpec, World, WorldConfig, WorldParams};
use lagoon_vessels::{ApadId, ApadSpec, Fleet};

/// A 200 m square of water `depth_m` deep with a uniform current, steady wind and `waves`.
pub fn world(
    depth_m: f32,
    current_m_s: (f32, f32),
    wind_m_s: (f32, f32),
    waves: WaveSpec,
) -> World {
    build(&config(depth_m, current_m_s, wind_m_s, waves))
}

/// The configuration of [`world`].
pub fn config(
    depth_m: f32,
    current_m_s: (f32, f32),
    wind_m_s: (f32, f32),
    waves: WaveSpec,
) -> WorldConfig {
    let (speed, dir) = (
        wind_m_s.0.hypot(wind_m_s.1),
        wind_m_s.1.atan2(wind_m_s.0).to_degrees(),
    );
    WorldConfig {
        area: vec![
            (-100.0, -100.0),
            (100.0, -100.0),
            (100.0, 100.0),
            (-100.0, 100.0),
        ],
        water_density_kg_m3: 1025.0,
        seabed: SeabedSpec::Flat { depth_m },
        waves,
        current: CurrentSpec {
            field: CurrentField::Uniform {
                velocity_m_s: current_m_s,
            },
            tide: None,
        },
        wind: WindSpec {
            speed_m_s: speed,
            direction_deg: dir,
            gust_std_m_s: 0.0,
            gust_time_s: 5.0,
            air_density_kg_m3: 1.225,
        },
        sun: SunSpec::default(),
    }
}

/// The world of `config`, at a 0.01 s step.
pub fn build(config: &WorldConfig) -> World {
    World::new(
        config,
        WorldParams {
            dt_s: 0.01,
            seed: 7,
        },
        Path::new("."),
    )
    .expect("valid test world")
}

/// Calm, still water.
pub fn calm(depth_m: f32) -> World {
    world(depth_m, (0.0, 0.0), (0.0, 0.0), WaveSpec::Calm)
}

/// Runs `seconds` of simulation, calling `each` after every step.
pub fn run(
    world: &mut World,
    fleet: &mut Fleet,
    seconds: f32,
    mut each: impl FnMut(&World, &mut Fleet),
) {
    let steps = (seconds / world.dt_s()).round() as usize;
    for _ in 0..steps {
        fleet.update(world).expect("fleet update");
        world.step();
        each(world, fleet);
    }
}

/// Horizontal position of aPad `id` (ground truth).
pub fn apad_xy(world: &World, fleet: &Fleet, id: ApadId) -> [f32; 2] {
    let p = fleet
        .apad(id)
        .and_then(|a| a.pose(world))
        .expect("aPad pose");
    [p.translation.x, p.translation.y]
}

/// Heading of aPad `id` (ground truth, rad).
pub fn apad_heading(world: &World, fleet: &Fleet, id: ApadId) -> f32 {
    let p = fleet
        .apad(id)
        .and_then(|a| a.pose(world))
        .expect("aPad pose");
    lagoon_vessels::navigation::heading_rad(p.rotation)
}

/// A fleet of one aPad, id 0, starting at `at_m` (m, world east/north) in `world`.
pub fn one_apad(world: &mut World, at_m: (f32, f32)) -> Fleet {
    Fleet::spawn(world, &[ApadSpec::new(ApadId(0), at_m)], &[], &[]).expect("one aPad")
}
