//! Boundary loops from the seeds (paper, section 2.2: "the vertices of the polygons simply
//! correspond to the seed positions"), and the cheap per-step area estimate from them.
//!
//! Each body primitive's valid seeds form runs (its territory's arcs). Per object, every run's
//! last seed is joined to the nearest unclaimed first seed of another run (greedy over
//! distances, deterministic), which stitches the territories into closed loops. The area of a
//! loop is Green's theorem split into pieces that are exact for circular arcs about the
//! primitive centres joined by straight chords:
//!
//! `A = sum_runs [ sum_k 1/2 t_k t_(k+1) dtheta + 1/2 x_i x (P_last - P_first) ] + sum_joins 1/2 P_a x P_b`
//!
//! so a lone circle's estimate is exact, whatever the seed count.

use glam::DVec2;

use crate::state::{wrap, Primitives, Seed};

/// One closed boundary loop of an object: `points[start..start+len]` in counter-clockwise order.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BoundaryLoop {
    pub object: u32,
    pub start: u32,
    pub len: u32,
    /// Signed area (positive for an outer boundary, negative for a hole).
    pub area: f64,
}

/// All loops of a frame.
#[derive(Clone, Debug, Default)]
pub struct Boundaries {
    pub points: Vec<DVec2>,
    pub loops: Vec<BoundaryLoop>,
    runs: Vec<Run>,
    pairs: Vec<(f64, u32, u32)>,
    next: Vec<u32>,
    open: Vec<u32>,
    claimed: Vec<bool>,
    done: Vec<bool>,
}

#[derive(Clone, Copy, Debug)]
struct Run {
    prim: u32,
    first: u32,
    len: u32,
    closed: bool,
}

