//! Docking campaigns: randomised closed-loop trials from one base scenario, scored by
//! success, time to dock and failure reason, split by condition.

use std::collections::BTreeMap;

use lagoon_camera::render::Renderer;
use lagoon_camera::vision::Detector;
use lagoon_engine::current::{CurrentField, CurrentSpec};
use lagoon_engine::rng::RngStreams;
use lagoon_engine::waves::{Spectrum, WaveSpec};
use lagoon_vessels::geometry::{AMUSSEL_BODY_RADIUS_M, APAD_LENGTH_M, PRONG_FLARE, dock_angle_rad};
use rand::Rng;
use serde::Serialize;

use crate::closed_loop::{self, LoopError, LoopIo, LoopParams, SampleTruth};
use crate::docking::{Failure, Phase};
use crate::scenario::Scenario;
use crate::simulation::Simulation;

/// Ranges the trials are drawn from.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CampaignRanges {
    /// Start distance of the aMussel from the aPad (m).
    pub distance_m: (f32, f32),
    /// Range of the sea-state level in [0, 1] each trial draws.
    pub sea_level: (f32, f32),
    /// When set, the aPad is told where the aMussel is (its reported GPS fix, this far off
    /// at most in each axis, m) and transits towards it first.
    pub reported_error_m: Option<f32>,
    /// Sun azimuth relative to the approach (degrees) drawn from this range.
    pub sun_relative_deg: (f32, f32),
    /// Fraction of trials at night (sun 10° below the horizon: the IR camera docks).
    pub night_fraction: f32,
    /// Largest significant wave height (m), wind (m/s) and current (m/s); each trial scales
    /// all three by its sea-state level.
    pub max_hs_m: f32,
    pub max_wind_m_s: f32,
    pub max_current_m_s: f32,
}

impl Default for CampaignRanges {
    fn default() -> Self {
        Self {
            distance_m: (2.0, 8.0),
            sea_level: (0.0, 1.0),
            reported_error_m: None,
            sun_relative_deg: (-180.0, 180.0),
            night_fraction: 0.0,
            max_hs_m: 0.3,
            max_wind_m_s: 8.0,
            max_current_m_s: 0.3,
        }
    }
}

/// One trial's conditions and outcome.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Trial {
    pub index: u32,
    pub seed: u64,
    pub distance_m: f32,
    /// Bearing of the aMussel from the aPad's bow (degrees, counter-clockwise).
    pub bearing_deg: f32,
    /// Sun azimuth relative to the direction from the aPad to the aMussel (degrees; 0 =
    /// approaching straight into the sun).
    pub sun_relative_deg: f32,
    pub hs_m: f32,
    /// Sun elevation (degrees; below 0 at night).
    pub sun_elevation_deg: f32,
    pub wind_m_s: f32,
    pub current_m_s: f32,
    pub success: bool,
    pub time_to_dock_s: Option<f64>,
    /// `docked`, `lost_target` (ended searching), `timeout`, `missed_grasp`, or
    /// `collision` (failed after the aMussel touched the hull outside the chosen dock).
    pub result: &'static str,
}

/// Aggregate figures of a set of trials.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Tally {
    pub trials: usize,
    pub success_rate: f64,
    pub median_time_s: Option<f64>,
    /// 10th and 90th percentiles of the time to dock (nearest rank, s).
    pub time_p10_s: Option<f64>,
    pub time_p90_s: Option<f64>,
    pub failures: BTreeMap<&'static str, usize>,
}

impl Tally {
    fn of<'a>(trials: impl Iterator<Item = &'a Trial>) -> Self {
        let trials: Vec<&Trial> = trials.collect();
        let mut times: Vec<f64> = trials.iter().filter_map(|t| t.time_to_dock_s).collect();
        times.sort_by(f64::total_cmp);
        let median_time_s = match times.len() {
            0 => None,
            n if n % 2 == 1 => Some(times[n / 2]),
            n => Some((times[n / 2 - 1] + times[n / 2]) / 2.0),
        };
        let rank = |q: f64| {
            (!times.is_empty())
                .then(|| times[((q * times.len() as f64).ceil() as usize).max(1) - 1])
        };
        let mut failures = BTreeMap::new();
        for t in trials.iter().filter(|t| !t.success) {
            *failures.entry(t.result).or_insert(0) += 1;
        }
        let successes = trials.iter().filter(|t| t.success).count();
        Self {
            trials: trials.len(),
            success_rate: if trials.is_empty() {
                0.0
            } else {
                successes as f64 / trials.len() as f64
            },
            median_time_s,
            time_p10_s: rank(0.1),
            time_p90_s: rank(0.9),
            failures,
        }
    }
}

