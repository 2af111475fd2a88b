//! Planner scenario files (`assets/scenarios/*.ron` whose top level is `PlannerScenario(...)`):
//! typed, `deny_unknown_fields`, defaulted, and validated; errors carry file:line:column.

use lagoon_fields::{FieldError, check, locate};
use std::path::Path;

use serde::{Deserialize, Serialize};
use thiserror::Error;

use crate::de::DeParams;
use crate::geometry::{Point, Vec2};
use crate::heuristics::Heuristic;
use crate::hyper::{BanditParams, RouletteParams};
use crate::kmeans::KMeansParams;

/// Why a scenario could not be loaded.
#[derive(Debug, Error)]
pub enum ScenarioError {
    /// The file could not be read.
    #[error("{path}: cannot read")]
    Io {
        /// File path.
        path: String,
        /// Cause.
        source: std::io::Error,
    },
    /// The text is not a well-formed `PlannerScenario(...)`.
    #[error("{origin}:{line}:{col}: {message}")]
    Parse {
        /// File name or other origin.
        origin: String,
        /// 1-based line.
        line: usize,
        /// 1-based column.
        col: usize,
        /// What ron expected.
        message: String,
    },
    /// A value is out of range or inconsistent.
    #[error("{origin}:{line}:{col}: `{field}`: expected {expected}")]
    Invalid {
        /// File name or other origin.
        origin: String,
        /// 1-based line of the field (1 when the field was defaulted).
        line: usize,
        /// 1-based column.
        col: usize,
        /// Dotted field path.
        field: String,
        /// What was expected, and what was found.
        expected: String,
    },
}

/// Rectangular deployment area, m.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Area {
    /// South-west corner.
    pub min: Point,
    /// North-east corner.
    pub max: Point,
}

/// A closed interval [min, max].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Interval {
    /// Lower end.
    pub min: f64,
    /// Upper end.
    pub max: f64,
}

/// Loss of thrust modelled as a speed factor from a given time (§4.3.2).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ThrusterFailure {
    /// Mission time of the failure, s.
    pub at_s: f64,
    /// Speed multiplier afterwards, (0, 1]; the thesis uses 0.1 (10× slower).
    pub speed_factor: f64,
}

/// A planner benchmark scenario in four sections: the `world` the aMussels live in, the
/// `fleet` of aPads, the `mission`'s length and charging policy, and the `method`'s tuning.
/// Defaults follow the Venice simulations (§4.3); values the thesis does not give are
/// *assumed* and marked so.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PlannerScenario {
    /// Short name used in output paths. Default `planner`.
    pub name: String,
    pub world: WorldSection,
    pub fleet: FleetSection,
    pub mission: MissionSection,
    pub method: MethodSection,
}

/// Where the aMussels are and what moves them.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct WorldSection {
    /// Area in which aMussel positions are drawn uniformly, m. *Assumed* default 100 m × 100 m.
    pub area: Area,
    /// Number of aMussels. *Assumed* default 24 (the swarm's per-aPad ratio).
    pub amussels: usize,
    /// Initial batteries are drawn uniformly from this interval. Default [0, 1].
    pub initial_battery: Interval,
    /// If set, the last aMussel is placed here instead (the outlier scenario), m.
    pub outlier: Option<Point>,
    /// Uniform water current (eq. 3.3), m/s. Default none.
    pub current_m_s: Vec2,
    /// aMussel drift: half-width of the uniform per-axis displacement per second, m/s.
    /// Default 0; the Biograd runs use 0.005 (U(−0.5, 0.5) cm/s).
    pub drift_m_s: f64,
}

/// The aPads.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct FleetSection {
    /// aPad start positions, m; one patrol zone per aPad. Default one aPad at (50, 50).
    pub apads: Vec<Point>,
    /// aPad speed through water, m/s. Default 0.3 (eq. 3.8).
    pub apad_speed_m_s: f64,
    /// Longest route an aPad battery allows in DE planning, m. *Assumed* default 10 000.
    pub apad_range_m: f64,
    /// Optional thruster failure.
    pub thruster_failure: Option<ThrusterFailure>,
    /// Docks per aPad (aMussels collected per cycle). Default 4.
    pub docks: usize,
    /// Docking duration: from the aPad's arrival at an aMussel until it is docked and
    /// charging, s. The aMussel is surfaced (not sensing) and discharging meanwhile; the aPad
    /// holds position. *Assumed* default 0 (the thesis gives none).
    pub dock_s: f64,
    /// Undocking duration: from the aPad's arrival at an aMussel's home, where it stops
    /// charging, until it senses again and the aPad leaves, s. *Assumed* default 0.
    pub undock_s: f64,
}

