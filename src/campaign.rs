//! Docking campaigns: randomised closed-loop trials from one base scenario, scored by
//! success (docked, and docked and charging), time to dock and failure reason, split by
//! condition.
//!
//! A campaign is drawn in full first ([`Campaign::draw`]: every trial's scenario, from the
//! campaign seed alone), then its trials run in any order and on any number of workers
//! ([`run_trials`]): a trial's result depends only on its own scenario, so the report is the
//! same for every `--jobs`, shard split and resume. The journal ([`journal`]) keeps every
//! finished trial on disk as it finishes.

pub mod journal;

use std::collections::BTreeMap;
use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Mutex, mpsc};

use lagoon_camera::render::{KinectModel, Renderer};
use lagoon_engine::current::{CurrentField, CurrentSpec};
use lagoon_engine::rng::RngStreams;
use lagoon_engine::waves::{Spectrum, WaveSpec};
use lagoon_vessels::geometry::{AMUSSEL_BODY_RADIUS_M, APAD_LENGTH_M, PRONG_FLARE, dock_angle_rad};
use rand::Rng;
use serde::{Deserialize, Serialize};

use crate::closed_loop::{
    self, Interruptible, LoopError, LoopIo, LoopParams, ObserverError, SampleTruth, load_detector,
};
use crate::scenario::Scenario;
use lagoon_fields::{FieldError, check};
use lagoon_vessels::docking::{Failure, ParameterSet, Phase};

/// How far the camera and vision find a cap on their own (m): the far edge of the region of
/// interest. Trials starting farther away need the aMussel's reported position.
pub const VISION_RANGE_M: f32 = 6.0;

/// Ranges the trials are drawn from.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct CampaignRanges {
    /// Start distance of the aMussel from the aPad (m); `None`: the base scenario's, ±0.5 m.
    pub distance_m: Option<(f32, f32)>,
    /// Range of the sea-state level in [0, 1] each trial draws (scaling the largest Hs,
    /// wind and current below); `None` keeps the base scenario's sea, wind and current.
    pub sea_level: Option<(f32, f32)>,
    /// When set, the aPad is told where the aMussel is (its reported GPS fix, this far off
    /// at most in each axis, m) and transits towards it first.
    pub reported_error_m: Option<f32>,
    /// Sun azimuth relative to the approach (degrees) drawn from this range.
    pub sun_relative_deg: (f32, f32),
    /// Fraction of trials at night (sun 10° below the horizon: the IR camera docks).
    pub night_fraction: f32,
    /// Largest significant wave height (m), wind (m/s) and current (m/s); a drawn sea-state
    /// level scales all three.
    pub max_hs_m: f32,
    pub max_wind_m_s: f32,
    pub max_current_m_s: f32,
}

/// Start distances a campaign may draw (m).
pub const DISTANCE_LIMITS_M: (f32, f32) = (0.5, 30.0);
/// Sun azimuths relative to the approach a campaign may draw (degrees).
pub const SUN_RELATIVE_LIMITS_DEG: (f32, f32) = (-180.0, 180.0);
/// Largest reported-fix error (m).
pub const MAX_REPORTED_ERROR_M: f32 = 10.0;
/// Most trials of one campaign.
pub const MAX_TRIALS: u32 = 100_000;

/// `Err` naming `field` unless `lo ≤ a ≤ b ≤ hi`, all finite.
pub fn check_range(
    field: &str,
    (a, b): (f32, f32),
    (lo, hi): (f32, f32),
) -> Result<(), FieldError> {
    check(
        a.is_finite() && b.is_finite() && lo <= a && a <= b && b <= hi,
        field,
        || format!("{lo} ≤ min ≤ max ≤ {hi}, got {a} {b}"),
    )
}

impl CampaignRanges {
    /// Checks every range; the field path and what was expected.
    pub fn validate(&self) -> Result<(), FieldError> {
        if let Some(d) = self.distance_m {
            check_range("distance_m", d, DISTANCE_LIMITS_M)?;
        }
        if let Some(level) = self.sea_level {
            check_range("sea_level", level, (0.0, 1.0))?;
        }
        check_range(
            "sun_relative_deg",
            self.sun_relative_deg,
            SUN_RELATIVE_LIMITS_DEG,
        )?;
        if let Some(e) = self.reported_error_m {
            check_range("reported_error_m", (e, e), (0.0, MAX_REPORTED_ERROR_M))?;
        }
        let f = self.night_fraction;
        check_range("night_fraction", (f, f), (0.0, 1.0))?;
        for (field, v, hi) in [
            ("max_hs_m", self.max_hs_m, 5.0),
            ("max_wind_m_s", self.max_wind_m_s, 50.0),
            ("max_current_m_s", self.max_current_m_s, 5.0),
        ] {
            check_range(field, (v, v), (0.0, hi))?;
        }
        Ok(())
    }
}

