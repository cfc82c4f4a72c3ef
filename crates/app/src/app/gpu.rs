//! The window's wgpu side: the surface (egui-wgpu's preferred framebuffer format, vsync), the
//! device, and per frame the world renderer into the surface texture, the side panel's cached
//! layer copied over it (see `ui_layer`), then the rest of egui.

use std::sync::Arc;

use anyhow::{anyhow, Context, Result};
use isoblob_render::{PrepareStats, Renderer, View};
use isoblob_sim::Frame;
use winit::window::Window;

use super::ui_layer::{egui_pass, split, PanelLayer, Split};

/// MSAA samples of the world renderer: `ISOBLOB_MSAA` (1 or 4) when set, else 4 on a GPU and 1
/// on a software rasteriser (lavapipe, llvmpipe), where resolving 4 samples costs more than
/// the rest of the frame.
fn msaa_samples(info: &wgpu::AdapterInfo) -> u32 {
    match std::env::var("ISOBLOB_MSAA").as_deref() {
        Ok("1") => 1,
        Ok("4") => 4,
        Ok(other) => {
            eprintln!("isoblob: ISOBLOB_MSAA `{other}` ignored: expected 1 or 4");
            default_samples(info)
        }
        Err(_) => default_samples(info),
    }
}

fn default_samples(info: &wgpu::AdapterInfo) -> u32 {
    if info.device_type == wgpu::DeviceType::Cpu {
        1
    } else {
        isoblob_render::SAMPLES
    }
}

/// What egui produced for one frame, ready to draw.
pub struct UiPaint<'a> {
    /// The primitives of the last UI run.
    pub jobs: &'a [egui::ClippedPrimitive],
    /// Whether that run was this frame's (else the panel's layer already holds its part).
    pub fresh: bool,
    pub textures: &'a egui::TexturesDelta,
    pub pixels_per_point: f32,
    /// Width of the side panel, in points (see `ui_layer`).
    pub panel_width: f32,
}

/// Surface, device and both renderers.
pub struct Gpu {
    surface: wgpu::Surface<'static>,
    device: wgpu::Device,
    queue: wgpu::Queue,
    config: wgpu::SurfaceConfiguration,
    world: Renderer,
    egui: egui_wgpu::Renderer,
    /// The panel's cached layer, when the surface can be copied into, and the primitives of
    /// the last UI run that lie outside it (drawn every frame).
    panel: Option<PanelLayer>,
    rest: Vec<egui::ClippedPrimitive>,
    adapter: wgpu::AdapterInfo,
}

impl Gpu {
    /// Opens a device that can present to `window` and configures its surface at the window's
    /// size. `instance` must have been made with the display handle (the GL backend needs it).
    pub fn new(instance: &wgpu::Instance, window: Arc<Window>) -> Result<Gpu> {
        let size = window.inner_size();
        let surface = instance.create_surface(window).context("cannot create a drawing surface for the window")?;
        let options = wgpu::RequestAdapterOptions {
            power_preference: wgpu::PowerPreference::from_env().unwrap_or_default(),
            compatible_surface: Some(&surface),
            ..Default::default()
        };
        let adapter = pollster::block_on(instance.request_adapter(&options)).map_err(|e| {
            anyhow!("no GPU adapter can draw into the window ({e}); on a machine without a GPU install lavapipe (Debian: mesa-vulkan-drivers) or try WGPU_BACKEND=gl")
        })?;
        let info = adapter.get_info();
        let desc = wgpu::DeviceDescriptor {
            label: Some("isoblob window"),
            // All the adapter offers, so the heat map runs wherever it can.
            required_limits: adapter.limits(),
            ..Default::default()
        };
        let (device, queue) =
            pollster::block_on(adapter.request_device(&desc)).with_context(|| format!("cannot open a device on adapter {}", info.name))?;
        let caps = surface.get_capabilities(&adapter);
        let format = egui_wgpu::preferred_framebuffer_format(&caps.formats)
            .map_err(|e| anyhow!("the surface offers no format on adapter {}: {e}", info.name))?;
        let copy_into = caps.usages.contains(wgpu::TextureUsages::COPY_DST);
        let usage = if copy_into { wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_DST } else { wgpu::TextureUsages::RENDER_ATTACHMENT };
        let config = wgpu::SurfaceConfiguration {
            usage,
            format,
            width: size.width.max(1),
            height: size.height.max(1),
            present_mode: wgpu::PresentMode::AutoVsync,
            desired_maximum_frame_latency: 2,
            alpha_mode: caps.alpha_modes.first().copied().unwrap_or(wgpu::CompositeAlphaMode::Auto),
            view_formats: vec![],
            color_space: wgpu::SurfaceColorSpace::Auto,
        };
        surface.configure(&device, &config);
        let world = Renderer::with_samples(&device, format, msaa_samples(&info));
        let egui = egui_wgpu::Renderer::new(&device, format, egui_wgpu::RendererOptions::default());
        let panel = copy_into.then(PanelLayer::new);
        Ok(Gpu { surface, device, queue, config, world, egui, panel, rest: Vec::new(), adapter: info })
    }

