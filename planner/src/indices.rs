//! Performance indices (thesis §3.4): uptime (eq. 3.4), movement time (eq. 3.5), SSE
//! (eq. 3.6), outlier preservation (eq. 3.7), uptime imbalance and active count, computed
//! from exact activity intervals of the discrete-event model.

use serde::{Deserialize, Serialize};

use crate::geometry::Point;

/// Number of indices the selectors and the ranking score.
pub const INDEX_COUNT: usize = 4;
/// Names of the scored indices, in [`Indices::to_array`] order.
pub const INDEX_NAMES: [&str; INDEX_COUNT] =
    ["uptime_pct", "movement_s", "outlier_m", "imbalance_pct"];
/// Whether a higher value is better, per scored index.
pub const HIGHER_IS_BETTER: [bool; INDEX_COUNT] = [true, false, true, false];

/// The four scored indices over an interval (a charging cycle or a mission).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Indices {
    /// Mean aMussel uptime (eq. 3.4), %.
    pub uptime_pct: f64,
    /// aPad thruster time (eq. 3.5), s.
    pub movement_s: f64,
    /// Time-averaged outlier preservation r (eq. 3.7), m.
    pub outlier_m: f64,
    /// Standard deviation of per-aMussel uptime, percentage points.
    pub imbalance_pct: f64,
    /// Distance the aPad covered over ground, m. Reported beside `movement_s`, not scored.
    pub movement_m: f64,
}

impl Indices {
    /// The indices in [`INDEX_NAMES`] order.
    pub fn to_array(self) -> [f64; INDEX_COUNT] {
        [
            self.uptime_pct,
            self.movement_s,
            self.outlier_m,
            self.imbalance_pct,
        ]
    }

    /// Field-wise mean of `items` (every field, `movement_m` included); zeros when empty.
    pub fn mean(items: impl IntoIterator<Item = Indices>) -> Indices {
        let (mut sum, mut n) = (Indices::default(), 0usize);
        for i in items {
            sum.uptime_pct += i.uptime_pct;
            sum.movement_s += i.movement_s;
            sum.outlier_m += i.outlier_m;
            sum.imbalance_pct += i.imbalance_pct;
            sum.movement_m += i.movement_m;
            n += 1;
        }
        if n == 0 {
            return sum;
        }
        let k = n as f64;
        Indices {
            uptime_pct: sum.uptime_pct / k,
            movement_s: sum.movement_s / k,
            outlier_m: sum.outlier_m / k,
            imbalance_pct: sum.imbalance_pct / k,
            movement_m: sum.movement_m / k,
        }
    }
}

/// SSE of `points` about `centroid` (eq. 3.6), m².
pub fn sse(points: impl IntoIterator<Item = Point>, centroid: Point) -> f64 {
    points
        .into_iter()
        .map(|p| p.distance_squared(centroid))
        .sum()
}

/// Population standard deviation; 0 for fewer than two values.
pub fn std_dev(values: &[f64]) -> f64 {
    if values.len() < 2 {
        return 0.0;
    }
    let mean = values.iter().sum::<f64>() / values.len() as f64;
    (values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / values.len() as f64).sqrt()
}

/// Active time intervals of one aMussel, s: closed ones plus an open one that ends at the
/// earlier of the query time and `open_until_s` (its depletion time).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Activity {
    closed: Vec<(f64, f64)>,
    open: Option<(f64, f64)>,
}

impl Activity {
    /// No activity at all.
    pub const EMPTY: Activity = Activity {
        closed: Vec::new(),
        open: None,
    };

    /// Starts an active stretch at `start_s` that lasts at most until `until_s`.
    pub fn open(&mut self, start_s: f64, until_s: f64) {
        self.open = Some((start_s, until_s));
    }

    /// Ends the open stretch at `end_s`.
    pub fn close(&mut self, end_s: f64) {
        if let Some((s, until)) = self.open.take() {
            let e = end_s.min(until);
            if e > s {
                self.closed.push((s, e));
            }
        }
    }

