//! A stress run's log: `stress.mcap` (JSON channels: every logged body's pose and velocity
//! and the conditions once per simulated second, the timeline's entries as they start,
//! every docking attempt, the violation if any), `last-30s.mcap` after a violation (the
//! same channels at every camera tick over the run's last 30 s, for replay), and the
//! timeline plot (conditions and per-window metrics over time, the script's entries marked).

use std::collections::VecDeque;
use std::path::Path;

use plotters::prelude::*;
use serde_json::{Value, json};

use super::windows::WindowReport;
use crate::dock_log::plots::{Plot, chart, draw, legend, lines};
use crate::dock_log::{DockLogError, write_png};
use crate::foxglove_log::{JsonLog, Live, LogClock, sim_ns, true_frames};
use crate::invariants::Violation;
use crate::simulation::Simulation;
use crate::timeline::Applied;
use lagoon_bridge::bag2::fleet::{FleetBag, VesselState};

/// Topics of the stress logs, one channel each, in channel order.
pub mod topics {
    /// Every logged body: pose (m; quaternion x, y, z, w), velocity (m/s, rad/s).
    pub const BODIES: &str = "/stress/bodies";
    /// Sea state, wind, current at the first aPad, sun, camera conditions, the activity.
    pub const CONDITIONS: &str = "/stress/conditions";
    /// Each timeline entry as it starts.
    pub const TIMELINE: &str = "/stress/timeline";
    /// Each docking attempt as it ends.
    pub const ATTEMPTS: &str = "/stress/attempts";
    /// The first broken invariant.
    pub const VIOLATION: &str = "/stress/violation";
    pub const ALL: [&str; 5] = [BODIES, CONDITIONS, TIMELINE, ATTEMPTS, VIOLATION];
}

/// Simulated seconds between two states in `stress.mcap`.
pub const LOG_PERIOD_S: f64 = 1.0;
/// How much of the run's end `last-30s.mcap` keeps (s).
pub const REPLAY_S: f64 = 30.0;
const PLOT_PX: (u32, u32) = (1400, 1100);

/// One sample of the conditions for the plot: time (s), Hs (m), wind (m/s), sun elevation (°).
type ConditionPoint = (f64, f32, f32, f32);

/// The log being written.
pub struct StressLog {
    mcap: JsonLog,
    clock: LogClock,
    /// The ROS 2 bag, when asked for ([`StressLog::with_ros2_bag`]).
    ros2_bag: Option<FleetBag>,
    next_log_s: f64,
    applied: usize,
    recent: VecDeque<(f64, Value, Value)>,
    conditions: Vec<ConditionPoint>,
    entries: Vec<Applied>,
    /// Every docking attempt: when it started, whether it docked.
    attempts: Vec<(f64, bool)>,
}

impl StressLog {
    /// Starts `stress.mcap` in `dir` (which must exist) on `clock`; with `live`, also serves
    /// it (see [`crate::foxglove_log::live`]).
    pub fn create(dir: &Path, clock: LogClock, live: Option<&Live>) -> Result<Self, DockLogError> {
        Ok(Self {
            mcap: JsonLog::objects(&dir.join("stress.mcap"), clock, &topics::ALL, live)?,
            clock,
            ros2_bag: None,
            next_log_s: 0.0,
            applied: 0,
            recent: VecDeque::new(),
            conditions: Vec::new(),
            entries: Vec::new(),
            attempts: Vec::new(),
        })
    }

    /// The live server, when the run is served.
    pub fn live(&self) -> Option<&crate::foxglove_log::LiveServer> {
        self.mcap.live()
    }

    /// Also writes the run as a ROS 2 bag, the directory `stress_ros2` in `dir`: every logged
    /// body's true pose (see [`lagoon_bridge::bag2::fleet`]) and this log's other topics as
    /// JSON `std_msgs/String`s.
    pub fn with_ros2_bag(mut self, dir: &Path) -> Result<Self, DockLogError> {
        self.ros2_bag = Some(FleetBag::create(&dir.join("stress_ros2"))?);
        Ok(self)
    }

    /// Writes `messages` at `time_s` into `stress.mcap` and, as JSON strings, the bag.
    fn write(&mut self, time_s: f64, messages: Vec<(usize, Value)>) -> Result<(), DockLogError> {
        if let Some(bag) = &mut self.ros2_bag {
            for (channel, message) in &messages {
                if *channel != 0 {
                    bag.record(topics::ALL[*channel], sim_ns(time_s), message.to_string())?;
                }
            }
        }
        Ok(self.mcap.write(time_s, messages)?)
    }