    pub fn adapter(&self) -> &wgpu::AdapterInfo {
        &self.adapter
    }

    /// MSAA samples of the world renderer.
    pub fn samples(&self) -> u32 {
        self.world.samples()
    }

    /// Times the side panel's layer was drawn (0 without one).
    pub fn panel_redraws(&self) -> u64 {
        self.panel.as_ref().map_or(0, |l| l.redraws)
    }

    pub fn heat_supported(&self) -> bool {
        self.world.heat_supported()
    }

    pub fn max_texture_side(&self) -> usize {
        self.device.limits().max_texture_dimension_2d as usize
    }

    /// The surface size in physical pixels.
    pub fn size(&self) -> [u32; 2] {
        [self.config.width, self.config.height]
    }

    /// Reconfigures the surface for a new window size; a zero-size one (minimised) is skipped.
    pub fn resize(&mut self, width: u32, height: u32) {
        if width == 0 || height == 0 || [width, height] == self.size() {
            return;
        }
        self.config.width = width;
        self.config.height = height;
        self.surface.configure(&self.device, &self.config);
    }

    /// Draws `frame` as `view` says, then the UI over it, and presents. `None` when no surface
    /// texture could be had this time (occluded, timed out, outdated: the next frame retries).
    pub fn draw(&mut self, window: &Window, frame: &Frame, view: &View, ui: UiPaint) -> Option<PrepareStats> {
        let texture = match self.surface.get_current_texture() {
            wgpu::CurrentSurfaceTexture::Success(t) | wgpu::CurrentSurfaceTexture::Suboptimal(t) => t,
            wgpu::CurrentSurfaceTexture::Outdated | wgpu::CurrentSurfaceTexture::Lost => {
                self.surface.configure(&self.device, &self.config);
                return None;
            }
            wgpu::CurrentSurfaceTexture::Timeout | wgpu::CurrentSurfaceTexture::Occluded | wgpu::CurrentSurfaceTexture::Validation => {
                return None;
            }
        };
        let target = texture.texture.create_view(&wgpu::TextureViewDescriptor::default());
        let stats = self.world.prepare(&self.device, &self.queue, frame, view);
        for (id, deltas) in &ui.textures.set {
            for delta in deltas {
                self.egui.update_texture(&self.device, &self.queue, *id, delta);
            }
        }
        let ppp = ui.pixels_per_point;
        let [width, height] = self.size();
        let panel_px = (((ui.panel_width + 1.0) * ppp).ceil() as u32).min(width);
        let jobs: &[egui::ClippedPrimitive] = match self.panel.as_mut() {
            Some(layer) if panel_px > 0 => {
                // the primitives are split (and the panel's fingerprinted) once per UI run
                if ui.fresh || !layer.has_size([panel_px, height]) {
                    let Split { panel, rest } = split(ui.jobs, ui.panel_width);
                    let background = self.world.letterbox_color();
                    let changed = !ui.textures.set.is_empty();
                    layer.update(&self.device, &self.queue, &mut self.egui, self.config.format, [panel_px, height], ppp, background, &panel, changed);
                    self.rest = rest;
                }
                &self.rest
            }
            _ => ui.jobs,
        };
        let mut encoder = self.device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("isoblob window") });
        self.world.render(&mut encoder, &target);
        if let Some(layer) = self.panel.as_ref().filter(|_| panel_px > 0) {
            layer.copy_into(&mut encoder, &texture.texture);
        }
        let mut commands = Vec::new();
        if !jobs.is_empty() {
            let screen = egui_wgpu::ScreenDescriptor { size_in_pixels: [width, height], pixels_per_point: ppp };
            commands = self.egui.update_buffers(&self.device, &self.queue, &mut encoder, jobs, &screen);
            let mut pass = egui_pass(&mut encoder, &target, wgpu::LoadOp::Load, "egui");
            self.egui.render(&mut pass, jobs, &screen);
        }
        for id in &ui.textures.free {
            self.egui.free_texture(id);
        }
        self.queue.submit(commands.into_iter().chain([encoder.finish()]));
        window.pre_present_notify();
        self.queue.present(texture);
        Some(stats)
    }
}