impl Boundaries {
    /// Rebuilds the loops of every object. `members` lists each object's body primitives
    /// (ascending), as `(object id, primitives)`. Returns nothing; read `loops`.
    pub fn rebuild<'a>(&mut self, prims: &Primitives, seeds: &[Seed], n: usize, axes: &[DVec2], members: impl IntoIterator<Item = (u32, &'a [u32])>) {
        self.points.clear();
        self.loops.clear();
        for (object, list) in members {
            self.add_object::<true>(prims, seeds, n, axes, object, list);
        }
    }

    /// Appends `other`'s loops and points, in their order (as if its objects had been added
    /// here after this one's).
    pub fn append(&mut self, other: &Boundaries) {
        let offset = self.points.len() as u32;
        self.points.extend_from_slice(&other.points);
        self.loops.extend(other.loops.iter().map(|l| BoundaryLoop { start: l.start + offset, ..*l }));
    }

    /// The seed estimate of one object's area (its loops' signed areas summed); the loops are
    /// built in this scratch structure and cleared first, without their points (the areas need
    /// only each run's ends).
    pub fn object_area(&mut self, prims: &Primitives, seeds: &[Seed], n: usize, axes: &[DVec2], list: &[u32]) -> f64 {
        self.points.clear();
        self.loops.clear();
        self.add_object::<false>(prims, seeds, n, axes, 0, list);
        // from +0.0, as the frame's areas were summed from the loops until session 17
        self.loops.iter().fold(0.0, |a, l| a + l.area)
    }

    /// Appends the loops of one object made of the body primitives `list` (with their `POINTS`,
    /// or with their areas alone).
    fn add_object<const POINTS: bool>(&mut self, prims: &Primitives, seeds: &[Seed], n: usize, axes: &[DVec2], object: u32, list: &[u32]) {
        let dtheta = std::f64::consts::TAU / n as f64;
        let wrap = |k: usize| wrap(k, n);
        {
            self.runs.clear();
            for &i in list.iter() {
                let s = &seeds[i as usize * n..(i as usize + 1) * n];
                let nvalid = s.iter().filter(|x| x.valid()).count();
                if nvalid == n {
                    self.runs.push(Run { prim: i, first: 0, len: n as u32, closed: true });
                    continue;
                }
                for k in 0..n {
                    if s[k].valid() && !s[wrap(k + n - 1)].valid() {
                        let mut len = 0;
                        while s[wrap(k + len)].valid() {
                            len += 1;
                        }
                        self.runs.push(Run { prim: i, first: k as u32, len: len as u32, closed: false });
                    }
                }
            }
            let point = |r: &Run, m: u32| -> DVec2 {
                let k = wrap((r.first + m) as usize);
                prims.pos[r.prim as usize] + axes[k] * seeds[r.prim as usize * n + k].t
            };
            // Stitch open runs: end of a -> start of b, nearest first. The pairs within half the
            // largest radius first (`near`, squared; a run's end meets the next run's start where
            // the seeds turn invalid, well within that): where they pair every run, the pairs beyond come after them in the
            // order and would pair none, so the loops are those of every pair sorted (the
            // fallback when not); sorting them all was 2% of a landing step's instructions
            self.open.clear();
            self.open.extend((0..self.runs.len() as u32).filter(|&r| !self.runs[r as usize].closed));
            let r_max = list.iter().map(|&i| prims.radius[i as usize]).fold(0.0, f64::max);
            for near in [0.25 * r_max * r_max, f64::INFINITY] {
                self.pairs.clear();
                for &a in &self.open {
                    let ra = self.runs[a as usize];
                    let end = point(&ra, ra.len - 1);
                    for &b in &self.open {
                        if a != b {
                            let d = (point(&self.runs[b as usize], 0) - end).length_squared();
                            if d <= near || near == f64::INFINITY {
                                self.pairs.push((d, a, b));
                            }
                        }
                    }
                }
                // (distance, a, b) is unique: the unstable sort orders as a stable one would, in place
                self.pairs.sort_unstable_by(|x, y| x.0.total_cmp(&y.0).then(x.1.cmp(&y.1)).then(x.2.cmp(&y.2)));
                self.next.clear();
                self.next.resize(self.runs.len(), u32::MAX);
                self.claimed.clear();
                self.claimed.resize(self.runs.len(), false);
                for &(_, a, b) in &self.pairs {
                    if self.next[a as usize] == u32::MAX && !self.claimed[b as usize] {
                        self.next[a as usize] = b;
                        self.claimed[b as usize] = true;
                    }
                }
                if self.open.iter().all(|&a| self.next[a as usize] != u32::MAX) {
                    break;
                }
            }
            for &a in &self.open {
                if self.next[a as usize] == u32::MAX {
                    let b = self.open.iter().copied().find(|&b| !self.claimed[b as usize]).unwrap_or(a);
                    self.next[a as usize] = b;
                    self.claimed[b as usize] = true;
                }
            }
            // Walk loops.
            self.done.clear();
            self.done.resize(self.runs.len(), false);
            for r0 in 0..self.runs.len() {
                if self.done[r0] {
                    continue;
                }
                let origin = prims.pos[self.runs[r0].prim as usize];
                let start = self.points.len() as u32;
                let mut area = 0.0;
                let mut r = r0;
                loop {
                    self.done[r] = true;
                    let run = self.runs[r];
                    let i = run.prim as usize;
                    let base = i * n;
                    if POINTS {
                        for m in 0..run.len {
                            self.points.push(point(&run, m));
                        }
                    }
                    let steps = if run.closed { run.len } else { run.len - 1 };
                    for m in 0..steps {
                        let ka = wrap((run.first + m) as usize);
                        let kb = wrap(ka + 1);
                        area += 0.5 * seeds[base + ka].t * seeds[base + kb].t * dtheta;
                    }
                    if run.closed {
                        break;
                    }
                    let c = prims.pos[i] - origin;
                    let first = point(&run, 0) - origin;
                    let last = point(&run, run.len - 1) - origin;
                    area += 0.5 * c.perp_dot(last - first);
                    let nr = self.next[r] as usize;
                    let nfirst = point(&self.runs[nr], 0) - origin;
                    area += 0.5 * last.perp_dot(nfirst);
                    r = nr;
                    if self.done[r] {
                        break;
                    }
                }
                let len = self.points.len() as u32 - start;
                self.loops.push(BoundaryLoop { object, start, len, area });
            }
        }
    }

    /// Points of one loop.
    pub fn points_of(&self, l: &BoundaryLoop) -> &[DVec2] {
        &self.points[l.start as usize..(l.start + l.len) as usize]
    }
}

