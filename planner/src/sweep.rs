//! Sensitivity sweeps over the regime parameters the thesis does not state for Venice
//! (`--sweep PARAM=v1,v2,...`): for each value the scenario is modified, benchmarked under a
//! protocol over the thesis' methods, and summarised in one [`SweepRow`]: roulette's rank,
//! the best method per index, how often the aPad waits for the pool, and whether the result
//! shows the qualitative signature of the thesis' Tables 4.1-4.3 (idle waits occur; Rush and
//! Cautious are each best on some index).

use std::fmt;
use std::str::FromStr;

use serde::Serialize;
use thiserror::Error;

use crate::PlannerError;
use crate::benchmark::{BOOTSTRAP_RESAMPLES, benchmark};
use crate::geometry::Point;
use crate::heuristics::Heuristic;
use crate::indices::INDEX_COUNT;
use crate::mission::{Method, MissionResult};
use crate::partition::{stream, streams};
use crate::protocol::{Protocol, thesis_benchmark};
use crate::scenario::PlannerScenario;
use crate::stats::{PairedDiff, paired_bootstrap_ci95};

/// Why a sweep could not be set up or run.
#[derive(Debug, Error, PartialEq)]
pub enum SweepError {
    /// The text is not `PARAM=v1,v2,...`.
    #[error("sweep {text:?}: {reason}")]
    Syntax {
        /// The text given.
        text: String,
        /// What was wrong.
        reason: String,
    },
    /// A value makes the scenario invalid.
    #[error("sweep {param}={value}: `{field}`: expected {expected}")]
    Invalid {
        /// Parameter name.
        param: &'static str,
        /// Value tried.
        value: f64,
        /// Field that failed validation.
        field: String,
        /// What validation expected.
        expected: String,
    },
    /// A mission failed.
    #[error(transparent)]
    Planner(#[from] PlannerError),
}

/// A swept scenario parameter.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
pub enum SweepParam {
    /// `amussels`: number of aMussels (a positive integer).
    Amussels,
    /// `area_scale`: factor on the area's size about its south-west corner; aPad start
    /// positions and the outlier scale with it (1 = the scenario's own area).
    AreaScale,
    /// `apad_speed`: aPad speed through water, m/s.
    ApadSpeed,
    /// `battery_min`: lower end of the start-battery interval (the upper end is kept).
    BatteryMin,
    /// `dock_s`: docking duration, s.
    DockS,
    /// `undock_s`: undocking duration, s.
    UndockS,
}

impl SweepParam {
    /// Every parameter.
    pub const ALL: [SweepParam; 6] = [
        SweepParam::Amussels,
        SweepParam::AreaScale,
        SweepParam::ApadSpeed,
        SweepParam::BatteryMin,
        SweepParam::DockS,
        SweepParam::UndockS,
    ];

    /// Name on the command line.
    pub fn name(self) -> &'static str {
        match self {
            SweepParam::Amussels => "amussels",
            SweepParam::AreaScale => "area_scale",
            SweepParam::ApadSpeed => "apad_speed",
            SweepParam::BatteryMin => "battery_min",
            SweepParam::DockS => "dock_s",
            SweepParam::UndockS => "undock_s",
        }
    }

    /// `s` with this parameter set to `value`, validated.
    pub fn apply(self, s: &PlannerScenario, value: f64) -> Result<PlannerScenario, SweepError> {
        let mut t = s.clone();
        match self {
            SweepParam::Amussels => {
                if value.fract() != 0.0 || value < 1.0 {
                    return Err(SweepError::Invalid {
                        param: self.name(),
                        value,
                        field: "world.amussels".into(),
                        expected: "a positive whole number".into(),
                    });
                }
                t.world.amussels = value as usize;
            }
            SweepParam::AreaScale => {
                let o = s.world.area.min;
                let scale =
                    |p: Point| Point::new(o.x + (p.x - o.x) * value, o.y + (p.y - o.y) * value);
                t.world.area.max = scale(s.world.area.max);
                t.fleet.apads = s.fleet.apads.iter().map(|&p| scale(p)).collect();
                t.world.outlier = s.world.outlier.map(scale);
            }
            SweepParam::ApadSpeed => t.fleet.apad_speed_m_s = value,
            SweepParam::BatteryMin => t.world.initial_battery.min = value,
            SweepParam::DockS => t.fleet.dock_s = value,
            SweepParam::UndockS => t.fleet.undock_s = value,
        }
        t.validate().map_err(|inv| SweepError::Invalid {
            param: self.name(),
            value,
            field: inv.path,
            expected: inv.expected,
        })?;
        Ok(t)
    }
}

