//! Sector lists: the neighbours that can reach each wedge of a primitive's seeds.
//!
//! A seed's evaluations of `G_i` (eqs. [1], [4], [5]) run over every neighbour of its
//! primitive, but neighbour `j` adds to the sum only where the point lies within `R_j` of
//! `x_j`. Seeds move little from one migration to the next (frame coherence, section 2.2), so
//! the seeds are grouped into sectors of [`SEEDS_PER_SECTOR`] consecutive axes, each seed gets
//! a window `[t - WINDOW R_i, t + WINDOW R_i]` around its starting distance, and each sector
//! keeps the neighbours whose disc of influence meets the bounding box of its seeds' windows.
//! Of another object's group only the ones whose blended field can exceed `Iso` somewhere in
//! the box are kept (a bound: each member at its least distance to the box); elsewhere its
//! contraction `min(0, Iso - F_B)` is zero. An evaluation inside its seed's window reads the
//! sector's list; one outside it (rare) reads the full list. Both keep the neighbour list's
//! order, so every field sum, and so the whole step, has the same bits as a sum over all
//! neighbours: culling changes the cost only.
//!
//! An object whose members' discs all lie outside a sector's box (tested once on the box that
//! bounds them) is skipped whole.
//!
//! Both lists hold the neighbours' data gathered into one contiguous array (centre, `R^2`,
//! `1 / R^2`, strength, relation to `i`), so an evaluation reads memory in order instead of
//! following indices into the primitive arrays.

use glam::DVec2;

use crate::kernel::{wyvill, ISO};
use crate::state::{Primitives, NONE};
use crate::volume::MAX_STRENGTH;

/// Consecutive seeds that share a sector list. Since the seeds' later evaluations are grouped
/// too (`migrate::migrate_in_lockstep`), wider sectors pay: session 29 counted (callgrind, 1
/// thread, with `WINDOW` 0.1) 4, 6, 8, 10, 12, 15 and 16 seeds at 1,345.8, 1,328.0, 1,280.9,
/// 1,287.5, 1,266.4, 1,278.2 and 1,270.1 M instructions over 3 landing steps of `rain-1000`
/// from step 150, and 186.4, 181.1, 175.4, 176.3, 171.6, 173.2 and 172.2 M over 30 steps of
/// `funnel-36-high` from step 120 (until then 8, where 4 to 15 had cost within a few percent).
pub const SEEDS_PER_SECTOR: usize = 12;

/// Shortest neighbour list worth sector lists (below it every seed reads the full list; 5 to 12
/// cost about the same).
pub const MIN_NEIGHBOURS: usize = 8;

/// Half-width of a seed's window, as a fraction of its primitive's radius of influence. Session
/// 29 (12 seeds a sector, the counts above): 0.03, 0.05, 0.07, 0.1 and 0.15 cost 1,266.3,
/// 1,262.6, 1,263.2, 1,266.4 and 1,274.2 M, and 169.7, 170.2, 170.8, 171.6 and 173.1 M; 0.05
/// also 0.8% and 0.7% less than 0.1 in the early landing and the falling rain (until then 0.1).
pub const WINDOW: f64 = 0.05;

/// How a neighbour relates to the primitive whose seeds are evaluated.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Kind {
    /// The primitive itself.
    #[default]
    Own,
    /// Another body primitive of the same object (it may invalidate the seed, eq. [3]).
    SameBody,
    /// A bulge of the primitive itself (it rides with it: its field in the primitive's frame
    /// changes only at a bulge update).
    OwnBulge,
    /// A bulge of another body primitive of the same object (it adds to the field but never
    /// invalidates, nor does an own bulge).
    SameBulge,
    /// A primitive of another object (its object's field may contract the seed, eq. [5]).
    Other,
}

/// One neighbour as an evaluation reads it.
#[derive(Clone, Copy, Debug, Default)]
pub struct Near {
    pub pos: DVec2,
    pub r2: f64,
    pub inv_r2: f64,
    pub strength: f64,
    pub radius: f64,
    pub j: u32,
    pub object: u32,
    pub kind: Kind,
    /// Whether it is a bulge whose strength the controller sets (below `MAX_STRENGTH`): its
    /// field counts in the seed's gain terms (`field::GainTerms`).
    pub gained: bool,
    /// First of its object in the list it is in (the evaluation closes the previous object's
    /// blended field here).
    pub new_group: bool,
}

