//! [`WorldSnapshot`]: the plain data the world hands the renderer each camera tick.
//!
//! Frames: world ENU (x east, y north, z up, still water at z = 0), metres, radians.
//! Body frames: x forward, y left, z up. Rotations are unit quaternions `[x, y, z, w]`.

use lagoon_engine::SunSpec;
use lagoon_engine::rapier3d::glamx::glam::{Quat, Vec3};
use lagoon_engine::waves::{WaveComponent, Wavefield};
use lagoon_fields::FieldError;
use rand::Rng;
use serde::{Deserialize, Serialize};

use super::error::RenderError;

/// Most wave components the GPU evaluates; more are rejected by [`WorldSnapshot::validate`].
pub const MAX_WAVE_COMPONENTS: usize = 64;
/// Most aMussels per snapshot.
pub const MAX_MUSSELS: usize = 32;

/// A rigid pose `world_from_body`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Pose {
    /// Body origin in the world frame (m).
    pub position_m: [f32; 3],
    /// Body-to-world rotation, unit quaternion `[x, y, z, w]`.
    pub rotation_xyzw: [f32; 4],
}

impl Pose {
    /// A pose at `position_m` turned by `yaw_rad` about world z, tilted by `roll_rad` (about
    /// body x) and `pitch_rad` (about body y).
    pub fn from_position_rpy(
        position_m: [f32; 3],
        roll_rad: f32,
        pitch_rad: f32,
        yaw_rad: f32,
    ) -> Self {
        let q = Quat::from_rotation_z(yaw_rad)
            * Quat::from_rotation_y(pitch_rad)
            * Quat::from_rotation_x(roll_rad);
        Self {
            position_m,
            rotation_xyzw: q.to_array(),
        }
    }

    /// Rotation as a glam quaternion (normalised).
    pub fn rotation(&self) -> Quat {
        Quat::from_array(self.rotation_xyzw).normalize()
    }

    /// Position as a glam vector (m).
    pub fn position(&self) -> Vec3 {
        Vec3::from_array(self.position_m)
    }

    /// Maps a body-frame point (m) to the world frame.
    pub fn transform_point(&self, p_body: Vec3) -> Vec3 {
        self.position() + self.rotation() * p_body
    }

    fn is_finite(&self) -> bool {
        self.position_m
            .iter()
            .chain(&self.rotation_xyzw)
            .all(|v| v.is_finite())
            && Quat::from_array(self.rotation_xyzw).length() > 0.5
    }
}

/// One aPad.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct ApadState {
    /// Hull pose; origin at the centre of the hull's bottom face (the frame of
    /// [`lagoon_vessels::geometry`]).
    pub world_from_body: Pose,
    /// Shutter arm state per dock, 0 = open, 1 = closed.
    pub shutter_closed: [f32; 4],
}

/// One aMussel.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct MusselState {
    /// Identifier reported in the labels.
    pub id: u32,
    /// Body pose; origin on the axis at the top of the main body cylinder, z up the axis
    /// (the frame of [`lagoon_vessels::geometry`]).
    pub world_from_body: Pose,
}

/// The Kinect on its pan mechanism.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct CameraState {
    /// Index into [`WorldSnapshot::apads`] of the aPad carrying the camera.
    pub apad: usize,
    /// Pan angle (rad) from the bow, counter-clockwise seen from above; dock `i` is at `i·π/2`.
    pub pan_rad: f32,
    /// Camera angular velocity in the optical frame (x right, y down, z forward; rad/s),
    /// used for motion blur over the exposure time.
    pub angular_velocity_rad_s: [f32; 3],
}

/// The sea state at the snapshot's instant, exactly as the physics evaluates it.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct WaveState {
    /// The wavefield's components.
    pub components: Vec<WaveComponent>,
    /// `(cos ψ_i, sin ψ_i)` per component at the snapshot time.
    pub temporal_phases: Vec<[f32; 2]>,
}

