//! A physical mission's log and plots, fed by the mission's observer every tick:
//! `mission.mcap` (JSON channels, once per simulated second: every vessel's pose, dock
//! states and batteries, what each aPad is doing; the planner's events and cycles — route,
//! heuristic, indices and selector weights — as they happen), and after the mission the
//! top view (aPad tracks coloured by cycle, aMussels at home coloured by their uptime), the
//! batteries over time, and the selector's weights over cycles. The same records go to the
//! ROS 2 bag and the live ROS 1 bridge when asked for.

use std::path::Path;

use lagoon_planner::mission::MissionResult;
use lagoon_planner::plots::colour;
use lagoon_vessels::fleet::heading_rad;
use plotters::prelude::*;
use serde_json::{Value, json};

use super::physics::MissionView;
use crate::dock_log::plots::{Plot, chart, draw, legend, lines, square_bounds};
use crate::dock_log::{DockLogError, write_png};
use crate::foxglove_log::{JsonLog, Live, LogClock, sim_ns, true_frames};
use lagoon_bridge::bag2::fleet::{FleetBag, VesselState};
use lagoon_bridge::ros1::fleet::FleetBridge;
use lagoon_bridge::tick::PlanarPose;

/// Topics of `mission.mcap`, one channel each, in channel order.
pub mod topics {
    /// Every aPad: true pose, navigation estimate, current order, docks, battery.
    pub const APADS: &str = "/mission/apads";
    /// Every aMussel: true position and depth, battery, surfaced, charging, docked.
    pub const AMUSSELS: &str = "/mission/amussels";
    /// The planner's events (surfaced, docked, undocked), as they happen.
    pub const EVENTS: &str = "/planner/events";
    /// Each finished charging cycle: route, heuristic, indices, selector fitness.
    pub const CYCLES: &str = "/planner/cycles";
    pub const ALL: [&str; 4] = [APADS, AMUSSELS, EVENTS, CYCLES];
}

/// Simulated seconds between two logged states.
pub const LOG_PERIOD_S: f64 = 1.0;

/// Plot sizes (px).
const TOP_PX: (u32, u32) = (1000, 1000);
const SERIES_PX: (u32, u32) = (1200, 600);

/// One aPad track point: time (s), true position (m), the cycle it belongs to.
type TrackPoint = (f64, [f64; 2], usize);

/// Panels of the replay view (Fig. 4.35 of the original), evenly spread over the mission.
pub const REPLAY_PANELS: usize = 12;
/// How much of each aPad's track a replay panel shows (s).
const REPLAY_TRACK_S: f64 = 120.0;
const REPLAY_PX: (u32, u32) = (1600, 1200);

/// An aMussel's state in the replay view.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ReplayState {
    /// Above the pool threshold, by its last report.
    Charged,
    /// At or below the pool threshold: waiting to be collected.
    InPool,
    /// Docked on an aPad.
    Charging,
}

/// One panel of the replay view.
#[derive(Clone, Debug)]
pub struct ReplayFrame {
    pub time_s: f64,
    /// Each aPad: its recent track (m), its order, its cumulative thruster time (s).
    pub apads: Vec<(Vec<[f64; 2]>, &'static str, f64)>,
    /// Each aMussel: true position (m) and state.
    pub amussels: Vec<([f64; 2], ReplayState)>,
}

/// The log being written and what the plots need.
pub struct MissionLog {
    mcap: JsonLog,
    /// The ROS 2 bag, when asked for ([`MissionLog::with_ros2_bag`]).
    ros2_bag: Option<FleetBag>,
    /// The live ROS 1 bridge, when asked for ([`MissionLog::with_ros1`]).
    ros1: Option<FleetBridge>,
    next_log_s: f64,
    events_logged: usize,
    cycles_logged: Vec<usize>,
    tracks: Vec<Vec<TrackPoint>>,
    batteries: Vec<Vec<(f64, f64)>>,
    homes: Vec<[f64; 2]>,
    pool_threshold: f64,
    replay_every_s: f64,
    replay: Vec<ReplayFrame>,
}

impl MissionLog {
    /// Starts `mission.mcap` in `dir` (which must exist) on `clock` for a mission of
    /// `mission_s` whose charging pool takes aMussels at or below `pool_threshold`; with
    /// `live`, also serves it (see [`crate::foxglove_log::live`]).
    pub fn create(
        dir: &Path,
        (mission_s, pool_threshold): (f64, f64),
        clock: LogClock,
        live: Option<&Live>,
    ) -> Result<Self, DockLogError> {
        let path = dir.join("mission.mcap");
        Ok(Self {
            mcap: JsonLog::objects(&path, clock, &topics::ALL, live)?,
            ros2_bag: None,
            ros1: None,
            next_log_s: 0.0,
            events_logged: 0,
            cycles_logged: Vec::new(),
            tracks: Vec::new(),
            batteries: Vec::new(),
            homes: Vec::new(),
            pool_threshold,
            replay_every_s: mission_s / REPLAY_PANELS as f64,
            replay: Vec::new(),
        })
    }