/// How long the mission runs, on which clock, and when aMussels are charged.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct MissionSection {
    /// Mission length, real seconds. Default 129 600 (45 days at θ = 30).
    pub mission_s: f64,
    /// Time scale θ: simulated minutes = real seconds · θ / 60. Default 30.
    pub time_scale: f64,
    /// Battery below which an aMussel joins the charging pool. Default 0.8.
    pub pool_threshold: f64,
    /// Battery every docked aMussel must exceed before redeployment. Default 0.99.
    pub full_threshold: f64,
    /// Whether an aMussel surfaces (stops sensing) when the aPad departs for it, as in the
    /// thesis' Collect step (§4.4.2), rather than when the aPad arrives. Default false.
    pub surface_on_departure: bool,
}

/// The selectors', partitioning's and route planning's parameters.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct MethodSection {
    /// Heuristic pool of the selectors. Default Greedy, Cautious, Rescue, Rush.
    pub pool: Vec<Heuristic>,
    /// Moving-average window of the selectors, cycles. Default 50.
    pub cma_window: usize,
    /// Roulette-wheel parameters (Algorithm 1).
    pub roulette: RouletteParams,
    /// Bandit-selector parameters.
    pub bandit: BanditParams,
    /// k-means parameters.
    pub kmeans: KMeansParams,
    /// Differential-evolution parameters.
    pub de: DeParams,
    /// K_idle ≥ 0 of eq. 3.2, per second of travel. *Assumed* default 0.
    pub k_idle: f64,
    /// Cost added per violated DE constraint. Default 1e12.
    pub penalty: f64,
    /// Consensus timeout after the first report, s. *Assumed* default 60.
    pub consensus_timeout_s: f64,
    /// Planning time per DE generation, which sets when an aPad reports, s. *Assumed* 0.05.
    pub de_generation_s: f64,
}

impl Default for PlannerScenario {
    fn default() -> Self {
        Self {
            name: "planner".into(),
            world: WorldSection::default(),
            fleet: FleetSection::default(),
            mission: MissionSection::default(),
            method: MethodSection::default(),
        }
    }
}

impl Default for WorldSection {
    fn default() -> Self {
        Self {
            area: Area {
                min: Point::new(0.0, 0.0),
                max: Point::new(100.0, 100.0),
            },
            amussels: 24,
            initial_battery: Interval { min: 0.0, max: 1.0 },
            outlier: None,
            current_m_s: Vec2::default(),
            drift_m_s: 0.0,
        }
    }
}

impl Default for FleetSection {
    fn default() -> Self {
        Self {
            apads: vec![Point::new(50.0, 50.0)],
            apad_speed_m_s: 0.3,
            apad_range_m: 10_000.0,
            thruster_failure: None,
            docks: 4,
            dock_s: 0.0,
            undock_s: 0.0,
        }
    }
}

impl Default for MissionSection {
    fn default() -> Self {
        Self {
            mission_s: 129_600.0,
            time_scale: 30.0,
            pool_threshold: 0.8,
            full_threshold: 0.99,
            surface_on_departure: false,
        }
    }
}

impl Default for MethodSection {
    fn default() -> Self {
        Self {
            pool: vec![
                Heuristic::Greedy,
                Heuristic::Cautious,
                Heuristic::Rescue,
                Heuristic::Rush,
            ],
            cma_window: 50,
            roulette: RouletteParams::default(),
            bandit: BanditParams::default(),
            kmeans: KMeansParams::default(),
            de: DeParams::default(),
            k_idle: 0.0,
            penalty: 1e12,
            consensus_timeout_s: 60.0,
            de_generation_s: 0.05,
        }
    }
}

/// Largest coordinate a planner area, aPad or outlier may have (m): far beyond any
/// lagoon, small enough that distances and areas stay finite.
pub const MAX_COORDINATE_M: f64 = 1.0e6;

