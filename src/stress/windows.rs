//! Metrics per window of a stress run's timeline: the run is cut at every time a timeline
//! entry starts, and each window gets docking success and time, the vision's precision and
//! recall against the ground truth, the tracker's error, thrust saturation, aMussel uptime
//! and the conditions it saw.

use serde::Serialize;

use crate::closed_loop::LoopSample;
use crate::simulation::Simulation;

/// Largest distance between a find and the true cap centre for the find to count as the
/// cap (normalised upright image units, [−1, 1] across the frame: 0.1 ≈ 32 px).
pub const MATCH_RADIUS: f64 = 0.1;
/// A cap counts as visible when at least this fraction of its label shows...
pub const VISIBLE_FRACTION: f32 = 0.5;
/// ...and it covers at least this many pixels unoccluded.
pub const VISIBLE_PIXELS: u32 = 30;

/// Finds of one vision source against the truth.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct SourceScore {
    /// Ticks with a find, and those whose find was the cap.
    pub finds: u32,
    pub correct: u32,
    /// Ticks the cap was visible, and those it was found.
    pub visible: u32,
    pub found: u32,
}

impl SourceScore {
    fn add(&mut self, find: Option<[f64; 2]>, cap: Option<[f64; 2]>, visible: bool) {
        let hit = match (find, cap) {
            (Some(f), Some(c)) => (f[0] - c[0]).hypot(f[1] - c[1]) <= MATCH_RADIUS,
            _ => false,
        };
        if find.is_some() {
            self.finds += 1;
            self.correct += u32::from(hit);
        }
        if visible {
            self.visible += 1;
            self.found += u32::from(hit);
        }
    }

    /// Correct finds over finds; `None` without finds.
    pub fn precision(&self) -> Option<f64> {
        (self.finds > 0).then(|| f64::from(self.correct) / f64::from(self.finds))
    }

    /// Visible ticks found over visible ticks; `None` when the cap was never visible.
    pub fn recall(&self) -> Option<f64> {
        (self.visible > 0).then(|| f64::from(self.found) / f64::from(self.visible))
    }
}

/// What one window accumulates.
#[derive(Clone, Debug, Default)]
struct Tally {
    attempts: u32,
    docked: u32,
    times_to_dock_s: Vec<f64>,
    threshold: SourceScore,
    detector: SourceScore,
    tracker_error_sum: f64,
    tracker_error_n: u32,
    ticks: u64,
    saturated_ticks: u64,
    sensing_s: f64,
    amussel_s: f64,
    hs_m: Option<[f32; 2]>,
    wind_m_s: f32,
    sun_elevation_deg: Option<[f32; 2]>,
    apad_charge: Option<f32>,
}

/// One window of the report.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct WindowReport {
    pub start_s: f64,
    pub end_s: f64,
    /// The timeline entries starting at this window's start (`sea`, `sun`, `fault`, ...).
    pub changes: Vec<&'static str>,
    /// Docking attempts started in the window and how many docked; their success rate and
    /// median time from the attempt's start to the capture (s).
    pub attempts: u32,
    pub docked: u32,
    pub success_rate: Option<f64>,
    pub median_time_to_dock_s: Option<f64>,
    /// The thresholder's and the detector's finds against the truth, per camera tick.
    pub threshold: SourceScore,
    pub threshold_precision: Option<f64>,
    pub threshold_recall: Option<f64>,
    pub detector: SourceScore,
    pub detector_precision: Option<f64>,
    pub detector_recall: Option<f64>,
    /// Mean distance of the tracker's estimate from the true cap centre (normalised image
    /// units) over the ticks with both.
    pub tracker_error: Option<f64>,
    /// Fraction of the activity's ticks in which an aPad's thrusters were saturated.
    pub thrust_saturation: Option<f64>,
    /// Share of the aMussels' time they were sensing (%, missions).
    pub uptime_pct: Option<f64>,
    /// Range of Hs (m) and sun elevation (degrees), and the strongest wind (m/s), seen.
    pub hs_m: Option<[f32; 2]>,
    pub sun_elevation_deg: Option<[f32; 2]>,
    pub max_wind_m_s: f32,
    /// The lowest state of charge of any aPad's pack in the window (0..1).
    pub min_apad_charge: Option<f32>,
}

