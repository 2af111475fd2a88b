//! The off-screen renderer: a compute pre-pass evaluating the wavefield at every water-grid
//! and object vertex, one scene pass (objects, then water blended over them) into an HDR
//! target and an object-id target, an optional unoccluded-cap id pass for the labels, and a
//! full-screen post pass producing the packed 8-bit sensor image; all read back through
//! staging buffers. Pipelines and buffers are created once and reused for every frame.
//!
//! Cost on CPU rasterisers (lavapipe): vertex stages run on one thread while compute and
//! fragment work is spread over all cores, hence the wave pre-pass; both sides of every
//! shader branch are executed, so the shaders avoid work behind branches; the post pass
//! visits only the droplets listed for each pixel's 32 × 32 px cell.
//!
//! Parts: [`targets`] (render targets, staging and readback), [`uniforms`] (the per-frame
//! uniforms and their buffers), [`geometry`] (water grid and object vertex buffers),
//! [`pipelines`] (layouts, bind groups, pipelines).

mod geometry;
mod pipelines;
mod targets;
mod uniforms;

use lagoon_engine::rapier3d::glamx::glam::Vec3;

use super::context::GpuContext;
use super::error::RenderError;
use super::kinect::{CameraPose, Intrinsics, KinectModel, Sensor};
use super::lighting::Lighting;
use super::meshes::MeshBuilder;
use super::snapshot::WorldSnapshot;
use geometry::{Geometry, OBJECT_VERTEX_CAPACITY};
use pipelines::{Bindings, Layouts, Pipelines};
use targets::{Staging, Targets};
use uniforms::{Uniforms, View};

/// A cap (or any object) still counts as seen through the water while no more than this
/// depth of water lies above it (m); in turbid lagoon water it is then faint but visible.
pub const VISIBLE_DEPTH_M: f32 = 0.05;

/// One rendered sensor frame.
#[derive(Clone, Debug, PartialEq)]
pub struct Frame {
    /// Which camera.
    pub sensor: Sensor,
    /// Its intrinsics.
    pub intrinsics: Intrinsics,
    /// Its pose.
    pub camera: CameraPose,
    /// Row-major pixels: RGB8 (3 bytes per pixel) for [`Sensor::Rgb`], L8 for [`Sensor::Ir`].
    pub pixels: Vec<u8>,
    /// Ground-truth passes, when requested.
    pub ground_truth: Option<IdPasses>,
}

/// Per-pixel object ids ([`super::meshes::object_id`]), row-major.
#[derive(Clone, Debug, PartialEq)]
pub struct IdPasses {
    /// The scene pass: what each pixel shows (water hides what is under it).
    pub scene: Vec<u32>,
    /// The caps alone, nothing occluding them: what each cap would cover if unoccluded.
    pub caps_unoccluded: Vec<u32>,
}

/// The headless Kinect renderer. Reuse one per thread for all frames.
pub struct Renderer {
    gpu: GpuContext,
    kinect: KinectModel,
    targets: Targets,
    staging: Staging,
    uniforms: Uniforms,
    geometry: Geometry,
    pipelines: Pipelines,
    bindings: Bindings,
    mesh: MeshBuilder,
}

/// Object vertices of one frame: the caps' come first, so that the cap pass draws a prefix.
#[derive(Clone, Copy)]
struct ObjectCounts {
    caps: u32,
    all: u32,
}

pub(super) fn buffer(
    device: &wgpu::Device,
    label: &str,
    size: u64,
    usage: wgpu::BufferUsages,
) -> wgpu::Buffer {
    device.create_buffer(&wgpu::BufferDescriptor {
        label: Some(label),
        size,
        usage,
        mapped_at_creation: false,
    })
}

/// A colour attachment cleared to `clear` and stored.
fn color(
    view: &wgpu::TextureView,
    clear: wgpu::Color,
) -> Option<wgpu::RenderPassColorAttachment<'_>> {
    Some(wgpu::RenderPassColorAttachment {
        view,
        depth_slice: None,
        resolve_target: None,
        ops: wgpu::Operations {
            load: wgpu::LoadOp::Clear(clear),
            store: wgpu::StoreOp::Store,
        },
    })
}

/// A depth attachment cleared to 0 (reversed depth); the scene's depth is kept for the post
/// pass (fog), the caps' is not needed.
fn depth(
    view: &wgpu::TextureView,
    store: wgpu::StoreOp,
) -> Option<wgpu::RenderPassDepthStencilAttachment<'_>> {
    Some(wgpu::RenderPassDepthStencilAttachment {
        view,
        depth_ops: Some(wgpu::Operations {
            load: wgpu::LoadOp::Clear(0.0),
            store,
        }),
        stencil_ops: None,
    })
}