/// Upper limits of the scenario's counts, `(field, most)`: beyond them a run would exhaust
/// memory before it starts (every aMussel, dock and window slot is allocated) or not end.
pub const COUNT_LIMITS: [(&str, usize); 7] = [
    ("world.amussels", 1000),
    ("fleet.docks", 64),
    ("method.cma_window", 100_000),
    ("method.kmeans.restarts", 1000),
    ("method.kmeans.max_iterations", 100_000),
    ("method.de.population", 10_000),
    ("method.de.generations", 1_000_000),
];

impl PlannerScenario {
    /// Parses and validates RON text; `origin` names it in errors (usually the file path).
    pub fn from_ron_str(text: &str, origin: &str) -> Result<Self, ScenarioError> {
        let scenario: Self = ron::from_str(text).map_err(|e| {
            let hint = match e.code {
                ron::Error::ExpectedDifferentStructName { .. }
                | ron::Error::ExpectedNamedStructLike(_) => {
                    " (a planner scenario file starts with `PlannerScenario(`)"
                }
                _ => "",
            };
            ScenarioError::Parse {
                origin: origin.into(),
                line: e.span.start.line,
                col: e.span.start.col,
                message: format!("{}{hint}", e.code),
            }
        })?;
        scenario.validate().map_err(|inv| {
            let (line, col) = locate(text, &inv.path);
            ScenarioError::Invalid {
                origin: origin.into(),
                line,
                col,
                field: inv.path,
                expected: inv.expected,
            }
        })?;
        Ok(scenario)
    }