/// The campaign's report: every trial, the overall tally and tallies by condition.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct CampaignReport {
    pub trials: Vec<Trial>,
    pub overall: Tally,
    pub by_condition: BTreeMap<String, Tally>,
}

/// A campaign: the base scenario (its first aPad docks with its first aMussel), where its
/// relative files live, the loop settings and the ranges trials are drawn from.
pub struct Campaign<'a> {
    pub base: &'a Scenario,
    pub base_dir: &'a std::path::Path,
    pub origin: &'a str,
    pub params: LoopParams,
    pub ranges: CampaignRanges,
}

/// A named condition trials are split by.
type Condition = (&'static str, fn(&Trial) -> bool);

/// The conditions of [`CampaignReport::by_condition`].
const CONDITIONS: [Condition; 9] = [
    ("distance_2_4m", |t| t.distance_m < 4.0),
    ("distance_4_6m", |t| {
        4.0 <= t.distance_m && t.distance_m < 6.0
    }),
    ("distance_6_8m", |t| t.distance_m >= 6.0),
    ("calm", |t| t.hs_m < 0.1),
    ("rough", |t| t.hs_m >= 0.1),
    ("into_sun", |t| t.sun_relative_deg.abs() < 45.0),
    ("sun_abeam", |t| {
        45.0 <= t.sun_relative_deg.abs() && t.sun_relative_deg.abs() < 135.0
    }),
    ("sun_behind", |t| t.sun_relative_deg.abs() >= 135.0),
    ("night", |t| t.sun_elevation_deg < 0.0),
];

impl Campaign<'_> {
    /// Runs `n` trials with draws from `seed`; `progress` is called after each with the
    /// trial and the scenario it ran (which `lagoon dock` replays exactly).
    pub fn run(
        &self,
        n: u32,
        seed: u64,
        renderer: &mut Renderer,
        mut detector: Option<&mut Detector>,
        mut progress: impl FnMut(&Trial, &Scenario),
    ) -> Result<CampaignReport, CampaignError> {
        let (base, base_dir, origin, params, ranges) = (
            self.base,
            self.base_dir,
            self.origin,
            &self.params,
            &self.ranges,
        );
        let mut rng = RngStreams::new(seed).stream("campaign");
        let mut trials = Vec::with_capacity(n as usize);
        for index in 0..n {
            let distance_m = rng.random_range(ranges.distance_m.0..=ranges.distance_m.1);
            let bearing_deg: f32 = rng.random_range(-180.0..180.0);
            let sun_relative_deg: f32 =
                rng.random_range(ranges.sun_relative_deg.0..=ranges.sun_relative_deg.1);
            let level: f32 = rng.random_range(ranges.sea_level.0..=ranges.sea_level.1);
            let night = rng.random::<f32>() < ranges.night_fraction;
            let trial_seed = rng.random::<u64>();
            let mut scenario = base.clone();
            scenario.seed = trial_seed;
            let apad = scenario
                .apads
                .first()
                .ok_or(CampaignError::Shape("an aPad"))?
                .clone();
            let mussel = scenario
                .amussels
                .first_mut()
                .ok_or(CampaignError::Shape("an aMussel"))?;
            let bearing_world = (apad.heading_deg + bearing_deg).to_radians();
            mussel.position_m = (
                apad.position_m.0 + distance_m * bearing_world.cos(),
                apad.position_m.1 + distance_m * bearing_world.sin(),
            );
            scenario.amussels.truncate(1);
            let (hs_m, wind_m_s, current_m_s) = (
                level * ranges.max_hs_m,
                level * ranges.max_wind_m_s,
                level * ranges.max_current_m_s,
            );
            let world = &mut scenario.world;
            world.sun.azimuth_deg = bearing_world.to_degrees() + sun_relative_deg;
            if night {
                world.sun.elevation_deg = -10.0;
            }
            let sun_elevation_deg = world.sun.elevation_deg;
            world.waves = if hs_m < 0.02 {
                WaveSpec::Calm
            } else {
                WaveSpec::Irregular {
                    hs_m,
                    tp_s: 1.5 + 4.0 * hs_m,
                    direction_deg: rng.random_range(0.0..360.0),
                    spreading_s: 8.0,
                    components: 32,
                    spectrum: Spectrum::Jonswap { gamma: 3.3 },
                }
            };
            let current_dir: f32 = rng.random_range(0.0..std::f32::consts::TAU);
            world.current = CurrentSpec {
                field: CurrentField::Uniform {
                    velocity_m_s: (
                        current_m_s * current_dir.cos(),
                        current_m_s * current_dir.sin(),
                    ),
                },
                tide: None,
            };
            world.wind.speed_m_s = wind_m_s;
            world.wind.direction_deg = rng.random_range(0.0..360.0);
            let mut sim: Simulation = scenario.build(base_dir, origin).map_err(Box::new)?;
            let reported_m = ranges.reported_error_m.map(|e| {
                let mut fix = RngStreams::new(trial_seed).stream("campaign.reported");
                let start = scenario.amussels[0].position_m;
                [
                    start.0 + fix.random_range(-e..=e),
                    start.1 + fix.random_range(-e..=e),
                ]
            });
            let trial_params = LoopParams {
                noise_seed: trial_seed,
                reported_m,
                environment: scenario.camera_environment(),
                detector_latency_s: scenario.camera.detector_latency_s,
                ..*params
            };
            let io = LoopIo {
                renderer,
                detector: detector.as_deref_mut(),
                observer: &mut (),
            };
            let outcome =
                closed_loop::dock(&mut sim, io, &trial_params, f64::from(scenario.duration_s))?;
            let collided = outcome
                .samples
                .iter()
                .any(|s| hull_contact_outside_dock(&s.truth, params.dock));
            let result = match outcome.final_phase {
                Phase::Docked => "docked",
                _ if collided => "collision",
                Phase::Failed(Failure::MissedGrasp) => "missed_grasp",
                Phase::Failed(Failure::Timeout) => "timeout",
                Phase::Search | Phase::Pan => "lost_target",
                _ => "timeout",
            };
            let trial = Trial {
                index,
                seed: trial_seed,
                distance_m,
                bearing_deg,
                sun_relative_deg,
                hs_m,
                sun_elevation_deg,
                wind_m_s,
                current_m_s,
                success: outcome.success,
                time_to_dock_s: outcome.time_to_dock_s,
                result,
            };
            progress(&trial, &scenario);
            trials.push(trial);
        }
        let by_condition = CONDITIONS
            .iter()
            .map(|(name, keep)| {
                (
                    name.to_string(),
                    Tally::of(trials.iter().filter(|t| keep(t))),
                )
            })
            .collect();
        Ok(CampaignReport {
            overall: Tally::of(trials.iter()),
            by_condition,
            trials,
        })
    }
}

