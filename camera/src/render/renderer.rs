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

use bytemuck::{Pod, Zeroable};
use lagoon_engine::rapier3d::glamx::glam::Vec3;
use lagoon_engine::rng::RngStreams;
use rand::Rng;
use wgpu::util::DeviceExt;

use super::context::GpuContext;
use super::error::RenderError;
use super::kinect::{CameraPose, HEIGHT, Intrinsics, KinectModel, NEAR_M, Sensor, WIDTH};
use super::lighting::{Lighting, LightingUniform};
use super::meshes::{MATERIALS, Material, MeshBuilder, Vertex};
use super::snapshot::WorldSnapshot;
use super::water::{WaveUniform, polar_grid};

const HDR_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba16Float;
const ID_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::R32Uint;
/// The post pass's output: RGBA8 packed in one `u32` per pixel.
const OUTPUT_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::R32Uint;
const DEPTH_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Depth32Float;
/// A cap (or any object) still counts as seen through the water while no more than this
/// depth of water lies above it (m); in turbid lagoon water it is then faint but visible.
pub const VISIBLE_DEPTH_M: f32 = 0.05;
/// Droplet and splash slots in the post uniform (two 32-bit cell masks hold them).
const MAX_DROPLETS: usize = 48;
/// Side of the post pass's droplet cells (px).
const DROP_CELL_PX: u32 = 32;
const DROP_CELLS_X: u32 = WIDTH.div_ceil(DROP_CELL_PX);
const DROP_CELLS: usize = (DROP_CELLS_X * HEIGHT.div_ceil(DROP_CELL_PX)) as usize;
/// Sensor full well (e⁻) and read noise (e⁻ rms) of the RGB and IR cameras.
const RGB_NOISE: (f32, f32) = (6000.0, 6.0);
const IR_NOISE: (f32, f32) = (3000.0, 8.0);

const SCENE_WGSL: &str = concat!(
    include_str!("shaders/common.wgsl"),
    include_str!("shaders/scene.wgsl")
);
const POST_WGSL: &str = concat!(
    include_str!("shaders/common.wgsl"),
    include_str!("shaders/post.wgsl")
);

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

struct Targets {
    hdr: wgpu::TextureView,
    output: wgpu::Texture,
    output_view: wgpu::TextureView,
    id: wgpu::Texture,
    id_view: wgpu::TextureView,
    depth: wgpu::TextureView,
    cap_id: wgpu::Texture,
    cap_id_view: wgpu::TextureView,
    cap_depth: wgpu::TextureView,
}

/// The pipelines whose fragment shaders depend on the sensor (`IR_SENSOR` in the shaders).
struct SensorPipelines {
    object: wgpu::RenderPipeline,
    water: wgpu::RenderPipeline,
    sky: wgpu::RenderPipeline,
    post: wgpu::RenderPipeline,
}

