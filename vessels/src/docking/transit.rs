//! The transit before docking proper: from the aMussel's reported position (its GPS fix
//! over the mesh), the point the aPad goes to first, at `stop_m` from the fix, so the cap
//! is inside the vision ROI's range when the search starts. Facing the sun is the
//! original's main failure (glare); its mitigation was choosing the approach side, which
//! [`TransitPlan::new`] does when asked: the last goal is then on the sun's side of the fix,
//! so the camera looks away from the sun, reached by a detour that keeps clear of the fix.
//! World frame (ENU, m).

use crate::docking::TransitGoal;

/// Turn to the sun-side approach when the approach would face the sun within this (rad).
const INTO_SUN_RAD: f32 = std::f32::consts::FRAC_PI_3;
/// …and the sun stands lower than this (deg): higher sun glints below the view.
const GLARE_ELEVATION_DEG: f32 = 60.0;
/// A second approach with the sun not ahead stops this fraction of the first's range.
const REAPPROACH_STOP_FRACTION: f32 = 0.6;
/// An intermediate waypoint counts as reached within this (m).
const WAYPOINT_REACHED_M: f32 = 0.8;

/// The goals of one transit, in order, and the target's reported position.
#[derive(Clone, Debug, PartialEq)]
pub struct TransitPlan {
    target_m: [f32; 2],
    goals_m: Vec<[f32; 2]>,
    next: usize,
}

impl TransitPlan {
    /// A plan from the aPad at `from_m` to the reported `target_m`, ending `stop_m` from it.
    /// With `sun_side` and the sun (azimuth from east CCW, elevation; degrees) low ahead,
    /// the last goal is on the sun's side of the target, via a detour abeam of it.
    pub fn new(
        from_m: [f32; 2],
        target_m: [f32; 2],
        stop_m: f32,
        sun_side: Option<(f32, f32)>,
    ) -> Self {
        let goals_m = sun_side
            .and_then(|sun| sun_side_detour(from_m, target_m, stop_m, sun))
            .unwrap_or_else(|| vec![straight_in(from_m, target_m, stop_m)]);
        Self::through(target_m, goals_m)
    }

    /// The plan of a second approach after a search from `from_m` found nothing: with the
    /// sun (degrees, as in [`Self::new`]) low ahead — the camera was looking into it — the
    /// sun-side detour at `stop_m`; otherwise straight in to [`REAPPROACH_STOP_FRACTION`] ×
    /// `stop_m` from the target, where the cap looks larger and a fix's error subtends
    /// more of the search turn.
    pub fn reapproach(from_m: [f32; 2], target_m: [f32; 2], stop_m: f32, sun: (f32, f32)) -> Self {
        let goals_m = sun_side_detour(from_m, target_m, stop_m, sun).unwrap_or_else(|| {
            vec![straight_in(
                from_m,
                target_m,
                REAPPROACH_STOP_FRACTION * stop_m,
            )]
        });
        Self::through(target_m, goals_m)
    }

    fn through(target_m: [f32; 2], goals_m: Vec<[f32; 2]>) -> Self {
        Self {
            target_m,
            goals_m,
            next: 0,
        }
    }

    /// The goals in order (m, world).
    pub fn goals_m(&self) -> &[[f32; 2]] {
        &self.goals_m
    }

    /// The goal relative to the aPad at `position_m` with `heading_rad` (its navigation
    /// estimate); moves on past intermediate goals as they are reached.
    pub fn goal(&mut self, position_m: [f32; 2], heading_rad: f32) -> TransitGoal {
        let last = self.goals_m.len() - 1;
        while self.next < last
            && norm(sub(self.goals_m[self.next], position_m)) < WAYPOINT_REACHED_M
        {
            self.next += 1;
        }
        let to_goal = sub(self.goals_m[self.next], position_m);
        let to_target = sub(self.target_m, position_m);
        TransitGoal {
            goal_range_m: norm(to_goal),
            goal_bearing_rad: to_goal[1].atan2(to_goal[0]) - heading_rad,
            target_bearing_rad: to_target[1].atan2(to_target[0]) - heading_rad,
            last: self.next == last,
        }
    }
}

/// The point `stop_m` short of `target_m` on the way from `from_m`.
fn straight_in(from_m: [f32; 2], target_m: [f32; 2], stop_m: f32) -> [f32; 2] {
    add(target_m, scale(unit(sub(target_m, from_m)), -stop_m))
}