/// One primitive's gathered neighbours and its sector lists (buffers reused between calls).
#[derive(Clone, Debug, Default)]
pub struct Sectors {
    all: Vec<Near>,
    lists: Vec<Near>,
    start: Vec<u32>,
    window: Vec<(f64, f64)>,
    /// Per object group of `all`: its range and the bounding box of its members' discs.
    groups: Vec<Group>,
}

/// One object's members in a gathered list and the box that holds their discs of influence.
#[derive(Clone, Copy, Debug)]
struct Group {
    start: usize,
    end: usize,
    lo: DVec2,
    hi: DVec2,
}

impl Sectors {
    /// Every neighbour.
    pub fn all(&self) -> &[Near] {
        &self.all
    }

    /// Gathers the neighbours `nbrs` (sorted by object) of primitive `i`, at centre `x`, and
    /// builds the sector lists (none for a short neighbour list) for its seeds along `axes`,
    /// seed `k` starting at `start(k)`, every evaluation within `[0, t_max]`.
    #[allow(clippy::too_many_arguments)]
    pub fn build(&mut self, prims: &Primitives, nbrs: &[u32], i: usize, x: DVec2, axes: &[DVec2], start: impl Fn(usize) -> f64, t_max: f64) {
        self.build_with(prims, nbrs, i, x, axes, start, t_max, WINDOW * t_max, false);
    }

    /// Sector lists for the contracting objects alone (`field::for_each_contracting`) at the
    /// points `t(k)` of the seeds that give one (NaN for the others, whose evaluations then read
    /// the full list): each seed's window is its point, and the primitive's own object is left
    /// out (it never contracts its seeds).
    #[allow(clippy::too_many_arguments)]
    pub fn build_contracting(&mut self, prims: &Primitives, nbrs: &[u32], i: usize, x: DVec2, axes: &[DVec2], t: impl Fn(usize) -> f64, t_max: f64) {
        self.build_with(prims, nbrs, i, x, axes, t, t_max, 0.0, true);
    }

    #[allow(clippy::too_many_arguments)]
    fn build_with(&mut self, prims: &Primitives, nbrs: &[u32], i: usize, x: DVec2, axes: &[DVec2], start: impl Fn(usize) -> f64, t_max: f64, delta: f64, others_only: bool) {
        gather(prims, nbrs, i, &mut self.all);
        self.window.clear();
        self.lists.clear();
        self.start.clear();
        if self.all.len() < MIN_NEIGHBOURS {
            return;
        }
        self.window.extend((0..axes.len()).map(|k| {
            let t = start(k);
            if t.is_finite() {
                ((t - delta).max(0.0), (t + delta).min(t_max))
            } else {
                (1.0, 0.0) // an empty window: every evaluation reads the full list
            }
        }));
        self.start.push(0);
        let eps = 1e-9 * t_max.max(1.0);
        // each group's range and box, once: a sector whose box misses a group's box can have
        // none of its members (each reaches a point only within its disc)
        self.groups.clear();
        let mut k = 0;
        while k < self.all.len() {
            let e = group_end(&self.all, k);
            let (mut lo, mut hi) = (DVec2::splat(f64::INFINITY), DVec2::splat(f64::NEG_INFINITY));
            for n in &self.all[k..e] {
                let reach = DVec2::splat(n.radius + eps);
                lo = lo.min(n.pos - reach);
                hi = hi.max(n.pos + reach);
            }
            self.groups.push(Group { start: k, end: e, lo, hi });
            k = e;
        }
        for first in (0..axes.len()).step_by(SEEDS_PER_SECTOR) {
            let (mut lo, mut hi) = (DVec2::splat(f64::INFINITY), DVec2::splat(f64::NEG_INFINITY));
            let end = (first + SEEDS_PER_SECTOR).min(axes.len());
            for (&(a, b), &u) in self.window[first..end].iter().zip(&axes[first..end]) {
                if a <= b {
                    for p in [x + u * a, x + u * b] {
                        lo = lo.min(p);
                        hi = hi.max(p);
                    }
                }
            }
            if lo.x <= hi.x {
                for &Group { start: k, end: e, lo: g_lo, hi: g_hi } in &self.groups {
                    if g_lo.x >= hi.x || g_lo.y >= hi.y || g_hi.x <= lo.x || g_hi.y <= lo.y {
                        continue;
                    }
                    // one object's group: its members that reach the box, and a bound on its
                    // blended field anywhere in the box (each member at its least distance)
                    let first_kept = self.lists.len();
                    let other = self.all[k].kind == Kind::Other;
                    if others_only && !other {
                        continue;
                    }
                    // the own object's group is always kept: start its bound at Iso
                    let mut bound = if other { 0.0 } else { ISO };
                    for n in &self.all[k..e] {
                        let reach = n.radius + eps;
                        let d2 = (n.pos - n.pos.clamp(lo, hi)).length_squared();
                        if d2 < reach * reach {
                            self.lists.push(Near { new_group: self.lists.len() == first_kept, ..*n });
                            if bound < ISO {
                                bound += n.strength * wyvill(d2 * n.inv_r2 * (1.0 - 1e-9));
                            }
                        }
                    }
                    // another object whose field stays below Iso in the box never contracts
                    // the seeds there (c_B = min(0, Iso - F_B) = 0): its group adds nothing
                    if other && bound < ISO - 1e-9 {
                        self.lists.truncate(first_kept);
                    }
                }
            }
            self.start.push(self.lists.len() as u32);
        }
    }

