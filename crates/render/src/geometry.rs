//! CPU tessellation of a frame (lyon), in drawing order: each object's boundary loops filled
//! and outlined, the funnel segments, the overlays (see `overlays`), the letterbox bars and the
//! box walls, which hide whatever reaches past the box, and last the seeds overlay.
//!
//! An object's loops (outer boundaries counter-clockwise, holes clockwise, as
//! `isoblob_sim::boundary` builds them) are filled as one path with the non-zero rule, so holes
//! stay empty. Its outline is stroked along the loops moved inwards by half the stroke width, so
//! that the drawn silhouette is the seed polygon itself: the outline never makes an object look
//! bigger than its seeds say.

use glam::DVec2;
use isoblob_sim::Frame;
use lyon_tessellation::math::point;
use lyon_tessellation::path::PathEvent;
use lyon_tessellation::{
    BuffersBuilder, FillOptions, FillRule, FillTessellator, LineJoin, StrokeOptions, StrokeTessellator,
};

use crate::mesh::{Mesh, Paint, Rgba};
use crate::palette;
use crate::view::{Letterbox, View};

/// Outline width in pixels.
pub const OUTLINE_PX: f64 = 1.5;
/// Width of box walls and funnel segments in pixels.
pub const OBSTACLE_PX: f64 = 5.0;
/// Opacity of the fills when the heat map is drawn under them.
const FILL_ALPHA_OVER_HEAT: f32 = 0.55;
/// Curve flattening tolerance in pixels (circles, stroke joins).
const TOLERANCE_PX: f64 = 0.1;

/// Reusable tessellators and scratch space.
#[derive(Default)]
pub struct Tessellation {
    fill: FillTessellator,
    stroke: StrokeTessellator,
    events: Vec<PathEvent>,
    inset: Vec<DVec2>,
    order: Vec<u32>,
    /// Influence-graph edges of the frame (overlay scratch).
    pub(crate) edges: Vec<(u32, u32)>,
    /// Paths lyon refused this frame (drawn without them, counted in the stats).
    pub failures: u32,
}

impl Tessellation {
    /// Appends the whole frame to `mesh` (which the caller cleared).
    pub fn build(&mut self, frame: &Frame, view: &View, lb: &Letterbox, mesh: &mut Mesh) {
        self.failures = 0;
        self.objects(frame, lb, view.overlays.heat, mesh);
        self.segments(frame, lb, mesh);
        crate::overlays::build(self, frame, &view.overlays, lb, mesh);
        // Last, so that they hide whatever reaches past the box (overlay circles, say).
        letterbox_bars(frame.size, view, lb, mesh);
        walls(frame, lb, mesh);
        if view.overlays.seeds {
            crate::overlays::seeds(frame, lb, mesh);
        }
    }

    /// Fills and outlines every object's loops; over the heat map (`heat`) the fills are
    /// translucent so that the field shows through.
    fn objects(&mut self, frame: &Frame, lb: &Letterbox, heat: bool, mesh: &mut Mesh) {
        let alpha = if heat { FILL_ALPHA_OVER_HEAT } else { 1.0 };
        let loops = frame.loops();
        self.order.clear();
        self.order.extend(0..loops.len() as u32);
        self.order.sort_by_key(|&l| loops[l as usize].object);
        let fill_opts = FillOptions::tolerance(lb.px(TOLERANCE_PX) as f32).with_fill_rule(FillRule::NonZero);
        let width = lb.px(OUTLINE_PX);
        let stroke_opts = StrokeOptions::tolerance(lb.px(TOLERANCE_PX) as f32)
            .with_line_width(width as f32)
            .with_line_join(LineJoin::MiterClip);
        for obj in frame.objects {
            let first = self.order.partition_point(|&l| loops[l as usize].object < obj.id);
            let count = self.order[first..].iter().take_while(|&&l| loops[l as usize].object == obj.id).count();
            if count == 0 {
                continue;
            }
            let base = frame.materials.get(obj.material as usize).map_or((0.5, 0.5, 0.5), |m| m.color);
            let fill = palette::object_shade(base, obj.id);
            let ids = first..first + count;

            self.events.clear();
            for k in ids.clone() {
                let pts = frame.boundaries.points_of(&loops[self.order[k] as usize]);
                push_closed(&mut self.events, pts.iter().copied());
            }
            let paint = Paint(mesh.color(fill, alpha));
            let mut out = BuffersBuilder::new(&mut mesh.buffers, paint);
            if self.fill.tessellate(self.events.iter().copied(), &fill_opts, &mut out).is_err() {
                self.failures += 1;
            }

            let outline = mesh.color(palette::outline_of(fill), 1.0);
            for k in ids {
                let pts = frame.boundaries.points_of(&loops[self.order[k] as usize]);
                inset(pts, 0.5 * width, &mut self.inset);
                self.events.clear();
                push_closed(&mut self.events, self.inset.iter().copied());
                let mut out = BuffersBuilder::new(&mut mesh.buffers, Paint(outline));
                if self.stroke.tessellate(self.events.iter().copied(), &stroke_opts, &mut out).is_err() {
                    self.failures += 1;
                }
            }
        }
    }

    /// Segments (the funnel): thick lines with round ends.
    fn segments(&mut self, frame: &Frame, lb: &Letterbox, mesh: &mut Mesh) {
        let t = lb.px(OBSTACLE_PX);
        let color = mesh.color(palette::OBSTACLE, 1.0);
        for s in &frame.obstacles.segments {
            mesh.line(s.a, s.b, t, color);
            self.disc(s.a, 0.5 * t, lb, color, mesh);
            self.disc(s.b, 0.5 * t, lb, color, mesh);
        }
    }

