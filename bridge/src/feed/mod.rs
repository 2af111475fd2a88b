//! The original system's simulated-aMussel feed (thesis §2.4.1, ≈ line 1099 of the thesis
//! text, and the 2018 trials of §3.6, ≈ line 2847): simulated aMussels that real aPads (or
//! anything else speaking the packets) can plan around and "charge".
//!
//! The aMussels are drawn as the planner's missions draw them ([`start_state`] of the scenario
//! and seed: uniform homes in the area, uniform batteries); while free they drift by the
//! scenario's per-second U(−a, a) random walk per axis and discharge by eq. 2.4; while an
//! aPad reports one docked they sit at that aPad's reported position and charge by eq. 2.5;
//! simulated minutes are real seconds · θ / 60. Every period each aMussel sends one
//! [`AmusselPacket`]; aPads send [`ApadStatus`] packets naming what they hold (see
//! [`packets`] for the schema). [`net::serve`] runs it over UDP.

pub mod net;
pub mod packets;

use lagoon_planner::battery::{charged, discharged, simulated_minutes};
use lagoon_planner::geometry::{Point, Vec2};
use lagoon_planner::mission::start_state;
use lagoon_planner::partition::stream;
use lagoon_planner::scenario::PlannerScenario;
use rand::Rng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};

pub use packets::{AmusselPacket, ApadStatus, Packet, Position, Sensors};

/// Stream of the feed's drift walk (distinct from the planner's streams).
const DRIFT_STREAM: u64 = 9_000;
/// Stream of the dummy sensor noise.
const SENSOR_STREAM: u64 = 9_001;
/// Clock time of day at simulated time 0 (h). *Assumed*: the thesis gives none.
const START_HOUR: f64 = 8.0;

/// What the feed needs beyond the mission scenario.
#[derive(Clone, Debug, PartialEq)]
pub struct FeedParams {
    /// Id of the first aMussel; the rest follow. Keep ids clear of any real agent's.
    pub first_id: u32,
    /// Water depth where the aMussels rest (m): their depth while not surfaced.
    pub depth_m: f64,
}

impl Default for FeedParams {
    fn default() -> Self {
        Self {
            first_id: 1,
            depth_m: 2.5,
        }
    }
}

/// One simulated aMussel.
#[derive(Clone, Debug, PartialEq)]
struct Mussel {
    id: u32,
    /// Position (m, world ENU).
    position: Point,
    /// Battery state of charge, 0..1.
    battery: f64,
    /// The aPad that holds it, if any.
    docked_at: Option<u32>,
    /// On the surface (told to surface, or held in a dock).
    surfaced: bool,
}

/// The feed's simulated aMussels and clock.
pub struct Feed {
    mussels: Vec<Mussel>,
    /// Simulated time (s, real seconds of the scenario, before θ).
    time_s: f64,
    /// Whole seconds of drift already walked.
    drift_steps: u64,
    time_scale: f64,
    drift_m_s: f64,
    pool_threshold: f64,
    depth_m: f64,
    drift_rng: ChaCha8Rng,
    sensor_rng: ChaCha8Rng,
    sequence: u64,
}

impl Feed {
    /// The aMussels of `scenario` on `seed`, numbered from `params.first_id`.
    pub fn new(scenario: &PlannerScenario, seed: u64, params: &FeedParams) -> Self {
        let start = start_state(scenario, seed);
        let mussels = start
            .homes
            .iter()
            .zip(&start.batteries)
            .zip(params.first_id..)
            .map(|((&position, &battery), id)| Mussel {
                id,
                position,
                battery,
                docked_at: None,
                surfaced: false,
            })
            .collect();
        Self {
            mussels,
            time_s: 0.0,
            drift_steps: 0,
            time_scale: scenario.mission.time_scale,
            drift_m_s: scenario.world.drift_m_s,
            pool_threshold: scenario.mission.pool_threshold,
            depth_m: params.depth_m,
            drift_rng: stream(seed, DRIFT_STREAM),
            sensor_rng: stream(seed, SENSOR_STREAM),
            sequence: 0,
        }
    }

    /// Simulated time (s).
    pub fn time_s(&self) -> f64 {
        self.time_s
    }

