//! The bind-group layouts, the bind groups over the renderer's buffers and targets, and the
//! render and compute pipelines (specialised per sensor where the shaders branch on it).

use super::geometry::{Geometry, WATER_VERTEX_BYTES};
use super::targets::{DEPTH_FORMAT, HDR_FORMAT, ID_FORMAT, OUTPUT_FORMAT, Targets};
use super::uniforms::Uniforms;
use crate::render::kinect::{NEAR_M, Sensor};
use crate::render::meshes::Vertex;

const SCENE_WGSL: &str = concat!(
    include_str!("../shaders/common.wgsl"),
    include_str!("../shaders/scene.wgsl")
);
const POST_WGSL: &str = concat!(
    include_str!("../shaders/common.wgsl"),
    include_str!("../shaders/post.wgsl")
);

/// The bind-group layouts: the scene's four uniforms (camera, lighting, waves, materials),
/// the wave pre-pass's storage buffers, and the post pass's HDR, uniforms and depth.
pub(super) struct Layouts {
    scene: wgpu::BindGroupLayout,
    wave: wgpu::BindGroupLayout,
    post: wgpu::BindGroupLayout,
}

/// The bind groups of the scene passes, the wave pre-pass and the post pass.
pub(super) struct Bindings {
    pub scene: wgpu::BindGroup,
    pub wave: wgpu::BindGroup,
    pub post: wgpu::BindGroup,
}

/// The pipelines whose fragment shaders depend on the sensor (`IR_SENSOR` in the shaders).
pub(super) struct SensorPipelines {
    pub object: wgpu::RenderPipeline,
    pub water: wgpu::RenderPipeline,
    pub sky: wgpu::RenderPipeline,
    pub post: wgpu::RenderPipeline,
}

/// Every pipeline of a frame.
pub(super) struct Pipelines {
    rgb: SensorPipelines,
    ir: SensorPipelines,
    /// Water ids: the surface lowered by `VISIBLE_DEPTH_M`, ids only, no depth write.
    pub water_id: wgpu::RenderPipeline,
    /// The unoccluded caps' ids.
    pub caps: wgpu::RenderPipeline,
    /// The wave pre-pass over the water grid and over the object vertices.
    pub water_waves: wgpu::ComputePipeline,
    pub object_waves: wgpu::ComputePipeline,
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

fn storage_entry(binding: u32, read_only: bool) -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry {
        binding,
        visibility: wgpu::ShaderStages::COMPUTE,
        ty: wgpu::BindingType::Buffer {
            ty: wgpu::BufferBindingType::Storage { read_only },
            has_dynamic_offset: false,
            min_binding_size: None,
        },
        count: None,
    }
}

fn texture_entry(binding: u32, sample_type: wgpu::TextureSampleType) -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry {
        binding,
        visibility: wgpu::ShaderStages::FRAGMENT,
        ty: wgpu::BindingType::Texture {
            sample_type,
            view_dimension: wgpu::TextureViewDimension::D2,
            multisampled: false,
        },
        count: None,
    }
}

/// A bind group of `resources` at bindings 0, 1, ….
fn bind_group(
    device: &wgpu::Device,
    label: &str,
    layout: &wgpu::BindGroupLayout,
    resources: Vec<wgpu::BindingResource<'_>>,
) -> wgpu::BindGroup {
    let entries: Vec<_> = resources
        .into_iter()
        .enumerate()
        .map(|(binding, resource)| wgpu::BindGroupEntry {
            binding: binding as u32,
            resource,
        })
        .collect();
    device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: Some(label),
        layout,
        entries: &entries,
    })
}

impl Layouts {
    pub fn new(device: &wgpu::Device) -> Self {
        let scene_stages = wgpu::ShaderStages::VERTEX_FRAGMENT | wgpu::ShaderStages::COMPUTE;
        let scene = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("scene"),
            entries: &(0..4)
                .map(|binding| uniform_entry(binding, scene_stages))
                .collect::<Vec<_>>(),
        });
        let wave = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("waves"),
            entries: &[
                storage_entry(0, true),
                storage_entry(1, false),
                storage_entry(2, true),
                storage_entry(3, false),
            ],
        });
        let post = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("post"),
            entries: &[
                texture_entry(0, wgpu::TextureSampleType::Float { filterable: true }),
                uniform_entry(1, wgpu::ShaderStages::FRAGMENT),
                uniform_entry(2, wgpu::ShaderStages::FRAGMENT),
                texture_entry(3, wgpu::TextureSampleType::Depth),
            ],
        });
        Self { scene, wave, post }
    }

    /// The bind groups over `uniforms`, `geometry` and `targets`.
    pub fn bind(
        &self,
        device: &wgpu::Device,
        uniforms: &Uniforms,
        geometry: &Geometry,
        targets: &Targets,
    ) -> Bindings {
        Bindings {
            scene: bind_group(
                device,
                "scene",
                &self.scene,
                vec![
                    uniforms.camera.as_entire_binding(),
                    uniforms.lighting.as_entire_binding(),
                    uniforms.waves.as_entire_binding(),
                    uniforms.materials.as_entire_binding(),
                ],
            ),
            wave: bind_group(
                device,
                "waves",
                &self.wave,
                vec![
                    geometry.water_grid.as_entire_binding(),
                    geometry.water_surface.as_entire_binding(),
                    geometry.object_vertices.as_entire_binding(),
                    geometry.object_eta.as_entire_binding(),
                ],
            ),
            post: bind_group(
                device,
                "post",
                &self.post,
                vec![
                    wgpu::BindingResource::TextureView(&targets.hdr),
                    uniforms.lighting.as_entire_binding(),
                    uniforms.post.as_entire_binding(),
                    wgpu::BindingResource::TextureView(&targets.depth),
                ],
            ),
        }
    }
}

