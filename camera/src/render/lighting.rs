//! Sun, sky, water-body and sensor figures of one frame, computed on the CPU from the
//! snapshot and shared by the scene and post shaders.
//!
//! Radiometry is relative: a white Lambertian surface under a high clear-sky sun has
//! radiance ≈ 1, which the exposure maps to the upper part of the 8-bit range.

use bytemuck::{Pod, Zeroable};
use lagoon_engine::SunSpec;
use lagoon_engine::rapier3d::glamx::glam::Vec3;

use super::kinect::Sensor;
use super::snapshot::Environment;

/// Direct solar irradiance of a clear sky, outside the atmosphere's attenuation (relative).
const SUN_IRRADIANCE: f32 = 2.6;
/// Radiance of the sun's disc relative to its irradiance (HDR; saturates any exposure).
const SUN_DISC_RADIANCE: f32 = 3000.0;
/// Kinect projector radiant intensity (relative): a white surface 1 m away ≈ 1.
pub const PROJECTOR_INTENSITY: f32 = 1.2;

/// GPU layout of the lighting uniform (see `shaders/common.wgsl`).
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
pub struct LightingUniform {
    sun_dir: [f32; 4],
    sun_irr: [f32; 4],
    sky_zenith: [f32; 4],
    sky_horizon: [f32; 4],
    pub(crate) water: [f32; 4],
    projector: [f32; 4],
    mode: [u32; 4],
}

/// The lighting of one frame.
#[derive(Clone, Copy, Debug)]
pub struct Lighting {
    /// Unit vector towards the sun (world).
    pub sun_dir: Vec3,
    /// Direct sun irradiance, linear RGB, after atmosphere and clouds.
    pub sun_rgb: Vec3,
    /// Direct sun irradiance in the IR band.
    pub sun_ir: f32,
    /// Sky radiance at the zenith and the horizon, linear RGB.
    pub sky_zenith: Vec3,
    /// Sky radiance at the horizon, linear RGB.
    pub sky_horizon: Vec3,
    /// IR sky radiance.
    pub sky_ir: f32,
    /// Sun visibility 0..1 (twilight and clouds), scaling glare.
    pub sun_visibility: f32,
    /// Upwelling radiance of the water body, linear RGB.
    pub water_body: Vec3,
    /// Exposure gain mapping radiance to the sensor's full well.
    pub exposure: f32,
}

fn smoothstep(e0: f32, e1: f32, x: f32) -> f32 {
    let t = ((x - e0) / (e1 - e0)).clamp(0.0, 1.0);
    t * t * (3.0 - 2.0 * t)
}

impl Lighting {
    /// Lighting for a sun position and environment.
    pub fn new(sun: &SunSpec, env: &Environment, sensor: Sensor) -> Self {
        let (el, az) = (sun.elevation_deg.to_radians(), sun.azimuth_deg.to_radians());
        let sun_dir = Vec3::new(el.cos() * az.cos(), el.cos() * az.sin(), el.sin());
        let day = smoothstep(-6.0, 4.0, sun.elevation_deg);
        // Kasten–Young air mass; Rayleigh-like per-channel optical depth.
        let h = sun.elevation_deg.max(0.0);
        let air_mass = 1.0 / (h.to_radians().sin() + 0.50572 * (h + 6.07995).powf(-1.6364));
        let tau = Vec3::new(0.09, 0.16, 0.32);
        let transmit = Vec3::new(
            (-tau.x * air_mass).exp(),
            (-tau.y * air_mass).exp(),
            (-tau.z * air_mass).exp(),
        );
        let cloud = env.cloud_cover;
        let direct = day * (1.0 - 0.85 * cloud);
        let sun_rgb = SUN_IRRADIANCE * transmit * direct;
        let sun_ir = SUN_IRRADIANCE * 0.8 * (-0.05 * air_mass).exp() * direct;
        let sky_level = 0.004 + day * (0.05 + 0.25 * el.max(0.0).sin().sqrt());
        let clear_zenith = Vec3::new(0.12, 0.24, 0.55);
        let clear_horizon =
            Vec3::new(0.45, 0.50, 0.58).lerp(Vec3::new(0.8, 0.5, 0.3), 1.0 - transmit.z);
        let grey = Vec3::splat(0.55);
        let sky_zenith = clear_zenith.lerp(grey, cloud) * sky_level;
        let sky_horizon = clear_horizon.lerp(grey * 1.1, cloud) * sky_level;
        let sky_ir = 0.3 * sky_level;
        let down =
            sun_rgb * el.max(0.0).sin() + (sky_zenith + sky_horizon) * 0.5 * std::f32::consts::PI;
        let water_body = Vec3::from_array(env.water_rgb) * down / std::f32::consts::PI;
        let key = (down.y / std::f32::consts::PI).max(1e-4);
        let exposure = match sensor {
            Sensor::Rgb => (0.45 / key).clamp(0.35, 60.0),
            Sensor::Ir => 1.0,
        };
        Self {
            sun_dir,
            sun_rgb,
            sun_ir,
            sky_zenith,
            sky_horizon,
            sky_ir,
            sun_visibility: direct,
            water_body,
            exposure,
        }
    }

    /// The uniform for `sensor`, with the IR projector at `projector_m` (world).
    pub fn uniform(
        &self,
        env: &Environment,
        sensor: Sensor,
        projector_m: Vec3,
        cloud_seed: u32,
    ) -> LightingUniform {
        let ir = sensor == Sensor::Ir;
        let body = if ir { Vec3::ZERO } else { self.water_body };
        LightingUniform {
            sun_dir: self.sun_dir.extend(SUN_DISC_RADIANCE).to_array(),
            sun_irr: self.sun_rgb.extend(self.sun_ir).to_array(),
            sky_zenith: self.sky_zenith.extend(self.sky_ir).to_array(),
            sky_horizon: self.sky_horizon.extend(env.cloud_cover).to_array(),
            water: body.extend(env.turbidity_per_m).to_array(),
            projector: projector_m
                .extend(if ir { PROJECTOR_INTENSITY } else { 0.0 })
                .to_array(),
            mode: [u32::from(ir), cloud_seed, 0, 0],
        }
    }
}