    /// The aMussels' ids.
    pub fn ids(&self) -> impl Iterator<Item = u32> + '_ {
        self.mussels.iter().map(|m| m.id)
    }

    /// Battery of aMussel `id`, if it is one of the feed's.
    pub fn battery(&self, id: u32) -> Option<f64> {
        self.mussels.iter().find(|m| m.id == id).map(|m| m.battery)
    }

    /// Advances the clock by `dt_s` (s): batteries by eqs. 2.4/2.5, and one U(−a, a) drift
    /// step per axis for every whole second crossed by each free aMussel.
    pub fn advance(&mut self, dt_s: f64) {
        let dt_min = simulated_minutes(dt_s.max(0.0), self.time_scale);
        for m in &mut self.mussels {
            m.battery = if m.docked_at.is_some() {
                charged(m.battery, dt_min)
            } else {
                discharged(m.battery, dt_min)
            };
        }
        self.time_s += dt_s.max(0.0);
        let steps = self.time_s.floor() as u64;
        let a = self.drift_m_s;
        while self.drift_steps < steps {
            self.drift_steps += 1;
            if a <= 0.0 {
                continue;
            }
            for m in self.mussels.iter_mut().filter(|m| m.docked_at.is_none()) {
                let dx = self.drift_rng.random_range(-a..=a);
                let dy = self.drift_rng.random_range(-a..=a);
                m.position = m.position.offset(Vec2::new(dx, dy));
            }
        }
    }

    /// Applies an aPad's status: the aMussels it names in `docked` are held at its position
    /// (and charge); any it held before and no longer names are released there and sink;
    /// those in `surface` come up. Ids that are not the feed's are ignored. Returns the
    /// changes, for the operator's log.
    pub fn apply(&mut self, status: &ApadStatus) -> Vec<Change> {
        let mut changes = Vec::new();
        for m in &mut self.mussels {
            let named = status.docked.contains(&m.id);
            match (m.docked_at, named) {
                (None, true) => {
                    m.docked_at = Some(status.apad_id);
                    m.surfaced = true;
                    changes.push(Change::Docked {
                        amussel: m.id,
                        apad: status.apad_id,
                    });
                }
                (Some(apad), false) if apad == status.apad_id => {
                    m.docked_at = None;
                    m.surfaced = false;
                    changes.push(Change::Released {
                        amussel: m.id,
                        apad,
                    });
                }
                _ => {}
            }
            let held_or_let_go = m.docked_at == Some(status.apad_id)
                || matches!(changes.last(), Some(Change::Released { amussel, .. }) if *amussel == m.id);
            if held_or_let_go {
                if let Some(p) = &status.position {
                    m.position = Point::new(p.x_m, p.y_m);
                }
            } else if status.surface.contains(&m.id) && !m.surfaced {
                m.surfaced = true;
                changes.push(Change::Surfaced { amussel: m.id });
            }
        }
        changes
    }

    /// One packet per aMussel at the current time, sequence numbers counting up.
    pub fn packets(&mut self) -> Vec<AmusselPacket> {
        let day = (START_HOUR / 24.0 + self.time_s * self.time_scale / 86_400.0).fract();
        let mut out = Vec::with_capacity(self.mussels.len());
        for m in &self.mussels {
            let depth_m = if m.surfaced { 0.0 } else { self.depth_m };
            let sensors = Sensors::dummy(day, depth_m, &mut self.sensor_rng);
            out.push(AmusselPacket {
                agent_id: m.id,
                sequence: self.sequence,
                time_s: self.time_s,
                position: Position {
                    x_m: m.position.x,
                    y_m: m.position.y,
                    depth_m,
                },
                battery: m.battery,
                charging_request: m.battery < self.pool_threshold,
                charging: m.docked_at.is_some(),
                docked_at: m.docked_at,
                surfaced: m.surfaced,
                sensors,
            });
        }
        self.sequence += 1;
        out
    }
}

/// A change the feed made on an aPad's word.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Change {
    Docked { amussel: u32, apad: u32 },
    Released { amussel: u32, apad: u32 },
    Surfaced { amussel: u32 },
}

impl std::fmt::Display for Change {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Change::Docked { amussel, apad } => {
                write!(f, "aMussel {amussel} docked at aPad {apad}")
            }
            Change::Released { amussel, apad } => {
                write!(f, "aMussel {amussel} released by aPad {apad}")
            }
            Change::Surfaced { amussel } => write!(f, "aMussel {amussel} surfaced"),
        }
    }
}

