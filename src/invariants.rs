//! What must stay true of a physical world at every step, checked by
//! [`crate::simulation::Simulation::step`] once [`crate::simulation::Simulation::watch`] is
//! called (the stress runs do): every state finite; no body above its height bound or below
//! the seabed; no body through another (a dock's prongs or shutter, a hull, the bed) beyond a
//! contact tolerance; batteries in [0, 1]; every aMussel accounted for (docked, or in the
//! area afloat, in the water or sunk, or reported lost); speeds and accelerations below
//! physical bounds. The first violation stops the run and names the time, the body and the
//! invariant.

use lagoon_fields::FieldError;
use std::collections::{BTreeSet, HashMap};

use lagoon_engine::World;
use lagoon_engine::rapier3d::prelude::{ColliderHandle, RigidBodyHandle};
use lagoon_engine::waves::GRAVITY_M_S2;
use lagoon_vessels::{AmusselId, Fleet};
use serde::{Deserialize, Serialize};

use crate::simulation::Tracked;

/// Which invariant broke.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Invariant {
    /// A pose or velocity is NaN or infinite.
    Finite,
    /// A body rose above its height bound.
    Height,
    /// A body's centre went below the seabed.
    BelowSeabed,
    /// Two bodies (or a body and the bed) overlap beyond the contact tolerance.
    Penetration,
    /// A battery left [0, 1] or is not finite.
    Battery,
    /// An aMussel left the area, not docked and not reported lost.
    Unaccounted,
    /// A body moves faster than its speed bound.
    Speed,
    /// A body accelerated beyond the acceleration bound in one step.
    Acceleration,
}

impl Invariant {
    pub fn name(self) -> &'static str {
        match self {
            Invariant::Finite => "finite",
            Invariant::Height => "height",
            Invariant::BelowSeabed => "below_seabed",
            Invariant::Penetration => "penetration",
            Invariant::Battery => "battery",
            Invariant::Unaccounted => "unaccounted",
            Invariant::Speed => "speed",
            Invariant::Acceleration => "acceleration",
        }
    }
}

/// The first broken invariant of a run.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Violation {
    /// Simulated time of the step that broke it (s) and the step's number.
    pub time_s: f64,
    pub step: u64,
    /// The body (its log name; `seabed` for the bed).
    pub body: String,
    pub invariant: Invariant,
    /// What was seen against what is allowed.
    pub detail: String,
}

impl std::fmt::Display for Violation {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "invariant `{}` broken at t = {:.2} s (step {}) by {}: {}",
            self.invariant.name(),
            self.time_s,
            self.step,
            self.body,
            self.detail
        )
    }
}

/// The bounds the invariants hold bodies to (a scenario's `invariants: (...)`; fields left
/// out keep their defaults).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Bounds {
    /// Height allowed above the higher of a body's start and still water, beyond the
    /// highest crest the wavefield can make (`Σ aᵢ`) (m).
    pub height_margin_m: f32,
    /// How far a body's centre may be below the seabed (m); negative: how far above it the
    /// centre must stay.
    pub seabed_tolerance_m: f32,
    /// Deepest overlap of two colliders (m).
    pub penetration_m: f32,
    /// Speed allowed beyond the fall speed from a body's start height (m/s).
    pub speed_m_s: f32,
    /// Angular speed (rad/s).
    pub angular_rad_s: f32,
    /// Change of velocity over one step divided by the step (m/s²).
    pub acceleration_m_s2: f32,
    /// How far outside the area's bounding box an aMussel may be (m).
    pub area_margin_m: f32,
}

impl Default for Bounds {
    fn default() -> Self {
        Self {
            height_margin_m: 3.0,
            seabed_tolerance_m: 0.1,
            penetration_m: 0.05,
            speed_m_s: 5.0,
            angular_rad_s: 20.0,
            acceleration_m_s2: 200.0,
            area_margin_m: 10.0,
        }
    }
}

impl Bounds {
    /// Checks every bound is finite and in range; returns the field and what was expected.
    pub fn validate(&self) -> Result<(), FieldError> {
        let positive = [
            ("height_margin_m", self.height_margin_m),
            ("penetration_m", self.penetration_m),
            ("speed_m_s", self.speed_m_s),
            ("angular_rad_s", self.angular_rad_s),
            ("acceleration_m_s2", self.acceleration_m_s2),
            ("area_margin_m", self.area_margin_m),
        ];
        for (field, v) in positive {
            if !(v.is_finite() && v > 0.0) {
                return Err(FieldError::new(field, format!("a positive bound, got {v}")));
            }
        }
        let t = self.seabed_tolerance_m;
        if !(t.is_finite() && (-1.0..=10.0).contains(&t)) {
            return Err(FieldError::new(
                "seabed_tolerance_m",
                format!("a tolerance in [−1, 10] m, got {t}"),
            ));
        }
        Ok(())
    }
}