    /// The live server, when the mission is served.
    pub fn live(&self) -> Option<&crate::foxglove_log::LiveServer> {
        self.mcap.live()
    }

    /// Also writes the mission as a ROS 2 bag, the directory `mission_ros2` in `dir` (see
    /// [`lagoon_bridge::bag2::fleet`]; vessels `apad_<id>` and `amussel_<id>`).
    pub fn with_ros2_bag(mut self, dir: &Path) -> Result<Self, DockLogError> {
        self.ros2_bag = Some(FleetBag::create(&dir.join("mission_ros2"))?);
        Ok(self)
    }

    /// Also publishes the mission live on ROS 1 through `bridge` (connected with
    /// [`topics::ALL`] as its records): once per [`LOG_PERIOD_S`] the fleet's state, typed,
    /// and every record of `mission.mcap` as JSON as it is logged.
    pub fn with_ros1(mut self, bridge: FleetBridge) -> Self {
        self.ros1 = Some(bridge);
        self
    }

    /// Logs what happened since the last tick; the vessels' state once per [`LOG_PERIOD_S`].
    pub fn observe(&mut self, v: &MissionView) -> Result<(), DockLogError> {
        let t = v.time_s;
        let clock = *self.mcap.clock();
        let stamp = |t_s| clock.stamp(t_s);
        let mut messages: Vec<(usize, Value)> = Vec::new();
        for e in &v.events[self.events_logged..] {
            messages.push((2, json!({ "timestamp": stamp(e.t_s), "event": e })));
        }
        self.events_logged = v.events.len();
        self.cycles_logged.resize(v.cycles.len(), 0);
        for (logged, cycles) in self.cycles_logged.iter_mut().zip(&v.cycles) {
            for c in &cycles[*logged..] {
                messages.push((3, json!({ "timestamp": stamp(c.end_s), "cycle": c })));
            }
            *logged = cycles.len();
        }
        if let Some(bag) = &mut self.ros2_bag {
            for (channel, message) in &messages {
                bag.record(topics::ALL[*channel], sim_ns(t), message.to_string())?;
            }
        }
        if t + 1e-9 >= self.next_log_s {
            self.next_log_s += LOG_PERIOD_S;
            messages.extend(self.state(v));
            let states = vessel_states(v);
            self.mcap.frames(t, true_frames(&states))?;
            if let Some(bag) = &mut self.ros2_bag {
                bag.state(sim_ns(t), &states)?;
            }
            if let Some(bridge) = &mut self.ros1 {
                bridge.publish(&crate::ros_run::fleet_tick(v.sim))?;
            }
        }
        if let Some(bridge) = &self.ros1 {
            for (channel, message) in &messages {
                bridge.record(topics::ALL[*channel], message.to_string())?;
            }
        }
        Ok(self.mcap.write(t, messages)?)
    }

