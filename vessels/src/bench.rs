//! The vessels benchmark scene: 5 aPads holding position with full thruster and controller
//! models and 120 aMussels with buoyancy engines (half floating, half on the seabed) on an
//! irregular sea of 32 components with current and wind, dt = 0.01 s.

use std::path::Path;
use std::time::Instant;

use lagoon_engine::current::{CurrentField, CurrentSpec};
use lagoon_engine::waves::{Spectrum, WaveSpec};
use lagoon_engine::wind::WindSpec;
use lagoon_engine::{SeabedSpec, SunSpec, World, WorldConfig, WorldParams};

use crate::buoyancy_engine::BuoyancyMode;
use crate::cpu_time::thread_cpu_s;
use crate::error::VesselError;
use crate::fleet::Fleet;
use crate::ids::{AmusselId, ApadId};
use crate::primitives::Primitive;
use crate::scenario::{AmusselSpec, ApadSpec};

/// Number of aPads in the swarm scene.
pub const SWARM_APADS: usize = 5;
/// Number of aMussels in the swarm scene.
pub const SWARM_AMUSSELS: usize = 120;

/// The swarm scene's world: 200 m × 200 m, 4 m deep, Hs 0.3 m JONSWAP sea (32 components),
/// 0.2 m/s current, 5 m/s wind with gusts.
pub fn swarm_world_config() -> WorldConfig {
    WorldConfig {
        area: vec![
            (-100.0, -100.0),
            (100.0, -100.0),
            (100.0, 100.0),
            (-100.0, 100.0),
        ],
        water_density_kg_m3: 1025.0,
        seabed: SeabedSpec::Flat { depth_m: 4.0 },
        waves: WaveSpec::Irregular {
            hs_m: 0.3,
            tp_s: 3.0,
            direction_deg: 30.0,
            spreading_s: 10.0,
            components: 32,
            spectrum: Spectrum::Jonswap { gamma: 3.3 },
        },
        current: CurrentSpec {
            field: CurrentField::Uniform {
                velocity_m_s: (0.15, 0.13),
            },
            tide: None,
        },
        wind: WindSpec {
            speed_m_s: 5.0,
            direction_deg: 60.0,
            gust_std_m_s: 1.0,
            gust_time_s: 5.0,
            air_density_kg_m3: 1.225,
        },
        sun: SunSpec::default(),
    }
}

/// Builds the swarm scene: aPads 30 m apart holding position, aMussels on an 8 m grid,
/// even ones floating and odd ones on the seabed.
pub fn swarm_scene(seed: u64) -> Result<(World, Fleet), VesselError> {
    let mut world = World::new(
        &swarm_world_config(),
        WorldParams { dt_s: 0.01, seed },
        Path::new("."),
    )?;
    let apads: Vec<ApadSpec> = (0..SWARM_APADS)
        .map(|i| ApadSpec::new(ApadId(i as u32), (-60.0 + 30.0 * i as f32, 50.0)))
        .collect();
    let amussels: Vec<AmusselSpec> = (0..SWARM_AMUSSELS)
        .map(|k| {
            let (col, row) = (k % 12, k / 12);
            let mode = if k % 2 == 0 {
                BuoyancyMode::Surface
            } else {
                BuoyancyMode::Sink
            };
            AmusselSpec::new(
                AmusselId(k as u32),
                (-44.0 + 8.0 * col as f32, -40.0 + 8.0 * row as f32),
                mode,
            )
        })
        .collect();
    let mut fleet = Fleet::spawn(&mut world, &apads, &amussels, &[])?;
    for a in &apads {
        fleet.command(
            a.id,
            Primitive::Hold {
                target_m: [a.position_m.0, a.position_m.1],
                heading_rad: 0.0,
            },
        )?;
    }
    Ok((world, fleet))
}

/// One benchmark measurement.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SwarmBench {
    /// Simulated time measured (s).
    pub sim_s: f64,
    /// Wall-clock time of the measured part (s).
    pub wall_s: f64,
    /// CPU time of the measuring thread (s), from [`crate::cpu_time::thread_cpu_s`]; `None`
    /// where that is unavailable.
    pub cpu_s: Option<f64>,
    /// Steps measured.
    pub steps: u64,
    /// Real-time factor on one core: simulated time / the thread's CPU time (wall time where
    /// CPU time is unavailable). Unlike wall time it does not count time the thread waited
    /// for a core on a shared machine.
    pub rtf: f64,
    /// Simulated time / wall time.
    pub rtf_wall: f64,
    /// Largest distance of an aPad from its hold point during the measured part (m), a check
    /// that the scene did the work it claims.
    pub max_hold_error_m: f32,
}

/// Runs the swarm scene: `warmup_s` simulated seconds unmeasured (floaters settle, sunk
/// nodes fall asleep), then `sim_s` measured, on the calling thread.
pub fn run_swarm(seed: u64, warmup_s: f64, sim_s: f64) -> Result<SwarmBench, VesselError> {
    let (mut world, mut fleet) = swarm_scene(seed)?;
    let targets: Vec<[f32; 2]> = fleet
        .apads()
        .iter()
        .map(|a| match a.primitive() {
            Primitive::Hold { target_m, .. } => target_m,
            _ => a.estimate().position_m,
        })
        .collect();
    let dt = f64::from(world.dt_s());
    let warm = (warmup_s / dt).round() as u64;
    let steps = (sim_s / dt).round() as u64;
    for _ in 0..warm {
        fleet.update(&mut world)?;
        world.step();
    }
    let cpu0 = thread_cpu_s();
    let start = Instant::now();
    let mut max_hold_error_m = 0.0f32;
    for _ in 0..steps {
        fleet.update(&mut world)?;
        world.step();
        for (a, target) in fleet.apads().iter().zip(&targets) {
            if let Some(p) = a.pose(&world) {
                max_hold_error_m = max_hold_error_m
                    .max((p.translation.x - target[0]).hypot(p.translation.y - target[1]));
            }
        }
    }
    let wall_s = start.elapsed().as_secs_f64();
    let cpu_s = thread_cpu_s().zip(cpu0).map(|(b, a)| b - a);
    let sim_s = steps as f64 * dt;
    let rtf_wall = sim_s / wall_s.max(1e-9);
    let rtf = cpu_s.map_or(rtf_wall, |c| sim_s / c.max(1e-9));
    Ok(SwarmBench {
        sim_s,
        wall_s,
        cpu_s,
        steps,
        rtf,
        rtf_wall,
        max_hold_error_m,
    })
}

/// Runs [`run_swarm`] `runs` times (fresh scene each) and returns the run with the median
/// real-time factor, to damp the noise of a shared machine.
pub fn run_swarm_median(
    seed: u64,
    runs: usize,
    warmup_s: f64,
    sim_s: f64,
) -> Result<SwarmBench, VesselError> {
    let mut all = (0..runs.max(1))
        .map(|_| run_swarm(seed, warmup_s, sim_s))
        .collect::<Result<Vec<_>, _>>()?;
    all.sort_by(|a, b| a.rtf.total_cmp(&b.rtf));
    Ok(all[all.len() / 2])
}