    /// The list an evaluation of seed `k` at distance `t` reads.
    #[inline]
    pub fn list(&self, k: usize, t: f64) -> &[Near] {
        let Some(&(a, b)) = self.window.get(k) else {
            return &self.all;
        };
        if t >= a && t <= b {
            let s = k / SEEDS_PER_SECTOR;
            &self.lists[self.start[s] as usize..self.start[s + 1] as usize]
        } else {
            &self.all
        }
    }
}

/// End of the object group that starts at `k` in a gathered list.
#[inline]
pub fn group_end(near: &[Near], k: usize) -> usize {
    near[k + 1..].iter().position(|n| n.new_group).map_or(near.len(), |e| k + 1 + e)
}

/// Gathers the neighbours `nbrs` (sorted by object) of primitive `i` into `out`.
pub fn gather(prims: &Primitives, nbrs: &[u32], i: usize, out: &mut Vec<Near>) {
    out.clear();
    let obj_i = prims.object[i];
    let mut last = NONE;
    for &j in nbrs {
        let j = j as usize;
        let (object, r) = (prims.object[j], prims.radius[j]);
        let kind = if j == i {
            Kind::Own
        } else if object != obj_i {
            Kind::Other
        } else if prims.bulge_of[j] == NONE {
            Kind::SameBody
        } else if prims.bulge_of[j] as usize == i {
            Kind::OwnBulge
        } else {
            Kind::SameBulge
        };
        out.push(Near {
            pos: prims.pos[j],
            r2: r * r,
            inv_r2: 1.0 / (r * r),
            strength: prims.strength[j],
            radius: r,
            j: j as u32,
            object,
            kind,
            gained: prims.bulge_of[j] != NONE && prims.strength[j] < MAX_STRENGTH,
            new_group: object != last,
        });
        last = object;
    }
}

/// Primitive 0 at the origin, radius of influence 80, among `others` (offset, radius, object,
/// bulge of 0 or not), and its neighbours sorted by object (tests).
#[cfg(test)]
pub(crate) fn crowd(others: &[(f64, f64, f64, u32, bool)]) -> (Primitives, Vec<u32>) {
    use crate::state::Primitive;
    let mut p = Primitives::default();
    let base = Primitive { id: 0, pos: DVec2::ZERO, vel: DVec2::ZERO, mass: 1.0, radius: 80.0, strength: 1.0, material: 0, object: 0, bulge_of: NONE };
    p.push(base);
    for (k, &(x, y, r, object, bulge)) in others.iter().enumerate() {
        let bulge_of = if bulge { 0 } else { NONE };
        p.push(Primitive { id: k as u32 + 1, pos: DVec2::new(x, y), radius: r, object, bulge_of, strength: 0.3 + r / 100.0, ..base });
    }
    let mut nbrs: Vec<u32> = (0..p.len() as u32).filter(|&j| p.pos[j as usize].length() < 80.0 + p.radius[j as usize]).collect();
    nbrs.sort_unstable_by_key(|&j| (p.object[j as usize], j));
    (p, nbrs)
}

