//! The frame's render targets and the staging buffers they are read back through.

use super::IdPasses;
use super::buffer;
use crate::render::error::RenderError;
use crate::render::kinect::{HEIGHT, Sensor, WIDTH};

pub(super) const HDR_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba16Float;
pub(super) const ID_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::R32Uint;
/// The post pass's output: RGBA8 packed in one `u32` per pixel.
pub(super) const OUTPUT_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::R32Uint;
pub(super) const DEPTH_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Depth32Float;
/// Bytes of one 640 × 480 target of 32-bit texels.
const IMAGE_BYTES: u64 = WIDTH as u64 * HEIGHT as u64 * 4;

/// The 640 × 480 targets: the scene pass's HDR colour, object ids and depth (kept for the
/// post pass's fog), the unoccluded-cap id pass and its depth, and the post pass's output.
pub(super) struct Targets {
    pub hdr: wgpu::TextureView,
    pub output: wgpu::Texture,
    pub output_view: wgpu::TextureView,
    pub id: wgpu::Texture,
    pub id_view: wgpu::TextureView,
    pub depth: wgpu::TextureView,
    pub cap_id: wgpu::Texture,
    pub cap_id_view: wgpu::TextureView,
    pub cap_depth: wgpu::TextureView,
}

impl Targets {
    pub fn new(device: &wgpu::Device) -> Self {
        let attach = wgpu::TextureUsages::RENDER_ATTACHMENT;
        let sampled = wgpu::TextureUsages::TEXTURE_BINDING;
        let copy = wgpu::TextureUsages::COPY_SRC;
        let hdr = target(device, "hdr", HDR_FORMAT, attach | sampled);
        let id = target(device, "id", ID_FORMAT, attach | copy);
        let cap_id = target(device, "cap-id", ID_FORMAT, attach | copy);
        let output = target(device, "output", OUTPUT_FORMAT, attach | copy);
        Self {
            hdr: hdr.create_view(&Default::default()),
            output_view: output.create_view(&Default::default()),
            output,
            id_view: id.create_view(&Default::default()),
            id,
            // Sampled by the post pass: each pixel's distance, for fog.
            depth: target(device, "depth", DEPTH_FORMAT, attach | sampled)
                .create_view(&Default::default()),
            cap_id_view: cap_id.create_view(&Default::default()),
            cap_id,
            cap_depth: target(device, "cap-depth", DEPTH_FORMAT, attach)
                .create_view(&Default::default()),
        }
    }
}

fn target(
    device: &wgpu::Device,
    label: &str,
    format: wgpu::TextureFormat,
    usage: wgpu::TextureUsages,
) -> wgpu::Texture {
    device.create_texture(&wgpu::TextureDescriptor {
        label: Some(label),
        size: wgpu::Extent3d {
            width: WIDTH,
            height: HEIGHT,
            depth_or_array_layers: 1,
        },
        mip_level_count: 1,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format,
        usage,
        view_formats: &[],
    })
}

/// Mappable copies of the output and, with ground truth, of both id targets.
pub(super) struct Staging {
    pixels: wgpu::Buffer,
    ids: wgpu::Buffer,
    caps: wgpu::Buffer,
}

impl Staging {
    pub fn new(device: &wgpu::Device) -> Self {
        let readback = wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST;
        Self {
            pixels: buffer(device, "staging-pixels", IMAGE_BYTES, readback),
            ids: buffer(device, "staging-ids", IMAGE_BYTES, readback),
            caps: buffer(device, "staging-caps", IMAGE_BYTES, readback),
        }
    }

    /// Records the copies of `targets` into the staging buffers.
    pub fn copy(&self, encoder: &mut wgpu::CommandEncoder, targets: &Targets, ground_truth: bool) {
        copy_target(encoder, &targets.output, &self.pixels);
        if ground_truth {
            copy_target(encoder, &targets.id, &self.ids);
            copy_target(encoder, &targets.cap_id, &self.caps);
        }
    }

    /// Waits for the submitted copies and reads them: `sensor`'s pixels (RGB8 or L8) and,
    /// with `ground_truth`, the id passes.
    pub fn read(
        &self,
        device: &wgpu::Device,
        sensor: Sensor,
        ground_truth: bool,
    ) -> Result<(Vec<u8>, Option<IdPasses>), RenderError> {
        let mut buffers = vec![&self.pixels];
        if ground_truth {
            buffers.extend([&self.ids, &self.caps]);
        }
        map_for_reading(device, &buffers)?;
        // RGBA8 in each little-endian u32: keep RGB, or the grey value of IR.
        let pixels = read_mapped(&self.pixels, |rgba| match sensor {
            Sensor::Rgb => {
                let mut rgb = Vec::with_capacity(rgba.len() / 4 * 3);
                for px in rgba.chunks_exact(4) {
                    rgb.extend_from_slice(&px[..3]);
                }
                rgb
            }
            Sensor::Ir => rgba.chunks_exact(4).map(|px| px[0]).collect(),
        })?;
        let ids = if ground_truth {
            let words = |b: &[u8]| bytemuck::cast_slice::<u8, u32>(b).to_vec();
            Some(IdPasses {
                scene: read_mapped(&self.ids, words)?,
                caps_unoccluded: read_mapped(&self.caps, words)?,
            })
        } else {
            None
        };
        Ok((pixels, ids))
    }
}

fn copy_target(
    encoder: &mut wgpu::CommandEncoder,
    texture: &wgpu::Texture,
    staging: &wgpu::Buffer,
) {
    encoder.copy_texture_to_buffer(
        wgpu::TexelCopyTextureInfo {
            texture,
            mip_level: 0,
            origin: wgpu::Origin3d::ZERO,
            aspect: wgpu::TextureAspect::All,
        },
        wgpu::TexelCopyBufferInfo {
            buffer: staging,
            layout: wgpu::TexelCopyBufferLayout {
                offset: 0,
                bytes_per_row: Some(WIDTH * 4),
                rows_per_image: Some(HEIGHT),
            },
        },
        wgpu::Extent3d {
            width: WIDTH,
            height: HEIGHT,
            depth_or_array_layers: 1,
        },
    );
}

/// Maps the staging buffers for reading and waits until they are.
fn map_for_reading(device: &wgpu::Device, buffers: &[&wgpu::Buffer]) -> Result<(), RenderError> {
    let (tx, rx) = std::sync::mpsc::channel();
    for b in buffers {
        let tx = tx.clone();
        b.map_async(wgpu::MapMode::Read, .., move |r| {
            // The receiver outlives the poll below; a send error cannot happen.
            let _ = tx.send(r);
        });
    }
    drop(tx);
    device
        .poll(wgpu::PollType::wait_indefinitely())
        .map_err(|e| RenderError::Readback(e.to_string()))?;
    for result in rx.iter() {
        result.map_err(|e| RenderError::Readback(e.to_string()))?;
    }
    Ok(())
}

/// `take` of a mapped staging buffer's bytes; unmaps it.
fn read_mapped<T>(buffer: &wgpu::Buffer, take: impl FnOnce(&[u8]) -> T) -> Result<T, RenderError> {
    let view = buffer
        .get_mapped_range(..)
        .map_err(|e| RenderError::Readback(e.to_string()))?;
    let out = take(&view);
    drop(view);
    buffer.unmap();
    Ok(out)
}
