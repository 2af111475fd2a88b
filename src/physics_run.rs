//! The headless physics run: step a scenario's world for its duration, log every object's
//! trajectory, and summarise what happened.

use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

use lagoon_engine::World;
use lagoon_engine::rapier3d::glamx::EulerRot;

use crate::output::CsvFile;
use crate::simulation::{Simulation, Tracked};

/// Columns of the trajectory CSV, one row per object per logged step: simulated time (s,
/// 3 decimals), the object's name (quoted where it holds a comma or a quote), position
/// world ENU (m, 5 decimals), roll, pitch and yaw as ZYX Euler angles (degrees, 3
/// decimals), linear velocity world (m/s, 5 decimals), submerged fraction (0..1, 4
/// decimals).
pub const TRAJECTORY_COLUMNS: [&str; 12] = [
    "time_s",
    "object",
    "x_m",
    "y_m",
    "z_m",
    "roll_deg",
    "pitch_deg",
    "yaw_deg",
    "vx_m_s",
    "vy_m_s",
    "vz_m_s",
    "submerged_fraction",
];

/// Per-object statistics of a run.
#[derive(Clone, Debug, PartialEq)]
pub struct ObjectSummary {
    pub name: String,
    /// Final position (m).
    pub final_position_m: [f32; 3],
    /// Horizontal distance travelled from the start (m).
    pub drift_m: f32,
    /// Lowest and highest z of the centre (m).
    pub z_range_m: [f32; 2],
    /// Largest tilt from upright (degrees).
    pub max_tilt_deg: f32,
    /// Final submerged fraction.
    pub submerged_fraction: f32,
}

/// The outcome of a run.
#[derive(Clone, Debug, PartialEq)]
pub struct RunSummary {
    pub simulated_s: f64,
    pub steps: u64,
    pub wall_s: f64,
    /// Whether Ctrl-C stopped the run early (nothing was written then).
    pub interrupted: bool,
    pub objects: Vec<ObjectSummary>,
}

/// Why a run stopped with an error.
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    #[error("writing the trajectory: {0}")]
    Io(#[from] std::io::Error),
    #[error(transparent)]
    Step(#[from] crate::simulation::StepError),
    /// What drives the aPads from outside (`lagoon run --ros`) failed.
    #[error("{0}")]
    Control(String),
}

/// Steps the simulation for `duration_s`, writing the trajectory at `log_rate_hz` to
/// `trajectory_path` (atomically: the file appears only if the run completes); at every
/// logged step `control` sees the simulation and may command it (the live ROS bridge), or
/// does nothing.
pub fn run(
    sim: &mut Simulation,
    (duration_s, log_rate_hz): (f32, f32),
    trajectory_path: &Path,
    interrupt: &AtomicBool,
    mut control: impl FnMut(&mut Simulation) -> Result<(), RunError>,
) -> Result<RunSummary, RunError> {
    let objects = sim.tracked.clone();
    let objects = objects.as_slice();
    let mut csv = CsvFile::create(trajectory_path, TRAJECTORY_COLUMNS)?;
    let steps = (f64::from(duration_s) / f64::from(sim.world.dt_s())).round() as u64;
    let log_every = ((1.0 / (log_rate_hz * sim.world.dt_s())).round() as u64).max(1);
    let start_xy: Vec<[f32; 2]> = objects
        .iter()
        .map(|o| {
            let t = sim.world.physics().bodies[o.handle].translation();
            [t.x, t.y]
        })
        .collect();
    let mut z_range = vec![[f32::MAX, f32::MIN]; objects.len()];
    let mut max_tilt = vec![0.0f32; objects.len()];
    let wall = Instant::now();
    let mut interrupted = false;
    for step in 0..=steps {
        if step % log_every == 0 {
            log_row(&mut csv, &sim.world, objects)?;
            control(sim)?;
        }
        for (i, o) in objects.iter().enumerate() {
            let body = &sim.world.physics().bodies[o.handle];
            let z = body.translation().z;
            z_range[i] = [z_range[i][0].min(z), z_range[i][1].max(z)];
            let up = *body.rotation() * lagoon_engine::rapier3d::math::Vector::Z;
            max_tilt[i] = max_tilt[i].max(up.z.clamp(-1.0, 1.0).acos().to_degrees());
        }
        if step == steps {
            break;
        }
        if interrupt.load(Ordering::Relaxed) {
            interrupted = true;
            break;
        }
        sim.step()?;
    }
    if !interrupted {
        csv.commit()?;
    }
    let summaries = objects
        .iter()
        .enumerate()
        .map(|(i, o)| {
            let t = sim.world.physics().bodies[o.handle].translation();
            ObjectSummary {
                name: o.name.clone(),
                final_position_m: [t.x, t.y, t.z],
                drift_m: (t.x - start_xy[i][0]).hypot(t.y - start_xy[i][1]),
                z_range_m: z_range[i],
                max_tilt_deg: max_tilt[i],
                submerged_fraction: sim
                    .world
                    .hydro_state(o.handle)
                    .map_or(0.0, |s| s.submerged_fraction),
            }
        })
        .collect();
    Ok(RunSummary {
        simulated_s: sim.world.time_s(),
        steps: sim.world.steps(),
        wall_s: wall.elapsed().as_secs_f64(),
        interrupted,
        objects: summaries,
    })
}

fn log_row(csv: &mut CsvFile, world: &World, objects: &[Tracked]) -> std::io::Result<()> {
    for o in objects {
        let body = &world.physics().bodies[o.handle];
        let t = body.translation();
        let (yaw, pitch, roll) = body.rotation().to_euler(EulerRot::ZYX);
        let v = body.linvel();
        let s = world
            .hydro_state(o.handle)
            .map_or(0.0, |s| s.submerged_fraction);
        csv.record([
            format!("{:.3}", world.time_s()),
            o.name.clone(),
            format!("{:.5}", t.x),
            format!("{:.5}", t.y),
            format!("{:.5}", t.z),
            format!("{:.3}", roll.to_degrees()),
            format!("{:.3}", pitch.to_degrees()),
            format!("{:.3}", yaw.to_degrees()),
            format!("{:.5}", v.x),
            format!("{:.5}", v.y),
            format!("{:.5}", v.z),
            format!("{s:.4}"),
        ])?;
    }
    Ok(())
}
