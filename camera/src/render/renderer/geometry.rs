//! The vertex buffers: the polar water grid the wave pre-pass displaces, and the objects'
//! vertices (rebuilt each frame) with their surface elevations.

use wgpu::util::DeviceExt;

use super::buffer;
use crate::render::meshes::Vertex;
use crate::render::water::polar_grid;

/// Bytes per water vertex written by the wave pre-pass: two `vec4<f32>`.
pub(super) const WATER_VERTEX_BYTES: u64 = 32;
/// Most object vertices a frame may have.
pub(super) const OBJECT_VERTEX_CAPACITY: u64 = 1 << 16;

pub(super) struct Geometry {
    /// The still-water grid (read by the wave pre-pass).
    pub water_grid: wgpu::Buffer,
    /// The displaced surface the pre-pass writes, and its triangle indices.
    pub water_surface: wgpu::Buffer,
    pub water_vertex_count: u32,
    pub water_indices: wgpu::Buffer,
    pub water_index_count: u32,
    /// This frame's object vertices, and the water elevation at each (pre-pass output).
    pub object_vertices: wgpu::Buffer,
    pub object_eta: wgpu::Buffer,
}

impl Geometry {
    pub fn new(device: &wgpu::Device) -> Self {
        let (grid, indices) = polar_grid();
        let computed = wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::VERTEX;
        Self {
            water_grid: device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some("water-grid"),
                contents: bytemuck::cast_slice(&grid),
                usage: wgpu::BufferUsages::STORAGE,
            }),
            water_surface: buffer(
                device,
                "water-surface",
                grid.len() as u64 * WATER_VERTEX_BYTES,
                computed,
            ),
            water_vertex_count: grid.len() as u32,
            water_indices: device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some("water-indices"),
                contents: bytemuck::cast_slice(&indices),
                usage: wgpu::BufferUsages::INDEX,
            }),
            water_index_count: indices.len() as u32,
            object_vertices: buffer(
                device,
                "object-vertices",
                OBJECT_VERTEX_CAPACITY * size_of::<Vertex>() as u64,
                wgpu::BufferUsages::VERTEX
                    | wgpu::BufferUsages::STORAGE
                    | wgpu::BufferUsages::COPY_DST,
            ),
            object_eta: buffer(device, "object-eta", OBJECT_VERTEX_CAPACITY * 4, computed),
        }
    }
}
