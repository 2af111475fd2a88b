//! Selection hyper-heuristics over a pool of low-level heuristics (thesis §4.2). They see
//! only arm numbers and index values — the domain barrier.
//!
//! * [`Roulette`]: Algorithm 1, roulette-wheel selection with reinforcement learning.
//! * [`RandomSelection`]: a uniformly random heuristic every cycle (the naive baseline).
//! * [`Fixed`]: one heuristic throughout.
//! * [`Ucb`]: a bandit (UCB1, optionally discounted) rewarded with the fraction of indices
//!   that beat their moving average — beyond the original.
//!
//! Reading of Algorithm 1 used here: after every application the new index values are
//! compared with the moving averages (window `cma_window`) of the values seen *before* this
//! application; each index that beats its average adds α to the applied heuristic's weight
//! (clamped to `w_max`); if every index is strictly worse, β is taken off (floored at
//! `w_min`). Then the new values enter the averages. The first n applications use every
//! heuristic once in random order and only fill the averages.

use std::collections::VecDeque;

use rand::{Rng, RngCore};
use serde::{Deserialize, Serialize};

use crate::indices::{HIGHER_IS_BETTER, INDEX_COUNT};

/// Roulette-wheel parameters (Algorithm 1); the thesis leaves the values open, these are ours.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RouletteParams {
    /// Initial weight w₀ of every heuristic. Default 1.
    pub w0: f64,
    /// Weight floor w_min > 0 (keeps every heuristic selectable). Default 0.1.
    pub w_min: f64,
    /// Weight ceiling w_max. Default 10.
    pub w_max: f64,
    /// Reward α per index that beat its moving average. Default 0.2.
    pub alpha: f64,
    /// Punishment β when every index is worse than its moving average. Default 0.1.
    pub beta: f64,
}

impl Default for RouletteParams {
    fn default() -> Self {
        Self {
            w0: 1.0,
            w_min: 0.1,
            w_max: 10.0,
            alpha: 0.2,
            beta: 0.1,
        }
    }
}

/// Bandit parameters.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct BanditParams {
    /// Exploration constant c of the bonus c·√(ln N / nᵢ). Default √2 (classic UCB1).
    pub exploration: f64,
    /// Discount γ ∈ (0, 1] applied to past pulls each cycle; 1 is plain UCB1. Default 1.
    pub discount: f64,
}

impl Default for BanditParams {
    fn default() -> Self {
        Self {
            exploration: std::f64::consts::SQRT_2,
            discount: 1.0,
        }
    }
}

/// Mean of the last `window` values pushed.
#[derive(Clone, Debug, PartialEq)]
pub struct MovingAverage {
    window: usize,
    values: VecDeque<f64>,
}

impl MovingAverage {
    /// An empty average over at most `window` (≥ 1) values.
    pub fn new(window: usize) -> Self {
        Self {
            window: window.max(1),
            values: VecDeque::new(),
        }
    }

    /// Adds a value, dropping the oldest beyond the window.
    pub fn push(&mut self, v: f64) {
        if self.values.len() == self.window {
            self.values.pop_front();
        }
        self.values.push_back(v);
    }

    /// The current mean; `None` before the first value.
    pub fn mean(&self) -> Option<f64> {
        (!self.values.is_empty())
            .then(|| self.values.iter().sum::<f64>() / self.values.len() as f64)
    }
}

/// How one application compares with the moving averages.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Verdict {
    /// Indices that beat their average.
    pub beaten: usize,
    /// Whether every index was strictly worse than its average.
    pub all_worse: bool,
}

/// Moving averages of the four indices, and the comparison against them.
#[derive(Clone, Debug, PartialEq)]
struct Judge {
    averages: Vec<MovingAverage>,
}

impl Judge {
    fn new(window: usize) -> Self {
        Self {
            averages: vec![MovingAverage::new(window); INDEX_COUNT],
        }
    }

    /// Compares `values` with the averages so far, then adds them.
    fn judge(&mut self, values: &[f64; INDEX_COUNT]) -> Verdict {
        let (mut beaten, mut worse) = (0, 0);
        for (j, avg) in self.averages.iter_mut().enumerate() {
            if let Some(m) = avg.mean() {
                let diff = if HIGHER_IS_BETTER[j] {
                    values[j] - m
                } else {
                    m - values[j]
                };
                if diff > 0.0 {
                    beaten += 1;
                } else if diff < 0.0 {
                    worse += 1;
                }
            }
            avg.push(values[j]);
        }
        Verdict {
            beaten,
            all_worse: worse == INDEX_COUNT,
        }
    }
}

/// Picks the arms of the initial round: every arm once, in random order.
#[derive(Clone, Debug, PartialEq)]
struct InitialRound {
    remaining: Vec<usize>,
    observed: usize,
    arms: usize,
}

