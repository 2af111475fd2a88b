//! The water surface mesh: a static polar grid around the camera, denser near it and
//! towards the view direction, displaced on the GPU by the engine's wavefield.
//!
//! A vertex is `(r, θ, spacing)`: ground range from the camera's foot point (m), azimuth
//! relative to the camera's heading (rad) and local vertex spacing (m). Rings are spaced
//! uniformly in depression angle below the horizon as seen from [`NOMINAL_HEIGHT_M`]
//! (`r = h / tan δ`, δ from [`NEAR_DEPRESSION_DEG`] to [`FAR_DEPRESSION_DEG`]), so each ring
//! step covers about the same number of image rows, near or far; azimuths are packed around
//! the heading (`θ = 0.55 t + 0.65 t⁵`, `t ∈ [−1, 1]`, ±69°: the view's footprint spans ±40°
//! at the image corners, the rest is margin for roll).
//! The vertex shader fades out wave components too short for the local grid spacing
//! (full amplitude while `k · spacing < π/2`, none beyond `π`) to avoid aliasing; where the
//! grid resolves a component the rendered surface is the physics' surface.

use bytemuck::{Pod, Zeroable};

use super::snapshot::{MAX_WAVE_COMPONENTS, WaveState};

/// Camera height above the still water the ring spacing is designed for (m).
pub const NOMINAL_HEIGHT_M: f32 = 0.6;
/// Depression angle of the innermost ring (degrees below the horizon).
pub const NEAR_DEPRESSION_DEG: f32 = 80.0;
/// Depression angle of the outermost ring (degrees): ≈ 1.7 km out, a fifth of a pixel
/// below the horizon; the sky pass fills the rest.
pub const FAR_DEPRESSION_DEG: f32 = 0.02;
/// Number of rings.
pub const RINGS: u32 = 150;
/// Number of azimuth columns.
pub const COLUMNS: u32 = 96;

/// The grid's vertices `(r, θ, spacing)` and triangle indices.
pub fn polar_grid() -> (Vec<[f32; 3]>, Vec<u32>) {
    let (near, far) = (
        NEAR_DEPRESSION_DEG.to_radians(),
        FAR_DEPRESSION_DEG.to_radians(),
    );
    let step = (near - far) / (RINGS - 1) as f32;
    let mut vertices = Vec::with_capacity((RINGS * COLUMNS) as usize);
    for i in 0..RINGS {
        let delta = near - step * i as f32;
        let r = NOMINAL_HEIGHT_M / delta.tan();
        // dr/dδ = h / sin²δ.
        let radial = NOMINAL_HEIGHT_M / delta.sin().powi(2) * step;
        for j in 0..COLUMNS {
            let t = 2.0 * j as f32 / (COLUMNS - 1) as f32 - 1.0;
            let dtheta_dt = 0.55 + 3.25 * t.powi(4);
            let spacing = radial.max(r * dtheta_dt * 2.0 / (COLUMNS - 1) as f32);
            vertices.push([r, 0.55 * t + 0.65 * t.powi(5), spacing]);
        }
    }
    let mut indices = Vec::with_capacity(((RINGS - 1) * (COLUMNS - 1) * 6) as usize);
    for i in 0..RINGS - 1 {
        for j in 0..COLUMNS - 1 {
            let a = i * COLUMNS + j;
            let (b, c, d) = (a + 1, a + COLUMNS, a + COLUMNS + 1);
            indices.extend_from_slice(&[a, c, b, b, c, d]);
        }
    }
    (vertices, indices)
}

/// GPU layout of the wave components: per component `(k cos β, k sin β, a, k)` and
/// `(cos ψ, sin ψ, 0, 0)`; `count` in the first word of the header.
#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable)]
pub struct WaveUniform {
    /// `[count, 0, 0, 0]`.
    pub header: [u32; 4],
    /// `(k cos β, k sin β, a, k)` (rad/m, rad/m, m, rad/m).
    pub spatial: [[f32; 4]; MAX_WAVE_COMPONENTS],
    /// `(cos ψ, sin ψ, 0, 0)`.
    pub temporal: [[f32; 4]; MAX_WAVE_COMPONENTS],
}

impl WaveUniform {
    /// Packs a validated wave state.
    pub fn new(waves: &WaveState) -> Self {
        let mut u = Self::zeroed();
        u.header[0] = waves.components.len() as u32;
        for (i, (c, &[cp, sp])) in waves
            .components
            .iter()
            .zip(&waves.temporal_phases)
            .enumerate()
        {
            let (s, co) = c.direction_rad.sin_cos();
            let k = c.wavenumber_rad_m;
            u.spatial[i] = [k * co, k * s, c.amplitude_m, k];
            u.temporal[i] = [cp, sp, 0.0, 0.0];
        }
        u
    }
}