    /// Logs the simulation after a tick of the activity (doing `activity`).
    pub fn observe(&mut self, sim: &Simulation, activity: &str) -> Result<(), DockLogError> {
        let t = sim.world.time_s();
        let mut messages = Vec::new();
        for applied in sim.timeline().applied().skip(self.applied) {
            messages.push((
                2,
                json!({ "timestamp": self.clock.stamp(applied.at_s), "entry": applied }),
            ));
            self.entries.push(applied);
        }
        self.applied = self.entries.len();
        let bodies = bodies(sim, &self.clock);
        let conditions = conditions(sim, &self.clock, activity);
        while self
            .recent
            .front()
            .is_some_and(|(s, _, _)| *s < t - REPLAY_S)
        {
            self.recent.pop_front();
        }
        self.recent
            .push_back((t, bodies.clone(), conditions.clone()));
        if t + 1e-9 >= self.next_log_s {
            self.next_log_s += LOG_PERIOD_S;
            let wind = sim.world.wind_velocity_m_s();
            self.conditions.push((
                t,
                sim.world.wavefield().significant_height_m(),
                wind[0].hypot(wind[1]),
                sim.world.sun().elevation_deg,
            ));
            messages.push((0, bodies));
            messages.push((1, conditions));
            let states = body_states(sim);
            self.mcap.frames(t, true_frames(&states))?;
            if let Some(bag) = &mut self.ros2_bag {
                bag.state(sim_ns(t), &states)?;
            }
        }
        self.write(t, messages)
    }

    /// Logs a docking attempt from `start_s` to `end_s` that docked or not.
    pub fn attempt(
        &mut self,
        (start_s, end_s): (f64, f64),
        docked: bool,
        attempt: &impl serde::Serialize,
    ) -> Result<(), DockLogError> {
        self.attempts.push((start_s, docked));
        let message = json!({ "timestamp": self.clock.stamp(end_s), "attempt": attempt });
        self.write(end_s, vec![(3, message)])
    }

    /// Closes the logs in `dir`: the violation into both MCAP files, the last 30 s after a
    /// violation, and the timeline plot of `windows`.
    pub fn finish(
        mut self,
        dir: &Path,
        violation: Option<&Violation>,
        windows: &[WindowReport],
    ) -> Result<(), DockLogError> {
        if let Some(v) = violation {
            let message = json!({ "timestamp": self.clock.stamp(v.time_s), "violation": v });
            self.write(v.time_s, vec![(4, message.clone())])?;
            let path = dir.join("last-30s.mcap");
            let mut replay = JsonLog::objects(&path, self.clock, &topics::ALL, None)?;
            for (t, bodies, conditions) in &self.recent {
                replay.write(*t, [(0, bodies.clone()), (1, conditions.clone())])?;
            }
            replay.write(v.time_s, [(4, message)])?;
            replay.finish()?;
        }
        self.mcap.finish()?;
        if let Some(bag) = self.ros2_bag {
            bag.finish()?;
        }
        let plot = timeline_plot(&self.conditions, &self.entries, windows, &self.attempts)?;
        write_png(&dir.join("timeline.png"), plot.image)
    }
}

/// Every logged body's true pose now, for the ROS 2 bag.
fn body_states(sim: &Simulation) -> Vec<VesselState> {
    let bodies = &sim.world.physics().bodies;
    sim.tracked
        .iter()
        .filter_map(|b| {
            let rb = bodies.get(b.handle)?;
            let (p, q) = (rb.translation(), rb.rotation());
            Some(VesselState {
                name: b.name.clone(),
                truth: Some((
                    [p.x, p.y, p.z].map(f64::from),
                    [q.x, q.y, q.z, q.w].map(f64::from),
                )),
                estimate: None,
                battery: None,
            })
        })
        .collect()
}

/// Every logged body's pose and velocity now.
fn bodies(sim: &Simulation, clock: &LogClock) -> Value {
    let bodies = &sim.world.physics().bodies;
    let list: Vec<Value> = sim
        .tracked
        .iter()
        .filter_map(|b| {
            let rb = bodies.get(b.handle)?;
            let (p, q, v, w) = (rb.translation(), rb.rotation(), rb.linvel(), rb.angvel());
            Some(json!({
                "name": b.name,
                "position_m": [p.x, p.y, p.z],
                "orientation": [q.x, q.y, q.z, q.w],
                "velocity_m_s": [v.x, v.y, v.z],
                "angular_rad_s": [w.x, w.y, w.z],
            }))
        })
        .collect();
    json!({ "timestamp": clock.stamp(sim.world.time_s()), "bodies": list })
}

/// The conditions now.
fn conditions(sim: &Simulation, clock: &LogClock, activity: &str) -> Value {
    let world = &sim.world;
    let at = sim
        .fleet
        .apads()
        .first()
        .map_or([0.0; 2], |a| a.estimate().position_m);
    json!({
        "timestamp": clock.stamp(world.time_s()),
        "activity": activity,
        "hs_m": world.wavefield().significant_height_m(),
        "wave_components": world.wavefield().components().len(),
        "wind_m_s": world.wind_velocity_m_s(),
        "current_m_s": world.current_velocity_m_s(at[0], at[1], 0.0),
        "sun": world.sun(),
        "camera": sim.camera,
    })
}

