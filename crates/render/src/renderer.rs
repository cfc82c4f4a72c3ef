//! The renderer: one `Frame` into any `wgpu::TextureView` of the format it was made for.
//!
//! `prepare` tessellates the frame on the CPU and uploads it into buffers kept from frame to
//! frame (they grow when too small and are never recreated otherwise); `render` records one
//! render pass into a 4x multisampled texture of its own, resolved into the target (or, for a
//! renderer made with one sample, straight into the target).

use std::time::Instant;

use isoblob_sim::Frame;

use crate::geometry::Tessellation;
use crate::gpu::{globals_layout, Globals, GrowBuffer};
use crate::heatmap::HeatMap;
use crate::mesh::{Mesh, Vertex};
use crate::palette;
use crate::view::View;

/// MSAA sample count of [`Renderer::new`].
pub const SAMPLES: u32 = 4;

/// What the last `prepare` did.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PrepareStats {
    pub vertices: u32,
    pub indices: u32,
    /// Primitives uploaded for the heat map (0 when it is off).
    pub heat_primitives: u32,
    /// Paths lyon could not tessellate (left out of the picture).
    pub failures: u32,
    /// CPU time of tessellation and uploads, in milliseconds.
    pub cpu_ms: f64,
}

/// The multisampled colour target, kept while the target size stays the same (absent for a
/// single-sample renderer, or before the first `prepare`).
struct Msaa {
    view: wgpu::TextureView,
    size: [u32; 2],
}

/// Draws frames into targets of one texture format.
pub struct Renderer {
    format: wgpu::TextureFormat,
    samples: u32,
    pipeline: wgpu::RenderPipeline,
    /// The same without blending, for frames with no translucent triangle: a software
    /// rasteriser then writes each pixel without reading it first.
    opaque: wgpu::RenderPipeline,
    /// Whether the prepared frame has a translucent triangle.
    translucent: bool,
    globals: wgpu::Buffer,
    globals_group: wgpu::BindGroup,
    vertices: GrowBuffer,
    indices: GrowBuffer,
    heat: Option<HeatMap>,
    msaa: Option<Msaa>,
    /// Whether the last `prepare` left something to draw (a view of non-zero size).
    prepared: bool,
    mesh: Mesh,
    tess: Tessellation,
    index_count: u32,
    draw_heat: bool,
    clear: wgpu::Color,
    allocations: u64,
}

impl Renderer {
    /// A renderer for targets of `target_format` (one that supports 4x multisampling, as every
    /// colour format a surface or `Rgba8UnormSrgb` offers does). The heat map is available when
    /// the device can read a storage buffer in a fragment shader ([`Renderer::heat_supported`]).
    pub fn new(device: &wgpu::Device, target_format: wgpu::TextureFormat) -> Renderer {
        Renderer::with_samples(device, target_format, SAMPLES)
    }