    /// The vessels' state now, and the plots' samples.
    fn state(&mut self, v: &MissionView) -> [(usize, Value); 2] {
        let (world, fleet) = (&v.sim.world, &v.sim.fleet);
        self.tracks.resize(fleet.apads().len(), Vec::new());
        let apads: Vec<Value> = fleet
            .apads()
            .iter()
            .enumerate()
            .map(|(i, a)| {
                let pose = a.pose(world);
                let xy = pose.map(|p| [f64::from(p.translation.x), f64::from(p.translation.y)]);
                if let Some(xy) = xy {
                    self.tracks[i].push((v.time_s, xy, v.cycles.get(i).map_or(0, |c| c.len())));
                }
                let docks: Vec<Value> = a
                    .docks()
                    .iter()
                    .map(|d| {
                        json!({
                            "captured": d.captured.map(|k| fleet.amussels()[k].id()),
                            "latched": d.latched,
                            "coils_aligned": d.coils_aligned,
                        })
                    })
                    .collect();
                json!({
                    "id": a.id(),
                    "truth_m": xy,
                    "heading_rad": pose.map(|p| heading_rad(p.rotation)),
                    "estimate_m": a.estimate().position_m,
                    "order": v.tasks.get(i),
                    "docks": docks,
                    "battery": a.battery().charge(),
                    "thruster_s": a.moving_s(),
                })
            })
            .collect();
        self.batteries.resize(fleet.amussels().len(), Vec::new());
        self.homes = fleet
            .amussels()
            .iter()
            .map(|m| m.home_m().map(f64::from))
            .collect();
        let amussels: Vec<Value> = fleet
            .amussels()
            .iter()
            .enumerate()
            .map(|(i, m)| {
                let battery = f64::from(m.batteries().primary);
                self.batteries[i].push((v.time_s, battery));
                let p = m.pose(world).map(|p| p.translation);
                json!({
                    "id": m.id(),
                    "truth_m": p.map(|p| [p.x, p.y]),
                    "depth_m": m.depth_m(),
                    "battery": battery,
                    "surfaced": m.surfaced(),
                    "charging": m.charging(),
                    "docked": m.docked().map(|(a, d)| json!({ "apad": a, "dock": d })),
                    "sensing": m.active(),
                })
            })
            .collect();
        let due = (self.replay.len() + 1) as f64 * self.replay_every_s;
        if v.time_s + LOG_PERIOD_S >= due && self.replay.len() < REPLAY_PANELS {
            self.replay.push(self.replay_frame(v));
        }
        let now = self.mcap.clock().stamp(v.time_s);
        [
            (0, json!({ "timestamp": now, "apads": apads })),
            (1, json!({ "timestamp": now, "amussels": amussels })),
        ]
    }

    /// The replay panel of this moment.
    fn replay_frame(&self, v: &MissionView) -> ReplayFrame {
        let fleet = &v.sim.fleet;
        let apads = self
            .tracks
            .iter()
            .zip(fleet.apads())
            .enumerate()
            .map(|(i, (track, a))| {
                let recent = track
                    .iter()
                    .filter(|p| p.0 >= v.time_s - REPLAY_TRACK_S)
                    .map(|p| p.1)
                    .collect();
                (
                    recent,
                    v.tasks.get(i).copied().unwrap_or("idle"),
                    a.moving_s(),
                )
            })
            .collect();
        let amussels = fleet
            .amussels()
            .iter()
            .zip(v.knowledge)
            .filter_map(|(m, k)| {
                let p = m.pose(&v.sim.world)?.translation;
                let state = if m.docked().is_some() {
                    ReplayState::Charging
                } else if k.battery <= self.pool_threshold {
                    ReplayState::InPool
                } else {
                    ReplayState::Charged
                };
                Some(([f64::from(p.x), f64::from(p.y)], state))
            })
            .collect();
        ReplayFrame {
            time_s: v.time_s,
            apads,
            amussels,
        }
    }