impl Default for CampaignRanges {
    fn default() -> Self {
        Self {
            distance_m: None,
            sea_level: None,
            reported_error_m: None,
            sun_relative_deg: (-180.0, 180.0),
            night_fraction: 0.0,
            max_hs_m: 0.3,
            max_wind_m_s: 8.0,
            max_current_m_s: 0.3,
        }
    }
}

/// How a trial ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TrialResult {
    Docked,
    /// Ended searching.
    LostTarget,
    Timeout,
    MissedGrasp,
    /// Failed after the aMussel touched the hull outside the chosen dock.
    Collision,
}

/// One trial's conditions and outcome.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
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
    /// Captured and locked.
    pub success: bool,
    /// Captured and charging over at least 90 % of the settling time after it.
    pub docked_and_charging: bool,
    pub charging_fraction: Option<f64>,
    pub time_to_dock_s: Option<f64>,
    /// Simulated time of the trial, settling included (s).
    pub simulated_s: f64,
    pub result: TrialResult,
}

/// Aggregate figures of a set of trials; rates and times are `None` without trials.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Tally {
    pub trials: usize,
    pub success_rate: Option<f64>,
    pub docked_and_charging_rate: Option<f64>,
    pub median_time_s: Option<f64>,
    /// 10th and 90th percentiles of the time to dock (nearest rank, s).
    pub time_p10_s: Option<f64>,
    pub time_p90_s: Option<f64>,
    pub failures: BTreeMap<TrialResult, usize>,
}

impl Tally {
    pub fn of<'a>(trials: impl Iterator<Item = &'a Trial>) -> Self {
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
        let rate = |keep: fn(&Trial) -> bool| {
            (!trials.is_empty())
                .then(|| trials.iter().filter(|t| keep(t)).count() as f64 / trials.len() as f64)
        };
        Self {
            trials: trials.len(),
            success_rate: rate(|t| t.success),
            docked_and_charging_rate: rate(|t| t.docked_and_charging),
            median_time_s,
            time_p10_s: rank(0.1),
            time_p90_s: rank(0.9),
            failures,
        }
    }
}

/// The campaign's report: every trial in index order, the overall tally and tallies by
/// condition.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct CampaignReport {
    pub trials: Vec<Trial>,
    pub overall: Tally,
    pub by_condition: BTreeMap<String, Tally>,
}

impl CampaignReport {
    /// The report of `trials` (any order).
    pub fn of(mut trials: Vec<Trial>) -> Self {
        trials.sort_by_key(|t| t.index);
        let by_condition = CONDITIONS
            .iter()
            .map(|(name, keep)| {
                (
                    name.to_string(),
                    Tally::of(trials.iter().filter(|t| keep(t))),
                )
            })
            .collect();
        Self {
            overall: Tally::of(trials.iter()),
            by_condition,
            trials,
        }
    }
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
    ("into_sun", |t| {
        sun_relation(t.sun_relative_deg) == "into_sun"
    }),
    ("sun_abeam", |t| {
        sun_relation(t.sun_relative_deg) == "sun_abeam"
    }),
    ("sun_behind", |t| {
        sun_relation(t.sun_relative_deg) == "sun_behind"
    }),
    ("night", |t| t.sun_elevation_deg < 0.0),
];

/// Where the sun is relative to an approach, from its azimuth relative to the approach
/// (degrees, 0 = into the sun): `into_sun` within 45°, `sun_behind` beyond 135°, else
/// `sun_abeam`.
pub fn sun_relation(relative_deg: f32) -> &'static str {
    match relative_deg.abs() {
        a if a < 45.0 => "into_sun",
        a if a < 135.0 => "sun_abeam",
        _ => "sun_behind",
    }
}

/// A campaign: the base scenario (its first aPad docks with its first aMussel), the
/// settings every trial shares and the ranges trials are drawn from.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Campaign {
    pub base: Scenario,
    /// Table 2.2's parameter set of every trial.
    pub set: ParameterSet,
    /// Whether the SSD detector runs beside the thresholder.
    pub detector: bool,
    /// With a reported fix, approach from the side that keeps a low sun behind the camera.
    pub sun_side: bool,
    pub ranges: CampaignRanges,
    pub trials: u32,
    pub seed: u64,
}

