//! Mission primitives (thesis §2.4.1): guidance laws turning a task and the navigation
//! estimate into a body-frame speed reference `ν* = [u* v* r*]` for the speed controller,
//! plus the hooks the docking controller needs (a direct speed reference, an open-loop
//! wrench). The aPad is omnidirectional: it translates towards its goals and holds its
//! heading (yaw control is independent).

use lagoon_engine::angles::wrap_pi;
use lagoon_fields::FieldError;
use serde::{Deserialize, Serialize};

use crate::navigation::NavEstimate;

/// Tuning of the guidance laws.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct GuidanceParams {
    /// Position gain of Hold and of the approach at the end of GoTo (1/s). *assumed*
    pub position_gain_1_s: f32,
    /// Largest speed while holding position (m/s). *assumed*
    pub hold_max_speed_m_s: f32,
    /// Heading gain (1/s). *assumed*
    pub heading_gain_1_s: f32,
    /// Largest yaw-rate reference (rad/s). *assumed*
    pub max_yaw_rate_rad_s: f32,
    /// Cross-track gain of line following (1/s). *assumed*
    pub cross_track_gain_1_s: f32,
}

impl Default for GuidanceParams {
    fn default() -> Self {
        Self {
            position_gain_1_s: 0.5,
            hold_max_speed_m_s: 0.3,
            heading_gain_1_s: 1.0,
            max_yaw_rate_rad_s: 0.5,
            cross_track_gain_1_s: 0.5,
        }
    }
}

impl GuidanceParams {
    /// Checks ranges; returns the field and what was expected.
    pub fn validate(&self) -> Result<(), FieldError> {
        let positive = [
            ("position_gain_1_s", self.position_gain_1_s),
            ("hold_max_speed_m_s", self.hold_max_speed_m_s),
            ("heading_gain_1_s", self.heading_gain_1_s),
            ("max_yaw_rate_rad_s", self.max_yaw_rate_rad_s),
            ("cross_track_gain_1_s", self.cross_track_gain_1_s),
        ];
        for (name, v) in positive {
            if !(v.is_finite() && v > 0.0) {
                return Err(FieldError::new(
                    name,
                    format!("a positive, finite number, got {v}"),
                ));
            }
        }
        Ok(())
    }
}

/// What an aPad is asked to do.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub enum Primitive {
    /// Thrusters off; drift.
    Idle,
    /// Open-loop body-frame wrench `[X Y N]` (N, N, N·m), bypassing the speed controller.
    Wrench { tau: [f32; 3] },
    /// Body-frame speed reference `[u v r]` over ground (m/s, m/s, rad/s).
    Velocity { nu: [f32; 3] },
    /// Body-frame speed reference `[u v r]` through the water (relative to the surface
    /// current), as the hull's speed log measures it: the visual servo's hook, so a target
    /// floating in the same water is approached as in still water. *assumed*: a speed log.
    VelocityThroughWater { nu: [f32; 3] },
    /// Go to a point at `speed_m_s`; arrived within `victory_radius_m`, then hold there.
    GoTo {
        target_m: [f32; 2],
        speed_m_s: f32,
        victory_radius_m: f32,
    },
    /// Dynamic positioning at a point and heading (rad, from east counter-clockwise).
    Hold {
        target_m: [f32; 2],
        heading_rad: f32,
    },
    /// Keep within a watch circle of `radius_m` around `target_m`, as a waiting or
    /// charging aPad does: thrusters off while the estimate is inside it; once outside,
    /// back towards the target at `speed_m_s` until within [`LOITER_RETURN_FRACTION`] of
    /// the radius, then off again. Status `Holding` while drifting inside, `Running` while
    /// returning. The heading is left to drift; a return keeps the heading it starts with.
    Loiter {
        target_m: [f32; 2],
        radius_m: f32,
        speed_m_s: f32,
    },
    /// Follow the segment `from_m → to_m` at `speed_m_s`; arrived within `victory_radius_m`
    /// of `to_m`, then hold there.
    LineFollow {
        from_m: [f32; 2],
        to_m: [f32; 2],
        speed_m_s: f32,
        victory_radius_m: f32,
    },
}

/// Where a [`Primitive::Loiter`] return ends: this fraction of the watch radius from its
/// target.
pub const LOITER_RETURN_FRACTION: f32 = 0.25;

/// From the estimated position to `target` (m, world).
fn offset(target: [f32; 2], est: &NavEstimate) -> [f32; 2] {
    [target[0] - est.position_m[0], target[1] - est.position_m[1]]
}