impl Sensors {
    /// Dummy readings (the thesis' simulated aMussels send "simulated or dummy sensor data"):
    /// a diurnal cycle at day fraction `day` (0 = midnight), light fading with `depth_m`,
    /// small Gaussian noise. Not a model of any real water body.
    fn dummy(day: f64, depth_m: f64, rng: &mut ChaCha8Rng) -> Self {
        let noise = |rng: &mut ChaCha8Rng, sd: f64| {
            Normal::new(0.0, sd).map_or(0.0, |n: Normal<f64>| n.sample(rng))
        };
        let phase = std::f64::consts::TAU * (day - 0.375);
        let sun = (std::f64::consts::TAU * (day - 0.25)).sin().max(0.0);
        Self {
            temperature_c: 17.0 + 1.5 * phase.sin() + noise(rng, 0.05),
            pressure_dbar: depth_m + noise(rng, 0.01).abs(),
            turbidity_ntu: 1.5 + noise(rng, 0.1).abs(),
            ambient_light_lux: 20_000.0 * sun * (-0.3 * depth_m).exp(),
            dissolved_oxygen_mg_l: 7.5 + 0.8 * phase.sin() + noise(rng, 0.05),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use lagoon_planner::battery::DISCHARGE_PER_MIN;

    fn scenario() -> PlannerScenario {
        let mut s = PlannerScenario::default();
        s.world.amussels = 3;
        s.mission.time_scale = 30.0;
        s.world.drift_m_s = 0.005;
        s
    }

    fn status(apad: u32, docked: &[u32]) -> ApadStatus {
        ApadStatus {
            apad_id: apad,
            time_s: None,
            position: Some(packets::PlanePosition { x_m: 1.0, y_m: 2.0 }),
            docked: docked.to_vec(),
            surface: Vec::new(),
        }
    }

    #[test]
    fn the_feed_starts_where_the_planner_s_missions_start() {
        let s = scenario();
        let mut feed = Feed::new(&s, 7, &FeedParams::default());
        let start = start_state(&s, 7);
        let packets = feed.packets();
        assert_eq!(packets.len(), 3);
        for (p, (home, u)) in packets.iter().zip(start.homes.iter().zip(&start.batteries)) {
            assert_eq!([p.position.x_m, p.position.y_m], [home.x, home.y]);
            assert_eq!(p.battery, *u);
            assert_eq!(p.charging_request, *u < s.mission.pool_threshold);
        }
        let ids: Vec<u32> = Feed::new(
            &s,
            7,
            &FeedParams {
                first_id: 101,
                ..FeedParams::default()
            },
        )
        .ids()
        .collect();
        assert_eq!(ids, [101, 102, 103]);
    }

    #[test]
    fn free_amussels_discharge_by_eq_2_4_and_docked_ones_charge_by_eq_2_5() {
        let s = scenario();
        let mut feed = Feed::new(&s, 1, &FeedParams::default());
        let u0: Vec<f64> = feed.ids().map(|id| feed.battery(id).unwrap()).collect();
        feed.apply(&status(9, &[2]));
        feed.advance(60.0);
        let dt_min = 60.0 * 30.0 / 60.0;
        assert!((feed.battery(1).unwrap() - (u0[0] - DISCHARGE_PER_MIN * dt_min)).abs() < 1e-12);
        assert_eq!(feed.battery(2).unwrap(), charged(u0[1], dt_min));
        assert!(feed.battery(2).unwrap() > u0[1]);
    }

    #[test]
    fn a_docked_amussel_sits_at_its_apad_and_is_released_there_when_no_longer_named() {
        let s = scenario();
        let mut feed = Feed::new(&s, 3, &FeedParams::default());
        assert_eq!(
            feed.apply(&status(4, &[1])),
            [Change::Docked {
                amussel: 1,
                apad: 4
            }]
        );
        feed.advance(10.0);
        let held = &feed.packets()[0];
        assert_eq!([held.position.x_m, held.position.y_m], [1.0, 2.0]);
        assert!(held.charging && held.surfaced && held.docked_at == Some(4));
        // Another aPad's status does not release it.
        assert!(feed.apply(&status(5, &[])).is_empty());
        let mut moved = status(4, &[]);
        moved.position = Some(packets::PlanePosition {
            x_m: 3.0,
            y_m: -1.0,
        });
        assert_eq!(
            feed.apply(&moved),
            [Change::Released {
                amussel: 1,
                apad: 4
            }]
        );
        let free = &feed.packets()[0];
        assert!(!free.charging && !free.surfaced && free.docked_at.is_none());
        assert_eq!(
            [free.position.x_m, free.position.y_m],
            [3.0, -1.0],
            "where it was let go"
        );
        assert_eq!(free.position.depth_m, 2.5);
    }

    #[test]
    fn free_amussels_drift_once_per_second_within_the_walk_s_bound() {
        let s = scenario();
        let mut feed = Feed::new(&s, 5, &FeedParams::default());
        feed.apply(&status(1, &[3]));
        let before: Vec<Point> = feed.mussels.iter().map(|m| m.position).collect();
        feed.advance(0.5);
        assert_eq!(feed.mussels[0].position, before[0], "no whole second yet");
        feed.advance(99.5);
        for (m, b) in feed.mussels.iter().zip(&before).take(2) {
            let d = [m.position.x - b.x, m.position.y - b.y];
            assert!(d.iter().all(|d| d.abs() <= 100.0 * 0.005 + 1e-12), "{d:?}");
            assert!(d.iter().any(|d| *d != 0.0));
        }
        assert_eq!(feed.mussels[2].position, Point::new(1.0, 2.0));
    }

    #[test]
    fn one_seed_gives_the_same_packets() {
        let s = scenario();
        let run = || {
            let mut feed = Feed::new(&s, 11, &FeedParams::default());
            (0..5)
                .flat_map(|_| {
                    feed.advance(1.0);
                    feed.packets()
                })
                .collect::<Vec<_>>()
        };
        assert_eq!(run(), run());
    }
}
