//! The per-frame uniforms (camera, lighting, waves, post) and their buffers, with the
//! constant material table.

use bytemuck::{Pod, Zeroable};
use lagoon_engine::rapier3d::glamx::glam::Vec3;
use lagoon_engine::rng::RngStreams;
use rand::Rng;
use wgpu::util::DeviceExt;

use super::{VISIBLE_DEPTH_M, buffer};
use crate::render::kinect::{CameraPose, HEIGHT, Intrinsics, Sensor, WIDTH};
use crate::render::lighting::{Lighting, LightingUniform};
use crate::render::meshes::{MATERIALS, Material};
use crate::render::snapshot::WorldSnapshot;
use crate::render::water::WaveUniform;

/// Droplet and splash slots in the post uniform (two 32-bit cell masks hold them).
const MAX_DROPLETS: usize = 48;
/// Side of the post pass's droplet cells (px).
const DROP_CELL_PX: u32 = 32;
const DROP_CELLS_X: u32 = WIDTH.div_ceil(DROP_CELL_PX);
const DROP_CELLS: usize = (DROP_CELLS_X * HEIGHT.div_ceil(DROP_CELL_PX)) as usize;
/// Sensor full well (e⁻) and read noise (e⁻ rms) of the RGB and IR cameras.
const RGB_NOISE: (f32, f32) = (6000.0, 6.0);
const IR_NOISE: (f32, f32) = (3000.0, 8.0);

#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable)]
struct CameraUniform {
    view_proj: [[f32; 4]; 4],
    position: [f32; 4],
    rot: [[f32; 4]; 3],
    intrinsics: [f32; 4],
    params: [f32; 4],
    counts: [u32; 4],
}

#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable)]
struct PostUniform {
    intrinsics: [f32; 4],
    size: [u32; 4],
    sensor: [f32; 4],
    glare: [f32; 4],
    blur: [f32; 4],
    sun_cam: [f32; 4],
    droplets: [[f32; 4]; MAX_DROPLETS],
    drop_cells: [[u32; 4]; DROP_CELLS / 2],
}

/// One frame's view: what the uniforms are made from.
pub(super) struct View<'a> {
    pub snapshot: &'a WorldSnapshot,
    pub sensor: Sensor,
    pub intrinsics: &'a Intrinsics,
    pub camera: &'a CameraPose,
    pub lighting: &'a Lighting,
    pub light: &'a LightingUniform,
    pub noise_seed: u64,
    /// Vertices of the water grid and of the objects this frame.
    pub counts: (u32, u32),
}

/// The uniform buffers of the scene and post passes.
pub(super) struct Uniforms {
    pub camera: wgpu::Buffer,
    pub lighting: wgpu::Buffer,
    pub waves: wgpu::Buffer,
    pub post: wgpu::Buffer,
    /// The constant material table ([`MATERIALS`], padded to 16).
    pub materials: wgpu::Buffer,
}

impl Uniforms {
    pub fn new(device: &wgpu::Device) -> Self {
        let uniform = wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST;
        let mut table = [Material::zeroed(); 16];
        table[..MATERIALS.len()].copy_from_slice(&MATERIALS);
        Self {
            camera: buffer(device, "camera", size_of::<CameraUniform>() as u64, uniform),
            lighting: buffer(
                device,
                "lighting",
                size_of::<LightingUniform>() as u64,
                uniform,
            ),
            waves: buffer(device, "waves", size_of::<WaveUniform>() as u64, uniform),
            post: buffer(device, "post", size_of::<PostUniform>() as u64, uniform),
            materials: device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some("materials"),
                contents: bytemuck::cast_slice(&table),
                usage: wgpu::BufferUsages::UNIFORM,
            }),
        }
    }

    /// Writes the camera, lighting, wave and post uniforms of `view`.
    pub fn write(&self, queue: &wgpu::Queue, view: &View<'_>) {
        let (k, camera) = (view.intrinsics, view.camera);
        let cam_pos = Vec3::from_array(camera.position_m);
        let axis = camera.rotation().z_axis;
        let view_proj = k.clip_from_optical() * camera.view();
        let r = camera.rotation();
        let rot = [r.x_axis, r.y_axis, r.z_axis];
        let cam_u = CameraUniform {
            view_proj: view_proj.to_cols_array_2d(),
            position: cam_pos.extend(axis.y.atan2(axis.x)).to_array(),
            rot: rot.map(|c| c.extend(0.0).to_array()),
            intrinsics: [k.fx, k.fy, k.cx, k.cy],
            params: [VISIBLE_DEPTH_M, 0.0, 0.0, 0.0],
            counts: [view.counts.0, view.counts.1, 0, 0],
        };
        queue.write_buffer(&self.camera, 0, bytemuck::bytes_of(&cam_u));
        queue.write_buffer(&self.lighting, 0, bytemuck::bytes_of(view.light));
        queue.write_buffer(
            &self.waves,
            0,
            bytemuck::bytes_of(&WaveUniform::new(&view.snapshot.waves)),
        );
        queue.write_buffer(&self.post, 0, bytemuck::bytes_of(&post_uniform(view)));
    }
}