    /// Reads, parses and validates a scenario file.
    pub fn load(path: impl AsRef<Path>) -> Result<Self, ScenarioError> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path).map_err(|source| ScenarioError::Io {
            path: path.display().to_string(),
            source,
        })?;
        Self::from_ron_str(&text, &path.display().to_string())
    }

    /// Checks ranges and consistency.
    pub fn validate(&self) -> Result<(), FieldError> {
        let positive = |v: f64| v > 0.0 && v.is_finite();
        check(
            positive(self.mission.mission_s),
            "mission.mission_s",
            || format!("a positive duration, got {}", self.mission.mission_s),
        )?;
        check(
            positive(self.mission.time_scale),
            "mission.time_scale",
            || format!("a positive θ, got {}", self.mission.time_scale),
        )?;
        let (min, max) = (self.world.area.min, self.world.area.max);
        let coordinate = |v: f64| v.is_finite() && v.abs() <= MAX_COORDINATE_M;
        check(
            [min.x, min.y, max.x, max.y].into_iter().all(coordinate),
            "world.area",
            || {
                format!(
                    "finite corners within ±{MAX_COORDINATE_M} m, got ({}, {}) .. ({}, {})",
                    min.x, min.y, max.x, max.y
                )
            },
        )?;
        check(max.x > min.x && max.y > min.y, "world.area", || {
            "max.x > min.x and max.y > min.y".into()
        })?;
        check(!self.fleet.apads.is_empty(), "fleet.apads", || {
            "at least one aPad position".into()
        })?;
        let inside = |p: &Point| (min.x..=max.x).contains(&p.x) && (min.y..=max.y).contains(&p.y);
        for (i, p) in self.fleet.apads.iter().enumerate() {
            check(inside(p), &format!("fleet.apads[{i}]"), || {
                format!("a position inside the area, got ({}, {})", p.x, p.y)
            })?;
        }
        if let Some(p) = &self.world.outlier {
            check(
                p.x.is_finite()
                    && p.y.is_finite()
                    && p.x.abs() <= MAX_COORDINATE_M
                    && p.y.abs() <= MAX_COORDINATE_M,
                "world.outlier",
                || {
                    format!(
                        "a finite position within ±{MAX_COORDINATE_M} m, got ({}, {})",
                        p.x, p.y
                    )
                },
            )?;
        }
        check(
            self.world.amussels >= self.fleet.apads.len(),
            "world.amussels",
            || {
                format!(
                    "at least one aMussel per aPad ({}), got {}",
                    self.fleet.apads.len(),
                    self.world.amussels
                )
            },
        )?;
        let b = &self.world.initial_battery;
        check(
            0.0 <= b.min && b.min <= b.max && b.max <= 1.0,
            "world.initial_battery",
            || format!("0 <= min <= max <= 1, got [{}, {}]", b.min, b.max),
        )?;
        check(
            positive(self.fleet.apad_speed_m_s),
            "fleet.apad_speed_m_s",
            || format!("a positive speed, got {}", self.fleet.apad_speed_m_s),
        )?;
        check(
            positive(self.fleet.apad_range_m),
            "fleet.apad_range_m",
            || format!("a positive range, got {}", self.fleet.apad_range_m),
        )?;
        let mut slowest = self.fleet.apad_speed_m_s;
        if let Some(f) = &self.fleet.thruster_failure {
            check(
                (0.0..=self.mission.mission_s).contains(&f.at_s),
                "fleet.thruster_failure.at_s",
                || {
                    format!(
                        "a time in [0, mission_s = {}], got {}",
                        self.mission.mission_s, f.at_s
                    )
                },
            )?;
            check(
                f.speed_factor > 0.0 && f.speed_factor <= 1.0,
                "fleet.thruster_failure.speed_factor",
                || format!("a factor in (0, 1], got {}", f.speed_factor),
            )?;
            slowest *= f.speed_factor;
        }
        check(
            self.world.current_m_s.norm() < slowest,
            "world.current_m_s",
            || {
                format!(
                    "a current slower than the slowest aPad speed {slowest} m/s, got {} m/s",
                    self.world.current_m_s.norm()
                )
            },
        )?;
        check(
            self.world.drift_m_s >= 0.0 && self.world.drift_m_s.is_finite(),
            "world.drift_m_s",
            || format!("a non-negative drift, got {}", self.world.drift_m_s),
        )?;
        check(
            0.0 < self.mission.pool_threshold
                && self.mission.pool_threshold < self.mission.full_threshold,
            "mission.pool_threshold",
            || {
                format!(
                    "0 < pool_threshold < full_threshold ({}), got {}",
                    self.mission.full_threshold, self.mission.pool_threshold
                )
            },
        )?;
        check(
            self.mission.full_threshold <= 1.0,
            "mission.full_threshold",
            || format!("at most 1, got {}", self.mission.full_threshold),
        )?;
        check(self.fleet.docks >= 1, "fleet.docks", || {
            "at least 1 dock".into()
        })?;
        let counts = [
            self.world.amussels,
            self.fleet.docks,
            self.method.cma_window,
            self.method.kmeans.restarts,
            self.method.kmeans.max_iterations,
            self.method.de.population,
            self.method.de.generations,
        ];
        for ((field, most), n) in COUNT_LIMITS.into_iter().zip(counts) {
            check(n <= most, field, || format!("at most {most}, got {n}"))?;
        }
        for (field, v) in [
            ("fleet.dock_s", self.fleet.dock_s),
            ("fleet.undock_s", self.fleet.undock_s),
        ] {
            check(v >= 0.0 && v.is_finite(), field, || {
                format!("a non-negative duration, got {v}")
            })?;
        }
        check(!self.method.pool.is_empty(), "method.pool", || {
            "at least one heuristic".into()
        })?;
        let mut sorted = self.method.pool.clone();
        sorted.sort();
        sorted.dedup();
        check(
            sorted.len() == self.method.pool.len(),
            "method.pool",
            || "each heuristic at most once".into(),
        )?;
        check(self.method.cma_window >= 1, "method.cma_window", || {
            "a window of at least 1 cycle".into()
        })?;
        let r = &self.method.roulette;
        check(r.w_min > 0.0, "method.roulette.w_min", || {
            format!("w_min > 0, got {}", r.w_min)
        })?;
        check(
            r.w_min <= r.w0 && r.w0 <= r.w_max,
            "method.roulette.w0",
            || {
                format!(
                    "w_min <= w0 <= w_max, got {} <= {} <= {}",
                    r.w_min, r.w0, r.w_max
                )
            },
        )?;
        check(
            (0.0..=r.w_max).contains(&r.alpha),
            "method.roulette.alpha",
            || format!("α in [0, w_max], got {}", r.alpha),
        )?;
        check(
            (0.0..=r.w_max).contains(&r.beta),
            "method.roulette.beta",
            || format!("β in [0, w_max], got {}", r.beta),
        )?;
        let u = &self.method.bandit;
        check(u.exploration >= 0.0, "method.bandit.exploration", || {
            format!("c >= 0, got {}", u.exploration)
        })?;
        check(
            u.discount > 0.0 && u.discount <= 1.0,
            "method.bandit.discount",
            || format!("γ in (0, 1], got {}", u.discount),
        )?;
        check(
            self.method.kmeans.restarts >= 1,
            "method.kmeans.restarts",
            || "at least 1 restart".into(),
        )?;
        let d = &self.method.de;
        check(d.population >= 4, "method.de.population", || {
            format!("at least 4, got {}", d.population)
        })?;
        check(
            d.differential_weight > 0.0 && d.differential_weight <= 2.0,
            "method.de.differential_weight",
            || format!("F in (0, 2], got {}", d.differential_weight),
        )?;
        check(
            (0.0..=1.0).contains(&d.crossover),
            "method.de.crossover",
            || format!("CR in [0, 1], got {}", d.crossover),
        )?;
        check(self.method.k_idle >= 0.0, "method.k_idle", || {
            format!("K_idle >= 0, got {}", self.method.k_idle)
        })?;
        check(positive(self.method.penalty), "method.penalty", || {
            format!("a positive penalty, got {}", self.method.penalty)
        })?;
        check(
            self.method.consensus_timeout_s >= 0.0,
            "method.consensus_timeout_s",
            || {
                format!(
                    "a non-negative timeout, got {}",
                    self.method.consensus_timeout_s
                )
            },
        )?;
        check(
            self.method.de_generation_s >= 0.0,
            "method.de_generation_s",
            || format!("a non-negative time, got {}", self.method.de_generation_s),
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn malformed_files_name_the_position_and_the_expectation() {
        let err = PlannerScenario::from_ron_str(
            "PlannerScenario(\n  name: \"x\",\n  mission: (mission_s: \"long\"),\n)",
            "t.ron",
        )
        .unwrap_err()
        .to_string();
        assert!(err.starts_with("t.ron:3:"), "{err}");
        assert!(err.contains("Expected"), "{err}");
        let err = PlannerScenario::from_ron_str("PlannerScenario(\n  nmae: \"x\",\n)", "t.ron")
            .unwrap_err()
            .to_string();
        assert!(err.starts_with("t.ron:2:") && err.contains("nmae"), "{err}");
        let err = PlannerScenario::from_ron_str("Scenario(name: \"x\")", "t.ron")
            .unwrap_err()
            .to_string();
        assert!(err.contains("PlannerScenario("), "{err}");
    }

    #[test]
    fn out_of_range_values_name_the_field_position() {
        let text = "PlannerScenario(\n  name: \"x\",\n  method: (\n    roulette: (\n      w0: 1.0,\n      w_min: -1.0,\n    ),\n  ),\n)";
        let err = PlannerScenario::from_ron_str(text, "t.ron")
            .unwrap_err()
            .to_string();
        assert_eq!(
            err,
            "t.ron:6:7: `method.roulette.w_min`: expected w_min > 0, got -1"
        );
        let text = "PlannerScenario(\n  mission: (\n    pool_threshold: 0.995,\n  ),\n)";
        let err = PlannerScenario::from_ron_str(text, "t.ron")
            .unwrap_err()
            .to_string();
        assert!(
            err.starts_with("t.ron:3:5: `mission.pool_threshold`"),
            "{err}"
        );
    }

    #[test]
    fn defaults_are_valid() {
        assert_eq!(PlannerScenario::default().validate(), Ok(()));
        assert_eq!(
            PlannerScenario::from_ron_str("PlannerScenario()", "t").unwrap(),
            PlannerScenario::default()
        );
    }

    #[test]
    fn counts_beyond_their_limits_are_refused_before_anything_is_allocated() {
        for (field, most) in COUNT_LIMITS {
            let value = |n: usize| {
                // `a.b.c: n` as `a: (b: (c: n))`.
                let mut body = format!("{n}");
                for name in field.rsplit('.') {
                    body = format!("{name}: {body}");
                    body = format!("({body})");
                }
                let body = &body[1..body.len() - 1];
                PlannerScenario::from_ron_str(&format!("PlannerScenario({body})"), "t.ron")
            };
            assert!(value(most).is_ok(), "{field} at {most}");
            let err = value(most + 1).expect_err(field).to_string();
            assert!(
                err.contains(&format!("`{field}`")) && err.contains(&format!("at most {most}")),
                "{field}: {err}"
            );
            // The count that made a 64 GiB allocation abort the process.
            assert!(value(4_294_967_296).is_err(), "{field}");
        }
    }
}
