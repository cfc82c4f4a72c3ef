//! Area of an object, measured three ways (paper, section 4.1; DESIGN section 2):
//!
//! - [`monte_carlo_area`]: the paper's method: uniform samples in a box around the object,
//!   inside test `G >= Iso`, with a seeded generator; returns the estimate and its standard error;
//! - [`reference_area`]: a quadrature accurate to 1e-4 relative or better: each row's inside
//!   intervals are found by sampling and refined by bisection, and the row lengths are
//!   integrated over height by adaptive Simpson;
//! - [`seed_area`]: the cheap per-step estimate from the seeds (see `boundary`).
//!
//! The inside test is the field the seeds see: `P` belongs to object `A` when
//! `G_A(P) = F_A(P) + sum_B min(0, Iso - F_B(P)) >= Iso` (eqs. [1], [4], [5]), `P` lies in the box
//! when the scene has walls, and the segment from `A`'s strongest body primitive to `P` crosses
//! no obstacle (so a wall clips the object as it clamps the seeds).

use glam::DVec2;
use rand::{Rng, SeedableRng};
use rayon::prelude::*;

use crate::frame::Frame;
use crate::grid::Grid;
use crate::kernel::{field_and_gradient, ISO};
use crate::state::NONE;

/// Evaluates the inside test at arbitrary points of a frame.
pub struct FieldProbe<'a> {
    frame: Frame<'a>,
    grid: Grid,
    segments: Vec<u16>,
}