/// Body-frame speed reference for approaching over dock `dock` (eqs. 2.8, 2.9):
/// `[u v]* = R(α) [u_ref 0]ᵀ` with `α = dock·π/2`, and yaw rate `r_ref`.
pub fn dock_speed_reference(dock: usize, u_ref_m_s: f32, r_ref_rad_s: f32) -> [f32; 3] {
    let (s, c) = crate::geometry::dock_angle_rad(dock).sin_cos();
    [c * u_ref_m_s, s * u_ref_m_s, r_ref_rad_s]
}

/// Progress of the current primitive.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
pub enum PrimitiveStatus {
    /// Idle, wrench or velocity primitives: nothing to reach.
    Open,
    /// On the way.
    Running,
    /// Within the victory radius (and now holding there).
    Arrived,
    /// Holding position.
    Holding,
}

/// What the guidance asks of the lower layers.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum GuidanceOutput {
    /// No thrust.
    Off,
    /// Open-loop wrench (body frame).
    Wrench([f32; 3]),
    /// Speed reference over ground for the PI controller (body frame).
    Speed([f32; 3]),
    /// Speed reference through the water for the PI controller (body frame).
    SpeedThroughWater([f32; 3]),
}

/// Guidance state of one aPad: the active primitive and its progress.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Guidance {
    /// Tuning.
    pub params: GuidanceParams,
    primitive: Primitive,
    status: PrimitiveStatus,
    heading_ref_rad: f32,
}

impl Guidance {
    /// Idle guidance.
    pub fn new(params: GuidanceParams, heading_rad: f32) -> Self {
        Self {
            params,
            primitive: Primitive::Idle,
            status: PrimitiveStatus::Open,
            heading_ref_rad: heading_rad,
        }
    }

    /// Starts `primitive`; GoTo and LineFollow keep the heading the aPad has now.
    pub fn set(&mut self, primitive: Primitive, heading_now_rad: f32) {
        self.heading_ref_rad = match primitive {
            Primitive::Hold { heading_rad, .. } => heading_rad,
            _ => heading_now_rad,
        };
        self.status = match primitive {
            Primitive::GoTo { .. } | Primitive::LineFollow { .. } => PrimitiveStatus::Running,
            Primitive::Hold { .. } | Primitive::Loiter { .. } => PrimitiveStatus::Holding,
            _ => PrimitiveStatus::Open,
        };
        self.primitive = primitive;
    }

    /// The active primitive.
    pub fn primitive(&self) -> Primitive {
        self.primitive
    }

    /// Its progress.
    pub fn status(&self) -> PrimitiveStatus {
        self.status
    }

    fn body_speed(&self, v_world: [f32; 2], est: &NavEstimate) -> [f32; 3] {
        let (s, c) = est.heading_rad.sin_cos();
        let p = &self.params;
        let r = (p.heading_gain_1_s * wrap_pi(self.heading_ref_rad - est.heading_rad))
            .clamp(-p.max_yaw_rate_rad_s, p.max_yaw_rate_rad_s);
        [
            c * v_world[0] + s * v_world[1],
            -s * v_world[0] + c * v_world[1],
            r,
        ]
    }

    /// Towards `target` at `speed_m_s`, slowing in with the position gain.
    fn towards(&self, target: [f32; 2], speed_m_s: f32, est: &NavEstimate) -> [f32; 3] {
        let d = offset(target, est);
        let dist = d[0].hypot(d[1]);
        let speed = speed_m_s.min(self.params.position_gain_1_s * dist);
        let v = [d[0] / dist.max(1e-6) * speed, d[1] / dist.max(1e-6) * speed];
        self.body_speed(v, est)
    }

    fn hold(&self, target: [f32; 2], est: &NavEstimate) -> [f32; 3] {
        let p = &self.params;
        let d = offset(target, est);
        let mut v = [p.position_gain_1_s * d[0], p.position_gain_1_s * d[1]];
        let n = v[0].hypot(v[1]);
        if n > p.hold_max_speed_m_s {
            v = [
                v[0] * p.hold_max_speed_m_s / n,
                v[1] * p.hold_max_speed_m_s / n,
            ];
        }
        self.body_speed(v, est)
    }