/// Vertex layouts: objects (position, normal, material, object id; then the wave pre-pass's
/// η per vertex) and water (the pre-pass output: (x, y, η, 0) and (∂η/∂x, ∂η/∂y, 0, 0)).
const OBJECT_ATTRIBUTES: [wgpu::VertexAttribute; 4] =
    wgpu::vertex_attr_array![0 => Float32x3, 1 => Float32x3, 2 => Uint32, 3 => Uint32];
const ETA_ATTRIBUTES: [wgpu::VertexAttribute; 1] = wgpu::vertex_attr_array![4 => Float32];
const WATER_ATTRIBUTES: [wgpu::VertexAttribute; 2] = [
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
];

fn object_layout() -> [wgpu::VertexBufferLayout<'static>; 2] {
    [
        wgpu::VertexBufferLayout {
            array_stride: size_of::<Vertex>() as u64,
            step_mode: wgpu::VertexStepMode::Vertex,
            attributes: &OBJECT_ATTRIBUTES,
        },
        wgpu::VertexBufferLayout {
            array_stride: 4,
            step_mode: wgpu::VertexStepMode::Vertex,
            attributes: &ETA_ATTRIBUTES,
        },
    ]
}

fn water_layout() -> [wgpu::VertexBufferLayout<'static>; 1] {
    [wgpu::VertexBufferLayout {
        array_stride: WATER_VERTEX_BYTES,
        step_mode: wgpu::VertexStepMode::Vertex,
        attributes: &WATER_ATTRIBUTES,
    }]
}

fn depth(write: bool) -> wgpu::DepthStencilState {
    wgpu::DepthStencilState {
        format: DEPTH_FORMAT,
        depth_write_enabled: Some(write),
        depth_compare: Some(wgpu::CompareFunction::Greater),
        stencil: Default::default(),
        bias: Default::default(),
    }
}

fn hdr_target(blend: Option<wgpu::BlendState>) -> Option<wgpu::ColorTargetState> {
    Some(wgpu::ColorTargetState {
        format: HDR_FORMAT,
        blend,
        write_mask: wgpu::ColorWrites::ALL,
    })
}

fn id_target() -> Option<wgpu::ColorTargetState> {
    Some(wgpu::ColorTargetState {
        format: ID_FORMAT,
        blend: None,
        write_mask: wgpu::ColorWrites::ALL,
    })
}

/// `t` with nothing written.
fn masked(t: Option<wgpu::ColorTargetState>) -> Option<wgpu::ColorTargetState> {
    t.map(|t| wgpu::ColorTargetState {
        write_mask: wgpu::ColorWrites::empty(),
        ..t
    })
}

/// Water colour is premultiplied and blended over what lies below.
const WATER_BLEND: wgpu::BlendState = wgpu::BlendState {
    color: wgpu::BlendComponent {
        src_factor: wgpu::BlendFactor::One,
        dst_factor: wgpu::BlendFactor::OneMinusSrcAlpha,
        operation: wgpu::BlendOperation::Add,
    },
    alpha: wgpu::BlendComponent::REPLACE,
};

/// One scene-pass pipeline of the scene shader module.
struct ScenePass<'a> {
    label: &'a str,
    vs: &'a str,
    fs: &'a str,
    buffers: &'a [wgpu::VertexBufferLayout<'a>],
    targets: &'a [Option<wgpu::ColorTargetState>],
    depth: wgpu::DepthStencilState,
    constants: &'a [(&'a str, f64)],
}

/// Builds the pipelines from the shader modules.
struct Builder<'a> {
    device: &'a wgpu::Device,
    scene_module: wgpu::ShaderModule,
    post_module: wgpu::ShaderModule,
    scene_layout: wgpu::PipelineLayout,
    wave_layout: wgpu::PipelineLayout,
    post_layout: wgpu::PipelineLayout,
}

