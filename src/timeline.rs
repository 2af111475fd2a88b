//! A scenario's timeline: what changes during a run, and when.
//!
//! `timeline: [ (at_s: 60, ramp_s: 600, set: Sea(Irregular(hs_m: 0.5, tp_s: 3.2, ...))), ... ]`
//! — each entry changes one thing at simulated time `at_s`, reaching its target over
//! `ramp_s` (0: at once): the sea state, wind and gusts, current, sun (through glare angles,
//! and below the horizon into night, where the docking loop switches to IR), the docking
//! camera's conditions (cloud, turbidity, water colour, glare, droplets and spray on the
//! Kinect tube), a fault (thruster loss, sensor dropout, aMussel drift), or floating debris
//! appearing. The world's changes are the engine's ([`lagoon_engine::conditions`]): the sea
//! stays one wavefield that physics and renderer share while it ramps. [`Timeline`] plays
//! the entries into a [`crate::simulation::Simulation`] before each step; the same seed
//! gives the same run.

use lagoon_fields::FieldError;
use std::path::{Path, PathBuf};

use lagoon_camera::render::snapshot::{DistractorKind, Environment, MAX_WAVE_COMPONENTS};
use lagoon_engine::conditions::{Ramp, validate_change};
use lagoon_engine::current::CurrentSpec;
use lagoon_engine::rapier3d::prelude::RigidBodyHandle;
use lagoon_engine::waves::WaveSpec;
use lagoon_engine::wind::WindSpec;
use lagoon_engine::{SunSpec, World, WorldChange};
use lagoon_vessels::{FaultKind, FaultSpec, VesselError};
use serde::{Deserialize, Serialize};

use crate::objects::ObjectSpec;
use crate::simulation::Tracked;

/// One entry of a scenario's timeline.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TimelineEntry {
    /// When the change starts (s of simulated time).
    pub at_s: f64,
    /// How long it takes to reach its target (s); 0 = at once. Faults and debris are
    /// instantaneous.
    #[serde(default)]
    pub ramp_s: f64,
    /// What changes.
    pub set: Change,
}

/// What a timeline entry changes.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum Change {
    /// The sea state (a `waves:` value): cross-faded over the ramp.
    Sea(WaveSpec),
    /// Wind and gusts (a `wind:` value).
    Wind(WindSpec),
    /// The current (a `current:` value).
    Current(CurrentSpec),
    /// The sun's azimuth and elevation (degrees; below 0 is night: IR).
    Sun(SunSpec),
    /// The docking camera's conditions; fields left out keep their value.
    Camera(CameraChange),
    /// A fault strikes (a `faults:` entry's `kind`).
    Fault(FaultKind),
    /// A passive object appears (an `objects:` entry), e.g. floating debris: a body in the
    /// physics, drawn by the docking camera ([`crate::objects::ObjectSpec::look`]).
    Debris(ObjectSpec),
}

impl Change {
    /// The change's name in reports and logs.
    pub fn name(&self) -> &'static str {
        match self {
            Change::Sea(_) => "sea",
            Change::Wind(_) => "wind",
            Change::Current(_) => "current",
            Change::Sun(_) => "sun",
            Change::Camera(_) => "camera",
            Change::Fault(_) => "fault",
            Change::Debris(_) => "debris",
        }
    }

    /// The engine's change, for the sea, wind, current and sun.
    fn world_change(&self) -> Option<WorldChange> {
        Some(match self {
            Change::Sea(s) => WorldChange::Sea(s.clone()),
            Change::Wind(w) => WorldChange::Wind(*w),
            Change::Current(c) => WorldChange::Current(c.clone()),
            Change::Sun(s) => WorldChange::Sun(*s),
            _ => return None,
        })
    }
}

/// New values of the docking camera's conditions (see [`Environment`]); each ramps from
/// its value when the entry starts.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CameraChange {
    /// Cloud cover, 0 (clear) to 1 (overcast).
    pub cloud_cover: Option<f32>,
    /// Beam attenuation of the water (1/m).
    pub turbidity_per_m: Option<f32>,
    /// Water body colour (linear RGB).
    pub water_rgb: Option<[f32; 3]>,
    /// Sun glare in the lens and tube, 0–2.
    pub glare_strength: Option<f32>,
    /// Rain and spray droplets on the tube, 0–1.
    pub droplets: Option<f32>,
    /// Splash blobs on the tube, 0–1.
    pub splash: Option<f32>,
    /// Fog in the air: extinction coefficient (1/m), 0–1 (visibility ≈ 3.9 / σ).
    pub fog_per_m: Option<f32>,
}