/// The windows of one run and their tallies.
#[derive(Clone, Debug)]
pub struct Windows {
    starts: Vec<f64>,
    end_s: f64,
    changes: Vec<Vec<&'static str>>,
    tallies: Vec<Tally>,
    uptime: bool,
}

impl Windows {
    /// Windows of a run of `end_s` cut where the timeline entries `(at_s, change)` start;
    /// `uptime` when the activity is a mission.
    pub fn new(entries: &[(f64, &'static str)], end_s: f64, uptime: bool) -> Self {
        let mut starts = vec![0.0];
        for &(at, _) in entries {
            if at > 0.0 && at < end_s && !starts.iter().any(|&s| (s - at).abs() < 1e-9) {
                starts.push(at);
            }
        }
        starts.sort_by(f64::total_cmp);
        let mut changes = vec![Vec::new(); starts.len()];
        for &(at, name) in entries {
            if at < end_s {
                changes[index(&starts, at)].push(name);
            }
        }
        Self {
            tallies: vec![Tally::default(); starts.len()],
            starts,
            end_s,
            changes,
            uptime,
        }
    }

    fn at(&mut self, t: f64) -> &mut Tally {
        let i = index(&self.starts, t);
        &mut self.tallies[i]
    }

    /// One tick of the activity at the simulation's time, `dt_s` long: thrust saturation,
    /// aMussel uptime, the conditions.
    pub fn tick(&mut self, sim: &Simulation, dt_s: f64) {
        let world = &sim.world;
        let hs = world.wavefield().significant_height_m();
        let [wx, wy] = world.wind_velocity_m_s();
        let sun = world.sun().elevation_deg;
        let tally = self.at(world.time_s());
        tally.ticks += 1;
        tally.saturated_ticks += u64::from(sim.fleet.apads().iter().any(|a| a.saturated()));
        for m in sim.fleet.amussels() {
            tally.amussel_s += dt_s;
            if m.active() {
                tally.sensing_s += dt_s;
            }
        }
        let widen = |range: &mut Option<[f32; 2]>, v: f32| {
            *range = Some(range.map_or([v, v], |[lo, hi]| [lo.min(v), hi.max(v)]));
        };
        widen(&mut tally.hs_m, hs);
        widen(&mut tally.sun_elevation_deg, sun);
        tally.wind_m_s = tally.wind_m_s.max(wx.hypot(wy));
        for a in sim.fleet.apads() {
            let c = a.battery().charge();
            tally.apad_charge = Some(tally.apad_charge.map_or(c, |m| m.min(c)));
        }
    }

    /// A docking attempt that started at `start_s`, docked `time_to_dock_s` later (or not),
    /// with its camera ticks `samples` (scored where they carry the cap's label).
    pub fn attempt(&mut self, start_s: f64, time_to_dock_s: Option<f64>, samples: &[LoopSample]) {
        let tally = self.at(start_s);
        tally.attempts += 1;
        if let Some(t) = time_to_dock_s {
            tally.docked += 1;
            tally.times_to_dock_s.push(t);
        }
        for s in samples {
            let Some(cap) = s.truth.cap else { continue };
            let centre = cap.centre.map(f64::from);
            let visible =
                cap.visible_fraction >= VISIBLE_FRACTION && cap.unoccluded_pixels >= VISIBLE_PIXELS;
            let tally = self.at(s.time_s);
            tally
                .threshold
                .add(s.vision.threshold, Some(centre), visible);
            tally.detector.add(s.vision.detector, Some(centre), visible);
            if let Some(e) = s.vision.tracked {
                tally.tracker_error_sum += (e[0] - centre[0]).hypot(e[1] - centre[1]);
                tally.tracker_error_n += 1;
            }
        }
    }

    /// The report of every window.
    pub fn report(&self) -> Vec<WindowReport> {
        self.tallies
            .iter()
            .enumerate()
            .map(|(i, t)| {
                let mut times = t.times_to_dock_s.clone();
                times.sort_by(f64::total_cmp);
                WindowReport {
                    start_s: self.starts[i],
                    end_s: self.starts.get(i + 1).copied().unwrap_or(self.end_s),
                    changes: self.changes[i].clone(),
                    attempts: t.attempts,
                    docked: t.docked,
                    success_rate: (t.attempts > 0)
                        .then(|| f64::from(t.docked) / f64::from(t.attempts)),
                    median_time_to_dock_s: median(&times),
                    threshold: t.threshold,
                    threshold_precision: t.threshold.precision(),
                    threshold_recall: t.threshold.recall(),
                    detector: t.detector,
                    detector_precision: t.detector.precision(),
                    detector_recall: t.detector.recall(),
                    tracker_error: (t.tracker_error_n > 0)
                        .then(|| t.tracker_error_sum / f64::from(t.tracker_error_n)),
                    thrust_saturation: (t.ticks > 0)
                        .then(|| t.saturated_ticks as f64 / t.ticks as f64),
                    uptime_pct: (self.uptime && t.amussel_s > 0.0)
                        .then(|| 100.0 * t.sensing_s / t.amussel_s),
                    hs_m: t.hs_m,
                    sun_elevation_deg: t.sun_elevation_deg,
                    max_wind_m_s: t.wind_m_s,
                    min_apad_charge: t.apad_charge,
                }
            })
            .collect()
    }
}

/// The window holding `t`: the last start at or before it.
fn index(starts: &[f64], t: f64) -> usize {
    starts.partition_point(|&s| s <= t + 1e-9).saturating_sub(1)
}

/// Median of sorted `values`.
pub fn median(values: &[f64]) -> Option<f64> {
    let n = values.len();
    match n {
        0 => None,
        _ if n % 2 == 1 => Some(values[n / 2]),
        _ => Some((values[n / 2 - 1] + values[n / 2]) / 2.0),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn windows_cut_where_entries_start_and_name_them() {
        let w = Windows::new(
            &[
                (0.0, "sea"),
                (60.0, "sun"),
                (60.0, "wind"),
                (500.0, "fault"),
            ],
            300.0,
            false,
        );
        let r = w.report();
        assert_eq!(r.len(), 2, "the fault starts after the run");
        assert_eq!((r[0].start_s, r[0].end_s), (0.0, 60.0));
        assert_eq!((r[1].start_s, r[1].end_s), (60.0, 300.0));
        assert_eq!(r[0].changes, ["sea"]);
        assert_eq!(r[1].changes, ["sun", "wind"]);
        assert_eq!(index(&w.starts, 59.99), 0);
        assert_eq!(index(&w.starts, 60.0), 1);
    }

    #[test]
    fn a_find_counts_only_near_the_cap() {
        let mut s = SourceScore::default();
        s.add(Some([0.0, 0.0]), Some([0.05, 0.05]), true);
        s.add(Some([0.5, 0.0]), Some([0.0, 0.0]), true);
        s.add(None, Some([0.0, 0.0]), true);
        s.add(Some([0.0, 0.0]), Some([0.0, 0.0]), false);
        assert_eq!((s.finds, s.correct, s.visible, s.found), (3, 2, 3, 1));
        assert_eq!(s.precision(), Some(2.0 / 3.0));
        assert_eq!(s.recall(), Some(1.0 / 3.0));
        assert_eq!(median(&[1.0, 2.0, 4.0, 8.0]), Some(3.0));
    }
}