impl<'a> Builder<'a> {
    fn new(device: &'a wgpu::Device, layouts: &Layouts) -> Self {
        let module = |label, source: &str| {
            device.create_shader_module(wgpu::ShaderModuleDescriptor {
                label: Some(label),
                source: wgpu::ShaderSource::Wgsl(source.into()),
            })
        };
        let layout = |label, groups: &[Option<&wgpu::BindGroupLayout>]| {
            device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
                label: Some(label),
                bind_group_layouts: groups,
                immediate_size: 0,
            })
        };
        Self {
            device,
            scene_module: module("scene.wgsl", SCENE_WGSL),
            post_module: module("post.wgsl", POST_WGSL),
            scene_layout: layout("scene", &[Some(&layouts.scene)]),
            wave_layout: layout("waves", &[Some(&layouts.scene), Some(&layouts.wave)]),
            post_layout: layout("post", &[Some(&layouts.post)]),
        }
    }

    fn scene(&self, p: ScenePass<'_>) -> wgpu::RenderPipeline {
        self.device
            .create_render_pipeline(&wgpu::RenderPipelineDescriptor {
                label: Some(p.label),
                layout: Some(&self.scene_layout),
                vertex: wgpu::VertexState {
                    module: &self.scene_module,
                    entry_point: Some(p.vs),
                    compilation_options: Default::default(),
                    buffers: &p.buffers.iter().cloned().map(Some).collect::<Vec<_>>(),
                },
                primitive: wgpu::PrimitiveState {
                    cull_mode: None,
                    ..Default::default()
                },
                depth_stencil: Some(p.depth),
                multisample: Default::default(),
                fragment: Some(wgpu::FragmentState {
                    module: &self.scene_module,
                    entry_point: Some(p.fs),
                    compilation_options: wgpu::PipelineCompilationOptions {
                        constants: p.constants,
                        ..Default::default()
                    },
                    targets: p.targets,
                }),
                multiview_mask: None,
                cache: None,
            })
    }

    fn compute(&self, entry: &str) -> wgpu::ComputePipeline {
        self.device
            .create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
                label: Some(entry),
                layout: Some(&self.wave_layout),
                module: &self.scene_module,
                entry_point: Some(entry),
                compilation_options: Default::default(),
                cache: None,
            })
    }

    fn post(&self, constants: &[(&str, f64)]) -> wgpu::RenderPipeline {
        self.device
            .create_render_pipeline(&wgpu::RenderPipelineDescriptor {
                label: Some("post"),
                layout: Some(&self.post_layout),
                vertex: wgpu::VertexState {
                    module: &self.post_module,
                    entry_point: Some("vs_post"),
                    compilation_options: Default::default(),
                    buffers: &[],
                },
                primitive: Default::default(),
                depth_stencil: None,
                multisample: Default::default(),
                fragment: Some(wgpu::FragmentState {
                    module: &self.post_module,
                    entry_point: Some("fs_post"),
                    compilation_options: wgpu::PipelineCompilationOptions {
                        constants,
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
            })
    }

    fn sensor(&self, ir: bool) -> SensorPipelines {
        let constants = [("IR_SENSOR", f64::from(u8::from(ir)))];
        let post_constants = [constants[0], ("NEAR_M", f64::from(NEAR_M))];
        SensorPipelines {
            object: self.scene(ScenePass {
                label: "objects",
                vs: "vs_object",
                fs: "fs_object",
                buffers: &object_layout(),
                targets: &[hdr_target(None), id_target()],
                depth: depth(true),
                constants: &constants,
            }),
            // Water colour: blended over what lies below; ids come from the lowered id
            // surface.
            water: self.scene(ScenePass {
                label: "water",
                vs: "vs_water",
                fs: "fs_water",
                buffers: &water_layout(),
                targets: &[hdr_target(Some(WATER_BLEND)), masked(id_target())],
                depth: depth(true),
                constants: &constants,
            }),
            // Drawn last at depth 0: only where nothing else was drawn.
            sky: self.scene(ScenePass {
                label: "sky",
                vs: "vs_sky",
                fs: "fs_sky",
                buffers: &[],
                targets: &[hdr_target(None), id_target()],
                depth: wgpu::DepthStencilState {
                    depth_compare: Some(wgpu::CompareFunction::GreaterEqual),
                    ..depth(false)
                },
                constants: &constants,
            }),
            post: self.post(&post_constants),
        }
    }
}

impl Pipelines {
    pub fn new(device: &wgpu::Device, layouts: &Layouts) -> Self {
        let b = Builder::new(device, layouts);
        Self {
            water_id: b.scene(ScenePass {
                label: "water-id",
                vs: "vs_water_id",
                fs: "fs_water_id",
                buffers: &water_layout(),
                targets: &[masked(hdr_target(None)), id_target()],
                depth: depth(false),
                constants: &[],
            }),
            caps: b.scene(ScenePass {
                label: "caps",
                vs: "vs_object",
                fs: "fs_id",
                buffers: &object_layout(),
                targets: &[id_target()],
                depth: depth(true),
                constants: &[],
            }),
            water_waves: b.compute("cs_water"),
            object_waves: b.compute("cs_objects"),
            rgb: b.sensor(false),
            ir: b.sensor(true),
        }
    }

    /// The pipelines specialised for `sensor`.
    pub fn for_sensor(&self, sensor: Sensor) -> &SensorPipelines {
        match sensor {
            Sensor::Rgb => &self.rgb,
            Sensor::Ir => &self.ir,
        }
    }
}
