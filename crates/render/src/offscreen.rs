//! Headless rendering: a device of its own (any adapter wgpu finds, lavapipe included; the
//! `WGPU_BACKEND` and `WGPU_ADAPTER_NAME` variables are honoured), the same renderer drawing
//! into an `Rgba8UnormSrgb` texture, and a read-back into an RGBA image.

use std::sync::mpsc;

use image::RgbaImage;
use isoblob_sim::Frame;

use crate::renderer::{PrepareStats, Renderer};
use crate::view::{Overlays, View};

/// The format offscreen images are rendered in (8-bit sRGB, like a PNG).
pub const OFFSCREEN_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8UnormSrgb;

/// Why an offscreen render failed.
#[derive(Debug, thiserror::Error)]
pub enum RenderError {
    #[error("no GPU adapter found ({0}); on a machine without a GPU install lavapipe (Debian: mesa-vulkan-drivers) or try WGPU_BACKEND=gl")]
    NoAdapter(String),
    #[error("cannot open a device on adapter {adapter}: {reason}")]
    Device { adapter: String, reason: String },
    #[error("image size {width}x{height} is not allowed: each side must be 1..={max} pixels")]
    Size { width: u32, height: u32, max: u32 },
    #[error("GPU error while rendering: {0}")]
    Gpu(String),
    #[error("reading the image back failed: {0}")]
    Readback(String),
}

/// A device, a queue and a renderer for offscreen images; reuse it for many frames.
pub struct Offscreen {
    device: wgpu::Device,
    queue: wgpu::Queue,
    info: wgpu::AdapterInfo,
    renderer: Renderer,
}

impl Offscreen {
    /// Opens the default adapter and a device on it, for a 4x MSAA renderer.
    pub fn new() -> Result<Offscreen, RenderError> {
        Offscreen::with_samples(crate::SAMPLES)
    }

    /// As [`Offscreen::new`], with `samples` MSAA samples per pixel (see
    /// [`Renderer::with_samples`]).
    pub fn with_samples(samples: u32) -> Result<Offscreen, RenderError> {
        let instance = wgpu::Instance::new(wgpu::InstanceDescriptor::new_without_display_handle_from_env());
        let options = wgpu::RequestAdapterOptions {
            power_preference: wgpu::PowerPreference::from_env().unwrap_or_default(),
            ..Default::default()
        };
        let adapter = pollster::block_on(instance.request_adapter(&options)).map_err(|e| RenderError::NoAdapter(e.to_string()))?;
        let info = adapter.get_info();
        let desc = wgpu::DeviceDescriptor {
            label: Some("isoblob offscreen"),
            // All the adapter offers: the largest images, and the heat map where it can run.
            required_limits: adapter.limits(),
            ..Default::default()
        };
        let (device, queue) = pollster::block_on(adapter.request_device(&desc))
            .map_err(|e| RenderError::Device { adapter: info.name.clone(), reason: e.to_string() })?;
        let renderer = Renderer::with_samples(&device, OFFSCREEN_FORMAT, samples);
        Ok(Offscreen { device, queue, info, renderer })
    }

    /// The adapter in use (name, backend, device type).
    pub fn adapter_info(&self) -> &wgpu::AdapterInfo {
        &self.info
    }

    /// The renderer (to read `allocations`, `heat_supported`).
    pub fn renderer(&self) -> &Renderer {
        &self.renderer
    }

    /// Largest image side this device allows.
    pub fn max_side(&self) -> u32 {
        self.device.limits().max_texture_dimension_2d
    }

    /// Renders `frame` as `view` says into an image of `view.size_px`.
    pub fn render(&mut self, frame: &Frame, view: &View) -> Result<(RgbaImage, PrepareStats), RenderError> {
        let [width, height] = view.size_px;
        let max = self.max_side();
        if width == 0 || height == 0 || width > max || height > max {
            return Err(RenderError::Size { width, height, max });
        }
        let scope = self.device.push_error_scope(wgpu::ErrorFilter::Validation);
        let stats = self.renderer.prepare(&self.device, &self.queue, frame, view);
        let texture = self.device.create_texture(&wgpu::TextureDescriptor {
            label: Some("isoblob offscreen target"),
            size: wgpu::Extent3d { width, height, depth_or_array_layers: 1 },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format: OFFSCREEN_FORMAT,
            usage: wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC,
            view_formats: &[],
        });
        let padded = (4 * width).next_multiple_of(wgpu::COPY_BYTES_PER_ROW_ALIGNMENT);
        let readback = self.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("isoblob readback"),
            size: padded as u64 * height as u64,
            usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
            mapped_at_creation: false,
        });
        let mut encoder = self.device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("isoblob offscreen") });
        self.renderer.render(&mut encoder, &texture.create_view(&Default::default()));
        encoder.copy_texture_to_buffer(
            wgpu::TexelCopyTextureInfo { texture: &texture, mip_level: 0, origin: wgpu::Origin3d::ZERO, aspect: wgpu::TextureAspect::All },
            wgpu::TexelCopyBufferInfo {
                buffer: &readback,
                layout: wgpu::TexelCopyBufferLayout { offset: 0, bytes_per_row: Some(padded), rows_per_image: Some(height) },
            },
            wgpu::Extent3d { width, height, depth_or_array_layers: 1 },
        );
        self.queue.submit([encoder.finish()]);
        if let Some(e) = pollster::block_on(scope.pop()) {
            return Err(RenderError::Gpu(e.to_string()));
        }
        let pixels = self.read(&readback, width, height, padded)?;
        let img = RgbaImage::from_raw(width, height, pixels).ok_or_else(|| RenderError::Readback("pixel count mismatch".into()))?;
        Ok((img, stats))
    }

    /// Maps `buf` and strips the row padding.
    fn read(&self, buf: &wgpu::Buffer, width: u32, height: u32, padded: u32) -> Result<Vec<u8>, RenderError> {
        let (tx, rx) = mpsc::channel();
        buf.slice(..).map_async(wgpu::MapMode::Read, move |r| {
            let _ = tx.send(r);
        });
        self.device.poll(wgpu::PollType::wait_indefinitely()).map_err(|e| RenderError::Readback(e.to_string()))?;
        rx.recv()
            .map_err(|e| RenderError::Readback(e.to_string()))?
            .map_err(|e| RenderError::Readback(e.to_string()))?;
        let row = 4 * width as usize;
        let mut out = Vec::with_capacity(row * height as usize);
        {
            let data = buf.get_mapped_range(..).map_err(|e| RenderError::Readback(e.to_string()))?;
            for y in 0..height as usize {
                let start = y * padded as usize;
                out.extend_from_slice(&data[start..start + row]);
            }
        }
        buf.unmap();
        Ok(out)
    }
}

/// Renders one frame into a `width` x `height` image with the given overlays, on a device
/// opened for the purpose (use [`Offscreen`] to render many).
pub fn render_to_rgba(frame: &Frame, width: u32, height: u32, overlays: Overlays) -> Result<RgbaImage, RenderError> {
    let mut off = Offscreen::new()?;
    let view = View { size_px: [width, height], area: None, overlays };
    off.render(frame, &view).map(|(img, _)| img)
}