    /// Active intervals clipped to [`a`, `b`].
    fn within(&self, a: f64, b: f64) -> impl Iterator<Item = (f64, f64)> + '_ {
        self.closed
            .iter()
            .copied()
            .chain(self.open)
            .filter_map(move |(s, e)| {
                let (s, e) = (s.max(a), e.min(b));
                (e > s).then_some((s, e))
            })
    }

    /// Active seconds within [`a`, `b`].
    pub fn active_s(&self, a: f64, b: f64) -> f64 {
        self.within(a, b).map(|(s, e)| e - s).sum()
    }
}

/// Time averages over [`a`, `b`] of the outlier score r (eq. 3.7: the largest distance from
/// `centroid` of an active aMussel; 0 when none is active) and of the active count.
pub fn outlier_and_active(
    activity: &[&Activity],
    positions: &[Point],
    centroid: Point,
    a: f64,
    b: f64,
) -> (f64, f64) {
    if b <= a {
        return (0.0, 0.0);
    }
    // Sweep over interval edges: +distance at starts, − at ends.
    let mut edges: Vec<(f64, bool, usize)> = Vec::new();
    for (i, act) in activity.iter().enumerate() {
        for (s, e) in act.within(a, b) {
            edges.push((s, true, i));
            edges.push((e, false, i));
        }
    }
    edges.sort_by(|x, y| x.0.total_cmp(&y.0).then(x.1.cmp(&y.1)));
    let mut active = vec![false; activity.len()];
    let (mut t, mut r_area, mut n_area, mut count) = (a, 0.0, 0.0, 0usize);
    let mut r_now = 0.0;
    for (time, starts, i) in edges {
        r_area += r_now * (time - t);
        n_area += count as f64 * (time - t);
        t = time;
        active[i] = starts;
        count = active.iter().filter(|&&x| x).count();
        r_now = (0..active.len())
            .filter(|&j| active[j])
            .map(|j| positions[j].distance(centroid))
            .fold(0.0, f64::max);
    }
    r_area += r_now * (b - t);
    n_area += count as f64 * (b - t);
    (r_area / (b - a), n_area / (b - a))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn activity_counts_only_active_time_until_depletion() {
        let mut act = Activity::default();
        act.open(0.0, 50.0); // depletes at 50 s
        act.close(80.0); // picked up at 80 s: active 0..50
        act.open(100.0, 1000.0);
        assert_eq!(act.active_s(0.0, 200.0), 50.0 + 100.0);
        assert_eq!(act.active_s(40.0, 120.0), 10.0 + 20.0);
    }

    #[test]
    fn outlier_score_is_the_farthest_active_distance_averaged_over_time() {
        // Over 0..100 s: aMussel 0 at 3 m active throughout, aMussel 1 at 10 m active 0..40.
        let (mut near, mut far) = (Activity::default(), Activity::default());
        near.open(0.0, f64::INFINITY);
        far.open(0.0, 40.0);
        let pos = [Point::new(3.0, 0.0), Point::new(0.0, 10.0)];
        let (r, n) = outlier_and_active(&[&near, &far], &pos, Point::new(0.0, 0.0), 0.0, 100.0);
        // r: 10 m for 40 s, 3 m for 60 s → 5.8 m; count: 2 for 40 s, 1 for 60 s → 1.4.
        assert!(
            (r - 5.8).abs() < 1e-12 && (n - 1.4).abs() < 1e-12,
            "{r} {n}"
        );
    }

    #[test]
    fn sse_and_std_dev_match_hand_values() {
        let pts = [
            Point::new(1.0, 0.0),
            Point::new(-1.0, 0.0),
            Point::new(0.0, 2.0),
        ];
        assert_eq!(sse(pts, Point::new(0.0, 0.0)), 6.0);
        assert_eq!(std_dev(&[2.0, 4.0, 4.0, 4.0, 5.0, 5.0, 7.0, 9.0]), 2.0);
    }
}