impl<'a> FieldProbe<'a> {
    pub fn new(frame: Frame<'a>) -> FieldProbe<'a> {
        let p = frame.primitives;
        let r_max = p.radius.iter().copied().fold(1.0, f64::max);
        let mut grid = Grid::default();
        let margin = DVec2::splat(r_max);
        grid.rebuild(&p.pos, -margin, frame.size + margin, 2.0 * r_max);
        let segments = (0..frame.obstacles.segments.len() as u16).collect();
        FieldProbe { frame, grid, segments }
    }

    /// Whether `p` is inside object `object`.
    pub fn inside(&self, object: u32, p: DVec2) -> bool {
        let prims = self.frame.primitives;
        let mut own = 0.0;
        let mut best = (0.0, NONE);
        // other objects' fields, per object
        let mut others: Vec<(u32, f64)> = Vec::new();
        self.grid.for_each_near(p, |j| {
            let j = j as usize;
            let d = p - prims.pos[j];
            let r = prims.radius[j];
            if d.length_squared() >= r * r {
                return;
            }
            let f = field_and_gradient(d, r, prims.strength[j]).0;
            let o = prims.object[j];
            if o == object {
                own += f;
                if prims.bulge_of[j] == NONE && f > best.0 {
                    best = (f, j as u32);
                }
            } else if let Some(slot) = others.iter_mut().find(|s| s.0 == o) {
                slot.1 += f;
            } else {
                others.push((o, f));
            }
        });
        let g = own + others.iter().map(|&(_, f)| (ISO - f).min(0.0)).sum::<f64>();
        if g < ISO || best.1 == NONE {
            return false;
        }
        let obstacles = self.frame.obstacles;
        if let Some(w) = obstacles.walls {
            if p.x < 0.0 || p.y < 0.0 || p.x > w.x || p.y > w.y {
                return false;
            }
        }
        if !self.segments.is_empty() {
            let c = prims.pos[best.1 as usize];
            let d = p - c;
            let len = d.length();
            if len > 0.0 && obstacles.ray(c, d / len, len, false, &self.segments).is_some() {
                return false;
            }
        }
        true
    }
}

/// Bounding box `(lo, hi)` of an object's seed loops, grown by 2% and 2 units (the surface
/// between seeds bulges a little beyond their polygon).
pub fn object_bounds(frame: &Frame, object: u32) -> Option<(DVec2, DVec2)> {
    let mut lo = DVec2::splat(f64::INFINITY);
    let mut hi = DVec2::splat(f64::NEG_INFINITY);
    for l in frame.loops().iter().filter(|l| l.object == object) {
        for p in frame.boundaries.points_of(l) {
            lo = lo.min(*p);
            hi = hi.max(*p);
        }
    }
    if !lo.is_finite() {
        return None;
    }
    let grow = (hi - lo) * 0.02 + DVec2::splat(2.0);
    Some((lo - grow, hi + grow))
}

/// The reference quadrature of an object's area (about 1e-4 relative or better; see the module
/// notes): `A = integral of L(y) dy`, `L(y)` the total length of the object's inside intervals
/// on the row at height `y`, integrated by adaptive Simpson on rows a quarter unit apart, so the
/// jumps of `L` (a flat floor) and its square-root tips are refined until they do not matter.
pub fn reference_area(frame: &Frame, object: u32) -> f64 {
    reference_area_with(&FieldProbe::new(*frame), frame, object)
}

/// [`reference_area`] of each of the frame's objects, in its object order, the objects shared
/// out over the current rayon pool with one probe (each is its own quadrature: the same bits
/// on any thread count).
pub fn reference_areas(frame: &Frame) -> Vec<f64> {
    let probe = FieldProbe::new(*frame);
    frame.objects.par_iter().map(|o| reference_area_with(&probe, frame, o.id)).collect()
}

fn reference_area_with(probe: &FieldProbe, frame: &Frame, object: u32) -> f64 {
    let Some((lo, hi)) = object_bounds(frame, object) else { return 0.0 };
    let ext = hi - lo;
    let h = (ext.max_element() / 400.0).min(0.25);
    let cols = (ext.x / h).ceil() as usize;
    let chord = |y: f64| chord_length(probe, object, lo.x, hi.x, cols, y);
    let rows = (ext.y / h).ceil() as usize;
    let hy = ext.y / rows as f64;
    let eps = 1e-5 * hy * ext.x;
    let mut area = 0.0;
    let mut ya = lo.y;
    let mut la = chord(ya);
    for r in 0..rows {
        let yb = lo.y + (r + 1) as f64 * hy;
        let lb = chord(yb);
        let ym = 0.5 * (ya + yb);
        let lm = chord(ym);
        area += adaptive_simpson(&chord, ya, yb, la, lm, lb, eps, 40);
        ya = yb;
        la = lb;
    }
    area
}

#[allow(clippy::too_many_arguments)] // the recursion carries its interval, its three samples, the tolerance and the depth
fn adaptive_simpson(f: &impl Fn(f64) -> f64, a: f64, b: f64, fa: f64, fm: f64, fb: f64, eps: f64, depth: u32) -> f64 {
    let whole = (b - a) / 6.0 * (fa + 4.0 * fm + fb);
    let m = 0.5 * (a + b);
    let (lm, rm) = (0.5 * (a + m), 0.5 * (m + b));
    let (flm, frm) = (f(lm), f(rm));
    let left = (m - a) / 6.0 * (fa + 4.0 * flm + fm);
    let right = (b - m) / 6.0 * (fm + 4.0 * frm + fb);
    if depth == 0 || (left + right - whole).abs() <= 15.0 * eps {
        return left + right + (left + right - whole) / 15.0;
    }
    adaptive_simpson(f, a, m, fa, flm, fm, 0.5 * eps, depth - 1) + adaptive_simpson(f, m, b, fm, frm, fb, 0.5 * eps, depth - 1)
}

/// Total length of the inside intervals of `object` on the row at height `y`, between `x0` and
/// `x1`: sampled at `cols` points, each crossing refined by bisection to 1e-10 relative.
fn chord_length(probe: &FieldProbe, object: u32, x0: f64, x1: f64, cols: usize, y: f64) -> f64 {
    let hx = (x1 - x0) / cols as f64;
    let mut total = 0.0;
    let mut prev_x = x0;
    let mut prev_in = probe.inside(object, DVec2::new(prev_x, y));
    let mut start = if prev_in { Some(prev_x) } else { None };
    for c in 1..=cols {
        let x = x0 + c as f64 * hx;
        let now_in = probe.inside(object, DVec2::new(x, y));
        if now_in != prev_in {
            let (mut a, mut b) = (prev_x, x);
            for _ in 0..32 {
                let mid = 0.5 * (a + b);
                if probe.inside(object, DVec2::new(mid, y)) == prev_in {
                    a = mid;
                } else {
                    b = mid;
                }
            }
            let cross = 0.5 * (a + b);
            if now_in {
                start = Some(cross);
            } else if let Some(s) = start.take() {
                total += cross - s;
            }
        }
        prev_x = x;
        prev_in = now_in;
    }
    if let Some(s) = start {
        total += x1 - s;
    }
    total
}

/// Monte Carlo estimate of an object's area with `samples` points from a generator seeded with
/// `seed`: `(estimate, standard error)`.
pub fn monte_carlo_area(frame: &Frame, object: u32, samples: usize, seed: u64) -> (f64, f64) {
    let Some((lo, hi)) = object_bounds(frame, object) else { return (0.0, 0.0) };
    let probe = FieldProbe::new(*frame);
    let mut rng = rand_pcg::Pcg64::seed_from_u64(seed);
    let mut hits = 0usize;
    for _ in 0..samples {
        let p = DVec2::new(rng.random_range(lo.x..hi.x), rng.random_range(lo.y..hi.y));
        if probe.inside(object, p) {
            hits += 1;
        }
    }
    let n = samples.max(1) as f64;
    let box_area = (hi - lo).x * (hi - lo).y;
    let p = hits as f64 / n;
    (box_area * p, box_area * (p * (1.0 - p) / n).sqrt())
}

/// The per-step estimate from the seeds.
pub fn seed_area(frame: &Frame, object: u32) -> f64 {
    frame.object(object).map_or(0.0, |o| o.area)
}

/// The paper's default sample count.
pub const MONTE_CARLO_SAMPLES: usize = 20_000;
