//! Planar points and vectors in the planner's flat local frame (metres), and travel times
//! under a uniform water current (thesis eq. 3.3, 3.8).

use serde::{Deserialize, Serialize};

/// A position in the local flat-earth frame, metres.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Point {
    /// East, m.
    pub x: f64,
    /// North, m.
    pub y: f64,
}

/// A displacement or velocity in the local frame (m or m/s, by context).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Vec2 {
    /// East component.
    pub x: f64,
    /// North component.
    pub y: f64,
}

impl Point {
    /// A point at (`x`, `y`) metres.
    pub const fn new(x: f64, y: f64) -> Self {
        Self { x, y }
    }

    /// Euclidean distance to `other`, m.
    pub fn distance(self, other: Point) -> f64 {
        self.distance_squared(other).sqrt()
    }

    /// Squared Euclidean distance to `other`, m².
    pub fn distance_squared(self, other: Point) -> f64 {
        let (dx, dy) = (self.x - other.x, self.y - other.y);
        dx * dx + dy * dy
    }

    /// This point moved by `offset`.
    pub fn offset(self, offset: Vec2) -> Point {
        Point::new(self.x + offset.x, self.y + offset.y)
    }

    /// The mean of `points`, or `None` when empty.
    pub fn centroid(points: impl IntoIterator<Item = Point>) -> Option<Point> {
        let (mut sx, mut sy, mut n) = (0.0, 0.0, 0usize);
        for p in points {
            sx += p.x;
            sy += p.y;
            n += 1;
        }
        (n > 0).then(|| Point::new(sx / n as f64, sy / n as f64))
    }
}

impl Vec2 {
    /// A vector (`x`, `y`).
    pub const fn new(x: f64, y: f64) -> Self {
        Self { x, y }
    }

    /// Euclidean length.
    pub fn norm(self) -> f64 {
        self.x.hypot(self.y)
    }
}

/// Ground speed (m/s) along the straight line `from` → `to` of a vehicle that moves at
/// `water_speed_m_s` through water flowing with `current_m_s` (eq. 3.3): the vehicle crabs
/// so that its ground track stays on the line. `None` when the current's cross component
/// or head-on component is too strong to make progress.
pub fn ground_speed(
    from: Point,
    to: Point,
    water_speed_m_s: f64,
    current_m_s: Vec2,
) -> Option<f64> {
    let d = from.distance(to);
    if d == 0.0 {
        return Some(water_speed_m_s);
    }
    let (ux, uy) = ((to.x - from.x) / d, (to.y - from.y) / d);
    let along = current_m_s.x * ux + current_m_s.y * uy;
    let cross = current_m_s.x * uy - current_m_s.y * ux;
    let remaining = water_speed_m_s * water_speed_m_s - cross * cross;
    if remaining <= 0.0 {
        return None;
    }
    let speed = along + remaining.sqrt();
    (speed > 0.0).then_some(speed)
}

/// Travel time (s) from `from` to `to` at `water_speed_m_s` with current (eq. 3.8 with
/// eq. 3.3: d / v without current); `None` when unreachable.
pub fn travel_time_s(
    from: Point,
    to: Point,
    water_speed_m_s: f64,
    current_m_s: Vec2,
) -> Option<f64> {
    ground_speed(from, to, water_speed_m_s, current_m_s).map(|s| from.distance(to) / s)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn still_water_travel_is_distance_over_speed() {
        let t = travel_time_s(
            Point::new(0.0, 0.0),
            Point::new(3.0, 4.0),
            0.3,
            Vec2::default(),
        );
        assert!((t.unwrap() - 5.0 / 0.3).abs() < 1e-12);
    }

    #[test]
    fn current_helps_downstream_and_hinders_upstream() {
        let c = Vec2::new(0.1, 0.0);
        let (a, b) = (Point::new(0.0, 0.0), Point::new(10.0, 0.0));
        assert!((ground_speed(a, b, 0.3, c).unwrap() - 0.4).abs() < 1e-12);
        assert!((ground_speed(b, a, 0.3, c).unwrap() - 0.2).abs() < 1e-12);
        // Pure cross current of 0.18 m/s: along-track speed sqrt(0.09 - 0.0324) = 0.24.
        let cross = Vec2::new(0.0, 0.18);
        assert!((ground_speed(a, b, 0.3, cross).unwrap() - 0.24).abs() < 1e-12);
        assert_eq!(ground_speed(a, b, 0.3, Vec2::new(-0.3, 0.0)), None);
    }
}