/// Conditions over time (top: Hs and wind; middle: sun elevation) and the windows' metrics
/// (bottom: docking success, the thresholder's and detector's recall, uptime, thrust
/// saturation; each docking attempt a dot at its start, green docked, red not), with a grey
/// line where each timeline entry starts.
pub fn timeline_plot(
    conditions: &[ConditionPoint],
    entries: &[Applied],
    windows: &[WindowReport],
    attempts: &[(f64, bool)],
) -> Result<Plot, DockLogError> {
    draw(PLOT_PX, |root| {
        let t_end = windows
            .last()
            .map_or(1.0, |w| w.end_s)
            .max(conditions.last().map_or(1.0, |c| c.0))
            .max(1.0);
        let panels = root.split_evenly((3, 1));
        let marks = |c: &mut crate::dock_log::plots::Chart<'_, BitMapBackend<'_>>,
                     (lo, hi): (f64, f64)|
         -> Result<(), DockLogError> {
            for e in entries {
                c.draw_series(LineSeries::new(
                    [(e.at_s, lo), (e.at_s, hi)],
                    RGBColor(150, 150, 150).stroke_width(1),
                ))
                .map_err(DockLogError::plot)?;
            }
            Ok(())
        };
        let max_sea = conditions
            .iter()
            .map(|c| f64::from(c.1.max(c.2 / 10.0)))
            .fold(0.1, f64::max)
            * 1.1;
        let mut sea = chart(
            &panels[0],
            "sea state and wind (grey: timeline entries)",
            0.0..t_end,
            0.0..max_sea,
            ("time (s)", "Hs (m), wind (10 m/s)"),
        )?;
        marks(&mut sea, (0.0, max_sea))?;
        let series = |f: fn(&ConditionPoint) -> f64| -> Vec<(f64, f64)> {
            conditions.iter().map(|c| (c.0, f(c))).collect()
        };
        lines(&mut sea, vec![series(|c| f64::from(c.1))], BLUE, "Hs (m)")?;
        lines(
            &mut sea,
            vec![series(|c| f64::from(c.2) / 10.0)],
            RED,
            "wind (10 m/s)",
        )?;
        legend(&mut sea, SeriesLabelPosition::UpperLeft)?;
        let mut sun = chart(
            &panels[1],
            "sun elevation",
            0.0..t_end,
            -30.0..90.0,
            ("time (s)", "elevation (deg)"),
        )?;
        marks(&mut sun, (-30.0, 90.0))?;
        lines(
            &mut sun,
            vec![vec![(0.0, 0.0), (t_end, 0.0)]],
            BLACK,
            "horizon",
        )?;
        lines(
            &mut sun,
            vec![series(|c| f64::from(c.3))],
            RGBColor(230, 150, 0),
            "sun",
        )?;
        legend(&mut sun, SeriesLabelPosition::UpperRight)?;
        let mut metrics = chart(
            &panels[2],
            "metrics per timeline window",
            0.0..t_end,
            0.0..1.05,
            ("time (s)", "fraction"),
        )?;
        marks(&mut metrics, (0.0, 1.05))?;
        let steps = |f: fn(&WindowReport) -> Option<f64>| -> Vec<Vec<(f64, f64)>> {
            windows
                .iter()
                .filter_map(|w| f(w).map(|v| vec![(w.start_s, v), (w.end_s, v)]))
                .collect()
        };
        lines(
            &mut metrics,
            steps(|w| w.success_rate),
            GREEN,
            "docking success",
        )?;
        lines(
            &mut metrics,
            steps(|w| w.threshold_recall),
            BLUE,
            "thresholder recall",
        )?;
        lines(
            &mut metrics,
            steps(|w| w.detector_recall),
            MAGENTA,
            "detector recall",
        )?;
        lines(
            &mut metrics,
            steps(|w| w.uptime_pct.map(|u| u / 100.0)),
            CYAN,
            "uptime",
        )?;
        lines(
            &mut metrics,
            steps(|w| w.thrust_saturation),
            RED,
            "thrust saturation",
        )?;
        metrics
            .draw_series(attempts.iter().map(|&(t, docked)| {
                let (y, colour) = if docked { (1.0, GREEN) } else { (0.0, RED) };
                Circle::new((t, y), 5, colour.filled())
            }))
            .map_err(DockLogError::plot)?;
        legend(&mut metrics, SeriesLabelPosition::UpperRight)?;
        Ok(vec![
            sea.as_coord_spec().clone(),
            sun.as_coord_spec().clone(),
            metrics.as_coord_spec().clone(),
        ])
    })
}
