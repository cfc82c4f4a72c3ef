//! The side panel's egui output drawn into a texture of its own and copied into each frame
//! while it does not change.
//!
//! A software rasteriser (lavapipe) spends more on egui's few thousand textured, feathered
//! triangles than on the whole world (about 15 ms a frame at 1400x900 here). The panel changes
//! a few times a second (its readout refreshes every `panel::READOUT_PERIOD_S`, and on hover
//! or a click), so most frames copy its pixels (one texture-to-texture copy, no shading)
//! instead of drawing them. What egui paints outside the panel (the grab marker, a dragged
//! material, dialogs, tooltips over the box) is drawn into the frame directly, every frame.

use egui::epaint::{ClippedPrimitive, Primitive};

/// The panel's texture and a fingerprint of what it holds.
pub struct PanelLayer {
    texture: Option<wgpu::Texture>,
    /// Fingerprint of the primitives drawn into it (0: nothing valid).
    key: u64,
    /// Times it was drawn (the end-to-end log reports it).
    pub redraws: u64,
}

/// egui's primitives split by where they are clipped: inside the panel's strip, or elsewhere.
pub struct Split {
    pub panel: Vec<ClippedPrimitive>,
    pub rest: Vec<ClippedPrimitive>,
}

/// Splits `jobs` (in paint order) into those that paint within the strip `x <= width + 1`
/// points (their clipped bounds; the panel's edge line straddles `x = width`) and the rest.
/// Each part keeps its order; a primitive of the rest that egui painted under a panel one ends
/// up over it, which only happens for shapes that cross into the panel from outside (a
/// tooltip, a dragged material) and belong on top anyway.
pub fn split(jobs: &[ClippedPrimitive], width: f32) -> Split {
    let (panel, rest) = jobs.iter().cloned().partition(|j| match &j.primitive {
        Primitive::Mesh(m) => m.calc_bounds().intersect(j.clip_rect).max.x <= width + 1.0,
        Primitive::Callback(_) => false,
    });
    Split { panel, rest }
}

/// A fingerprint of primitives: clip rectangles, textures, vertices and indices (FNV-1a over
/// 32-bit words; a collision would show a stale panel until the next change).
pub fn fingerprint(jobs: &[ClippedPrimitive]) -> u64 {
    const PRIME: u64 = 0x0000_0100_0000_01b3;
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    let mut word = |w: u32| h = (h ^ w as u64).wrapping_mul(PRIME);
    for j in jobs {
        let r = j.clip_rect;
        for v in [r.min.x, r.min.y, r.max.x, r.max.y] {
            word(v.to_bits());
        }
        match &j.primitive {
            Primitive::Mesh(m) => {
                let (kind, id) = match m.texture_id {
                    egui::TextureId::Managed(id) => (1, id),
                    egui::TextureId::User(id) => (2, id),
                };
                word(kind);
                word(id as u32);
                word((id >> 32) as u32);
                word(m.vertices.len() as u32);
                for v in &m.vertices {
                    word(v.pos.x.to_bits());
                    word(v.pos.y.to_bits());
                    word(v.uv.x.to_bits());
                    word(v.uv.y.to_bits());
                    word(u32::from_le_bytes(v.color.to_array()));
                }
                for &i in &m.indices {
                    word(i);
                }
            }
            Primitive::Callback(_) => word(3),
        }
    }
    h.max(1)
}

impl PanelLayer {
    pub fn new() -> PanelLayer {
        PanelLayer { texture: None, key: 0, redraws: 0 }
    }

    /// Whether the texture is `size` pixels.
    pub fn has_size(&self, size: [u32; 2]) -> bool {
        self.texture.as_ref().is_some_and(|t| t.width() == size[0] && t.height() == size[1])
    }

