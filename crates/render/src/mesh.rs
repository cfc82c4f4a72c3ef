//! The CPU-side triangle mesh of one frame: coloured vertices in world coordinates and a
//! triangle list, in drawing order (later triangles are drawn over earlier ones). Its vectors
//! are cleared, not freed, between frames.

use bytemuck::{Pod, Zeroable};
use glam::DVec2;
use lyon_tessellation::{FillVertex, FillVertexConstructor, StrokeVertex, StrokeVertexConstructor, VertexBuffers};

use crate::palette::{srgb_to_linear, Rgb};

/// One vertex as the mesh shader reads it: world position and colour (straight alpha, in the
/// target's encoding: linear for an sRGB target, sRGB otherwise).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct Vertex {
    pub pos: [f32; 2],
    pub color: [f32; 4],
}

/// A colour ready for the target.
pub type Rgba = [f32; 4];

/// Triangles of one frame.
pub struct Mesh {
    pub buffers: VertexBuffers<Vertex, u32>,
    /// Whether the target stores sRGB (then colours are given to it in linear light).
    linear: bool,
}

impl Mesh {
    /// An empty mesh for a target whose format is sRGB-encoded (`srgb_target`) or not.
    pub fn new(srgb_target: bool) -> Mesh {
        Mesh { buffers: VertexBuffers::new(), linear: srgb_target }
    }

    pub fn clear(&mut self) {
        self.buffers.clear();
    }

    /// The sRGB colour `c` with opacity `alpha`, encoded for the target.
    pub fn color(&self, c: Rgb, alpha: f32) -> Rgba {
        let c = if self.linear { c.map(srgb_to_linear) } else { c };
        [c[0], c[1], c[2], alpha]
    }

    /// A quadrilateral `a b c d` (in order around it).
    pub fn quad(&mut self, a: DVec2, b: DVec2, c: DVec2, d: DVec2, color: Rgba) {
        let base = self.buffers.vertices.len() as u32;
        for p in [a, b, c, d] {
            self.buffers.vertices.push(Vertex { pos: [p.x as f32, p.y as f32], color });
        }
        self.buffers.indices.extend_from_slice(&[base, base + 1, base + 2, base, base + 2, base + 3]);
    }

    /// An axis-aligned rectangle between corners `lo` and `hi`.
    pub fn rect(&mut self, lo: DVec2, hi: DVec2, color: Rgba) {
        self.quad(lo, DVec2::new(hi.x, lo.y), hi, DVec2::new(lo.x, hi.y), color);
    }

    /// A square of half side `half` centred on `c`.
    pub fn square(&mut self, c: DVec2, half: f64, color: Rgba) {
        self.rect(c - DVec2::splat(half), c + DVec2::splat(half), color);
    }

    /// A straight line of width `width` from `a` to `b`, with flat ends (nothing for `a == b`).
    pub fn line(&mut self, a: DVec2, b: DVec2, width: f64, color: Rgba) {
        let d = b - a;
        let len = d.length();
        if len <= 0.0 || !len.is_finite() {
            return;
        }
        let n = d.perp() * (0.5 * width / len);
        self.quad(a - n, b - n, b + n, a + n, color);
    }
}

/// A lyon vertex constructor that gives every vertex one colour.
pub struct Paint(pub Rgba);

impl FillVertexConstructor<Vertex> for Paint {
    fn new_vertex(&mut self, v: FillVertex) -> Vertex {
        let p = v.position();
        Vertex { pos: [p.x, p.y], color: self.0 }
    }
}

impl StrokeVertexConstructor<Vertex> for Paint {
    fn new_vertex(&mut self, v: StrokeVertex) -> Vertex {
        let p = v.position();
        Vertex { pos: [p.x, p.y], color: self.0 }
    }
}