/// With the sun low within [`INTO_SUN_RAD`] of the way from `from_m` to `target_m`: the
/// goals abeam of the target and then `stop_m` on its sun side; `None` otherwise.
fn sun_side_detour(
    from_m: [f32; 2],
    target_m: [f32; 2],
    stop_m: f32,
    (azimuth_deg, elevation_deg): (f32, f32),
) -> Option<Vec<[f32; 2]>> {
    let towards = unit(sub(target_m, from_m));
    let sun = [
        azimuth_deg.to_radians().cos(),
        azimuth_deg.to_radians().sin(),
    ];
    let into_sun = dot(towards, sun) > INTO_SUN_RAD.cos();
    if !(into_sun && (0.0..GLARE_ELEVATION_DEG).contains(&elevation_deg)) {
        return None;
    }
    // Round the target on the side the aPad is already a little towards.
    let left = [-sun[1], sun[0]];
    let side = if dot(sub(from_m, target_m), left) >= 0.0 {
        left
    } else {
        scale(left, -1.0)
    };
    Some(vec![
        add(target_m, scale(side, stop_m)),
        add(target_m, scale(sun, stop_m)),
    ])
}

fn add(a: [f32; 2], b: [f32; 2]) -> [f32; 2] {
    [a[0] + b[0], a[1] + b[1]]
}
fn sub(a: [f32; 2], b: [f32; 2]) -> [f32; 2] {
    [a[0] - b[0], a[1] - b[1]]
}
fn scale(a: [f32; 2], k: f32) -> [f32; 2] {
    [a[0] * k, a[1] * k]
}
fn dot(a: [f32; 2], b: [f32; 2]) -> f32 {
    a[0] * b[0] + a[1] * b[1]
}
fn norm(a: [f32; 2]) -> f32 {
    a[0].hypot(a[1])
}
fn unit(a: [f32; 2]) -> [f32; 2] {
    let n = norm(a).max(1e-6);
    scale(a, 1.0 / n)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: [f32; 2], b: [f32; 2]) -> bool {
        norm(sub(a, b)) < 1e-4
    }

    #[test]
    fn stops_short_of_the_target_on_the_way_there() {
        let plan = TransitPlan::new([0.0, 0.0], [8.0, 0.0], 4.0, None);
        assert!(close(plan.goals_m()[0], [4.0, 0.0]));
        // Sun behind the aPad (west): no detour.
        let plan = TransitPlan::new([0.0, 0.0], [8.0, 0.0], 4.0, Some((180.0, 20.0)));
        assert_eq!(plan.goals_m().len(), 1);
    }

    #[test]
    fn rounds_the_target_to_keep_a_low_sun_behind() {
        // Target due east, low sun due east: go abeam (north, the aPad's side), then east
        // of the target, and look back west, away from the sun.
        let mut plan = TransitPlan::new([0.0, 0.5], [8.0, 0.0], 4.0, Some((0.0, 15.0)));
        let goals = plan.goals_m().to_vec();
        assert!(close(goals[0], [8.0, 4.0]), "{goals:?}");
        assert!(close(goals[1], [12.0, 0.0]), "{goals:?}");
        let first = plan.goal([0.0, 0.5], 0.0);
        assert!(!first.last);
        let last = plan.goal([8.0, 4.2], 0.0);
        assert!(last.last, "the abeam waypoint counts as reached");
        assert!((last.target_bearing_rad + std::f32::consts::FRAC_PI_2).abs() < 0.1);
        // A high sun does not glare into the view: straight in.
        let plan = TransitPlan::new([0.0, 0.0], [8.0, 0.0], 4.0, Some((0.0, 75.0)));
        assert_eq!(plan.goals_m().len(), 1);
    }

    #[test]
    fn a_second_approach_rounds_a_glaring_sun_or_closes_in() {
        // Stopped 4 m west of the fix looking east into a low sun: round it.
        let plan = TransitPlan::reapproach([4.0, 0.0], [8.0, 0.0], 4.0, (0.0, 20.0));
        assert_eq!(plan.goals_m().len(), 2, "{:?}", plan.goals_m());
        assert!(close(plan.goals_m()[1], [12.0, 0.0]));
        // The sun behind: straight in to 0.6 × 4 m of the fix.
        let plan = TransitPlan::reapproach([4.0, 0.0], [8.0, 0.0], 4.0, (180.0, 20.0));
        assert_eq!(plan.goals_m().len(), 1);
        assert!(close(plan.goals_m()[0], [5.6, 0.0]), "{:?}", plan.goals_m());
        // A high sun ahead does not glare: straight in too.
        let plan = TransitPlan::reapproach([4.0, 0.0], [8.0, 0.0], 4.0, (0.0, 75.0));
        assert!(close(plan.goals_m()[0], [5.6, 0.0]));
    }
}