    /// Makes the texture hold `jobs` drawn over `background`, at `size` pixels: redraws it (and
    /// submits that) only when the size, the primitives or egui's textures changed.
    #[allow(clippy::too_many_arguments)]
    pub fn update(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        egui: &mut egui_wgpu::Renderer,
        format: wgpu::TextureFormat,
        size: [u32; 2],
        pixels_per_point: f32,
        background: wgpu::Color,
        jobs: &[ClippedPrimitive],
        textures_changed: bool,
    ) {
        if !self.has_size(size) {
            self.texture = Some(device.create_texture(&wgpu::TextureDescriptor {
                label: Some("isoblob panel"),
                size: wgpu::Extent3d { width: size[0], height: size[1], depth_or_array_layers: 1 },
                mip_level_count: 1,
                sample_count: 1,
                dimension: wgpu::TextureDimension::D2,
                format,
                usage: wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC,
                view_formats: &[],
            }));
            self.key = 0;
        }
        let key = fingerprint(jobs);
        if key == self.key && !textures_changed {
            return;
        }
        let texture = self.texture.as_ref().expect("made above");
        let view = texture.create_view(&wgpu::TextureViewDescriptor::default());
        let screen = egui_wgpu::ScreenDescriptor { size_in_pixels: size, pixels_per_point };
        let mut encoder = device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("isoblob panel") });
        let commands = egui.update_buffers(device, queue, &mut encoder, jobs, &screen);
        {
            let mut pass = egui_pass(&mut encoder, &view, wgpu::LoadOp::Clear(background), "isoblob panel");
            egui.render(&mut pass, jobs, &screen);
        }
        // submitted now: the buffers egui just filled are refilled for the rest of the frame
        queue.submit(commands.into_iter().chain([encoder.finish()]));
        self.key = key;
        self.redraws += 1;
    }

    /// Copies the panel into the top-left corner of `target` (same format, at least as large).
    pub fn copy_into(&self, encoder: &mut wgpu::CommandEncoder, target: &wgpu::Texture) {
        let Some(t) = &self.texture else { return };
        encoder.copy_texture_to_texture(t.as_image_copy(), target.as_image_copy(), t.size());
    }
}

/// A render pass for egui over one colour target, cleared or loaded as `load` says.
pub fn egui_pass(encoder: &mut wgpu::CommandEncoder, view: &wgpu::TextureView, load: wgpu::LoadOp<wgpu::Color>, label: &str) -> wgpu::RenderPass<'static> {
    encoder
        .begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some(label),
            color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                view,
                depth_slice: None,
                resolve_target: None,
                ops: wgpu::Operations { load, store: wgpu::StoreOp::Store },
            })],
            depth_stencil_attachment: None,
            timestamp_writes: None,
            occlusion_query_set: None,
            multiview_mask: None,
        })
        .forget_lifetime()
}

#[cfg(test)]
mod tests {
    use super::*;
    use egui::{Color32, Mesh, Pos2, Rect};

    fn job(x: f32, color: Color32) -> ClippedPrimitive {
        let mut m = Mesh::default();
        m.colored_vertex(Pos2::new(x, 0.0), color);
        m.colored_vertex(Pos2::new(x + 1.0, 0.0), color);
        m.colored_vertex(Pos2::new(x, 1.0), color);
        m.add_triangle(0, 1, 2);
        ClippedPrimitive { clip_rect: Rect::from_min_max(Pos2::ZERO, Pos2::new(x + 10.0, 900.0)), primitive: Primitive::Mesh(m) }
    }

    #[test]
    fn split_keeps_the_panel_strip_and_the_order() {
        let mut clipped = job(295.0, Color32::RED);
        clipped.clip_rect.max.x = 300.0;
        let jobs = vec![job(10.0, Color32::RED), job(500.0, Color32::RED), job(20.0, Color32::BLUE), job(300.5, Color32::RED), clipped];
        let s = split(&jobs, 300.0);
        assert_eq!(s.panel.len(), 3, "inside, inside, and the one clipped to the strip");
        assert_eq!(s.rest.len(), 2, "the one at 500 and the one reaching 301.5");
        assert_eq!(s.panel[1].clip_rect.max.x, 30.0);
    }

    #[test]
    fn fingerprint_sees_a_changed_colour_position_or_clip() {
        let a = fingerprint(&[job(10.0, Color32::RED)]);
        assert_eq!(a, fingerprint(&[job(10.0, Color32::RED)]));
        assert_ne!(a, fingerprint(&[job(10.0, Color32::BLUE)]));
        assert_ne!(a, fingerprint(&[job(11.0, Color32::RED)]));
        let mut clipped = job(10.0, Color32::RED);
        clipped.clip_rect.max.y = 800.0;
        assert_ne!(a, fingerprint(&[clipped]));
        assert_ne!(a, fingerprint(&[]));
    }
}