#[cfg(test)]
mod tests {
    use proptest::prelude::*;

    use super::*;
    use crate::field::seed_sample;
    use crate::state::axes;

    proptest! {
        /// Inside its window a seed's sector list gives the very bits of the full list.
        #[test]
        fn sector_lists_give_the_full_lists_bits(
            others in prop::collection::vec((-150.0..150.0f64, -150.0..150.0f64, 20.0..80.0f64, 0u32..4, any::<bool>()), 12..40),
            starts in prop::collection::vec(0.0..80.0f64, 60),
            offsets in prop::collection::vec(-1.0..1.0f64, 60),
        ) {
            let (p, nbrs) = crowd(&others);
            let ax = axes(60);
            let mut s = Sectors::default();
            s.build(&p, &nbrs, 0, DVec2::ZERO, &ax, |k| starts[k], 80.0);
            for k in 0..60 {
                let t = (starts[k] + offsets[k] * WINDOW * 80.0).clamp(0.0, 80.0);
                let list = s.list(k, t);
                let (h, dh, a) = seed_sample(list, ax[k] * t, ax[k]);
                let (h0, dh0, b) = seed_sample(s.all(), ax[k] * t, ax[k]);
                prop_assert_eq!((h.to_bits(), dh.to_bits(), a.dominant_j, a.own.to_bits()), (h0.to_bits(), dh0.to_bits(), b.dominant_j, b.own.to_bits()));
            }
        }
    }

    /// One contracting object as bits: id, field, gradient, strongest member, in-reach members.
    type Report = (u32, u64, u64, u64, u32, Vec<(u32, u64)>);

    /// What `for_each_contracting` reports at `p` over `near`.
    fn contracting(near: &[Near], at: DVec2) -> Vec<Report> {
        let mut out = Vec::new();
        let mut weights = Vec::new();
        crate::field::for_each_contracting(near, at, &mut weights, |b, w| {
            let members = b.members.iter().zip(w).filter(|&(_, &f)| f != crate::field::OUT_OF_REACH).map(|(m, f)| (m.j, f.to_bits())).collect();
            out.push((b.object, b.field.to_bits(), b.gradient.x.to_bits(), b.gradient.y.to_bits(), b.strongest, members));
        });
        out
    }

    proptest! {
        /// At its seed's point a contracting-objects list (`build_contracting`) reports the very
        /// objects, fields and members of the full list.
        #[test]
        fn contracting_lists_give_the_full_lists_pieces(
            others in prop::collection::vec((-150.0..150.0f64, -150.0..150.0f64, 20.0..80.0f64, 0u32..4, any::<bool>()), 12..40),
            points in prop::collection::vec(0.0..80.0f64, 60),
            picked in prop::collection::vec(any::<bool>(), 60),
        ) {
            let (p, nbrs) = crowd(&others);
            let ax = axes(60);
            let mut s = Sectors::default();
            s.build_contracting(&p, &nbrs, 0, DVec2::ZERO, &ax, |k| if picked[k] { points[k] } else { f64::NAN }, 80.0);
            for k in (0..60).filter(|&k| picked[k]) {
                let at = ax[k] * points[k];
                prop_assert_eq!(contracting(s.list(k, points[k]), at), contracting(s.all(), at));
            }
        }
    }

    #[test]
    fn a_far_wedge_drops_a_neighbour_and_a_point_outside_the_window_reads_all() {
        // 13 neighbours all on the +x side; seed 30 points along -x
        let others: Vec<_> = (0..13).map(|k| (60.0 + k as f64, 0.0, 40.0, 1, false)).collect();
        let (p, nbrs) = crowd(&others);
        let ax = axes(60);
        let mut s = Sectors::default();
        s.build(&p, &nbrs, 0, DVec2::ZERO, &ax, |_| 40.0, 80.0);
        assert_eq!(s.all().len(), 14);
        assert_eq!(s.list(30, 40.0).len(), 1, "only the primitive itself reaches the -x wedge");
        assert_eq!(s.list(0, 40.0).len(), 14, "every neighbour reaches the +x wedge");
        assert_eq!(s.list(30, 60.0).len(), 14, "outside the window: the full list");
    }
}