    /// A renderer with `samples` MSAA samples per pixel (1 draws straight into the target with
    /// no resolve, for software rasterisers where the resolve is the largest cost; otherwise a
    /// count the format supports, 4 always being one).
    pub fn with_samples(device: &wgpu::Device, target_format: wgpu::TextureFormat, samples: u32) -> Renderer {
        let layout = globals_layout(device);
        let globals = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("isoblob globals"),
            size: std::mem::size_of::<Globals>() as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let globals_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("isoblob globals"),
            layout: &layout,
            entries: &[wgpu::BindGroupEntry { binding: 0, resource: globals.as_entire_binding() }],
        });
        let pipeline = mesh_pipeline(device, &layout, target_format, samples, Some(wgpu::BlendState::ALPHA_BLENDING));
        let opaque = mesh_pipeline(device, &layout, target_format, samples, None);
        let heat = HeatMap::supported(device).then(|| HeatMap::new(device, &layout, target_format, samples));
        let srgb = target_format.is_srgb();
        let mesh = Mesh::new(srgb);
        let l = mesh.color(palette::BACKGROUND, 1.0);
        Renderer {
            format: target_format,
            samples,
            pipeline,
            opaque,
            translucent: false,
            globals,
            globals_group,
            vertices: GrowBuffer::new(device, "isoblob vertices", wgpu::BufferUsages::VERTEX, 1 << 16),
            indices: GrowBuffer::new(device, "isoblob indices", wgpu::BufferUsages::INDEX, 1 << 16),
            heat,
            msaa: None,
            prepared: false,
            mesh,
            tess: Tessellation::default(),
            index_count: 0,
            draw_heat: false,
            clear: wgpu::Color { r: l[0] as f64, g: l[1] as f64, b: l[2] as f64, a: 1.0 },
            allocations: 0,
        }
    }

    /// The letterbox colour as this renderer writes it into its target (for a layer that
    /// covers part of the letterbox and must match it).
    pub fn letterbox_color(&self) -> wgpu::Color {
        let c = self.mesh.color(palette::LETTERBOX, 1.0);
        wgpu::Color { r: c[0] as f64, g: c[1] as f64, b: c[2] as f64, a: 1.0 }
    }

    /// The target format this renderer draws into.
    pub fn format(&self) -> wgpu::TextureFormat {
        self.format
    }

    /// MSAA samples per pixel.
    pub fn samples(&self) -> u32 {
        self.samples
    }

    /// Whether the heat-map overlay can be drawn on this device (otherwise it is ignored).
    pub fn heat_supported(&self) -> bool {
        self.heat.is_some()
    }

    /// GPU buffers and textures (re)allocated since the renderer was made: it stays constant
    /// from frame to frame once the buffers are large enough and the size is unchanged.
    pub fn allocations(&self) -> u64 {
        self.allocations
    }

    /// Builds the geometry of `frame` for `view` and uploads it. A zero-size view draws nothing.
    pub fn prepare(&mut self, device: &wgpu::Device, queue: &wgpu::Queue, frame: &Frame, view: &View) -> PrepareStats {
        let start = Instant::now();
        let [w, h] = view.size_px;
        self.index_count = 0;
        self.draw_heat = false;
        self.prepared = w > 0 && h > 0;
        if !self.prepared {
            return PrepareStats::default();
        }
        if self.samples > 1 && self.msaa.as_ref().is_none_or(|m| m.size != view.size_px) {
            self.msaa = Some(msaa_target(device, self.format, self.samples, view.size_px));
            self.allocations += 1;
        }
        let lb = view.letterbox(frame.size);
        self.mesh.clear();
        self.tess.build(frame, view, &lb, &mut self.mesh);

        let mut heat_primitives = 0;
        if let (true, Some(heat)) = (view.overlays.heat, self.heat.as_mut()) {
            let (n, grew) = heat.prepare(device, queue, frame);
            heat_primitives = n;
            self.allocations += grew as u64;
            self.draw_heat = true;
        }
        let s = lb.scale as f32;
        let (wf, hf) = (w as f32, h as f32);
        let globals = Globals {
            scale: [2.0 * s / wf, 2.0 * s / hf],
            offset: [
                2.0 * lb.offset.x as f32 / wf - 1.0,
                1.0 - 2.0 * (lb.offset.y as f32 + frame.size.y as f32 * s) / hf,
            ],
            world: [frame.size.x as f32, frame.size.y as f32],
            count: heat_primitives,
            linear_out: self.format.is_srgb() as u32,
            px_per_unit: s,
            _pad: [0.0; 3],
        };
        queue.write_buffer(&self.globals, 0, bytemuck::bytes_of(&globals));
        let b = &self.mesh.buffers;
        self.allocations += self.vertices.write(device, queue, bytemuck::cast_slice::<Vertex, u8>(&b.vertices)) as u64;
        self.allocations += self.indices.write(device, queue, bytemuck::cast_slice(&b.indices)) as u64;
        self.index_count = b.indices.len() as u32;
        self.translucent = b.vertices.iter().any(|v| v.color[3] < 1.0);
        PrepareStats {
            vertices: b.vertices.len() as u32,
            indices: self.index_count,
            heat_primitives,
            failures: self.tess.failures,
            cpu_ms: start.elapsed().as_secs_f64() * 1e3,
        }
    }

    /// Records the pass that draws the last prepared frame into `target` (a view of the
    /// renderer's format and of the prepared size), clearing it first.
    pub fn render(&self, encoder: &mut wgpu::CommandEncoder, target: &wgpu::TextureView) {
        if !self.prepared {
            return;
        }
        let (view, resolve_target, store) = match &self.msaa {
            Some(m) => (&m.view, Some(target), wgpu::StoreOp::Discard),
            _ => (target, None, wgpu::StoreOp::Store),
        };
        let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("isoblob frame"),
            color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                view,
                depth_slice: None,
                resolve_target,
                ops: wgpu::Operations { load: wgpu::LoadOp::Clear(self.clear), store },
            })],
            depth_stencil_attachment: None,
            timestamp_writes: None,
            occlusion_query_set: None,
            multiview_mask: None,
        });
        pass.set_bind_group(0, &self.globals_group, &[]);
        if let (true, Some(heat)) = (self.draw_heat, &self.heat) {
            heat.draw(&mut pass);
        }
        if self.index_count > 0 {
            pass.set_pipeline(if self.translucent || self.draw_heat { &self.pipeline } else { &self.opaque });
            pass.set_vertex_buffer(0, self.vertices.buffer().slice(..));
            pass.set_index_buffer(self.indices.buffer().slice(..), wgpu::IndexFormat::Uint32);
            pass.draw_indexed(0..self.index_count, 0, 0..1);
        }
    }
}