impl WaveState {
    /// The state of `wavefield` at time `t_s` (s).
    pub fn of(wavefield: &Wavefield, t_s: f64) -> Self {
        let clock = wavefield.at_time(t_s);
        Self {
            components: wavefield.components().to_vec(),
            temporal_phases: clock
                .temporal_phases()
                .iter()
                .map(|&(c, s)| [c, s])
                .collect(),
        }
    }
}

/// Lighting, water optics and sensor conditions.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Environment {
    /// Cloud cover, 0 (clear) to 1 (overcast): dims the sun, greys and brightens the sky.
    pub cloud_cover: f32,
    /// Beam attenuation coefficient of the water (1/m): 1 clear, 4 a typical lagoon, 10 murky.
    pub turbidity_per_m: f32,
    /// Water body colour (linear RGB reflectance of the water column).
    pub water_rgb: [f32; 3],
    /// Strength of sun glare scattered in the lens and the plexiglass tube, 0–2.
    pub glare_strength: f32,
    /// Water droplets on the tube, 0 (dry) to 1 (covered).
    pub droplets: f32,
    /// Splash blobs on the tube after waves, 0 to 1.
    pub splash: f32,
    /// Seed of the droplet/splash layout on the tube (stable across frames).
    pub tube_seed: u64,
    /// Vignetting strength, 0 (none) to 1 (strong).
    pub vignetting: f32,
    /// Exposure time (s), for motion blur; 0 disables it.
    pub exposure_s: f32,
    /// Extinction coefficient of fog or haze in the air (1/m): each pixel's radiance is
    /// attenuated by exp(−σ·d) over its distance d and the horizon sky's light scattered in
    /// (Koschmieder: visibility ≈ 3.9 / σ, so 0.1 is 39 m). 0 (clear air, the default and
    /// every training frame) leaves the image unchanged.
    #[serde(default)]
    pub fog_per_m: f32,
}

impl Default for Environment {
    fn default() -> Self {
        Self {
            cloud_cover: 0.2,
            turbidity_per_m: 4.0,
            water_rgb: [0.02, 0.05, 0.045],
            glare_strength: 1.0,
            droplets: 0.0,
            splash: 0.0,
            tube_seed: 0,
            vignetting: 0.3,
            exposure_s: 0.0,
            fog_per_m: 0.0,
        }
    }
}

impl Environment {
    /// Checks every range the renderer relies on.
    pub fn validate(&self) -> Result<(), FieldError> {
        let ranges = [
            ("cloud_cover", self.cloud_cover, 0.0, 1.0),
            ("turbidity_per_m", self.turbidity_per_m, 0.0, 20.0),
            ("water_rgb[0]", self.water_rgb[0], 0.0, 1.0),
            ("water_rgb[1]", self.water_rgb[1], 0.0, 1.0),
            ("water_rgb[2]", self.water_rgb[2], 0.0, 1.0),
            ("glare_strength", self.glare_strength, 0.0, 2.0),
            ("droplets", self.droplets, 0.0, 1.0),
            ("splash", self.splash, 0.0, 1.0),
            ("vignetting", self.vignetting, 0.0, 1.0),
            ("exposure_s", self.exposure_s, 0.0, 0.1),
            ("fog_per_m", self.fog_per_m, 0.0, 1.0),
        ];
        for (field, v, lo, hi) in ranges {
            if !(lo..=hi).contains(&v) {
                return Err(FieldError::new(
                    field,
                    format!("a value in [{lo}, {hi}], got {v}"),
                ));
            }
        }
        Ok(())
    }