/// The post pass's sensor, glare, motion-blur and droplet parameters for `view`.
fn post_uniform(view: &View<'_>) -> PostUniform {
    let (snapshot, sensor, k, lighting) =
        (view.snapshot, view.sensor, view.intrinsics, view.lighting);
    let env = &snapshot.environment;
    let r = view.camera.rotation();
    let sun_cam = r.transpose() * lighting.sun_dir;
    let sun_level = match sensor {
        Sensor::Rgb => lighting.sun_rgb.y,
        Sensor::Ir => lighting.sun_ir,
    } / 2.6;
    let g = env.glare_strength;
    let mut droplets = [[0.0f32; 4]; MAX_DROPLETS];
    let mut drop_cells = [[0u32; 4]; DROP_CELLS / 2];
    let mut rng = RngStreams::new(env.tube_seed).stream("tube");
    let n_drops = (env.droplets * 36.0).round() as usize;
    let n_splash = (env.splash * 8.0).round() as usize;
    for (i, slot) in droplets.iter_mut().take(n_drops + n_splash).enumerate() {
        let splash = i >= n_drops;
        let radius = if splash {
            rng.random_range(40.0..110.0)
        } else {
            rng.random_range(5.0..20.0)
        };
        *slot = [
            rng.random_range(0.0..WIDTH as f32),
            rng.random_range(0.0..HEIGHT as f32),
            radius,
            if splash { 1.0 } else { 0.0 },
        ];
        mark_droplet_cells(&mut drop_cells, i, *slot);
    }
    // Motion blur: rotation about optical y moves the image along x, about x along −y.
    let [wx, wy, _] = snapshot.camera.angular_velocity_rad_s;
    let blur = [k.fx * wy * env.exposure_s, -k.fy * wx * env.exposure_s];
    let blur_len = (blur[0] * blur[0] + blur[1] * blur[1]).sqrt();
    let taps = if blur_len > 1.0 {
        (blur_len / 2.0).ceil().clamp(2.0, 12.0)
    } else {
        1.0
    };
    let (full_well, read_noise) = if sensor == Sensor::Rgb {
        RGB_NOISE
    } else {
        IR_NOISE
    };
    let noise_seed = view.noise_seed;
    PostUniform {
        intrinsics: [k.fx, k.fy, k.cx, k.cy],
        size: [
            WIDTH,
            HEIGHT,
            hash_u32((noise_seed ^ (noise_seed >> 32)) as u32),
            0,
        ],
        sensor: [lighting.exposure, full_well, read_noise, 0.0],
        glare: [g * sun_level, 0.35 * g * sun_level, g, env.vignetting],
        blur: [blur[0], blur[1], taps, env.fog_per_m],
        sun_cam: sun_cam.extend(lighting.sun_visibility).to_array(),
        droplets,
        drop_cells,
    }
}

/// Sets droplet `i`'s bit in every droplet cell its disc `[x, y, radius, _]` (px) may touch;
/// one pixel of margin keeps the test conservative.
fn mark_droplet_cells(cells: &mut [[u32; 4]; DROP_CELLS / 2], i: usize, [x, y, r, _]: [f32; 4]) {
    let size = DROP_CELL_PX as f32;
    let reach = r + 1.0;
    let range = |c: f32, n: u32| {
        let lo = ((c - reach) / size).floor().max(0.0) as u32;
        let hi = (((c + reach) / size).floor() as u32).min(n - 1);
        lo..=hi
    };
    for cy in range(y, HEIGHT.div_ceil(DROP_CELL_PX)) {
        for cx in range(x, DROP_CELLS_X) {
            // Distance from the disc's centre to the cell's rectangle.
            let dx = (cx as f32 * size - x)
                .max(x - (cx + 1) as f32 * size)
                .max(0.0);
            let dy = (cy as f32 * size - y)
                .max(y - (cy + 1) as f32 * size)
                .max(0.0);
            if dx * dx + dy * dy < reach * reach {
                let cell = (cy * DROP_CELLS_X + cx) as usize;
                let word = (cell % 2) * 2 + i / 32;
                cells[cell / 2][word] |= 1 << (i % 32);
            }
        }
    }
}

/// The shaders' `hash_u32` (common.wgsl), for values hashed once per frame on the CPU.
fn hash_u32(x: u32) -> u32 {
    let mut h = (x ^ 61) ^ (x >> 16);
    h = h.wrapping_mul(9);
    h ^= h >> 4;
    h = h.wrapping_mul(0x27d4_eb2d);
    h ^ (h >> 15)
}