impl InitialRound {
    fn new(arms: usize) -> Self {
        Self {
            remaining: (0..arms).collect(),
            observed: 0,
            arms,
        }
    }

    fn select(&mut self, rng: &mut dyn RngCore) -> Option<usize> {
        (!self.remaining.is_empty()).then(|| {
            self.remaining
                .swap_remove(rng.random_range(0..self.remaining.len()))
        })
    }

    /// Counts an observation; true while it still belongs to the initial round.
    fn observe(&mut self) -> bool {
        self.observed += 1;
        self.observed <= self.arms
    }
}

/// A heuristic-selection strategy.
pub trait Selector: Send {
    /// The arm (index into the heuristic pool) to apply next.
    fn select(&mut self, rng: &mut dyn RngCore) -> usize;
    /// Feedback after applying `arm`: the cycle's indices in [`crate::indices::INDEX_NAMES`] order.
    fn observe(&mut self, arm: usize, values: &[f64; INDEX_COUNT]);
    /// Current fitness per arm, for logs (selection probabilities, or mean rewards).
    fn fitness(&self) -> Vec<f64>;
}

/// Algorithm 1: roulette wheel with rewards and punishments.
#[derive(Clone, Debug, PartialEq)]
pub struct Roulette {
    params: RouletteParams,
    weights: Vec<f64>,
    judge: Judge,
    initial: InitialRound,
}

impl Roulette {
    /// `arms` heuristics, moving averages over `window` cycles.
    pub fn new(arms: usize, window: usize, params: RouletteParams) -> Self {
        Self {
            weights: vec![params.w0; arms],
            judge: Judge::new(window),
            initial: InitialRound::new(arms),
            params,
        }
    }

    /// Current weights wᵢ.
    pub fn weights(&self) -> &[f64] {
        &self.weights
    }
}

impl Selector for Roulette {
    fn select(&mut self, rng: &mut dyn RngCore) -> usize {
        if let Some(arm) = self.initial.select(rng) {
            return arm;
        }
        let mut r = rng.random::<f64>() * self.weights.iter().sum::<f64>();
        for (i, w) in self.weights.iter().enumerate() {
            r -= w;
            if r < 0.0 {
                return i;
            }
        }
        self.weights.len() - 1
    }

    fn observe(&mut self, arm: usize, values: &[f64; INDEX_COUNT]) {
        let initial = self.initial.observe();
        let verdict = self.judge.judge(values);
        if initial {
            return;
        }
        let p = &self.params;
        let w = &mut self.weights[arm];
        for _ in 0..verdict.beaten {
            *w = (*w + p.alpha).min(p.w_max);
        }
        if verdict.all_worse {
            *w = (*w - p.beta).max(p.w_min);
        }
    }

    fn fitness(&self) -> Vec<f64> {
        let total: f64 = self.weights.iter().sum();
        self.weights.iter().map(|w| w / total).collect()
    }
}

/// A uniformly random arm every cycle.
#[derive(Clone, Debug, PartialEq)]
pub struct RandomSelection {
    arms: usize,
}

impl RandomSelection {
    /// Over `arms` heuristics.
    pub fn new(arms: usize) -> Self {
        Self { arms }
    }
}

impl Selector for RandomSelection {
    fn select(&mut self, rng: &mut dyn RngCore) -> usize {
        rng.random_range(0..self.arms)
    }

    fn observe(&mut self, _arm: usize, _values: &[f64; INDEX_COUNT]) {}

    fn fitness(&self) -> Vec<f64> {
        vec![1.0 / self.arms as f64; self.arms]
    }
}

/// Always the same arm.
#[derive(Clone, Debug, PartialEq)]
pub struct Fixed {
    arm: usize,
    arms: usize,
}

impl Fixed {
    /// Arm `arm` of `arms`.
    pub fn new(arm: usize, arms: usize) -> Self {
        Self { arm, arms }
    }
}

impl Selector for Fixed {
    fn select(&mut self, _rng: &mut dyn RngCore) -> usize {
        self.arm
    }

    fn observe(&mut self, _arm: usize, _values: &[f64; INDEX_COUNT]) {}

    fn fitness(&self) -> Vec<f64> {
        (0..self.arms)
            .map(|i| if i == self.arm { 1.0 } else { 0.0 })
            .collect()
    }
}

/// UCB1 (discounted when γ < 1) with reward = indices beaten / 4 against the moving averages.
#[derive(Clone, Debug, PartialEq)]
pub struct Ucb {
    params: BanditParams,
    pulls: Vec<f64>,
    rewards: Vec<f64>,
    judge: Judge,
    initial: InitialRound,
}

impl Ucb {
    /// `arms` heuristics, moving averages over `window` cycles.
    pub fn new(arms: usize, window: usize, params: BanditParams) -> Self {
        Self {
            params,
            pulls: vec![0.0; arms],
            rewards: vec![0.0; arms],
            judge: Judge::new(window),
            initial: InitialRound::new(arms),
        }
    }
}

