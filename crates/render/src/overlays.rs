//! Overlay geometry drawn over the objects: seed axes, influence-graph edges, bulge primitives,
//! and (on top of everything) seeds. The heat map is a separate pass (`heatmap`).

use glam::DVec2;
use isoblob_sim::state::NONE;
use isoblob_sim::Frame;

use crate::geometry::Tessellation;
use crate::mesh::Mesh;
use crate::palette::{self, Rgb};
use crate::view::{Letterbox, Overlays};

/// Half side of a seed's square, in pixels.
const SEED_HALF_PX: f64 = 1.75;

/// Appends the overlays that `o` switches on, except the seeds (see [`seeds`]).
pub fn build(t: &mut Tessellation, frame: &Frame, o: &Overlays, lb: &Letterbox, mesh: &mut Mesh) {
    if o.axes {
        axes(frame, lb, mesh);
    }
    if o.graph {
        graph(&mut t.edges, frame, lb, mesh);
    }
    if o.bulges {
        bulges(t, frame, lb, mesh);
    }
}

/// A thin line from each body primitive's centre to each of its seeds.
fn axes(frame: &Frame, lb: &Letterbox, mesh: &mut Mesh) {
    let color = mesh.color(palette::AXIS, 0.45);
    let w = lb.px(1.0);
    for i in 0..frame.bodies {
        let c = frame.primitives.pos[i];
        for k in 0..frame.seeds_per_primitive {
            mesh.line(c, frame.seed_position(i, k), w, color);
        }
    }
}

/// One line per pair (i, j) such that a seed of body primitive i is invalid because j
/// dominates it (eq. [3]), with a dot on each primitive centre that has an edge.
fn graph(edges: &mut Vec<(u32, u32)>, frame: &Frame, lb: &Letterbox, mesh: &mut Mesh) {
    let n = frame.primitives.len();
    edges.clear();
    for i in 0..frame.bodies {
        for s in frame.seeds_of(i) {
            let j = s.dominated_by;
            if !s.valid() && j != NONE && (j as usize) < n && j as usize != i {
                let i = i as u32;
                edges.push((i.min(j), i.max(j)));
            }
        }
    }
    edges.sort_unstable();
    edges.dedup();
    let color = mesh.color(palette::GRAPH_EDGE, 0.9);
    let (w, half) = (lb.px(1.5), lb.px(2.5));
    for &(a, b) in edges.iter() {
        let (pa, pb) = (frame.primitives.pos[a as usize], frame.primitives.pos[b as usize]);
        mesh.line(pa, pb, w, color);
        mesh.square(pa, half, color);
        mesh.square(pb, half, color);
    }
}

/// A dot at each bulge centre and a circle at half its radius of influence (where a primitive
/// of strength 1 would have its surface).
fn bulges(t: &mut Tessellation, frame: &Frame, lb: &Letterbox, mesh: &mut Mesh) {
    let color = mesh.color(palette::BULGE, 0.9);
    let p = frame.primitives;
    for i in frame.bodies..p.len() {
        if p.bulge_of[i] == NONE {
            continue;
        }
        t.disc(p.pos[i], lb.px(2.0), lb, color, mesh);
        t.ring(p.pos[i], 0.5 * p.radius[i], 1.0, lb, color, mesh);
    }
}

/// The colour of a seed: invalid, else squashed, else valid.
fn seed_color(valid: bool, squashed: bool) -> Rgb {
    match (valid, squashed) {
        (false, _) => palette::SEED_INVALID,
        (true, true) => palette::SEED_SQUASHED,
        (true, false) => palette::SEED_VALID,
    }
}

/// A small square on every seed: drawn after everything else, walls included, so that seeds
/// clamped at a wall stay visible.
pub fn seeds(frame: &Frame, lb: &Letterbox, mesh: &mut Mesh) {
    let half = lb.px(SEED_HALF_PX);
    for i in 0..frame.bodies {
        for (k, s) in frame.seeds_of(i).iter().enumerate() {
            let color = mesh.color(seed_color(s.valid(), s.squashed()), 1.0);
            let p: DVec2 = frame.seed_position(i, k);
            mesh.square(p, half, color);
        }
    }
}