impl CameraChange {
    /// `from` with this change's values, `alpha` (0..1) of the way there.
    fn blend(&self, from: &Environment, alpha: f32) -> Environment {
        let lerp = |a: f32, b: Option<f32>| b.map_or(a, |b| a + (b - a) * alpha);
        let rgb = self.water_rgb.map_or(from.water_rgb, |to| {
            std::array::from_fn(|i| from.water_rgb[i] + (to[i] - from.water_rgb[i]) * alpha)
        });
        Environment {
            cloud_cover: lerp(from.cloud_cover, self.cloud_cover),
            turbidity_per_m: lerp(from.turbidity_per_m, self.turbidity_per_m),
            water_rgb: rgb,
            glare_strength: lerp(from.glare_strength, self.glare_strength),
            droplets: lerp(from.droplets, self.droplets),
            splash: lerp(from.splash, self.splash),
            fog_per_m: lerp(from.fog_per_m, self.fog_per_m),
            ..*from
        }
    }
}

/// Checks the timeline of a scenario with step `dt_s`, starting sea `waves` and camera
/// `camera`: ranges, ramps, one sea change at a time (the renderer holds both seas' components
/// while one ramps: at most [`MAX_WAVE_COMPONENTS`]). Faults, debris and fleet ids are
/// checked by the scenario with its own lists. Returns the field path and what was expected.
pub fn validate(
    entries: &[TimelineEntry],
    dt_s: f32,
    waves: &WaveSpec,
    camera: &Environment,
) -> Result<(), FieldError> {
    let mut sea = (waves.clone(), f64::NEG_INFINITY);
    for (i, e) in entries.iter().enumerate() {
        let at = |field: &str| format!("timeline[{i}].{field}");
        if !(e.at_s.is_finite() && e.at_s >= 0.0) {
            return Err(FieldError::new(
                at("at_s"),
                format!("a time ≥ 0 s, got {}", e.at_s),
            ));
        }
        if !(e.ramp_s.is_finite() && e.ramp_s >= 0.0) {
            return Err(FieldError::new(
                at("ramp_s"),
                format!("a ramp ≥ 0 s, got {}", e.ramp_s),
            ));
        }
        if matches!(e.set, Change::Fault(_) | Change::Debris(_)) && e.ramp_s != 0.0 {
            return Err(FieldError::new(
                at("ramp_s"),
                format!(
                    "0 for a {} (it happens at once), got {}",
                    e.set.name(),
                    e.ramp_s
                ),
            ));
        }
        if let Some(change) = e.set.world_change() {
            validate_change(&change).map_err(|e| {
                // The engine names the variant (`Sea.hs_m`); the file has `set: Sea(hs_m: …)`.
                let field = e.path.split_once('.').map_or("", |(_, f)| f);
                FieldError::new(format!("timeline[{i}].set{}", dotted(field)), e.expected)
            })?;
        }
        match &e.set {
            Change::Sea(spec) => spec
                .check_time_step(dt_s)
                .map_err(|expected| FieldError::new(at("set"), expected))?,
            Change::Camera(c) => c
                .blend(camera, 1.0)
                .validate()
                .map_err(|e| e.within("set").at("timeline", i))?,
            _ => {}
        }
    }
    let mut order: Vec<usize> = (0..entries.len()).collect();
    order.sort_by(|&a, &b| entries[a].at_s.total_cmp(&entries[b].at_s));
    for i in order {
        let e = &entries[i];
        let Change::Sea(to) = &e.set else { continue };
        if e.at_s < sea.1 {
            return Err(FieldError::new(
                format!("timeline[{i}].at_s"),
                format!(
                    "a sea change after the previous one has ended (its ramp ends at {} s), \
                     got {} s",
                    sea.1, e.at_s
                ),
            ));
        }
        let n = sea.0.component_count() + to.component_count();
        if n > MAX_WAVE_COMPONENTS {
            return Err(FieldError::new(
                format!("timeline[{i}].set"),
                format!(
                    "at most {MAX_WAVE_COMPONENTS} wave components in the two seas of a ramp \
                     (the renderer draws both), got {n}"
                ),
            ));
        }
        sea = (to.clone(), e.at_s + e.ramp_s);
    }
    Ok(())
}

fn dotted(field: &str) -> String {
    if field.is_empty() {
        String::new()
    } else {
        format!(".{field}")
    }
}

/// The timeline's faults, as the fleet's fault schedule takes them.
pub fn faults(entries: &[TimelineEntry]) -> impl Iterator<Item = (usize, FaultSpec)> + '_ {
    entries
        .iter()
        .enumerate()
        .filter_map(|(i, e)| match &e.set {
            Change::Fault(kind) => Some((
                i,
                FaultSpec {
                    at_s: e.at_s,
                    kind: kind.clone(),
                },
            )),
            _ => None,
        })
}