#[cfg(test)]
mod tests {
    use proptest::prelude::*;

    use super::*;
    use crate::state::{axes, flags, Primitive, NONE};

    proptest! {
        /// The runs are stitched as a greedy pass over every pair sorted by distance would
        /// stitch them, whether the pairs within reach pair every run or the fallback runs
        /// (primitives far apart, or runs whose ends are far from every start).
        #[test]
        fn runs_are_stitched_as_over_every_pair_sorted(
            prims in prop::collection::vec((-200.0..200.0f64, -200.0..200.0f64, 20.0..80.0f64), 1..6),
            valid in prop::collection::vec(prop::collection::vec(any::<bool>(), 24), 6),
            t in prop::collection::vec(0.1..1.0f64, 24),
        ) {
            let n = 24;
            let mut p = Primitives::default();
            for (k, &(x, y, r)) in prims.iter().enumerate() {
                p.push(Primitive { id: k as u32, pos: DVec2::new(x, y), vel: DVec2::ZERO, mass: 1.0, radius: r, strength: 1.0, material: 0, object: 0, bulge_of: NONE });
            }
            let seeds: Vec<Seed> = (0..prims.len() * n)
                .map(|s| {
                    let (i, k) = (s / n, s % n);
                    let t = t[k] * p.radius[i];
                    Seed { t, t0: t, t_eq: t, c: 0.0, flags: if valid[i][k] { flags::VALID } else { 0 }, evals: 0, dominated_by: NONE, c_obstacle: 0.0, contracted: false }
                })
                .collect();
            let list: Vec<u32> = (0..prims.len() as u32).collect();
            let ax = axes(n);
            let mut b = Boundaries::default();
            b.add_object::<false>(&p, &seeds, n, &ax, 0, &list);
            // every pair, sorted, then the greedy pass and its fallback for runs left unpaired
            let point = |r: &Run, m: u32| p.pos[r.prim as usize] + ax[wrap((r.first + m) as usize, n)] * seeds[r.prim as usize * n + wrap((r.first + m) as usize, n)].t;
            let open: Vec<u32> = (0..b.runs.len() as u32).filter(|&r| !b.runs[r as usize].closed).collect();
            let mut pairs = Vec::new();
            for &a in &open {
                for &c in open.iter().filter(|&&c| c != a) {
                    pairs.push(((point(&b.runs[c as usize], 0) - point(&b.runs[a as usize], b.runs[a as usize].len - 1)).length_squared(), a, c));
                }
            }
            pairs.sort_by(|x, y| x.0.total_cmp(&y.0).then(x.1.cmp(&y.1)).then(x.2.cmp(&y.2)));
            let (mut next, mut claimed) = (vec![u32::MAX; b.runs.len()], vec![false; b.runs.len()]);
            for &(_, a, c) in &pairs {
                if next[a as usize] == u32::MAX && !claimed[c as usize] {
                    next[a as usize] = c;
                    claimed[c as usize] = true;
                }
            }
            for &a in &open {
                if next[a as usize] == u32::MAX {
                    let c = open.iter().copied().find(|&c| !claimed[c as usize]).unwrap_or(a);
                    next[a as usize] = c;
                    claimed[c as usize] = true;
                }
            }
            for &a in &open {
                prop_assert_eq!(b.next[a as usize], next[a as usize], "run {}", a);
            }
        }
    }
}