/// The largest values seen of what the bounds limit, to show how close a run came.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct Extremes {
    pub height_above_start_m: f32,
    pub penetration_m: f32,
    pub speed_m_s: f32,
    pub angular_rad_s: f32,
    pub acceleration_m_s2: f32,
}

/// The checker: bounds, every body's start height and last velocity, aMussels reported lost.
#[derive(Clone, Debug)]
pub struct Invariants {
    pub bounds: Bounds,
    start_z: HashMap<RigidBodyHandle, f32>,
    last_velocity: HashMap<RigidBodyHandle, [f32; 3]>,
    lost: BTreeSet<AmusselId>,
    extremes: Extremes,
    steps: u64,
}

impl Invariants {
    /// A checker with `bounds`, for the `tracked` bodies of `world` as they are now (bodies
    /// that appear later start where they are first seen).
    pub fn new(bounds: Bounds, world: &World, tracked: &[Tracked]) -> Self {
        let bodies = &world.physics().bodies;
        let start_z = tracked
            .iter()
            .filter_map(|t| Some((t.handle, bodies.get(t.handle)?.translation().z)))
            .collect();
        Self {
            bounds,
            start_z,
            last_velocity: HashMap::new(),
            lost: BTreeSet::new(),
            extremes: Extremes::default(),
            steps: 0,
        }
    }

    /// aMussel `id` was reported lost by an event: it may leave the area.
    pub fn report_lost(&mut self, id: AmusselId) {
        self.lost.insert(id);
    }

    /// The largest values seen so far.
    pub fn extremes(&self) -> Extremes {
        self.extremes
    }

    /// Steps checked.
    pub fn steps(&self) -> u64 {
        self.steps
    }