/// Ground truth, for the tally only: the aMussel (body radius included) touches the hull's
/// footprint anywhere but in front of the chosen dock's funnel.
fn hull_contact_outside_dock(s: &SampleTruth, dock: usize) -> bool {
    let half = APAD_LENGTH_M / 2.0 + AMUSSEL_BODY_RADIUS_M;
    let (dx, dy) = (
        s.nearest_amussel_m[0] - s.apad_m[0],
        s.nearest_amussel_m[1] - s.apad_m[1],
    );
    let (sin, cos) = (s.heading_rad + dock_angle_rad(dock)).sin_cos();
    // Along and across the dock's axis.
    let (along, across) = (cos * dx + sin * dy, -sin * dx + cos * dy);
    let touching = along.abs() < half && across.abs() < half;
    let in_funnel = along > 0.0 && across.abs() < PRONG_FLARE[1][1];
    touching && !in_funnel
}

/// Why a campaign could not run.
#[derive(Debug, thiserror::Error)]
pub enum CampaignError {
    #[error("a docking campaign needs {0} in its scenario")]
    Shape(&'static str),
    #[error(transparent)]
    Scenario(#[from] Box<crate::scenario::ScenarioError>),
    #[error(transparent)]
    Loop(#[from] LoopError),
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hull_contact_counts_outside_the_chosen_dock_only() {
        let at = |x: f32, y: f32| SampleTruth {
            apad_m: [0.0, 0.0],
            heading_rad: 0.0,
            nearest_amussel_m: [x, y],
            ..crate::dock_log::tests::sample(0.0).truth
        };
        assert!(
            !hull_contact_outside_dock(&at(0.41, 0.0), 0),
            "in dock 0's funnel"
        );
        assert!(
            hull_contact_outside_dock(&at(0.0, 0.41), 0),
            "against the port side"
        );
        assert!(
            !hull_contact_outside_dock(&at(0.0, 0.41), 1),
            "port is dock 1's funnel"
        );
        assert!(
            !hull_contact_outside_dock(&at(1.5, 0.0), 0),
            "clear of the hull"
        );
    }
}