    /// Closes the log and writes the plots beside it (`mission_top.png`,
    /// `mission_batteries.png`, `mission_weights.png`, `mission_replay.png`).
    pub fn finish(self, result: &MissionResult, dir: &Path) -> Result<(), DockLogError> {
        self.mcap.finish()?;
        if let Some(bag) = self.ros2_bag {
            bag.finish()?;
        }
        let plots = [
            (
                "mission_top.png",
                top_view(&self.tracks, &self.homes, &result.uptime_pct)?,
            ),
            ("mission_batteries.png", batteries(&self.batteries)?),
            ("mission_weights.png", weights(result)?),
            ("mission_replay.png", replay(&self.replay)?),
        ];
        for (name, plot) in plots {
            write_png(&dir.join(name), plot.image)?;
        }
        Ok(())
    }
}

/// Top view (m, east/north): each aPad's track in the colour of its cycle, aMussel homes
/// as dots shaded from red (0 % uptime) to green (100 %).
pub fn top_view(
    tracks: &[Vec<TrackPoint>],
    homes: &[[f64; 2]],
    uptime_pct: &[f64],
) -> Result<Plot, DockLogError> {
    draw(TOP_PX, |root| {
        let points: Vec<(f64, f64)> = tracks
            .iter()
            .flatten()
            .map(|(_, [x, y], _)| (*x, *y))
            .chain(homes.iter().map(|[x, y]| (*x, *y)))
            .collect();
        let (x, y) = square_bounds(points.iter(), 2.0);
        let mut chart = chart(
            root,
            "Mission: aPad tracks by cycle, aMussels by uptime",
            x,
            y,
            ("x (m, east)", "y (m, north)"),
        )?;
        for track in tracks {
            let mut cycle_runs: Vec<(usize, Vec<(f64, f64)>)> = Vec::new();
            for &(_, [x, y], c) in track {
                match cycle_runs.last_mut() {
                    Some((rc, run)) if *rc == c => run.push((x, y)),
                    _ => cycle_runs.push((c, vec![(x, y)])),
                }
            }
            for (c, run) in cycle_runs {
                lines(&mut chart, vec![run], colour(c), &format!("cycle {c}"))?;
            }
        }
        for (i, [x, y]) in homes.iter().enumerate() {
            let u = uptime_pct.get(i).copied().unwrap_or(0.0).clamp(0.0, 100.0) / 100.0;
            let shade = RGBColor((255.0 * (1.0 - u)) as u8, (180.0 * u) as u8, 40);
            chart
                .draw_series([Circle::new((*x, *y), 6, shade.filled())])
                .map_err(DockLogError::plot)?;
        }
        Ok(vec![chart.as_coord_spec().clone()])
    })
}

/// Every aMussel's primary battery over mission time (one colour each).
pub fn batteries(series: &[Vec<(f64, f64)>]) -> Result<Plot, DockLogError> {
    draw(SERIES_PX, |root| {
        let t_end = series.iter().flatten().map(|p| p.0).fold(1.0, f64::max);
        let mut chart = chart(
            root,
            "aMussel batteries",
            0.0..t_end,
            0.0..1.05,
            ("mission time (s)", "primary battery"),
        )?;
        for (i, s) in series.iter().enumerate() {
            lines(
                &mut chart,
                vec![s.clone()],
                colour(i),
                &format!("aMussel {}", i + 1),
            )?;
        }
        legend(&mut chart, SeriesLabelPosition::LowerLeft)?;
        Ok(vec![chart.as_coord_spec().clone()])
    })
}

/// The selector's fitness of every heuristic after each cycle, per aPad in turn.
pub fn weights(result: &MissionResult) -> Result<Plot, DockLogError> {
    draw(SERIES_PX, |root| {
        let n = result.cycles.len().max(1) as f64;
        let top = result
            .cycles
            .iter()
            .flat_map(|c| c.fitness.iter().copied())
            .filter(|f| f.is_finite())
            .fold(1.0, f64::max);
        let mut chart = chart(
            root,
            "Selector fitness per heuristic after each cycle",
            0.0..n,
            0.0..top * 1.05,
            ("cycle (all aPads, in order)", "fitness"),
        )?;
        for (h, arm) in result.arms.iter().enumerate() {
            let points: Vec<(f64, f64)> = result
                .cycles
                .iter()
                .enumerate()
                .filter_map(|(i, c)| c.fitness.get(h).map(|&f| (i as f64 + 1.0, f)))
                .collect();
            lines(&mut chart, vec![points], colour(h), arm.name())?;
        }
        legend(&mut chart, SeriesLabelPosition::UpperLeft)?;
        Ok(vec![chart.as_coord_spec().clone()])
    })
}

/// Colours of the replay states: charged (green), in the charging pool (orange), charging
/// (blue).
pub fn replay_colour(state: ReplayState) -> RGBColor {
    match state {
        ReplayState::Charged => RGBColor(77, 175, 74),
        ReplayState::InPool => RGBColor(255, 127, 0),
        ReplayState::Charging => RGBColor(55, 126, 184),
    }
}

/// The replay view, as the original's Fig. 4.35: panels at evenly spread times, each with
/// the aMussels as dots by state ([`replay_colour`]), every aPad's last two minutes of track
/// (black, a triangle where it is), and in the caption the time, each aPad's order and its
/// cumulative movement cost (thruster seconds). Panels in reading order.
pub fn replay(frames: &[ReplayFrame]) -> Result<Plot, DockLogError> {
    draw(REPLAY_PX, |root| {
        let points: Vec<(f64, f64)> = frames
            .iter()
            .flat_map(|f| {
                f.amussels.iter().map(|(p, _)| (p[0], p[1])).chain(
                    f.apads
                        .iter()
                        .flat_map(|a| a.0.iter().map(|p| (p[0], p[1]))),
                )
            })
            .collect();
        let (x, y) = square_bounds(points.iter(), 2.0);
        let mut panels = Vec::new();
        for (area, f) in root.split_evenly((3, 4)).iter().zip(frames) {
            let orders: Vec<String> = f
                .apads
                .iter()
                .enumerate()
                .map(|(i, (_, order, cost))| format!("aPad {}: {order}, {cost:.0} s", i + 1))
                .collect();
            let caption = format!("t = {:.0} s; {}", f.time_s, orders.join("; "));
            let mut chart = chart(area, &caption, x.clone(), y.clone(), ("x (m)", "y (m)"))?;
            for state in [
                ReplayState::Charged,
                ReplayState::InPool,
                ReplayState::Charging,
            ] {
                let c = replay_colour(state);
                chart
                    .draw_series(
                        f.amussels
                            .iter()
                            .filter(|m| m.1 == state)
                            .map(|(p, _)| Circle::new((p[0], p[1]), 5, c.filled())),
                    )
                    .map_err(DockLogError::plot)?;
            }
            for (track, _, _) in &f.apads {
                let line: Vec<(f64, f64)> = track.iter().map(|p| (p[0], p[1])).collect();
                if let Some(&last) = line.last() {
                    lines(&mut chart, vec![line], BLACK, "aPad")?;
                    chart
                        .draw_series([TriangleMarker::new(last, 7, BLACK.filled())])
                        .map_err(DockLogError::plot)?;
                }
            }
            panels.push(chart.as_coord_spec().clone());
        }
        Ok(panels)
    })
}

/// Every vessel's state for the ROS 2 bag: true poses, the aPads' estimates, batteries.
fn vessel_states(v: &MissionView) -> Vec<VesselState> {
    let (world, fleet) = (&v.sim.world, &v.sim.fleet);
    let truth = |p: Option<lagoon_engine::rapier3d::math::Pose>| {
        p.map(|p| {
            let (t, q) = (p.translation, p.rotation);
            (
                [t.x, t.y, t.z].map(f64::from),
                [q.x, q.y, q.z, q.w].map(f64::from),
            )
        })
    };
    let apads = fleet.apads().iter().map(|a| {
        let e = a.estimate();
        VesselState {
            name: format!("apad_{}", a.id()),
            truth: truth(a.pose(world)),
            estimate: Some(PlanarPose {
                x_m: f64::from(e.position_m[0]),
                y_m: f64::from(e.position_m[1]),
                heading_rad: f64::from(e.heading_rad),
            }),
            battery: Some(f64::from(a.battery().charge())),
        }
    });
    let amussels = fleet.amussels().iter().map(|m| VesselState {
        name: format!("amussel_{}", m.id()),
        truth: truth(m.pose(world)),
        estimate: None,
        battery: Some(f64::from(m.batteries().primary)),
    });
    apads.chain(amussels).collect()
}