impl Renderer {
    /// Opens the GPU and builds pipelines and buffers for 640 × 480 frames.
    pub fn new(kinect: KinectModel) -> Result<Self, RenderError> {
        let gpu = GpuContext::new()?;
        let device = &gpu.device;
        let targets = Targets::new(device);
        let uniforms = Uniforms::new(device);
        let geometry = Geometry::new(device);
        let layouts = Layouts::new(device);
        let pipelines = Pipelines::new(device, &layouts);
        let bindings = layouts.bind(device, &uniforms, &geometry, &targets);
        Ok(Self {
            kinect,
            staging: Staging::new(device),
            targets,
            uniforms,
            geometry,
            pipelines,
            bindings,
            mesh: MeshBuilder::default(),
            gpu,
        })
    }
    /// The Kinect model in use.
    pub fn kinect(&self) -> &KinectModel {
        &self.kinect
    }
    /// Name, driver and backend of the adapter.
    pub fn adapter_label(&self) -> String {
        self.gpu.adapter_label()
    }

    /// Renders `sensor`'s view of `snapshot`. `noise_seed` drives the sensor noise; with
    /// `ground_truth` the id passes are read back too. Identical inputs give identical bytes
    /// on the same adapter.
    pub fn render(
        &mut self,
        snapshot: &WorldSnapshot,
        sensor: Sensor,
        noise_seed: u64,
        ground_truth: bool,
    ) -> Result<Frame, RenderError> {
        snapshot.validate()?;
        let intrinsics = self.kinect.intrinsics(sensor);
        let camera = self.kinect.camera_pose(snapshot, sensor);
        let env = &snapshot.environment;
        let lighting = Lighting::new(&snapshot.sun, env, sensor);
        let cloud_seed = (env.tube_seed as u32) ^ 0x5bd1_e995;
        let light = lighting.uniform(env, sensor, Vec3::from_array(camera.position_m), cloud_seed);
        let objects = self.build_objects(snapshot)?;

        let queue = &self.gpu.queue;
        self.uniforms.write(
            queue,
            &View {
                snapshot,
                sensor,
                intrinsics: &intrinsics,
                camera: &camera,
                lighting: &lighting,
                light: &light,
                noise_seed,
                counts: (self.geometry.water_vertex_count, objects.all),
            },
        );
        queue.write_buffer(
            &self.geometry.object_vertices,
            0,
            bytemuck::cast_slice(&self.mesh.vertices),
        );

        let device = &self.gpu.device;
        let mut encoder = device.create_command_encoder(&wgpu::CommandEncoderDescriptor {
            label: Some("frame"),
        });
        self.wave_pass(&mut encoder, objects);
        let [r, g, b, _] = light.water;
        let water = wgpu::Color {
            r: f64::from(r),
            g: f64::from(g),
            b: f64::from(b),
            a: 1.0,
        };
        self.scene_pass(&mut encoder, sensor, objects, water, ground_truth);
        if ground_truth {
            self.cap_pass(&mut encoder, objects);
        }
        self.post_pass(&mut encoder, sensor);
        self.staging.copy(&mut encoder, &self.targets, ground_truth);
        queue.submit([encoder.finish()]);

        let (pixels, ground_truth) = self.staging.read(device, sensor, ground_truth)?;
        Ok(Frame {
            sensor,
            intrinsics,
            camera,
            pixels,
            ground_truth,
        })
    }

    /// Builds this frame's object vertices: caps first (the cap pass draws that prefix), then
    /// aMussel bodies, aPads and distractors.
    fn build_objects(&mut self, snapshot: &WorldSnapshot) -> Result<ObjectCounts, RenderError> {
        self.mesh.vertices.clear();
        for (i, m) in snapshot.mussels.iter().enumerate() {
            self.mesh.cap(i, m);
        }
        let caps = self.mesh.vertices.len() as u32;
        for (i, m) in snapshot.mussels.iter().enumerate() {
            self.mesh.mussel_body(i, m);
        }
        for apad in &snapshot.apads {
            self.mesh.apad(apad);
        }
        for d in &snapshot.distractors {
            self.mesh.distractor(d);
        }
        let vertex_count = self.mesh.vertices.len() as u64;
        if vertex_count > OBJECT_VERTEX_CAPACITY {
            return Err(RenderError::InvalidSnapshot {
                field: "distractors",
                expected: format!(
                    "at most {OBJECT_VERTEX_CAPACITY} object vertices, got {vertex_count}"
                ),
            });
        }
        Ok(ObjectCounts {
            caps,
            all: vertex_count as u32,
        })
    }