/// One drawn trial: its conditions and the scenario it runs, which `lagoon dock
/// --scenario` replays exactly.
#[derive(Clone, Debug, PartialEq)]
pub struct TrialSetup {
    pub index: u32,
    pub scenario: Scenario,
    pub distance_m: f32,
    pub bearing_deg: f32,
    pub sun_relative_deg: f32,
    pub hs_m: f32,
    pub wind_m_s: f32,
    pub current_m_s: f32,
}

impl Campaign {
    /// The start distances trials draw from (m).
    pub fn distance_range_m(&self) -> Result<(f32, f32), CampaignError> {
        if let Some(range) = self.ranges.distance_m {
            return Ok(range);
        }
        let apad = self
            .base
            .apads
            .first()
            .ok_or(CampaignError::Shape("an aPad"))?;
        let mussel = self
            .base
            .amussels
            .first()
            .ok_or(CampaignError::Shape("an aMussel"))?;
        let ((ax, ay), (mx, my)) = (apad.position_m, mussel.position_m);
        let d = (mx - ax).hypot(my - ay);
        Ok(((d - 0.5).max(1.0), (d + 0.5).max(1.0)))
    }

    /// Checks that every trial can be run: a valid base with an aPad and an aMussel,
    /// settings and ranges within their limits (a campaign read back from a manifest is
    /// checked as one built from the command line), and start distances within the
    /// vision's reach unless the aPad is told where to look.
    pub fn validate(&self) -> Result<(), CampaignError> {
        let invalid = |e: FieldError| CampaignError::Invalid(e);
        self.base
            .validate()
            .map_err(|e| invalid(e.within("base")))?;
        self.ranges
            .validate()
            .map_err(|e| invalid(e.within("ranges")))?;
        check((1..=MAX_TRIALS).contains(&self.trials), "trials", || {
            format!("1 to {MAX_TRIALS} trials, got {}", self.trials)
        })
        .map_err(invalid)?;
        let (_, far) = self.distance_range_m()?;
        if far > VISION_RANGE_M && self.ranges.reported_error_m.is_none() {
            return Err(CampaignError::OutOfReach { far_m: far });
        }
        Ok(())
    }

    /// Every trial of the campaign, drawn from its seed in index order.
    pub fn draw(&self) -> Result<Vec<TrialSetup>, CampaignError> {
        self.validate()?;
        let ranges = &self.ranges;
        let distance = self.distance_range_m()?;
        let mut rng = RngStreams::new(self.seed).stream("campaign");
        let mut setups = Vec::with_capacity(self.trials as usize);
        for index in 0..self.trials {
            let distance_m = rng.random_range(distance.0..=distance.1);
            let bearing_deg: f32 = rng.random_range(-180.0..180.0);
            let sun_relative_deg: f32 =
                rng.random_range(ranges.sun_relative_deg.0..=ranges.sun_relative_deg.1);
            let level = ranges.sea_level.map(|(lo, hi)| rng.random_range(lo..=hi));
            let night = rng.random::<f32>() < ranges.night_fraction;
            let trial_seed = rng.random::<u64>();
            let mut scenario = self.base.clone();
            scenario.seed = trial_seed;
            scenario.docking_parameters = self.set;
            scenario.docking.detector = self.detector;
            scenario.docking.sun_side = self.sun_side;
            let apad = scenario.apads[0].clone();
            scenario.amussels.truncate(1);
            let bearing_world = (apad.heading_deg + bearing_deg).to_radians();
            let start = (
                apad.position_m.0 + distance_m * bearing_world.cos(),
                apad.position_m.1 + distance_m * bearing_world.sin(),
            );
            scenario.amussels[0].position_m = start;
            let world = &mut scenario.world;
            world.sun.azimuth_deg = bearing_world.to_degrees() + sun_relative_deg;
            if night {
                world.sun.elevation_deg = -10.0;
            }
            if let Some(level) = level {
                let hs_m = level * ranges.max_hs_m;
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
                let current_m_s = level * ranges.max_current_m_s;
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
                world.wind.speed_m_s = level * ranges.max_wind_m_s;
                world.wind.direction_deg = rng.random_range(0.0..360.0);
            }
            scenario.docking.reported_position_m = ranges.reported_error_m.map(|e| {
                let mut fix = RngStreams::new(trial_seed).stream("campaign.reported");
                (
                    start.0 + fix.random_range(-e..=e),
                    start.1 + fix.random_range(-e..=e),
                )
            });
            let (hs_m, wind_m_s, current_m_s) = (
                world.waves.significant_height_m(),
                world.wind.speed_m_s,
                current_speed_m_s(&world.current),
            );
            setups.push(TrialSetup {
                index,
                scenario,
                distance_m,
                bearing_deg,
                sun_relative_deg,
                hs_m,
                wind_m_s,
                current_m_s,
            });
        }
        Ok(setups)
    }
}