    /// One guidance step from the estimate.
    pub fn output(&mut self, est: &NavEstimate) -> GuidanceOutput {
        let p = self.params;
        match self.primitive {
            Primitive::Idle => GuidanceOutput::Off,
            Primitive::Wrench { tau } => GuidanceOutput::Wrench(tau),
            Primitive::Velocity { nu } => GuidanceOutput::Speed(nu),
            Primitive::VelocityThroughWater { nu } => GuidanceOutput::SpeedThroughWater(nu),
            Primitive::Hold { target_m, .. } => GuidanceOutput::Speed(self.hold(target_m, est)),
            Primitive::GoTo {
                target_m,
                speed_m_s,
                victory_radius_m,
            } => {
                let [dx, dy] = offset(target_m, est);
                let dist = dx.hypot(dy);
                if self.status == PrimitiveStatus::Running && dist <= victory_radius_m {
                    self.status = PrimitiveStatus::Arrived;
                }
                if self.status == PrimitiveStatus::Arrived {
                    return GuidanceOutput::Speed(self.hold(target_m, est));
                }
                GuidanceOutput::Speed(self.towards(target_m, speed_m_s, est))
            }
            Primitive::Loiter {
                target_m,
                radius_m,
                speed_m_s,
            } => {
                let [dx, dy] = offset(target_m, est);
                let dist = dx.hypot(dy);
                match self.status {
                    PrimitiveStatus::Holding if dist > radius_m => {
                        self.status = PrimitiveStatus::Running;
                        self.heading_ref_rad = est.heading_rad;
                    }
                    PrimitiveStatus::Running if dist <= LOITER_RETURN_FRACTION * radius_m => {
                        self.status = PrimitiveStatus::Holding;
                    }
                    _ => {}
                }
                if self.status == PrimitiveStatus::Running {
                    GuidanceOutput::Speed(self.towards(target_m, speed_m_s, est))
                } else {
                    GuidanceOutput::Off
                }
            }
            Primitive::LineFollow {
                from_m,
                to_m,
                speed_m_s,
                victory_radius_m,
            } => {
                let seg = [to_m[0] - from_m[0], to_m[1] - from_m[1]];
                let len = seg[0].hypot(seg[1]).max(1e-6);
                let t = [seg[0] / len, seg[1] / len];
                let n = [-t[1], t[0]];
                let rel = [est.position_m[0] - from_m[0], est.position_m[1] - from_m[1]];
                let along = rel[0] * t[0] + rel[1] * t[1];
                let cross = rel[0] * n[0] + rel[1] * n[1];
                let [dx, dy] = offset(to_m, est);
                let to_go = dx.hypot(dy);
                if self.status == PrimitiveStatus::Running && to_go <= victory_radius_m {
                    self.status = PrimitiveStatus::Arrived;
                }
                if self.status == PrimitiveStatus::Arrived {
                    return GuidanceOutput::Speed(self.hold(to_m, est));
                }
                let u = speed_m_s
                    .min(p.position_gain_1_s * (len - along).max(0.0))
                    .max(0.05);
                let w = (-p.cross_track_gain_1_s * cross).clamp(-speed_m_s, speed_m_s);
                GuidanceOutput::Speed(
                    self.body_speed([u * t[0] + w * n[0], u * t[1] + w * n[1]], est),
                )
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dock_speed_reference_rotates_surge_onto_the_dock_axis() {
        let [u, v, r] = dock_speed_reference(1, 0.25, 0.1);
        assert!(u.abs() < 1e-6 && (v - 0.25).abs() < 1e-6 && r == 0.1);
        let [u, v, _] = dock_speed_reference(2, 0.25, 0.0);
        assert!((u + 0.25).abs() < 1e-6 && v.abs() < 1e-6);
    }

    #[test]
    fn loiter_is_off_inside_its_circle_and_returns_to_a_quarter_of_it() {
        let mut g = Guidance::new(GuidanceParams::default(), 0.0);
        let loiter = Primitive::Loiter {
            target_m: [10.0, 0.0],
            radius_m: 2.0,
            speed_m_s: 0.3,
        };
        g.set(loiter, 0.0);
        let at = |x: f32| NavEstimate {
            position_m: [x, 0.0],
            ..NavEstimate::default()
        };
        // Inside: off, however close to the edge.
        for x in [10.0, 11.0, 11.99] {
            assert_eq!(g.output(&at(x)), GuidanceOutput::Off, "at x = {x}");
            assert_eq!(g.status(), PrimitiveStatus::Holding);
        }
        // Out: back towards the target at the loiter's speed, until within 0.5 m of it.
        for x in [12.5, 11.0, 10.6] {
            let GuidanceOutput::Speed([u, v, _]) = g.output(&at(x)) else {
                panic!("not returning at x = {x}");
            };
            assert!(
                (u + 0.3).abs() < 1e-6 && v.abs() < 1e-6,
                "u {u} v {v} at x = {x}"
            );
            assert_eq!(g.status(), PrimitiveStatus::Running);
        }
        assert_eq!(g.output(&at(10.4)), GuidanceOutput::Off);
        assert_eq!(g.status(), PrimitiveStatus::Holding);
        assert_eq!(g.output(&at(11.5)), GuidanceOutput::Off);
    }
}
