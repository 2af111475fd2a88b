//! `lagoon run`: headless physics run of a scenario.

use std::path::PathBuf;

use anyhow::Context;
use clap::Args;
use lagoon::output::prepare_dir;
use lagoon::physics_run;
use lagoon::ros_run::RosRun;
use lagoon::scenario::{DEFAULT_SCENARIO, DEFAULT_SCENARIO_ORIGIN, Scenario};
use lagoon_bridge::ros1::fleet::{FleetBridge, FleetControl, FleetTopics};

#[derive(Args)]
pub struct RunArgs {
    /// Scenario file (RON); the embedded default scenario when omitted.
    #[arg(long)]
    scenario: Option<PathBuf>,
    /// Override the scenario's seed.
    #[arg(long)]
    seed: Option<u64>,
    /// Override the scenario's duration (simulated seconds).
    #[arg(long)]
    seconds: Option<f32>,
    /// Output directory.
    #[arg(long, default_value = "out/run")]
    out: PathBuf,
    /// Publish the run live on a ROS 1 master (this URI, or ROS_MASTER_URI, or
    /// http://127.0.0.1:11311 when given bare) and let ROS nodes drive the aPads: a Twist on
    /// /apad_<id>/cmd_vel, a PoseStamped on /apad_<id>/goal or /apad_<id>/hold (see README
    /// "ROS and robots").
    #[arg(long, num_args = 0..=1, default_missing_value = "", value_name = "MASTER_URI")]
    ros: Option<String>,
    /// With --ros: simulated seconds per wall-clock second (default 1; not with --lock-step).
    #[arg(long)]
    realtime_factor: Option<f64>,
    /// With --ros: wait, each logged step, for one command for every aPad, received after
    /// that step was published (deterministic for a seed when the ROS nodes are).
    #[arg(long)]
    lock_step: bool,
    /// With --lock-step: longest wait for the commands (wall-clock s).
    #[arg(long, default_value_t = 10.0)]
    ros_timeout_s: f64,
    /// With --ros: the speed an aPad sent to a /apad_<id>/goal goes at (m/s).
    #[arg(long, default_value_t = 0.5)]
    goal_speed_m_s: f32,
}

pub fn run(args: &RunArgs) -> anyhow::Result<()> {
    let (mut scenario, origin, base_dir) = Scenario::load_or_embedded(
        args.scenario.as_deref(),
        DEFAULT_SCENARIO,
        DEFAULT_SCENARIO_ORIGIN,
    )?;
    if let Some(seed) = args.seed {
        scenario.seed = seed;
    }
    if let Some(seconds) = args.seconds {
        anyhow::ensure!(
            seconds.is_finite() && seconds > 0.0 && seconds <= 1.0e7,
            "--seconds: expected a duration in (0, 1e7] s, got {seconds}"
        );
        scenario.duration_s = seconds;
    }
    scenario.validate()?;
    let ros = ros_params(args)?;
    prepare_dir(&args.out)?;
    let mut sim = scenario.build(&base_dir, &origin)?;
    sim.hold_station()?;
    let interrupt = super::interrupt::flag()?;
    let trajectory = args.out.join("trajectory.csv");
    println!(
        "lagoon run: scenario `{}` ({origin}), seed {}, {} s at dt {} s; {} aPads holding station, {} aMussels, {} objects",
        scenario.name,
        scenario.seed,
        scenario.duration_s,
        scenario.dt_s,
        scenario.apads.len(),
        scenario.amussels.len(),
        scenario.objects.len()
    );
    let period = (scenario.duration_s, scenario.log_rate_hz);
    let summary = match ros {
        Some((master_uri, control, factor)) => {
            let ids: Vec<u32> = sim.fleet.apads().iter().map(|a| a.id().0).collect();
            let amussels: Vec<u32> = sim.fleet.amussels().iter().map(|m| m.id().0).collect();
            let topics = FleetTopics {
                apads: &ids,
                amussels: &amussels,
                records: &[],
            };
            let bridge = FleetBridge::connect(&master_uri, "lagoon", topics, control)?;
            println!(
                "ROS 1: node /lagoon on {master_uri}, {} aPads driven by ROS{}",
                ids.len(),
                if factor.is_none() {
                    ", in lock step"
                } else {
                    ""
                }
            );
            let mut live = RosRun::new(bridge, factor, args.goal_speed_m_s);
            physics_run::run(&mut sim, period, &trajectory, &interrupt, |sim| {
                live.tick(sim)
            })
        }
        None => physics_run::run(&mut sim, period, &trajectory, &interrupt, |_| Ok(())),
    }
    .with_context(|| format!("running {origin}"))?;
    if summary.interrupted {
        return Err(super::exit::interrupted(format!(
            "at t = {:.2} s; nothing was written",
            summary.simulated_s
        )));
    }
    println!(
        "simulated {:.1} s in {} steps, {:.2} s wall ({:.0}× real time)",
        summary.simulated_s,
        summary.steps,
        summary.wall_s,
        summary.simulated_s / summary.wall_s.max(1e-9)
    );
    println!(
        "{:<12} {:>28} {:>9} {:>17} {:>9} {:>10}",
        "object", "final x, y, z (m)", "drift m", "z range (m)", "tilt°", "submerged"
    );
    for o in &summary.objects {
        let [x, y, z] = o.final_position_m;
        println!(
            "{:<12} {:>9.2} {:>9.2} {:>8.3} {:>9.2} {:>8.3} {:>8.3} {:>9.1} {:>10.3}",
            o.name,
            x,
            y,
            z,
            o.drift_m,
            o.z_range_m[0],
            o.z_range_m[1],
            o.max_tilt_deg,
            o.submerged_fraction
        );
    }
    println!("trajectory: {}", trajectory.display());
    Ok(())
}

/// The master's URI, who drives and the pace (none in lock step), when `--ros` was given;
/// the flags checked.
fn ros_params(args: &RunArgs) -> anyhow::Result<Option<(String, FleetControl, Option<f64>)>> {
    let Some(uri) = &args.ros else {
        anyhow::ensure!(
            args.realtime_factor.is_none() && !args.lock_step,
            "--realtime-factor and --lock-step need --ros"
        );
        return Ok(None);
    };
    anyhow::ensure!(
        args.goal_speed_m_s.is_finite() && args.goal_speed_m_s > 0.0,
        "--goal-speed-m-s: expected a positive speed, got {}",
        args.goal_speed_m_s
    );
    anyhow::ensure!(
        args.ros_timeout_s.is_finite() && args.ros_timeout_s > 0.0,
        "--ros-timeout-s: expected a positive number of seconds, got {}",
        args.ros_timeout_s
    );
    let (control, pace) = match (args.lock_step, args.realtime_factor) {
        (true, Some(_)) => anyhow::bail!("--realtime-factor: a lock-step run has no pace"),
        (true, None) => (
            FleetControl::LockStep {
                timeout_s: args.ros_timeout_s,
            },
            None,
        ),
        (false, factor) => {
            let factor = factor.unwrap_or(1.0);
            anyhow::ensure!(
                factor.is_finite() && factor > 0.0,
                "--realtime-factor: expected a positive number, got {factor}"
            );
            (FleetControl::FreeRunning, Some(factor))
        }
    };
    Ok(Some((lagoon_bridge::ros1::master_uri(uri), control, pace)))
}