impl fmt::Display for SweepParam {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// A parameter and the values to try, from `PARAM=v1,v2,...`.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Sweep {
    /// Parameter.
    pub param: SweepParam,
    /// Values, in the order given (the parameter's unit).
    pub values: Vec<f64>,
}

impl FromStr for Sweep {
    type Err = SweepError;

    fn from_str(text: &str) -> Result<Self, Self::Err> {
        let syntax = |reason: String| SweepError::Syntax {
            text: text.into(),
            reason,
        };
        let (name, list) = text
            .split_once('=')
            .ok_or_else(|| syntax("expected PARAM=v1,v2,...".into()))?;
        let param = SweepParam::ALL
            .into_iter()
            .find(|p| p.name() == name.trim())
            .ok_or_else(|| {
                let names: Vec<&str> = SweepParam::ALL.iter().map(|p| p.name()).collect();
                syntax(format!(
                    "unknown parameter {name:?}; expected one of {}",
                    names.join(", ")
                ))
            })?;
        let values = list
            .split(',')
            .map(|v| {
                v.trim()
                    .parse::<f64>()
                    .ok()
                    .filter(|x| x.is_finite())
                    .ok_or_else(|| syntax(format!("{v:?} is not a number")))
            })
            .collect::<Result<Vec<_>, _>>()?;
        Ok(Sweep { param, values })
    }
}

/// The outcome at one value of the swept parameter.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SweepRow {
    /// The parameter's value.
    pub value: f64,
    /// Roulette's rank by total score among the thesis' methods (1 = best).
    pub roulette_rank: usize,
    /// Total score per method (protocol's own: mean per-seed score, or score of the
    /// per-cycle means), in `methods` order.
    pub total_scores: Vec<f64>,
    /// Method names, in [`Method::thesis`] order.
    pub methods: Vec<&'static str>,
    /// Best method per index (rank 1; the first in table order on a tie), in
    /// [`crate::indices::INDEX_NAMES`] order.
    pub best_by_index: [&'static str; INDEX_COUNT],
    /// Share of charging cycles, over every mission run, in which the aPad waited for the
    /// pool to fill (planned after its start), [0, 1].
    pub idle_wait_share: f64,
    /// Roulette's per-seed total score minus that of the best other method, paired over
    /// seeds (`lagoon` protocol only).
    pub roulette_vs_best_other: Option<PairedDiff>,
    /// Idle waits occur, and Rush and Cautious are each best on some index.
    pub thesis_signature: bool,
}

/// Share of cycles in `missions` with an idle wait.
fn idle_wait_share<'a>(missions: impl IntoIterator<Item = &'a MissionResult>) -> f64 {
    let (mut waited, mut all) = (0usize, 0usize);
    for r in missions {
        for c in &r.cycles {
            all += 1;
            waited += usize::from(c.planned_s > c.start_s);
        }
    }
    if all == 0 {
        0.0
    } else {
        waited as f64 / all as f64
    }
}