/// The timeline's debris objects.
pub fn debris(entries: &[TimelineEntry]) -> impl Iterator<Item = (usize, &ObjectSpec)> + '_ {
    entries
        .iter()
        .enumerate()
        .filter_map(|(i, e)| match &e.set {
            Change::Debris(object) => Some((i, object)),
            _ => None,
        })
}

/// A timeline entry that has started, for reports and plots.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Applied {
    /// Index of the entry in the scenario's `timeline`.
    pub entry: usize,
    pub at_s: f64,
    pub ramp_s: f64,
    /// What it changed (`sea`, `wind`, `current`, `sun`, `camera`, `fault`, `debris`).
    pub change: &'static str,
}

/// Plays a scenario's timeline into a running simulation.
#[derive(Clone, Debug, Default)]
pub struct Timeline {
    /// Entries in time order (equal times keep the file's order), with their index.
    entries: Vec<(usize, TimelineEntry)>,
    next: usize,
    base_dir: PathBuf,
    camera: Option<(Environment, CameraChange, Ramp)>,
}

impl Timeline {
    /// The timeline of `entries`; grid files of current changes resolve against `base_dir`.
    pub fn new(entries: &[TimelineEntry], base_dir: &Path) -> Self {
        let mut entries: Vec<(usize, TimelineEntry)> =
            entries.iter().cloned().enumerate().collect();
        entries.sort_by(|a, b| a.1.at_s.total_cmp(&b.1.at_s));
        Self {
            entries,
            next: 0,
            base_dir: base_dir.to_path_buf(),
            camera: None,
        }
    }

    /// The entries in time order, with their index in the scenario.
    pub fn entries(&self) -> impl Iterator<Item = (usize, &TimelineEntry)> {
        self.entries.iter().map(|(i, e)| (*i, e))
    }

    /// The entries that have started so far.
    pub fn applied(&self) -> impl Iterator<Item = Applied> + '_ {
        self.entries[..self.next].iter().map(|(i, e)| Applied {
            entry: *i,
            at_s: e.at_s,
            ramp_s: e.ramp_s,
            change: e.set.name(),
        })
    }

    /// Starts every entry due at the world's time (faults are the fleet's, from its
    /// schedule) and moves the camera's conditions along their ramp.
    pub fn apply_due(
        &mut self,
        world: &mut World,
        camera: &mut Environment,
        (tracked, drawn): (
            &mut Vec<Tracked>,
            &mut Vec<(RigidBodyHandle, DistractorKind, f32)>,
        ),
    ) -> Result<(), VesselError> {
        let t = world.time_s();
        while let Some((_, e)) = self.entries.get(self.next).filter(|(_, e)| e.at_s <= t) {
            if let Some(change) = e.set.world_change() {
                world.change(&change, e.ramp_s, &self.base_dir)?;
            }
            match &e.set {
                Change::Camera(c) => {
                    let ramp = Ramp {
                        start_s: t,
                        duration_s: e.ramp_s,
                    };
                    self.camera = Some((*camera, *c, ramp));
                }
                Change::Debris(object) => {
                    let handle = object.spawn(world)?;
                    tracked.push(Tracked {
                        name: object.name.clone(),
                        handle,
                    });
                    let (kind, scale) = object.look();
                    drawn.push((handle, kind, scale));
                }
                _ => {}
            }
            self.next += 1;
        }
        if let Some((from, change, ramp)) = &self.camera {
            *camera = change.blend(from, ramp.fraction(t));
            if ramp.ended(t) {
                self.camera = None;
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_camera_change_ramps_the_fields_it_gives_and_keeps_the_rest() {
        let from = Environment::default();
        let change = CameraChange {
            fog_per_m: Some(0.2),
            droplets: Some(0.5),
            ..CameraChange::default()
        };
        let half = change.blend(&from, 0.5);
        assert!((half.fog_per_m - 0.1).abs() < 1e-6, "{}", half.fog_per_m);
        assert!((half.droplets - 0.25).abs() < 1e-6);
        assert_eq!(half.turbidity_per_m, from.turbidity_per_m);
        assert_eq!(change.blend(&from, 1.0).fog_per_m, 0.2);
        // Out of range: named where it is written.
        let entries = [TimelineEntry {
            at_s: 1.0,
            ramp_s: 0.0,
            set: Change::Camera(CameraChange {
                fog_per_m: Some(2.0),
                ..CameraChange::default()
            }),
        }];
        let FieldError {
            path: field,
            expected,
        } = validate(&entries, 0.01, &WaveSpec::Calm, &from).unwrap_err();
        assert_eq!(field, "timeline[0].set.fog_per_m");
        assert!(expected.contains("[0, 1]"), "{expected}");
    }
}
