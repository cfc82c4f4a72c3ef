//! GPU buffers reused from frame to frame, and the uniform block every pass reads.

use bytemuck::{Pod, Zeroable};

/// A buffer that keeps its allocation between frames and grows (to the next power of two) only
/// when a frame's data does not fit.
pub struct GrowBuffer {
    buffer: wgpu::Buffer,
    label: &'static str,
    usage: wgpu::BufferUsages,
}

impl GrowBuffer {
    /// A buffer of `capacity` bytes (at least 256) for `usage` (`COPY_DST` is added).
    pub fn new(device: &wgpu::Device, label: &'static str, usage: wgpu::BufferUsages, capacity: u64) -> GrowBuffer {
        let usage = usage | wgpu::BufferUsages::COPY_DST;
        let buffer = create(device, label, usage, capacity.max(256));
        GrowBuffer { buffer, label, usage }
    }

    /// Uploads `data` at offset 0 (its length must be a multiple of 4); returns `true` when the
    /// buffer had to be reallocated (bind groups that name it must then be rebuilt).
    pub fn write(&mut self, device: &wgpu::Device, queue: &wgpu::Queue, data: &[u8]) -> bool {
        let need = data.len() as u64;
        let grew = need > self.buffer.size();
        if grew {
            self.buffer = create(device, self.label, self.usage, need.next_power_of_two());
        }
        if need > 0 {
            queue.write_buffer(&self.buffer, 0, data);
        }
        grew
    }

    pub fn buffer(&self) -> &wgpu::Buffer {
        &self.buffer
    }
}

fn create(device: &wgpu::Device, label: &str, usage: wgpu::BufferUsages, size: u64) -> wgpu::Buffer {
    device.create_buffer(&wgpu::BufferDescriptor { label: Some(label), size, usage, mapped_at_creation: false })
}

/// The uniform block of `shaders/*.wgsl` (`struct Globals`): world to clip space
/// `ndc = world * scale + offset`, the box size, the number of primitives in the heat map's
/// storage buffer, whether colours must be written in linear light (sRGB target), and the
/// letterbox scale in pixels per world unit.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct Globals {
    pub scale: [f32; 2],
    pub offset: [f32; 2],
    pub world: [f32; 2],
    pub count: u32,
    pub linear_out: u32,
    pub px_per_unit: f32,
    pub _pad: [f32; 3],
}

/// The bind group layout of group 0 (the `Globals` uniform), shared by every pipeline.
pub fn globals_layout(device: &wgpu::Device) -> wgpu::BindGroupLayout {
    device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
        label: Some("isoblob globals"),
        entries: &[wgpu::BindGroupLayoutEntry {
            binding: 0,
            visibility: wgpu::ShaderStages::VERTEX_FRAGMENT,
            ty: wgpu::BindingType::Buffer {
                ty: wgpu::BufferBindingType::Uniform,
                has_dynamic_offset: false,
                min_binding_size: wgpu::BufferSize::new(std::mem::size_of::<Globals>() as u64),
            },
            count: None,
        }],
    })
}