/// Runs `sweep` on `s` under `protocol`: `lagoon` over `seeds`; `thesis` from the first seed
/// with `runs` replicates per stochastic method. One row per value, in order.
pub fn run_sweep(
    s: &PlannerScenario,
    sweep: &Sweep,
    protocol: Protocol,
    seeds: &[u64],
    runs: usize,
    threads: usize,
) -> Result<Vec<SweepRow>, SweepError> {
    let methods = Method::thesis(s);
    let names: Vec<&'static str> = methods.iter().map(|m| m.name()).collect();
    sweep
        .values
        .iter()
        .map(|&value| {
            let t = sweep.param.apply(s, value)?;
            let (totals, ranks, idle, paired) = match protocol {
                Protocol::Lagoon => {
                    let b = benchmark(&t, &methods, seeds, threads)?;
                    let totals: Vec<f64> = b.summary.iter().map(|m| m.total_score).collect();
                    let ranks: Vec<[f64; INDEX_COUNT]> =
                        b.summary.iter().map(|m| m.table.ranks).collect();
                    let best_other = (1..totals.len())
                        .max_by(|&i, &j| totals[i].total_cmp(&totals[j]).then(j.cmp(&i)));
                    let paired = best_other.map(|i| {
                        paired_bootstrap_ci95(
                            &b.summary[0].per_seed_totals,
                            &b.summary[i].per_seed_totals,
                            BOOTSTRAP_RESAMPLES,
                            &mut stream(0, streams::PAIRED_BOOTSTRAP),
                        )
                    });
                    (
                        totals,
                        ranks,
                        idle_wait_share(b.runs.iter().flatten()),
                        paired,
                    )
                }
                Protocol::Thesis => {
                    let b =
                        thesis_benchmark(&t, seeds.first().copied().unwrap_or(0), runs, threads)?;
                    let totals = b.methods.iter().map(|m| m.table.total_score).collect();
                    let ranks = b.methods.iter().map(|m| m.table.ranks).collect();
                    (totals, ranks, idle_wait_share(&b.missions), None)
                }
            };
            let best_by_index: [&'static str; INDEX_COUNT] = std::array::from_fn(|j| {
                let best = (0..ranks.len())
                    .min_by(|&a, &b| ranks[a][j].total_cmp(&ranks[b][j]).then(a.cmp(&b)))
                    .unwrap_or(0);
                names[best]
            });
            let roulette = totals.first().copied().unwrap_or(0.0);
            let best_on_some = |h: Heuristic| best_by_index.contains(&h.name());
            Ok(SweepRow {
                value,
                roulette_rank: 1 + totals.iter().filter(|&&x| x > roulette).count(),
                total_scores: totals,
                methods: names.clone(),
                best_by_index,
                idle_wait_share: idle,
                roulette_vs_best_other: paired,
                thesis_signature: idle > 0.0
                    && best_on_some(Heuristic::Rush)
                    && best_on_some(Heuristic::Cautious),
            })
        })
        .collect()
}

/// The sweep as a Markdown table: a header, then one line per row, in order.
pub fn markdown(param: SweepParam, rows: &[SweepRow]) -> String {
    use std::fmt::Write as _;
    let methods = rows.first().map_or(Vec::new(), |r| r.methods.clone());
    let mut t = format!(
        "| {param} | roulette rank | {} | best uptime | best movement | best outlier | best imbalance | idle-wait cycles [%] | roulette − best other [95 % CI] | thesis signature |\n|---|---|{}---|---|---|---|---|---|---|\n",
        methods.join(" | "),
        "---|".repeat(methods.len())
    );
    for r in rows {
        let scores: Vec<String> = r.total_scores.iter().map(|s| format!("{s:.1}")).collect();
        let paired = r.roulette_vs_best_other.map_or("–".into(), |d| {
            format!("{:+.1} [{:+.1}, {:+.1}]", d.mean, d.ci95[0], d.ci95[1])
        });
        let _ = writeln!(
            t,
            "| {} | {} | {} | {} | {:.1} | {} | {} |",
            r.value,
            r.roulette_rank,
            scores.join(" | "),
            r.best_by_index.join(" | "),
            100.0 * r.idle_wait_share,
            paired,
            if r.thesis_signature { "yes" } else { "no" }
        );
    }
    t
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_parameters_and_values() {
        let s: Sweep = "apad_speed=0.3, 1,9".parse().unwrap();
        assert_eq!(s.param, SweepParam::ApadSpeed);
        assert_eq!(s.values, vec![0.3, 1.0, 9.0]);
        let err = "speed=1".parse::<Sweep>().unwrap_err().to_string();
        assert!(
            err.contains("unknown parameter") && err.contains("apad_speed"),
            "{err}"
        );
        assert!("amussels".parse::<Sweep>().is_err());
        assert!("amussels=1,x".parse::<Sweep>().is_err());
    }

    #[test]
    fn applying_a_value_changes_only_that_parameter_and_validates() {
        let mut s = PlannerScenario::default();
        s.world.outlier = Some(Point::new(300.0, 300.0));
        let t = SweepParam::AreaScale.apply(&s, 2.0).unwrap();
        assert_eq!(t.world.area.max, Point::new(200.0, 200.0));
        assert_eq!(t.fleet.apads, vec![Point::new(100.0, 100.0)]);
        assert_eq!(t.world.outlier, Some(Point::new(600.0, 600.0)));
        assert_eq!(
            SweepParam::DockS.apply(&s, 30.0).unwrap().fleet.dock_s,
            30.0
        );
        let err = SweepParam::BatteryMin.apply(&s, 1.5).unwrap_err();
        assert!(
            matches!(err, SweepError::Invalid { ref field, .. } if field == "world.initial_battery")
        );
        assert!(SweepParam::Amussels.apply(&s, 2.5).is_err());
    }
}