    /// Conditions drawn from `rng` the way the detector's training frames draw them (the
    /// dataset generator calls this): cloud cover, turbidity, water colour, glare, droplets,
    /// splash (more likely and stronger in higher seas of significant height `hs_m`, m),
    /// the tube's droplet layout, vignetting and, with `blur`, an exposure time of
    /// 5–30 ms, so that a turning camera smears.
    pub fn random(rng: &mut impl Rng, hs_m: f32, blur: bool) -> Self {
        let green = rng.random::<f32>();
        Self {
            cloud_cover: rng.random::<f32>().powi(2),
            turbidity_per_m: rng.random_range(1.5..8.0),
            water_rgb: [
                0.02 + 0.02 * green,
                0.04 + 0.04 * green,
                0.05 - 0.01 * green,
            ],
            glare_strength: rng.random_range(0.4..1.6),
            droplets: if rng.random::<f32>() < 0.4 {
                rng.random_range(0.0..0.7)
            } else {
                0.0
            },
            splash: if hs_m > 0.15 && rng.random::<f32>() < 0.5 {
                (rng.random::<f32>() * hs_m * 2.0).min(1.0)
            } else {
                0.0
            },
            tube_seed: rng.random(),
            vignetting: rng.random_range(0.0..0.6),
            exposure_s: if blur {
                rng.random_range(0.005..0.03)
            } else {
                0.0
            },
            // No fog in the training draw: fog is a stress condition (the timeline's).
            fog_per_m: 0.0,
        }
    }
}

/// Kinds of clutter that are not aMussels.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum DistractorKind {
    /// A flat piece of floating wood (≈ 0.4 × 0.1 m).
    Debris,
    /// A green lily pad (Ø ≈ 0.3 m).
    LilyPad,
    /// A red mooring buoy (Ø ≈ 0.3 m): red like a cap, but not retro-reflective.
    RedBuoy,
    /// A grey pontoon (≈ 4 × 1.5 m).
    Pontoon,
}

/// One distractor; its body origin is at its waterline centre.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Distractor {
    /// Which object.
    pub kind: DistractorKind,
    /// Its pose.
    pub world_from_body: Pose,
    /// Uniform scale (1 = nominal size).
    pub scale: f32,
}

/// Everything the renderer draws for one frame.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct WorldSnapshot {
    /// Simulation time (s); informational, the waves come as temporal phases.
    pub time_s: f64,
    /// The camera.
    pub camera: CameraState,
    /// All aPads.
    pub apads: Vec<ApadState>,
    /// All aMussels.
    pub mussels: Vec<MusselState>,
    /// Sea state.
    pub waves: WaveState,
    /// Sun direction.
    pub sun: SunSpec,
    /// Lighting, water and sensor conditions.
    pub environment: Environment,
    /// Clutter.
    pub distractors: Vec<Distractor>,
}

impl WorldSnapshot {
    /// Checks counts and ranges before rendering.
    pub fn validate(&self) -> Result<(), RenderError> {
        let bad = |field: &'static str, expected: String| {
            Err(RenderError::InvalidSnapshot { field, expected })
        };
        if self.camera.apad >= self.apads.len() {
            return bad(
                "camera.apad",
                format!(
                    "an index below {}, got {}",
                    self.apads.len(),
                    self.camera.apad
                ),
            );
        }
        if self.waves.components.len() != self.waves.temporal_phases.len() {
            return bad(
                "waves.temporal_phases",
                format!(
                    "one per component ({}), got {}",
                    self.waves.components.len(),
                    self.waves.temporal_phases.len()
                ),
            );
        }
        if self.waves.components.len() > MAX_WAVE_COMPONENTS {
            return bad(
                "waves.components",
                format!(
                    "at most {MAX_WAVE_COMPONENTS}, got {}",
                    self.waves.components.len()
                ),
            );
        }
        if self.mussels.len() > MAX_MUSSELS {
            return bad(
                "mussels",
                format!("at most {MAX_MUSSELS}, got {}", self.mussels.len()),
            );
        }
        let poses_ok = self.apads.iter().all(|a| a.world_from_body.is_finite())
            && self.mussels.iter().all(|m| m.world_from_body.is_finite())
            && self
                .distractors
                .iter()
                .all(|d| d.world_from_body.is_finite() && d.scale.is_finite() && d.scale > 0.0);
        if !poses_ok {
            return bad("poses", "finite positions and non-zero quaternions".into());
        }
        if !(self.camera.pan_rad.is_finite()
            && self.sun.azimuth_deg.is_finite()
            && self.sun.elevation_deg.is_finite())
        {
            return bad("camera.pan_rad / sun", "finite angles".into());
        }
        self.environment
            .validate()
            .or_else(|e| bad("environment", e.to_string()))
    }
}
