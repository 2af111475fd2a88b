//! The physics benchmark scene: 5 aPad-sized hulls and 120 aMussel-sized floats (half
//! surfaced, half resting on the seabed) on a 32-component irregular sea with current
//! and wind, dt = 0.01 s — and the same scene on flat water.

use std::time::Instant;

use lagoon_engine::current::{CurrentField, CurrentSpec};
use lagoon_engine::waves::{Spectrum, WaveSpec};
use lagoon_engine::wind::WindSpec;
use lagoon_engine::{EngineError, SeabedSpec, SunSpec, World, WorldConfig, WorldParams};
use lagoon_vessels::cpu_time::thread_cpu_s;

use crate::objects::{ObjectSpec, Shape};

/// Number of hull-sized bodies in the swarm scene.
pub const HULLS: usize = 5;
/// Number of aMussel-sized bodies in the swarm scene.
pub const FLOATS: usize = 120;
/// Step of the benchmark (s).
pub const DT_S: f32 = 0.01;

/// Builds the swarm scene, with waves or on flat water.
pub fn swarm_world(waves: bool, seed: u64) -> Result<World, EngineError> {
    let config = WorldConfig {
        area: vec![
            (-100.0, -100.0),
            (100.0, -100.0),
            (100.0, 100.0),
            (-100.0, 100.0),
        ],
        water_density_kg_m3: 1020.0,
        seabed: SeabedSpec::Flat { depth_m: 3.0 },
        waves: if waves {
            WaveSpec::Irregular {
                hs_m: 0.3,
                tp_s: 2.5,
                direction_deg: 30.0,
                spreading_s: 10.0,
                components: 32,
                spectrum: Spectrum::Jonswap { gamma: 3.3 },
            }
        } else {
            WaveSpec::Calm
        },
        current: CurrentSpec {
            field: CurrentField::Uniform {
                velocity_m_s: (0.2, 0.05),
            },
            tide: None,
        },
        wind: WindSpec {
            speed_m_s: 6.0,
            direction_deg: 45.0,
            gust_std_m_s: 1.0,
            ..WindSpec::default()
        },
        sun: SunSpec::default(),
    };
    let mut world = World::new(
        &config,
        WorldParams { dt_s: DT_S, seed },
        std::path::Path::new("."),
    )?;
    for i in 0..HULLS {
        ObjectSpec {
            name: format!("hull{i}"),
            shape: Shape::Cuboid {
                half_extents_m: (0.378, 0.378, 0.1925),
            },
            mass_kg: 25.0,
            position_m: (i as f32 * 15.0 - 30.0, 20.0, 0.0),
            rpy_deg: (0.0, 0.0, 0.0),
            velocity_m_s: (0.0, 0.0, 0.0),
            hydro: None,
        }
        .spawn(&mut world)?;
    }
    for i in 0..FLOATS {
        let surfaced = i % 2 == 0;
        let (col, row) = ((i % 12) as f32, (i / 12) as f32);
        ObjectSpec {
            name: format!("float{i}"),
            shape: Shape::Cylinder {
                radius_m: 0.055,
                height_m: 0.45,
            },
            // Surfaced ones float high; sunk ones are denser than water.
            mass_kg: if surfaced { 3.5 } else { 5.5 },
            position_m: (
                col * 6.0 - 33.0,
                row * 6.0 - 30.0,
                if surfaced { 0.0 } else { -2.77 },
            ),
            rpy_deg: (0.0, 0.0, 0.0),
            velocity_m_s: (0.0, 0.0, 0.0),
            hydro: None,
        }
        .spawn(&mut world)?;
    }
    Ok(world)
}

/// Real-time factors of `steps` steps after `warmup` steps.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Rtf {
    /// Simulated seconds per wall-clock second.
    pub wall: f64,
    /// Simulated seconds per CPU second of this thread: the one-core figure, robust to
    /// other processes sharing the machine.
    pub thread_cpu: f64,
}

/// Measures the real-time factor of `world` over `steps` steps after `warmup` steps.
pub fn real_time_factor(world: &mut World, warmup: u64, steps: u64) -> Rtf {
    for _ in 0..warmup {
        world.step();
    }
    let (wall, cpu) = (Instant::now(), thread_cpu_s());
    for _ in 0..steps {
        world.step();
    }
    let simulated = steps as f64 * f64::from(world.dt_s());
    let cpu_s = thread_cpu_s().zip(cpu).map_or(f64::NAN, |(b, a)| b - a);
    Rtf {
        wall: simulated / wall.elapsed().as_secs_f64(),
        thread_cpu: simulated / cpu_s,
    }
}

/// Number of bodies rapier has put to sleep.
pub fn sleeping_bodies(world: &World) -> usize {
    world
        .physics()
        .bodies
        .iter()
        .filter(|(_, b)| b.is_dynamic() && b.is_sleeping())
        .count()
}