impl Selector for Ucb {
    fn select(&mut self, rng: &mut dyn RngCore) -> usize {
        if let Some(arm) = self.initial.select(rng) {
            return arm;
        }
        let total: f64 = self.pulls.iter().sum();
        let score = |i: usize| {
            if self.pulls[i] <= 0.0 {
                return f64::INFINITY;
            }
            self.rewards[i] / self.pulls[i]
                + self.params.exploration * (total.max(1.0).ln() / self.pulls[i]).sqrt()
        };
        (0..self.pulls.len())
            .max_by(|&a, &b| score(a).total_cmp(&score(b)).then(b.cmp(&a)))
            .unwrap_or(0)
    }

    fn observe(&mut self, arm: usize, values: &[f64; INDEX_COUNT]) {
        let initial = self.initial.observe();
        let verdict = self.judge.judge(values);
        if initial {
            return;
        }
        for (n, s) in self.pulls.iter_mut().zip(&mut self.rewards) {
            *n *= self.params.discount;
            *s *= self.params.discount;
        }
        self.pulls[arm] += 1.0;
        self.rewards[arm] += verdict.beaten as f64 / INDEX_COUNT as f64;
    }

    fn fitness(&self) -> Vec<f64> {
        self.pulls
            .iter()
            .zip(&self.rewards)
            .map(|(n, s)| if *n > 0.0 { s / n } else { 0.0 })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    #[test]
    fn moving_average_keeps_the_window() {
        let mut m = MovingAverage::new(2);
        assert_eq!(m.mean(), None);
        for v in [1.0, 2.0, 6.0] {
            m.push(v);
        }
        assert_eq!(m.mean(), Some(4.0));
    }

    #[test]
    fn initial_round_applies_every_heuristic_once() {
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        let mut r = Roulette::new(4, 50, RouletteParams::default());
        let mut seen: Vec<usize> = (0..4)
            .map(|_| {
                let a = r.select(&mut rng);
                r.observe(a, &[1.0; 4]);
                a
            })
            .collect();
        seen.sort();
        assert_eq!(seen, vec![0, 1, 2, 3]);
        assert_eq!(r.weights(), &[1.0; 4]);
    }

    #[test]
    fn weights_follow_algorithm_1_on_a_scripted_sequence() {
        // [uptime ↑, movement ↓, outlier ↑, imbalance ↓]
        let params = RouletteParams {
            w0: 1.0,
            w_min: 0.85,
            w_max: 1.5,
            alpha: 0.2,
            beta: 0.1,
        };
        let mut r = Roulette::new(3, 50, params);
        for arm in 0..3 {
            r.observe(arm, &[50.0, 100.0, 10.0, 5.0]); // initial round: no learning
        }
        assert_eq!(r.weights(), &[1.0, 1.0, 1.0]);
        // Two indices beat the averages (50, 100); two equal: reward 2α.
        r.observe(0, &[60.0, 90.0, 10.0, 5.0]);
        assert!((r.weights()[0] - 1.4).abs() < 1e-12);
        // All four beat: 1.4 + 0.8 = 2.2, clamped to w_max.
        r.observe(0, &[60.0, 90.0, 11.0, 4.0]);
        assert_eq!(r.weights()[0], 1.5);
        // All four worse: punished by β.
        r.observe(1, &[40.0, 120.0, 9.0, 6.0]);
        assert!((r.weights()[1] - 0.9).abs() < 1e-12);
        // Averages now 51.67, 100, 10, 5: all worse again, 0.8 floored at w_min.
        r.observe(1, &[40.0, 120.0, 9.0, 6.0]);
        assert_eq!(r.weights()[1], 0.85);
        // One index better, three worse: reward α, no punishment.
        r.observe(2, &[100.0, 1000.0, 0.0, 100.0]);
        assert!((r.weights()[2] - 1.2).abs() < 1e-12);
        let p = r.fitness();
        assert!((p[0] - 1.5 / 3.55).abs() < 1e-12 && (p.iter().sum::<f64>() - 1.0).abs() < 1e-12);
    }

    #[test]
    fn ucb_prefers_the_arm_that_beats_the_averages() {
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        let mut u = Ucb::new(
            2,
            50,
            BanditParams {
                exploration: 0.1,
                discount: 1.0,
            },
        );
        let mut picks = [0usize; 2];
        for step in 0..60 {
            let arm = u.select(&mut rng);
            picks[arm] += 1;
            // Arm 1 always improves uptime a little; arm 0 always worsens everything.
            let values = if arm == 1 {
                [50.0 + step as f64, 100.0, 10.0, 5.0]
            } else {
                [0.0, 1e3, 0.0, 1e3]
            };
            u.observe(arm, &values);
        }
        assert!(picks[1] > 50, "{picks:?}");
        assert!(u.fitness()[1] > u.fitness()[0]);
    }
}
