//! The headless GPU: adapter selection (Vulkan first, GL fallback), device and queue.
//!
//! Without a display, Mesa's implicit `VK_LAYER_MESA_device_select` layer prints
//! `error: XDG_RUNTIME_DIR is invalid or not set in the environment.` twice when the
//! instance is created: wgpu-hal 30 always enables `VK_KHR_wayland_surface` when the driver
//! offers it, and the layer then tries to reach a Wayland compositor to pick the default GPU.
//! wgpu has no option to leave the surface extensions out, so the renderer cannot avoid it;
//! the message is harmless, and `NODEVICE_SELECT=1` in the environment disables the layer.

use super::error::RenderError;

/// A headless wgpu device with its queue; no window, no surface.
pub struct GpuContext {
    /// The logical device.
    pub device: wgpu::Device,
    /// Its queue.
    pub queue: wgpu::Queue,
    /// Adapter name, driver and backend, for reports and golden-image notes.
    pub adapter_info: wgpu::AdapterInfo,
}

impl GpuContext {
    /// Opens the first adapter found, trying Vulkan (the GPU, or lavapipe on CPU-only
    /// machines) and then GL. `WGPU_BACKEND` and `WGPU_ADAPTER_NAME` are honoured.
    pub fn new() -> Result<Self, RenderError> {
        let mut errors = Vec::new();
        for backends in [wgpu::Backends::VULKAN, wgpu::Backends::GL] {
            let mut desc = wgpu::InstanceDescriptor::new_without_display_handle();
            desc.backends = backends;
            let desc = desc.with_env();
            let instance = wgpu::Instance::new(desc);
            let options = wgpu::RequestAdapterOptions {
                power_preference: wgpu::PowerPreference::HighPerformance,
                force_fallback_adapter: false,
                compatible_surface: None,
                apply_limit_buckets: false,
            };
            let adapter = match pollster::block_on(instance.request_adapter(&options)) {
                Ok(adapter) => adapter,
                Err(e) => {
                    errors.push(format!("{backends:?}: {e}"));
                    continue;
                }
            };
            let limits = wgpu::Limits::downlevel_defaults().using_resolution(adapter.limits());
            let desc = wgpu::DeviceDescriptor {
                label: Some("lagoon-camera"),
                required_features: wgpu::Features::empty(),
                required_limits: limits,
                experimental_features: wgpu::ExperimentalFeatures::disabled(),
                memory_hints: wgpu::MemoryHints::Performance,
                trace: wgpu::Trace::Off,
            };
            let (device, queue) = pollster::block_on(adapter.request_device(&desc))?;
            return Ok(Self {
                device,
                queue,
                adapter_info: adapter.get_info(),
            });
        }
        Err(RenderError::NoAdapter(errors.join("; ")))
    }

    /// "name (driver, backend)" of the adapter.
    pub fn adapter_label(&self) -> String {
        let i = &self.adapter_info;
        format!(
            "{} ({} {}, {:?})",
            i.name, i.driver, i.driver_info, i.backend
        )
    }
}