    /// A filled disc.
    pub fn disc(&mut self, c: DVec2, r: f64, lb: &Letterbox, color: Rgba, mesh: &mut Mesh) {
        let opts = FillOptions::tolerance(lb.px(TOLERANCE_PX) as f32);
        let mut out = BuffersBuilder::new(&mut mesh.buffers, Paint(color));
        if self.fill.tessellate_circle(point(c.x as f32, c.y as f32), r as f32, &opts, &mut out).is_err() {
            self.failures += 1;
        }
    }

    /// A circle outline of radius `r` and width `width_px` pixels.
    pub fn ring(&mut self, c: DVec2, r: f64, width_px: f64, lb: &Letterbox, color: Rgba, mesh: &mut Mesh) {
        let opts = StrokeOptions::tolerance(lb.px(TOLERANCE_PX) as f32).with_line_width(lb.px(width_px) as f32);
        let mut out = BuffersBuilder::new(&mut mesh.buffers, Paint(color));
        if self.stroke.tessellate_circle(point(c.x as f32, c.y as f32), r as f32, &opts, &mut out).is_err() {
            self.failures += 1;
        }
    }
}

/// The bars around the box, up to the target's edges (the target is cleared to the
/// background colour, so the box itself costs no drawing).
fn letterbox_bars(world: DVec2, view: &View, lb: &Letterbox, mesh: &mut Mesh) {
    let lo = lb.to_world(DVec2::new(0.0, view.size_px[1] as f64));
    let hi = lb.to_world(DVec2::new(view.size_px[0] as f64, 0.0));
    let c = mesh.color(palette::LETTERBOX, 1.0);
    mesh.rect(lo, DVec2::new(0.0, hi.y), c);
    mesh.rect(DVec2::new(world.x, lo.y), hi, c);
    mesh.rect(DVec2::new(0.0, lo.y), DVec2::new(world.x, 0.0), c);
    mesh.rect(DVec2::new(0.0, world.y), DVec2::new(world.x, hi.y), c);
}

/// Box walls: bands just outside the box, so that they hide nothing inside it.
fn walls(frame: &Frame, lb: &Letterbox, mesh: &mut Mesh) {
    let Some(w) = frame.obstacles.walls else { return };
    let t = lb.px(OBSTACLE_PX);
    let color = mesh.color(palette::OBSTACLE, 1.0);
    mesh.rect(DVec2::new(-t, -t), DVec2::new(w.x + t, 0.0), color);
    mesh.rect(DVec2::new(-t, w.y), DVec2::new(w.x + t, w.y + t), color);
    mesh.rect(DVec2::new(-t, 0.0), DVec2::new(0.0, w.y), color);
    mesh.rect(DVec2::new(w.x, 0.0), DVec2::new(w.x + t, w.y), color);
}

/// Appends the path events of the closed polygon `pts` (nothing for fewer than 3 points).
fn push_closed(events: &mut Vec<PathEvent>, pts: impl ExactSizeIterator<Item = DVec2> + Clone) {
    if pts.len() < 3 {
        return;
    }
    let to = |p: DVec2| point(p.x as f32, p.y as f32);
    let mut it = pts.map(to);
    let Some(first) = it.next() else { return };
    events.push(PathEvent::Begin { at: first });
    let mut last = first;
    for p in it {
        events.push(PathEvent::Line { from: last, to: p });
        last = p;
    }
    events.push(PathEvent::End { last, first, close: true });
}

/// The closed polygon `pts` moved by `d` to the left of its direction of travel (inwards for a
/// counter-clockwise outer loop and for a clockwise hole alike), with mitred corners whose
/// reach is capped at 4 `d`.
fn inset(pts: &[DVec2], d: f64, out: &mut Vec<DVec2>) {
    out.clear();
    let n = pts.len();
    for i in 0..n {
        let (prev, cur, next) = (pts[(i + n - 1) % n], pts[i], pts[(i + 1) % n]);
        let mut a = (cur - prev).perp().normalize_or_zero();
        let mut b = (next - cur).perp().normalize_or_zero();
        if a == DVec2::ZERO {
            a = b;
        }
        if b == DVec2::ZERO {
            b = a;
        }
        let m = (a + b).normalize_or_zero();
        let p = if m == DVec2::ZERO { cur + a * d } else { cur + m * (d / m.dot(a).max(0.25)) };
        out.push(p);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn inset_moves_a_ccw_square_inwards() {
        let sq = [DVec2::new(0.0, 0.0), DVec2::new(10.0, 0.0), DVec2::new(10.0, 10.0), DVec2::new(0.0, 10.0)];
        let mut out = Vec::new();
        inset(&sq, 1.0, &mut out);
        let want = [DVec2::new(1.0, 1.0), DVec2::new(9.0, 1.0), DVec2::new(9.0, 9.0), DVec2::new(1.0, 9.0)];
        for (p, q) in out.iter().zip(want) {
            assert!((*p - q).length() < 1e-12, "{p} {q}");
        }
        let rev: Vec<DVec2> = sq.iter().rev().copied().collect();
        inset(&rev, 1.0, &mut out);
        assert!(out.iter().all(|p| p.x < 0.0 || p.x > 10.0 || p.y < 0.0 || p.y > 10.0), "a CW loop (a hole) grows");
    }
}