    /// Checks every invariant after a step of `world`; the first one broken, if any.
    pub fn check(
        &mut self,
        world: &World,
        fleet: &Fleet,
        tracked: &[Tracked],
    ) -> Option<Violation> {
        self.steps += 1;
        let (t, step, dt) = (world.time_s(), world.steps(), world.dt_s());
        let violation = |body: &str, invariant, detail: String| {
            Some(Violation {
                time_s: t,
                step,
                body: body.to_string(),
                invariant,
                detail,
            })
        };
        let b = self.bounds;
        let crest =
            (world.wavefield().components().iter()).fold(0.0, |sum, c| sum + c.amplitude_m.abs());
        let bodies = &world.physics().bodies;
        for body in tracked {
            let Some(rb) = bodies.get(body.handle) else {
                continue;
            };
            let name = body.name.as_str();
            let p = rb.translation();
            let (v, w) = (rb.linvel(), rb.angvel());
            let q = rb.rotation();
            if !(p.is_finite() && v.is_finite() && w.is_finite() && q.is_finite()) {
                return violation(
                    name,
                    Invariant::Finite,
                    format!("position {p:?}, velocity {v:?}"),
                );
            }
            let z0 = *self.start_z.entry(body.handle).or_insert(p.z);
            let ceiling = z0.max(0.0) + crest + b.height_margin_m;
            self.extremes.height_above_start_m =
                self.extremes.height_above_start_m.max(p.z - z0.max(0.0));
            if p.z > ceiling {
                return violation(
                    name,
                    Invariant::Height,
                    format!(
                        "z = {:.3} m, bound {ceiling:.3} m (start {z0:.2} m, crest {crest:.2} m, \
                         margin {} m)",
                        p.z, b.height_margin_m
                    ),
                );
            }
            let bed = -world.seabed_depth_m(p.x, p.y);
            if p.z < bed - b.seabed_tolerance_m {
                return violation(
                    name,
                    Invariant::BelowSeabed,
                    format!(
                        "centre at z = {:.3} m, the seabed at {bed:.3} m (tolerance {} m)",
                        p.z, b.seabed_tolerance_m
                    ),
                );
            }
            let speed_bound = b.speed_m_s + (2.0 * GRAVITY_M_S2 * z0.max(0.0)).sqrt();
            let speed = v.length();
            self.extremes.speed_m_s = self.extremes.speed_m_s.max(speed);
            if speed > speed_bound {
                return violation(
                    name,
                    Invariant::Speed,
                    format!("{speed:.3} m/s, bound {speed_bound:.2} m/s"),
                );
            }
            let spin = w.length();
            self.extremes.angular_rad_s = self.extremes.angular_rad_s.max(spin);
            if spin > b.angular_rad_s {
                return violation(
                    name,
                    Invariant::Speed,
                    format!("{spin:.3} rad/s, bound {} rad/s", b.angular_rad_s),
                );
            }
            let now = [v.x, v.y, v.z];
            if let Some(last) = self.last_velocity.insert(body.handle, now) {
                let dv = (0..3)
                    .map(|i| (now[i] - last[i]).powi(2))
                    .sum::<f32>()
                    .sqrt();
                let accel = dv / dt;
                self.extremes.acceleration_m_s2 = self.extremes.acceleration_m_s2.max(accel);
                if accel > b.acceleration_m_s2 {
                    return violation(
                        name,
                        Invariant::Acceleration,
                        format!(
                            "{accel:.1} m/s² over one step, bound {} m/s²",
                            b.acceleration_m_s2
                        ),
                    );
                }
            }
        }
        if let Some(v) = self.penetration(world, fleet, tracked) {
            return Some(v);
        }
        for a in fleet.apads() {
            let charge = a.battery().charge();
            if !(charge.is_finite() && (0.0..=1.0).contains(&charge)) {
                return violation(
                    &format!("apad{}", a.id()),
                    Invariant::Battery,
                    format!("state of charge {charge}, allowed [0, 1]"),
                );
            }
        }
        let ([x0, y0], [x1, y1]) = world.config().area_bounds();
        let m = b.area_margin_m;
        for a in fleet.amussels() {
            let name = format!("amussel{}", a.id());
            let cells = a.batteries();
            for (cell, level) in [("primary", cells.primary), ("secondary", cells.secondary)] {
                if !(level.is_finite() && (0.0..=1.0).contains(&level)) {
                    return violation(
                        &name,
                        Invariant::Battery,
                        format!("{cell} battery {level}, allowed [0, 1]"),
                    );
                }
            }
            let Some(rb) = bodies.get(a.handle()) else {
                if self.lost.contains(&a.id()) {
                    continue;
                }
                return violation(&name, Invariant::Unaccounted, "its body is gone".into());
            };
            let p = rb.translation();
            let inside = (x0 - m..=x1 + m).contains(&p.x) && (y0 - m..=y1 + m).contains(&p.y);
            if !(inside || a.docked().is_some() || self.lost.contains(&a.id())) {
                return violation(
                    &name,
                    Invariant::Unaccounted,
                    format!(
                        "at ({:.1}, {:.1}) m, outside the area (x {x0}..{x1}, y {y0}..{y1} m, \
                         margin {m} m), not docked and not reported lost",
                        p.x, p.y
                    ),
                );
            }
        }
        None
    }

    /// The deepest overlap of any two colliders, if beyond the tolerance.
    fn penetration(
        &mut self,
        world: &World,
        fleet: &Fleet,
        tracked: &[Tracked],
    ) -> Option<Violation> {
        let physics = world.physics();
        let owner = |c: ColliderHandle| -> String {
            if c == world.seabed_collider() {
                return "seabed".into();
            }
            let Some(body) = physics.colliders.get(c).and_then(|c| c.parent()) else {
                return format!("collider {:?}", c.0);
            };
            if let Some(t) = tracked.iter().find(|t| t.handle == body) {
                return t.name.clone();
            }
            // The docks' shutter arms are bodies of their own.
            for a in fleet.apads() {
                if let Some(dock) = a.shutter_arms().iter().position(|&h| h == body) {
                    return format!("apad{} dock {dock} shutter", a.id());
                }
            }
            format!("an unlogged body (collider {:?})", c.0)
        };
        let mut deepest: Option<(f32, ColliderHandle, ColliderHandle)> = None;
        for pair in physics.narrow_phase.contact_pairs() {
            let Some((_, contact)) = pair.find_deepest_contact() else {
                continue;
            };
            let depth = -contact.dist;
            if deepest.is_none_or(|(d, _, _)| depth > d) {
                deepest = Some((depth, pair.collider1, pair.collider2));
            }
        }
        let (depth, c1, c2) = deepest?;
        self.extremes.penetration_m = self.extremes.penetration_m.max(depth);
        (depth > self.bounds.penetration_m).then(|| Violation {
            time_s: world.time_s(),
            step: world.steps(),
            body: owner(c1),
            invariant: Invariant::Penetration,
            detail: format!(
                "{:.3} mm into {}, tolerance {} mm",
                1e3 * depth,
                owner(c2),
                1e3 * self.bounds.penetration_m
            ),
        })
    }
}