/// The headless Kinect renderer. Reuse one per thread for all frames.
pub struct Renderer {
    gpu: GpuContext,
    kinect: KinectModel,
    targets: Targets,
    rgb_pipelines: SensorPipelines,
    ir_pipelines: SensorPipelines,
    water_id_pipeline: wgpu::RenderPipeline,
    cap_pipeline: wgpu::RenderPipeline,
    water_wave_pipeline: wgpu::ComputePipeline,
    object_wave_pipeline: wgpu::ComputePipeline,
    camera_buf: wgpu::Buffer,
    lighting_buf: wgpu::Buffer,
    waves_buf: wgpu::Buffer,
    post_buf: wgpu::Buffer,
    scene_bind: wgpu::BindGroup,
    wave_bind: wgpu::BindGroup,
    post_bind: wgpu::BindGroup,
    water_surface: wgpu::Buffer,
    water_vertex_count: u32,
    water_indices: wgpu::Buffer,
    water_index_count: u32,
    object_vertices: wgpu::Buffer,
    object_eta: wgpu::Buffer,
    staging_pixels: wgpu::Buffer,
    staging_ids: wgpu::Buffer,
    staging_caps: wgpu::Buffer,
    mesh: MeshBuilder,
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

fn buffer(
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

fn uniform_entry(binding: u32, visibility: wgpu::ShaderStages) -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry {
        binding,
        visibility,
        ty: wgpu::BindingType::Buffer {
            ty: wgpu::BufferBindingType::Uniform,
            has_dynamic_offset: false,
            min_binding_size: None,
        },
        count: None,
    }
}

const IMAGE_BYTES: u64 = WIDTH as u64 * HEIGHT as u64 * 4;
/// Bytes per water vertex written by the wave pre-pass: two `vec4<f32>`.
const WATER_VERTEX_BYTES: u64 = 32;
const OBJECT_VERTEX_CAPACITY: u64 = 1 << 16;

impl Renderer {
    /// Opens the GPU and builds pipelines and buffers for 640 × 480 frames.
    pub fn new(kinect: KinectModel) -> Result<Self, RenderError> {
        let gpu = GpuContext::new()?;
        let device = &gpu.device;
        let attach = wgpu::TextureUsages::RENDER_ATTACHMENT;
        let sampled = wgpu::TextureUsages::TEXTURE_BINDING;
        let copy = wgpu::TextureUsages::COPY_SRC;
        let hdr = target(device, "hdr", HDR_FORMAT, attach | sampled);
        let id = target(device, "id", ID_FORMAT, attach | copy);
        let cap_id = target(device, "cap-id", ID_FORMAT, attach | copy);
        let output = target(device, "output", OUTPUT_FORMAT, attach | copy);
        let targets = Targets {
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
        };

        let scene_module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("scene.wgsl"),
            source: wgpu::ShaderSource::Wgsl(SCENE_WGSL.into()),
        });
        let post_module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("post.wgsl"),
            source: wgpu::ShaderSource::Wgsl(POST_WGSL.into()),
        });

        let uniform = wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST;
        let camera_buf = buffer(device, "camera", size_of::<CameraUniform>() as u64, uniform);
        let lighting_buf = buffer(
            device,
            "lighting",
            size_of::<LightingUniform>() as u64,
            uniform,
        );
        let waves_buf = buffer(device, "waves", size_of::<WaveUniform>() as u64, uniform);
        let post_buf = buffer(device, "post", size_of::<PostUniform>() as u64, uniform);
        let mut table = [Material::zeroed(); 16];
        table[..MATERIALS.len()].copy_from_slice(&MATERIALS);
        let materials_buf = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("materials"),
            contents: bytemuck::cast_slice(&table),
            usage: wgpu::BufferUsages::UNIFORM,
        });

        let scene_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("scene"),
            entries: &(0..4)
                .map(|binding| {
                    uniform_entry(
                        binding,
                        wgpu::ShaderStages::VERTEX_FRAGMENT | wgpu::ShaderStages::COMPUTE,
                    )
                })
                .collect::<Vec<_>>(),
        });
        let scene_pipeline_layout =
            device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
                label: Some("scene"),
                bind_group_layouts: &[Some(&scene_layout)],
                immediate_size: 0,
            });
        let scene_bind = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("scene"),
            layout: &scene_layout,
            entries: &[
                wgpu::BindGroupEntry {
                    binding: 0,
                    resource: camera_buf.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 1,
                    resource: lighting_buf.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 2,
                    resource: waves_buf.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 3,
                    resource: materials_buf.as_entire_binding(),
                },
            ],
        });

        let object_layout = [
            wgpu::VertexBufferLayout {
                array_stride: size_of::<Vertex>() as u64,
                step_mode: wgpu::VertexStepMode::Vertex,
                attributes: &wgpu::vertex_attr_array![0 => Float32x3, 1 => Float32x3, 2 => Uint32, 3 => Uint32],
            },
            wgpu::VertexBufferLayout {
                array_stride: 4,
                step_mode: wgpu::VertexStepMode::Vertex,
                attributes: &wgpu::vertex_attr_array![4 => Float32],
            },
        ];
        // The wave pre-pass output: (x, y, η, 0) and (∂η/∂x, ∂η/∂y, 0, 0) per vertex.
        let water_layout = [wgpu::VertexBufferLayout {
            array_stride: WATER_VERTEX_BYTES,
            step_mode: wgpu::VertexStepMode::Vertex,
            attributes: &[
                wgpu::VertexAttribute {
                    format: wgpu::VertexFormat::Float32x3,
                    offset: 0,
                    shader_location: 0,
                },
                wgpu::VertexAttribute {
                    format: wgpu::VertexFormat::Float32x2,
                    offset: 16,
                    shader_location: 1,
                },
            ],
        }];
        let depth = |write: bool| wgpu::DepthStencilState {
            format: DEPTH_FORMAT,
            depth_write_enabled: Some(write),
            depth_compare: Some(wgpu::CompareFunction::Greater),
            stencil: Default::default(),
            bias: Default::default(),
        };
        let hdr_target = |blend| {
            Some(wgpu::ColorTargetState {
                format: HDR_FORMAT,
                blend,
                write_mask: wgpu::ColorWrites::ALL,
            })
        };
        let id_target = Some(wgpu::ColorTargetState {
            format: ID_FORMAT,
            blend: None,
            write_mask: wgpu::ColorWrites::ALL,
        });
        let water_blend = wgpu::BlendState {
            color: wgpu::BlendComponent {
                src_factor: wgpu::BlendFactor::One,
                dst_factor: wgpu::BlendFactor::OneMinusSrcAlpha,
                operation: wgpu::BlendOperation::Add,
            },
            alpha: wgpu::BlendComponent::REPLACE,
        };
        let pipeline = |label,
                        vs,
                        fs,
                        layout: &[wgpu::VertexBufferLayout<'_>],
                        targets: &[Option<wgpu::ColorTargetState>],
                        depth_write: bool,
                        constants: &[(&str, f64)]| {
            device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
                label: Some(label),
                layout: Some(&scene_pipeline_layout),
                vertex: wgpu::VertexState {
                    module: &scene_module,
                    entry_point: Some(vs),
                    compilation_options: Default::default(),
                    buffers: &layout.iter().cloned().map(Some).collect::<Vec<_>>(),
                },
                primitive: wgpu::PrimitiveState {
                    cull_mode: None,
                    ..Default::default()
                },
                depth_stencil: Some(depth(depth_write)),
                multisample: Default::default(),
                fragment: Some(wgpu::FragmentState {
                    module: &scene_module,
                    entry_point: Some(fs),
                    compilation_options: wgpu::PipelineCompilationOptions {
                        constants,
                        ..Default::default()
                    },
                    targets,
                }),
                multiview_mask: None,
                cache: None,
            })
        };
        let masked = |t: &Option<wgpu::ColorTargetState>| {
            t.clone().map(|t| wgpu::ColorTargetState {
                write_mask: wgpu::ColorWrites::empty(),
                ..t
            })
        };
        // Water ids: the surface lowered by `VISIBLE_DEPTH_M`, ids only, no depth write.
        let water_id_pipeline = pipeline(
            "water-id",
            "vs_water_id",
            "fs_water_id",
            &water_layout,
            &[masked(&hdr_target(None)), id_target.clone()],
            false,
            &[],
        );
        let cap_pipeline = pipeline(
            "caps",
            "vs_object",
            "fs_id",
            &object_layout,
            std::slice::from_ref(&id_target),
            true,
            &[],
        );
        let storage_entry = |binding, read_only| wgpu::BindGroupLayoutEntry {
            binding,
            visibility: wgpu::ShaderStages::COMPUTE,
            ty: wgpu::BindingType::Buffer {
                ty: wgpu::BufferBindingType::Storage { read_only },
                has_dynamic_offset: false,
                min_binding_size: None,
            },
            count: None,
        };
        let wave_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("waves"),
            entries: &[
                storage_entry(0, true),
                storage_entry(1, false),
                storage_entry(2, true),
                storage_entry(3, false),
            ],
        });
        let wave_pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("waves"),
            bind_group_layouts: &[Some(&scene_layout), Some(&wave_layout)],
            immediate_size: 0,
        });
        let wave_pipeline = |entry| {
            device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
                label: Some(entry),
                layout: Some(&wave_pipeline_layout),
                module: &scene_module,
                entry_point: Some(entry),
                compilation_options: Default::default(),
                cache: None,
            })
        };
        let water_wave_pipeline = wave_pipeline("cs_water");
        let object_wave_pipeline = wave_pipeline("cs_objects");

        let post_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("post"),
            entries: &[
                wgpu::BindGroupLayoutEntry {
                    binding: 0,
                    visibility: wgpu::ShaderStages::FRAGMENT,
                    ty: wgpu::BindingType::Texture {
                        sample_type: wgpu::TextureSampleType::Float { filterable: true },
                        view_dimension: wgpu::TextureViewDimension::D2,
                        multisampled: false,
                    },
                    count: None,
                },
                uniform_entry(1, wgpu::ShaderStages::FRAGMENT),
                uniform_entry(2, wgpu::ShaderStages::FRAGMENT),
                wgpu::BindGroupLayoutEntry {
                    binding: 3,
                    visibility: wgpu::ShaderStages::FRAGMENT,
                    ty: wgpu::BindingType::Texture {
                        sample_type: wgpu::TextureSampleType::Depth,
                        view_dimension: wgpu::TextureViewDimension::D2,
                        multisampled: false,
                    },
                    count: None,
                },
            ],
        });
        let post_pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("post"),
            bind_group_layouts: &[Some(&post_layout)],
            immediate_size: 0,
        });
        let sensor_pipelines = |ir: bool| {
            let constants = [("IR_SENSOR", f64::from(u8::from(ir)))];
            let post_constants = [constants[0], ("NEAR_M", f64::from(NEAR_M))];
            SensorPipelines {
                object: pipeline(
                    "objects",
                    "vs_object",
                    "fs_object",
                    &object_layout,
                    &[hdr_target(None), id_target.clone()],
                    true,
                    &constants,
                ),
                // Water colour: blended over what lies below; ids come from the lowered id
                // surface.
                water: pipeline(
                    "water",
                    "vs_water",
                    "fs_water",
                    &water_layout,
                    &[hdr_target(Some(water_blend)), masked(&id_target)],
                    true,
                    &constants,
                ),
                sky: device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
                    label: Some("sky"),
                    layout: Some(&scene_pipeline_layout),
                    vertex: wgpu::VertexState {
                        module: &scene_module,
                        entry_point: Some("vs_sky"),
                        compilation_options: Default::default(),
                        buffers: &[],
                    },
                    primitive: Default::default(),
                    // Drawn last at depth 0: only where nothing else was drawn.
                    depth_stencil: Some(wgpu::DepthStencilState {
                        depth_compare: Some(wgpu::CompareFunction::GreaterEqual),
                        ..depth(false)
                    }),
                    multisample: Default::default(),
                    fragment: Some(wgpu::FragmentState {
                        module: &scene_module,
                        entry_point: Some("fs_sky"),
                        compilation_options: wgpu::PipelineCompilationOptions {
                            constants: &constants,
                            ..Default::default()
                        },
                        targets: &[hdr_target(None), id_target.clone()],
                    }),
                    multiview_mask: None,
                    cache: None,
                }),
                post: device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
                    label: Some("post"),
                    layout: Some(&post_pipeline_layout),
                    vertex: wgpu::VertexState {
                        module: &post_module,
                        entry_point: Some("vs_post"),
                        compilation_options: Default::default(),
                        buffers: &[],
                    },
                    primitive: Default::default(),
                    depth_stencil: None,
                    multisample: Default::default(),
                    fragment: Some(wgpu::FragmentState {
                        module: &post_module,
                        entry_point: Some("fs_post"),
                        compilation_options: wgpu::PipelineCompilationOptions {
                            constants: &post_constants,
                            ..Default::default()
                        },
                        targets: &[Some(wgpu::ColorTargetState {
                            format: OUTPUT_FORMAT,
                            blend: None,
                            write_mask: wgpu::ColorWrites::ALL,
                        })],
                    }),
                    multiview_mask: None,
                    cache: None,
                }),
            }
        };
        let rgb_pipelines = sensor_pipelines(false);
        let ir_pipelines = sensor_pipelines(true);
        let post_bind = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("post"),
            layout: &post_layout,
            entries: &[
                wgpu::BindGroupEntry {
                    binding: 0,
                    resource: wgpu::BindingResource::TextureView(&targets.hdr),
                },
                wgpu::BindGroupEntry {
                    binding: 1,
                    resource: lighting_buf.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 2,
                    resource: post_buf.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 3,
                    resource: wgpu::BindingResource::TextureView(&targets.depth),
                },
            ],
        });

        let (grid, indices) = polar_grid();
        let water_grid = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("water-grid"),
            contents: bytemuck::cast_slice(&grid),
            usage: wgpu::BufferUsages::STORAGE,
        });
        let computed = wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::VERTEX;
        let water_surface = buffer(
            device,
            "water-surface",
            grid.len() as u64 * WATER_VERTEX_BYTES,
            computed,
        );
        let water_indices = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("water-indices"),
            contents: bytemuck::cast_slice(&indices),
            usage: wgpu::BufferUsages::INDEX,
        });
        let object_vertices = buffer(
            device,
            "object-vertices",
            OBJECT_VERTEX_CAPACITY * size_of::<Vertex>() as u64,
            wgpu::BufferUsages::VERTEX | wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST,
        );
        let object_eta = buffer(device, "object-eta", OBJECT_VERTEX_CAPACITY * 4, computed);
        let wave_bind = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("waves"),
            layout: &wave_layout,
            entries: &[
                wgpu::BindGroupEntry {
                    binding: 0,
                    resource: water_grid.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 1,
                    resource: water_surface.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 2,
                    resource: object_vertices.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 3,
                    resource: object_eta.as_entire_binding(),
                },
            ],
        });
        let readback = wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST;
        let staging_pixels = buffer(device, "staging-pixels", IMAGE_BYTES, readback);
        let staging_ids = buffer(device, "staging-ids", IMAGE_BYTES, readback);
        let staging_caps = buffer(device, "staging-caps", IMAGE_BYTES, readback);
        Ok(Self {
            kinect,
            targets,
            rgb_pipelines,
            ir_pipelines,
            water_id_pipeline,
            cap_pipeline,
            water_wave_pipeline,
            object_wave_pipeline,
            camera_buf,
            lighting_buf,
            waves_buf,
            post_buf,
            scene_bind,
            wave_bind,
            post_bind,
            water_surface,
            water_vertex_count: grid.len() as u32,
            water_indices,
            water_index_count: indices.len() as u32,
            object_vertices,
            object_eta,
            staging_pixels,
            staging_ids,
            staging_caps,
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
        let cam_pos = Vec3::from_array(camera.position_m);
        let axis = camera.rotation().z_axis;
        let cloud_seed = (env.tube_seed as u32) ^ 0x5bd1_e995;
        let light_u = lighting.uniform(env, sensor, cam_pos, cloud_seed);

        // Geometry: caps first, so that the cap pass draws a prefix of the buffer.
        self.mesh.vertices.clear();
        for (i, m) in snapshot.mussels.iter().enumerate() {
            self.mesh.cap(i, m);
        }
        let cap_vertices = self.mesh.vertices.len() as u32;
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

        let queue = &self.gpu.queue;
        let view_proj = intrinsics.clip_from_optical() * camera.view();
        let r = camera.rotation();
        let rot = [r.x_axis, r.y_axis, r.z_axis];
        let cam_u = CameraUniform {
            view_proj: view_proj.to_cols_array_2d(),
            position: cam_pos.extend(axis.y.atan2(axis.x)).to_array(),
            rot: rot.map(|c| c.extend(0.0).to_array()),
            intrinsics: [intrinsics.fx, intrinsics.fy, intrinsics.cx, intrinsics.cy],
            params: [VISIBLE_DEPTH_M, 0.0, 0.0, 0.0],
            counts: [self.water_vertex_count, vertex_count as u32, 0, 0],
        };
        queue.write_buffer(&self.camera_buf, 0, bytemuck::bytes_of(&cam_u));
        queue.write_buffer(&self.lighting_buf, 0, bytemuck::bytes_of(&light_u));
        queue.write_buffer(
            &self.waves_buf,
            0,
            bytemuck::bytes_of(&WaveUniform::new(&snapshot.waves)),
        );
        queue.write_buffer(
            &self.object_vertices,
            0,
            bytemuck::cast_slice(&self.mesh.vertices),
        );
        let post_u = self.post_uniform(
            snapshot,
            sensor,
            &intrinsics,
            &camera,
            &lighting,
            noise_seed,
        );
        queue.write_buffer(&self.post_buf, 0, bytemuck::bytes_of(&post_u));

        let device = &self.gpu.device;
        let pipelines = match sensor {
            Sensor::Rgb => &self.rgb_pipelines,
            Sensor::Ir => &self.ir_pipelines,
        };
        let mut encoder = device.create_command_encoder(&wgpu::CommandEncoderDescriptor {
            label: Some("frame"),
        });
        {
            let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
                label: Some("waves"),
                timestamp_writes: None,
            });
            pass.set_bind_group(0, &self.scene_bind, &[]);
            pass.set_bind_group(1, &self.wave_bind, &[]);
            pass.set_pipeline(&self.water_wave_pipeline);
            pass.dispatch_workgroups(self.water_vertex_count.div_ceil(64), 1, 1);
            if vertex_count > 0 {
                pass.set_pipeline(&self.object_wave_pipeline);
                pass.dispatch_workgroups((vertex_count as u32).div_ceil(64), 1, 1);
            }
        }
        let body = light_u.water;
        let clear = wgpu::Color {
            r: f64::from(body[0]),
            g: f64::from(body[1]),
            b: f64::from(body[2]),
            a: 1.0,
        };
        let color = |view, clear| {
            Some(wgpu::RenderPassColorAttachment {
                view,
                depth_slice: None,
                resolve_target: None,
                ops: wgpu::Operations {
                    load: wgpu::LoadOp::Clear(clear),
                    store: wgpu::StoreOp::Store,
                },
            })
        };
        // The scene's depth is kept for the post pass (fog); the caps' is not needed.
        let depth = |view, store| {
            Some(wgpu::RenderPassDepthStencilAttachment {
                view,
                depth_ops: Some(wgpu::Operations {
                    load: wgpu::LoadOp::Clear(0.0),
                    store,
                }),
                stencil_ops: None,
            })
        };
        {
            let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("scene"),
                color_attachments: &[
                    color(&self.targets.hdr, clear),
                    color(&self.targets.id_view, wgpu::Color::TRANSPARENT),
                ],
                depth_stencil_attachment: depth(&self.targets.depth, wgpu::StoreOp::Store),
                timestamp_writes: None,
                occlusion_query_set: None,
                multiview_mask: None,
            });
            pass.set_bind_group(0, &self.scene_bind, &[]);
            if vertex_count > 0 {
                pass.set_pipeline(&pipelines.object);
                pass.set_vertex_buffer(0, self.object_vertices.slice(..));
                pass.set_vertex_buffer(1, self.object_eta.slice(..));
                pass.draw(0..vertex_count as u32, 0..1);
            }
            pass.set_vertex_buffer(0, self.water_surface.slice(..));
            pass.set_index_buffer(self.water_indices.slice(..), wgpu::IndexFormat::Uint32);
            if ground_truth {
                pass.set_pipeline(&self.water_id_pipeline);
                pass.draw_indexed(0..self.water_index_count, 0, 0..1);
            }
            pass.set_pipeline(&pipelines.water);
            pass.draw_indexed(0..self.water_index_count, 0, 0..1);
            pass.set_pipeline(&pipelines.sky);
            pass.draw(0..3, 0..1);
        }
        if ground_truth {
            let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("caps"),
                color_attachments: &[color(&self.targets.cap_id_view, wgpu::Color::TRANSPARENT)],
                depth_stencil_attachment: depth(&self.targets.cap_depth, wgpu::StoreOp::Discard),
                timestamp_writes: None,
                occlusion_query_set: None,
                multiview_mask: None,
            });
            if cap_vertices > 0 {
                pass.set_bind_group(0, &self.scene_bind, &[]);
                pass.set_pipeline(&self.cap_pipeline);
                pass.set_vertex_buffer(0, self.object_vertices.slice(..));
                pass.set_vertex_buffer(1, self.object_eta.slice(..));
                pass.draw(0..cap_vertices, 0..1);
            }
        }
        {
            let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("post"),
                color_attachments: &[color(&self.targets.output_view, wgpu::Color::TRANSPARENT)],
                depth_stencil_attachment: None,
                timestamp_writes: None,
                occlusion_query_set: None,
                multiview_mask: None,
            });
            pass.set_pipeline(&pipelines.post);
            pass.set_bind_group(0, &self.post_bind, &[]);
            pass.draw(0..3, 0..1);
        }
        copy_target(&mut encoder, &self.targets.output, &self.staging_pixels);
        if ground_truth {
            copy_target(&mut encoder, &self.targets.id, &self.staging_ids);
            copy_target(&mut encoder, &self.targets.cap_id, &self.staging_caps);
        }
        queue.submit([encoder.finish()]);

        let mut buffers = vec![&self.staging_pixels];
        if ground_truth {
            buffers.extend([&self.staging_ids, &self.staging_caps]);
        }
        map_for_reading(device, &buffers)?;
        // RGBA8 in each little-endian u32: keep RGB, or the grey value of IR.
        let pixels = read_mapped(&self.staging_pixels, |rgba| match sensor {
            Sensor::Rgb => {
                let mut rgb = Vec::with_capacity(rgba.len() / 4 * 3);
                for px in rgba.chunks_exact(4) {
                    rgb.extend_from_slice(&px[..3]);
                }
                rgb
            }
            Sensor::Ir => rgba.chunks_exact(4).map(|px| px[0]).collect(),
        })?;
        let ground_truth = if ground_truth {
            let words = |b: &[u8]| bytemuck::cast_slice::<u8, u32>(b).to_vec();
            Some(IdPasses {
                scene: read_mapped(&self.staging_ids, words)?,
                caps_unoccluded: read_mapped(&self.staging_caps, words)?,
            })
        } else {
            None
        };
        Ok(Frame {
            sensor,
            intrinsics,
            camera,
            pixels,
            ground_truth,
        })
    }

    fn post_uniform(
        &self,
        snapshot: &WorldSnapshot,
        sensor: Sensor,
        k: &Intrinsics,
        camera: &CameraPose,
        lighting: &Lighting,
        noise_seed: u64,
    ) -> PostUniform {
        let env = &snapshot.environment;
        let r = camera.rotation();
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