/// The speed of a uniform current (m/s); 0 for other fields (they vary in space).
fn current_speed_m_s(current: &CurrentSpec) -> f32 {
    match current.field {
        CurrentField::Uniform {
            velocity_m_s: (u, v),
        } => u.hypot(v),
        _ => 0.0,
    }
}

/// Runs one trial with `renderer` and `detector` (loaded when the scenario asks for it);
/// stops with [`CampaignError::Interrupted`] once `interrupt` is set.
pub fn run_trial(
    setup: &TrialSetup,
    base_dir: &Path,
    origin: &str,
    renderer: &mut Renderer,
    detector: Option<&mut lagoon_camera::vision::DetectorWorker>,
    interrupt: &AtomicBool,
) -> Result<Trial, CampaignError> {
    let scenario = &setup.scenario;
    let mut sim = scenario.build(base_dir, origin).map_err(Box::new)?;
    let params = LoopParams::for_scenario(scenario).ok_or(CampaignError::Shape("an aPad"))?;
    let io = LoopIo {
        renderer,
        detector: detector.filter(|_| scenario.docking.detector),
        observer: &mut Interruptible {
            inner: &mut (),
            flag: interrupt,
        },
    };
    let outcome = match closed_loop::dock(&mut sim, io, &params, f64::from(scenario.duration_s)) {
        Err(LoopError::Observer(ObserverError::Interrupted)) => {
            return Err(CampaignError::Interrupted);
        }
        other => other?,
    };
    let collided = outcome
        .samples
        .iter()
        .any(|s| hull_contact_outside_dock(&s.truth, params.dock));
    let result = match outcome.final_phase {
        Phase::Docked => TrialResult::Docked,
        _ if collided => TrialResult::Collision,
        Phase::Failed(Failure::MissedGrasp) => TrialResult::MissedGrasp,
        Phase::Failed(Failure::Timeout) => TrialResult::Timeout,
        Phase::Search | Phase::Pan => TrialResult::LostTarget,
        _ => TrialResult::Timeout,
    };
    let world = &scenario.world;
    Ok(Trial {
        index: setup.index,
        seed: scenario.seed,
        distance_m: setup.distance_m,
        bearing_deg: setup.bearing_deg,
        sun_relative_deg: setup.sun_relative_deg,
        hs_m: setup.hs_m,
        sun_elevation_deg: world.sun.elevation_deg,
        wind_m_s: setup.wind_m_s,
        current_m_s: setup.current_m_s,
        success: outcome.success,
        docked_and_charging: outcome.docked_and_charging(),
        charging_fraction: outcome.charging_fraction,
        time_to_dock_s: outcome.time_to_dock_s,
        simulated_s: outcome.samples.last().map_or(0.0, |s| s.time_s),
        result,
    })
}