fn msaa_target(device: &wgpu::Device, format: wgpu::TextureFormat, samples: u32, size: [u32; 2]) -> Msaa {
    let texture = device.create_texture(&wgpu::TextureDescriptor {
        label: Some("isoblob msaa"),
        size: wgpu::Extent3d { width: size[0], height: size[1], depth_or_array_layers: 1 },
        mip_level_count: 1,
        sample_count: samples,
        dimension: wgpu::TextureDimension::D2,
        format,
        usage: wgpu::TextureUsages::RENDER_ATTACHMENT,
        view_formats: &[],
    });
    Msaa { view: texture.create_view(&Default::default()), size }
}

fn mesh_pipeline(
    device: &wgpu::Device,
    globals: &wgpu::BindGroupLayout,
    format: wgpu::TextureFormat,
    samples: u32,
    blend: Option<wgpu::BlendState>,
) -> wgpu::RenderPipeline {
    let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: Some("mesh.wgsl"),
        source: wgpu::ShaderSource::Wgsl(include_str!("../../../shaders/mesh.wgsl").into()),
    });
    let layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
        label: Some("isoblob mesh"),
        bind_group_layouts: &[Some(globals)],
        immediate_size: 0,
    });
    device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
        label: Some("isoblob mesh"),
        layout: Some(&layout),
        vertex: wgpu::VertexState {
            module: &module,
            entry_point: Some("vs_main"),
            compilation_options: Default::default(),
            buffers: &[Some(wgpu::VertexBufferLayout {
                array_stride: std::mem::size_of::<Vertex>() as u64,
                step_mode: wgpu::VertexStepMode::Vertex,
                attributes: &wgpu::vertex_attr_array![0 => Float32x2, 1 => Float32x4],
            })],
        },
        primitive: wgpu::PrimitiveState::default(),
        depth_stencil: None,
        multisample: wgpu::MultisampleState { count: samples, ..Default::default() },
        fragment: Some(wgpu::FragmentState {
            module: &module,
            entry_point: Some("fs_main"),
            compilation_options: Default::default(),
            targets: &[Some(wgpu::ColorTargetState {
                format,
                blend,
                write_mask: wgpu::ColorWrites::ALL,
            })],
        }),
        multiview_mask: None,
        cache: None,
    })
}
