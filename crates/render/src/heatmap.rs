//! The field heat map: a triangle over the box, drawn under the objects, whose fragment shader
//! (`shaders/heat.wgsl`) sums every primitive's Wyvill field (eq. [2]) from a storage buffer of
//! `(x, y, R, s)`. It shows the sum over all primitives, which is each object's own field
//! wherever objects do not overlap.

use bytemuck::{Pod, Zeroable};
use isoblob_sim::Frame;

use crate::gpu::GrowBuffer;

/// One primitive as `heat.wgsl` reads it.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
struct GpuPrimitive {
    pos: [f32; 2],
    radius: f32,
    strength: f32,
}

/// The heat-map pipeline and its storage buffer of primitives.
pub struct HeatMap {
    pipeline: wgpu::RenderPipeline,
    layout: wgpu::BindGroupLayout,
    primitives: GrowBuffer,
    bind_group: wgpu::BindGroup,
    scratch: Vec<GpuPrimitive>,
}

impl HeatMap {
    /// Whether `device` can run it (a storage buffer read in a fragment shader).
    pub fn supported(device: &wgpu::Device) -> bool {
        device.limits().max_storage_buffers_per_shader_stage >= 1
    }

    pub fn new(device: &wgpu::Device, globals: &wgpu::BindGroupLayout, format: wgpu::TextureFormat, samples: u32) -> HeatMap {
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("isoblob heat primitives"),
            entries: &[wgpu::BindGroupLayoutEntry {
                binding: 0,
                visibility: wgpu::ShaderStages::FRAGMENT,
                ty: wgpu::BindingType::Buffer {
                    ty: wgpu::BufferBindingType::Storage { read_only: true },
                    has_dynamic_offset: false,
                    min_binding_size: wgpu::BufferSize::new(std::mem::size_of::<GpuPrimitive>() as u64),
                },
                count: None,
            }],
        });
        let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("heat.wgsl"),
            source: wgpu::ShaderSource::Wgsl(include_str!("../../../shaders/heat.wgsl").into()),
        });
        let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("isoblob heat"),
            bind_group_layouts: &[Some(globals), Some(&layout)],
            immediate_size: 0,
        });
        let pipeline = device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
            label: Some("isoblob heat"),
            layout: Some(&pipeline_layout),
            vertex: wgpu::VertexState {
                module: &module,
                entry_point: Some("vs_main"),
                compilation_options: Default::default(),
                buffers: &[],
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
                    blend: None,
                    write_mask: wgpu::ColorWrites::ALL,
                })],
            }),
            multiview_mask: None,
            cache: None,
        });
        let primitives = GrowBuffer::new(device, "isoblob heat primitives", wgpu::BufferUsages::STORAGE, 64 * 16);
        let bind_group = bind(device, &layout, &primitives);
        HeatMap { pipeline, layout, primitives, bind_group, scratch: Vec::new() }
    }

    /// Uploads the frame's primitives; returns how many, and whether a buffer was reallocated.
    pub fn prepare(&mut self, device: &wgpu::Device, queue: &wgpu::Queue, frame: &Frame) -> (u32, bool) {
        let p = frame.primitives;
        self.scratch.clear();
        self.scratch.extend((0..p.len()).map(|i| GpuPrimitive {
            pos: [p.pos[i].x as f32, p.pos[i].y as f32],
            radius: p.radius[i] as f32,
            strength: p.strength[i] as f32,
        }));
        let grew = self.primitives.write(device, queue, bytemuck::cast_slice(&self.scratch));
        if grew {
            self.bind_group = bind(device, &self.layout, &self.primitives);
        }
        (self.scratch.len() as u32, grew)
    }

    /// Draws the triangle that covers the box (group 0 must already be set).
    pub fn draw(&self, pass: &mut wgpu::RenderPass<'_>) {
        pass.set_pipeline(&self.pipeline);
        pass.set_bind_group(1, &self.bind_group, &[]);
        pass.draw(0..3, 0..1);
    }
}

fn bind(device: &wgpu::Device, layout: &wgpu::BindGroupLayout, buf: &GrowBuffer) -> wgpu::BindGroup {
    device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: Some("isoblob heat primitives"),
        layout,
        entries: &[wgpu::BindGroupEntry { binding: 0, resource: buf.buffer().as_entire_binding() }],
    })
}