/// Runs `setups` on `jobs` workers, each with its own renderer and (when `detector`)
/// detector; `done` is called on this thread with every finished trial and its setup, in
/// the order they finish. Once `interrupt` is set no trial starts, the ones running stop,
/// and the call ends with [`CampaignError::Interrupted`] after every finished one was
/// handed to `done`.
pub fn run_trials(
    setups: &[TrialSetup],
    jobs: usize,
    (base_dir, origin): (&Path, &str),
    detector: bool,
    interrupt: &AtomicBool,
    mut done: impl FnMut(Trial, &TrialSetup) -> Result<(), CampaignError>,
) -> Result<(), CampaignError> {
    let queue = Mutex::new(setups.iter());
    let (tx, rx) = mpsc::channel();
    std::thread::scope(|scope| {
        for _ in 0..jobs.clamp(1, setups.len().max(1)) {
            let (tx, queue) = (tx.clone(), &queue);
            scope.spawn(move || {
                let worker = || -> Result<(), CampaignError> {
                    let mut renderer = Renderer::new(KinectModel::default())
                        .map_err(|e| CampaignError::Loop(e.into()))?;
                    let mut detector = detector
                        .then(load_detector)
                        .transpose()
                        .map_err(|e| CampaignError::Loop(e.into()))?;
                    loop {
                        if interrupt.load(Ordering::Relaxed) {
                            return Err(CampaignError::Interrupted);
                        }
                        let Some(setup) = queue.lock().map_or(None, |mut q| q.next()) else {
                            return Ok(());
                        };
                        let trial = run_trial(
                            setup,
                            base_dir,
                            origin,
                            &mut renderer,
                            detector.as_mut(),
                            interrupt,
                        )?;
                        if tx.send(Ok((trial, setup))).is_err() {
                            return Ok(());
                        }
                    }
                };
                if let Err(e) = worker() {
                    let _ = tx.send(Err(e));
                }
            });
        }
        drop(tx);
        let mut first_error = None;
        for message in rx {
            match message {
                Ok((trial, setup)) if first_error.is_none() => {
                    if let Err(e) = done(trial, setup) {
                        interrupt.store(true, Ordering::Relaxed);
                        first_error = Some(e);
                    }
                }
                Ok(_) => {}
                Err(e) => {
                    // Stop the other workers; an interruption is reported only if nothing
                    // worse happened.
                    interrupt.store(true, Ordering::Relaxed);
                    if first_error
                        .as_ref()
                        .is_none_or(|f| matches!(f, CampaignError::Interrupted))
                    {
                        first_error = Some(e);
                    }
                }
            }
        }
        first_error.map_or(Ok(()), Err)
    })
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
    #[error("campaign `{}`: expected {}", .0.path, .0.expected)]
    Invalid(FieldError),
    #[error(
        "trials start up to {far_m:.1} m away, beyond the ≈ {VISION_RANGE_M} m the camera \
         reaches on its own: give the aPad a reported fix (--reported-error-m) or shorter \
         distances (--distance-m)"
    )]
    OutOfReach { far_m: f32 },
    #[error(transparent)]
    Scenario(#[from] Box<crate::scenario::ScenarioError>),
    #[error(transparent)]
    Loop(#[from] LoopError),
    #[error("interrupted")]
    Interrupted,
    #[error(transparent)]
    Journal(#[from] journal::JournalError),
    #[error("{0}")]
    Output(String),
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

    fn trial(index: u32, time_to_dock_s: Option<f64>) -> Trial {
        Trial {
            index,
            seed: 0,
            distance_m: 3.0,
            bearing_deg: 0.0,
            sun_relative_deg: 90.0,
            hs_m: 0.0,
            sun_elevation_deg: 40.0,
            wind_m_s: 0.0,
            current_m_s: 0.0,
            success: time_to_dock_s.is_some(),
            docked_and_charging: time_to_dock_s.is_some_and(|t| t < 25.0),
            charging_fraction: None,
            time_to_dock_s,
            simulated_s: 0.0,
            result: if time_to_dock_s.is_some() {
                TrialResult::Docked
            } else {
                TrialResult::Timeout
            },
        }
    }

    /// Median, nearest-rank percentiles and rates against hand-computed values.
    #[test]
    fn tally_takes_median_percentiles_and_rates_by_hand() {
        let times = [30.0, 10.0, 20.0, 40.0, 50.0, 60.0, 70.0, 80.0, 90.0, 100.0];
        let mut trials: Vec<Trial> = times
            .iter()
            .enumerate()
            .map(|(i, t)| trial(i as u32, Some(*t)))
            .collect();
        trials.push(trial(10, None));
        trials.push(trial(11, None));
        let tally = Tally::of(trials.iter());
        assert_eq!(tally.trials, 12);
        assert_eq!(tally.success_rate, Some(10.0 / 12.0));
        // Docked and charging: the two docked under 25 s (10 and 20 s).
        assert_eq!(tally.docked_and_charging_rate, Some(2.0 / 12.0));
        // Ten times: the median is the mean of the 5th and 6th (50, 60).
        assert_eq!(tally.median_time_s, Some(55.0));
        // Nearest rank: ⌈0.1·10⌉ = 1st (10 s) and ⌈0.9·10⌉ = 9th (90 s).
        assert_eq!(tally.time_p10_s, Some(10.0));
        assert_eq!(tally.time_p90_s, Some(90.0));
        assert_eq!(tally.failures.get(&TrialResult::Timeout), Some(&2));
        let odd = Tally::of(trials[..3].iter());
        assert_eq!(odd.median_time_s, Some(20.0));
        let empty = Tally::of(std::iter::empty());
        assert_eq!((empty.trials, empty.success_rate), (0, None));
        assert_eq!(empty.median_time_s, None);
    }

    #[test]
    fn the_report_is_the_same_in_any_order() {
        let trials: Vec<Trial> = (0..5).map(|i| trial(i, Some(f64::from(i) * 7.0))).collect();
        let mut shuffled = trials.clone();
        shuffled.reverse();
        shuffled.swap(1, 3);
        assert_eq!(CampaignReport::of(trials), CampaignReport::of(shuffled));
    }
}