    /// The compute pre-pass: the wavefield at every water-grid and object vertex.
    fn wave_pass(&self, encoder: &mut wgpu::CommandEncoder, objects: ObjectCounts) {
        let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
            label: Some("waves"),
            timestamp_writes: None,
        });
        pass.set_bind_group(0, &self.bindings.scene, &[]);
        pass.set_bind_group(1, &self.bindings.wave, &[]);
        pass.set_pipeline(&self.pipelines.water_waves);
        pass.dispatch_workgroups(self.geometry.water_vertex_count.div_ceil(64), 1, 1);
        if objects.all > 0 {
            pass.set_pipeline(&self.pipelines.object_waves);
            pass.dispatch_workgroups(objects.all.div_ceil(64), 1, 1);
        }
    }

    /// The scene pass into the HDR, id and depth targets (cleared to the water's body
    /// colour): objects, the lowered water-id surface with `ground_truth`, the water blended
    /// over them, then the sky where nothing was drawn.
    fn scene_pass(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        sensor: Sensor,
        objects: ObjectCounts,
        water: wgpu::Color,
        ground_truth: bool,
    ) {
        let pipelines = self.pipelines.for_sensor(sensor);
        let geometry = &self.geometry;
        let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("scene"),
            color_attachments: &[
                color(&self.targets.hdr, water),
                color(&self.targets.id_view, wgpu::Color::TRANSPARENT),
            ],
            depth_stencil_attachment: depth(&self.targets.depth, wgpu::StoreOp::Store),
            timestamp_writes: None,
            occlusion_query_set: None,
            multiview_mask: None,
        });
        pass.set_bind_group(0, &self.bindings.scene, &[]);
        if objects.all > 0 {
            pass.set_pipeline(&pipelines.object);
            pass.set_vertex_buffer(0, geometry.object_vertices.slice(..));
            pass.set_vertex_buffer(1, geometry.object_eta.slice(..));
            pass.draw(0..objects.all, 0..1);
        }
        pass.set_vertex_buffer(0, geometry.water_surface.slice(..));
        pass.set_index_buffer(geometry.water_indices.slice(..), wgpu::IndexFormat::Uint32);
        if ground_truth {
            pass.set_pipeline(&self.pipelines.water_id);
            pass.draw_indexed(0..geometry.water_index_count, 0, 0..1);
        }
        pass.set_pipeline(&pipelines.water);
        pass.draw_indexed(0..geometry.water_index_count, 0, 0..1);
        pass.set_pipeline(&pipelines.sky);
        pass.draw(0..3, 0..1);
    }

    /// The unoccluded-cap id pass (for the labels).
    fn cap_pass(&self, encoder: &mut wgpu::CommandEncoder, objects: ObjectCounts) {
        let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("caps"),
            color_attachments: &[color(&self.targets.cap_id_view, wgpu::Color::TRANSPARENT)],
            depth_stencil_attachment: depth(&self.targets.cap_depth, wgpu::StoreOp::Discard),
            timestamp_writes: None,
            occlusion_query_set: None,
            multiview_mask: None,
        });
        if objects.caps > 0 {
            pass.set_bind_group(0, &self.bindings.scene, &[]);
            pass.set_pipeline(&self.pipelines.caps);
            pass.set_vertex_buffer(0, self.geometry.object_vertices.slice(..));
            pass.set_vertex_buffer(1, self.geometry.object_eta.slice(..));
            pass.draw(0..objects.caps, 0..1);
        }
    }

    /// The full-screen post pass: fog, lens and tube effects and the sensor, into the packed
    /// 8-bit output.
    fn post_pass(&self, encoder: &mut wgpu::CommandEncoder, sensor: Sensor) {
        let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("post"),
            color_attachments: &[color(&self.targets.output_view, wgpu::Color::TRANSPARENT)],
            depth_stencil_attachment: None,
            timestamp_writes: None,
            occlusion_query_set: None,
            multiview_mask: None,
        });
        pass.set_pipeline(&self.pipelines.for_sensor(sensor).post);
        pass.set_bind_group(0, &self.bindings.post, &[]);
        pass.draw(0..3, 0..1);
    }
}
