//! Uniform-grid neighbour search. Every field evaluation and pair force in the step goes
//! through these lists: no all-pairs loop.

use glam::DVec2;
use rayon::prelude::*;

use crate::state::NONE;

/// Primitives bucketed into square cells of side `cell` (at least the largest interaction
/// distance `R_i + R_j`, so a 3 x 3 block of cells holds every neighbour).
#[derive(Clone, Debug, Default)]
pub struct Grid {
    origin: DVec2,
    cell: f64,
    nx: usize,
    ny: usize,
    start: Vec<u32>,
    items: Vec<u32>,
    /// Next free slot per cell while filling (reused).
    fill: Vec<u32>,
}

impl Grid {
    /// Rebuilds the grid over `lo..hi` for the given centres (centres outside fall in the
    /// border cells, which only costs a few more candidates).
    pub fn rebuild(&mut self, centres: &[DVec2], lo: DVec2, hi: DVec2, cell: f64) {
        self.origin = lo;
        self.cell = cell;
        let span = (hi - lo).max(DVec2::splat(cell));
        self.nx = ((span.x / cell).ceil() as usize).clamp(1, 4096);
        self.ny = ((span.y / cell).ceil() as usize).clamp(1, 4096);
        let ncell = self.nx * self.ny;
        self.start.clear();
        self.start.resize(ncell + 1, 0);
        for &c in centres {
            let k = self.cell_of(c);
            self.start[k + 1] += 1;
        }
        for k in 0..ncell {
            self.start[k + 1] += self.start[k];
        }
        self.items.clear();
        self.items.resize(centres.len(), 0);
        let mut fill = std::mem::take(&mut self.fill);
        fill.clear();
        fill.extend_from_slice(&self.start[..ncell]);
        for (i, &c) in centres.iter().enumerate() {
            let k = self.cell_of(c);
            self.items[fill[k] as usize] = i as u32;
            fill[k] += 1;
        }
        self.fill = fill;
    }

    fn coords(&self, p: DVec2) -> (usize, usize) {
        let q = (p - self.origin) / self.cell;
        let cx = if q.x.is_finite() { q.x.floor().clamp(0.0, (self.nx - 1) as f64) as usize } else { 0 };
        let cy = if q.y.is_finite() { q.y.floor().clamp(0.0, (self.ny - 1) as f64) as usize } else { 0 };
        (cx, cy)
    }

    fn cell_of(&self, p: DVec2) -> usize {
        let (cx, cy) = self.coords(p);
        cy * self.nx + cx
    }

    /// Calls `f` for every item in the 3 x 3 block of cells around `p`.
    pub fn for_each_near(&self, p: DVec2, mut f: impl FnMut(u32)) {
        let (cx, cy) = self.coords(p);
        for y in cy.saturating_sub(1)..=(cy + 1).min(self.ny - 1) {
            let row = y * self.nx;
            let a = self.start[row + cx.saturating_sub(1)] as usize;
            let b = self.start[row + (cx + 1).min(self.nx - 1) + 1] as usize;
            for &i in &self.items[a..b] {
                f(i);
            }
        }
    }

    /// The items in cell order (`rows_within` gives ranges of this).
    pub fn items(&self) -> &[u32] {
        &self.items
    }

    /// The ranges of `items()` that the cells meeting the square `p +- reach` hold, one a row of
    /// cells: every item within `reach` of `p`, whatever the cell size (a search whose reach
    /// differs from item to item visits the cells its own reach asks, where a 3 x 3 block must
    /// be sized for the largest).
    pub fn rows_within(&self, p: DVec2, reach: f64) -> impl Iterator<Item = std::ops::Range<usize>> + '_ {
        let ((x0, y0), (x1, y1)) = (self.coords(p - DVec2::splat(reach)), self.coords(p + DVec2::splat(reach)));
        (y0..=y1).map(move |y| self.start[y * self.nx + x0] as usize..self.start[y * self.nx + x1 + 1] as usize)
    }
}

/// Per-primitive neighbour lists in one flat buffer: `list[start[i]..start[i+1]]` holds every
/// `j` (including `i`) with `|x_i - x_j| < R_i + R_j` ([`within_reach`]), sorted by (object,
/// index) so that the primitives of one object are contiguous.
///
/// The lists are Verlet lists: built with a skin (`|x_i - x_j| < R_i + R_j + skin`), they hold
/// every pair within reach for as long as the primitives are the same ones (count and radii)
/// and none has moved more than half the skin since ([`Neighbours::validity`]), so most
/// substeps reuse them; where only objects changed (a fusion or a split: the order), the lists
/// that hold a primitive of a changed object are sorted again ([`Neighbours::resort`]) instead
/// of built again. Every user either skips the
/// pairs out of reach (their fields and forces are exactly zero there) or tests
/// [`within_reach`], so the step has the same bits as with lists rebuilt every substep.
#[derive(Clone, Debug, Default)]
pub struct Neighbours {
    pub start: Vec<u32>,
    pub list: Vec<u32>,
    /// Per chunk of [`CHUNK`] primitives: its lists, their lengths, and a buffer of sort keys
    /// (filled in parallel).
    parts: Vec<(Vec<u32>, Vec<u32>, Vec<u64>)>,
    /// The primitives as the lists were built for: centres, radii, objects, and the skin.
    built_pos: Vec<DVec2>,
    built_radius: Vec<f64>,
    built_object: Vec<u32>,
    built_owners: usize,
    skin: f64,
    /// Per primitive, whether its object changed (`resort`'s scratch).
    changed: Vec<bool>,
}

/// What lists built for earlier centres, radii and objects are worth now ([`Neighbours::validity`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Validity {
    /// They hold every pair within reach, in order.
    Valid,
    /// They hold every pair within reach, and some primitives changed object: sorted again
    /// ([`Neighbours::resort`]), they are in order.
    Resort,
    /// They must be built again.
    Rebuild,
}

/// The lists' skin, as a fraction of the largest radius of influence: a wider skin rebuilds
/// less often and lists more pairs out of reach.
pub const SKIN: f64 = 0.15;

/// Whether primitives at `a` and `b` (radii of influence `ra`, `rb`) are within reach of each
/// other, `|a - b| < R_a + R_b`: the pairs a neighbour list must hold.
#[inline]
pub fn within_reach(a: DVec2, ra: f64, b: DVec2, rb: f64) -> bool {
    let reach = ra + rb;
    (b - a).length_squared() < reach * reach
}

/// Primitives per parallel task of the rebuild. (64 until session 30: `funnel-36-high`'s 36
/// primitives were then one task, and with the step's other worker kept awake (`awake`) its
/// steps took 4-6% less time with 16, the rain's within noise.)
const CHUNK: usize = 16;

impl Neighbours {
    pub fn of(&self, i: usize) -> &[u32] {
        &self.list[self.start[i] as usize..self.start[i + 1] as usize]
    }

    /// The skin the lists were built with.
    pub fn skin(&self) -> f64 {
        self.skin
    }

    /// Whether the lists were built for more primitives than carry seeds (bulges among them).
    pub fn holds_bulges(&self) -> bool {
        self.built_pos.len() > self.built_owners
    }

    /// Whether the lists still hold every pair within reach (see [`Neighbours`]) for the first
    /// `owners` of these primitives, and in order. A move common to all of them changes no
    /// distance: each displacement is taken relative to the centre of the box that bounds them
    /// all (a rain falling together keeps its lists), and then none may exceed half the skin.
    pub fn validity(&self, centres: &[DVec2], radii: &[f64], objects: &[u32], owners: usize) -> Validity {
        let holds = self.hold_every_pair(centres, radii, owners);
        match (holds, objects == &self.built_object[..]) {
            (false, _) => Validity::Rebuild,
            (true, true) => Validity::Valid,
            (true, false) => Validity::Resort,
        }
    }

    /// Whether the lists hold every pair within reach, in order, once sorted again where only
    /// objects changed (`Validity::Resort`); `false` where they must be built again.
    pub fn refresh(&mut self, centres: &[DVec2], radii: &[f64], objects: &[u32], owners: usize) -> bool {
        match self.validity(centres, radii, objects, owners) {
            Validity::Valid => true,
            Validity::Resort => {
                self.resort(objects);
                true
            }
            Validity::Rebuild => false,
        }
    }

    fn hold_every_pair(&self, centres: &[DVec2], radii: &[f64], owners: usize) -> bool {
        // half the skin, less a hair for the rounding of the distances
        let half = 0.5 * self.skin * (1.0 - 1e-9);
        // (a NaN centre fails the comparison: the lists are rebuilt)
        self.largest_move2(centres, radii, owners).is_some_and(|d2| d2 < half * half)
    }

    /// The square of the largest move of these primitives since the lists were built, relative
    /// to the centre of the box that bounds every move; `None` where they are not the same ones.
    fn largest_move2(&self, centres: &[DVec2], radii: &[f64], owners: usize) -> Option<f64> {
        if owners != self.built_owners || centres.len() != self.built_pos.len() || radii != &self.built_radius[..] {
            return None;
        }
        let common = self.common_move(centres);
        Some(centres.iter().zip(&self.built_pos).map(|(&c, &b)| (c - b - common).length_squared()).fold(0.0, |a: f64, x| if x > a || x.is_nan() { x } else { a }))
    }

    /// The skin these lists have left for these primitives, in order (`Validity::Valid`): every
    /// pair within `R_i + R_j + slack` is listed, `slack = skin - 2 d` with `d` the largest
    /// move since the build (two primitives each `d` nearer); `None` where that is not so.
    pub fn slack(&self, centres: &[DVec2], radii: &[f64], objects: &[u32], owners: usize) -> Option<f64> {
        if objects != &self.built_object[..] {
            return None;
        }
        let d = self.largest_move2(centres, radii, owners)?.sqrt();
        let slack = (self.skin - 2.0 * d) * (1.0 - 1e-9);
        (slack > 0.0).then_some(slack)
    }

    /// Lists for `owners` body primitives and the bulges after them (`centres[owners..]`, which
    /// own no list): each body's list in `bodies` (the bulge-free lists, holding every pair
    /// within `R_i + R_j + skin`: `skin` from their `slack`) merged in (object, index) order
    /// with the bulges within `R_i + R_b + skin` found in `bulge_grid` (the bulges' centres
    /// alone, cells of at least `2 R_max + skin`). The lists a rebuild with this skin would
    /// make but for pairs out of that reach (every user skips those): most of a rebuild's
    /// search is of the bodies, whose pairs the bulge-free lists already hold. In parallel
    /// chunks joined in order, as `rebuild`.
    #[allow(clippy::too_many_arguments)]
    pub fn merge_bulges(&mut self, bodies: &Neighbours, bulge_grid: &Grid, centres: &[DVec2], radii: &[f64], objects: &[u32], owners: usize, skin: f64) {
        self.search(owners, |i, keys, list| merge_near(list, bodies.of(i), bulge_grid, i, owners, skin, (centres, radii, objects), keys));
        self.finish(centres, radii, objects, owners, skin);
    }

    /// Each of the first `owners` primitives' list appended by `each(i, keys, list)` (`keys` a
    /// scratch buffer, cleared), in parallel chunks of [`CHUNK`] primitives joined in order by
    /// `finish`: the lists do not depend on the thread count.
    fn search(&mut self, owners: usize, each: impl Fn(usize, &mut Vec<u64>, &mut Vec<u32>) + Sync) {
        let chunks = owners.div_ceil(CHUNK);
        if self.parts.len() < chunks {
            self.parts.resize_with(chunks, Default::default);
        }
        self.parts[..chunks].par_iter_mut().enumerate().for_each(|(c, (list, lens, keys))| {
            list.clear();
            lens.clear();
            for i in c * CHUNK..((c + 1) * CHUNK).min(owners) {
                let start = list.len();
                keys.clear();
                each(i, keys, list);
                lens.push((list.len() - start) as u32);
            }
        });
    }

    fn finish(&mut self, centres: &[DVec2], radii: &[f64], objects: &[u32], owners: usize, skin: f64) {
        self.join(owners);
        self.built_pos.clear();
        self.built_pos.extend_from_slice(centres);
        self.built_radius.clear();
        self.built_radius.extend_from_slice(radii);
        self.built_object.clear();
        self.built_object.extend_from_slice(objects);
        self.built_owners = owners;
        self.skin = skin;
    }

    /// Each owner's list made again from its old one by `each(old, i, keys, list)` (`keys` a
    /// scratch buffer), in parallel chunks joined in order, as `rebuild`.
    fn remake(&mut self, each: impl Fn(&[u32], usize, &mut Vec<u64>, &mut Vec<u32>) + Sync) {
        let (old_start, old_list) = (std::mem::take(&mut self.start), std::mem::take(&mut self.list));
        self.search(self.built_owners, |i, keys, list| each(&old_list[old_start[i] as usize..old_start[i + 1] as usize], i, keys, list));
        (self.start, self.list) = (old_start, old_list);
        self.join(self.built_owners);
    }

    /// The lists as `search` left them in its chunks, joined in order.
    fn join(&mut self, owners: usize) {
        let chunks = owners.div_ceil(CHUNK);
        self.start.clear();
        self.list.clear();
        self.start.push(0);
        let mut end = 0;
        for (list, lens, _) in &self.parts[..chunks] {
            for &n in lens {
                end += n;
                self.start.push(end);
            }
            self.list.extend_from_slice(list);
        }
    }

    /// Adds the primitives from `first` on (bulges just placed, which own no lists) to lists
    /// that hold every pair within reach for the ones before (`Validity::Valid`; `grid`: the new
    /// ones' centres alone, cells of at least `2 R_max + 1.5 skin`), where a rebuild would
    /// search every pair. Each owner's list takes, in (object, index) order, the new ones within
    /// `R_i + R_b + 1.5 skin`, and each new one is recorded as built where it is less the lists'
    /// common move (see `validity`), as if it had moved with them since the build. While every
    /// move relative to the common one stays under half the skin, a pair left out then comes no
    /// nearer than `R_i + R_b`: since the insertion the pair's distance changed by the owner's
    /// move less the new one's, which is under the skin, less the owner's move at the insertion,
    /// which was under half of it. In parallel chunks joined in order (`remake`).
    pub fn insert(&mut self, grid: &Grid, centres: &[DVec2], radii: &[f64], objects: &[u32], first: usize) {
        let common = self.common_move(&centres[..first]);
        let reach = 1.5 * self.skin;
        self.remake(|own, i, keys, list| merge_near(list, own, grid, i, first, reach, (centres, radii, objects), keys));
        self.built_pos.extend(centres[first..].iter().map(|&c| c - common));
        self.built_radius.extend_from_slice(&radii[first..]);
        self.built_object.extend_from_slice(&objects[first..]);
    }

    /// The centre of the box that bounds every move since the lists were built (`validity`).
    fn common_move(&self, centres: &[DVec2]) -> DVec2 {
        let (mut lo, mut hi) = (DVec2::splat(f64::INFINITY), DVec2::splat(f64::NEG_INFINITY));
        for (&c, &b) in centres.iter().zip(&self.built_pos) {
            lo = lo.min(c - b);
            hi = hi.max(c - b);
        }
        0.5 * (lo + hi)
    }

    /// Drops from the lists the primitives that `map` sends to `NONE` and numbers the others
    /// `map[j]`, an order-keeping renumbering of the primitives after the first `owners` (the
    /// bulges, as `Primitives::retain` keeps some of them): the lists stay sorted by
    /// (object, index) and hold every pair within reach that they held, so they stay valid for
    /// the primitives kept, for a pass over the lists where a rebuild searches the grid. In
    /// parallel chunks joined in order (`remake`; serially 1.2 M instructions a call in the
    /// resting `rain-1000`).
    pub fn retain(&mut self, map: &[u32]) {
        self.remake(|own, _, _, list| list.extend(own.iter().map(|&j| map[j as usize]).filter(|&j| j != NONE)));
        let mut kept = 0;
        for (j, &to) in map.iter().enumerate().take(self.built_pos.len()) {
            if to != NONE {
                self.built_pos[kept] = self.built_pos[j];
                self.built_radius[kept] = self.built_radius[j];
                self.built_object[kept] = self.built_object[j];
                kept += 1;
            }
        }
        self.built_pos.truncate(kept);
        self.built_radius.truncate(kept);
        self.built_object.truncate(kept);
    }

    /// Sorts again by (object, index) each list that holds a primitive whose object is not the
    /// one the lists were built or last sorted for (`Validity::Resort`): the same lists a
    /// rebuild from the same centres would make, for far less than a search of the grid (most
    /// of a falling rain's rebuilds were for a fusion somewhere).
    pub fn resort(&mut self, objects: &[u32]) {
        self.changed.clear();
        self.changed.extend(objects.iter().zip(&self.built_object).map(|(a, b)| a != b));
        let (changed, list) = (&self.changed, &mut self.list);
        for w in self.start.windows(2) {
            let l = &mut list[w[0] as usize..w[1] as usize];
            if l.iter().any(|&j| changed[j as usize]) {
                // (object, index) packed into one key, as `rebuild` sorts them (unique keys)
                l.sort_unstable_by_key(|&j| (objects[j as usize] as u64) << 32 | j as u64);
            }
        }
        self.built_object.copy_from_slice(objects);
    }

    /// Rebuilds the lists of the first `owners` primitives (those that carry seeds; bulges
    /// appear in lists but need none of their own) from the grid of all of them (cells of at
    /// least `2 R_max + skin`), with the skin `skin`. Chunks of primitives are searched in
    /// parallel (on the current rayon pool) and joined in order, so the lists do not depend on
    /// the thread count.
    pub fn rebuild(&mut self, grid: &Grid, centres: &[DVec2], radii: &[f64], objects: &[u32], owners: usize, skin: f64) {
        self.search(owners, |i, keys, list| {
            let ci = centres[i];
            grid.for_each_near(ci, |j| {
                let reach = radii[i] + radii[j as usize] + skin;
                if (centres[j as usize] - ci).length_squared() < reach * reach {
                    // (object, index) packed into one integer: the sort compares keys that
                    // sit in the buffer instead of looking both up per comparison
                    keys.push((objects[j as usize] as u64) << 32 | j as u64);
                }
            });
            keys.sort_unstable();
            list.extend(keys.iter().map(|&k| k as u32));
        });
        self.finish(centres, radii, objects, owners, skin);
    }
}

/// Appends to `list` the list `own` (in (object, index) order) merged in that order with the
/// primitives `first + k`, `k` an item of `grid` near primitive `i`, within `R_i + R_b + margin`
/// of it (`keys`: scratch): a list with the bulges that `grid` holds merged in.
#[allow(clippy::too_many_arguments)]
fn merge_near(list: &mut Vec<u32>, own: &[u32], grid: &Grid, i: usize, first: usize, margin: f64, (centres, radii, objects): (&[DVec2], &[f64], &[u32]), keys: &mut Vec<u64>) {
    let key = |j: u32| (objects[j as usize] as u64) << 32 | j as u64;
    let ci = centres[i];
    keys.clear();
    grid.for_each_near(ci, |k| {
        let b = first + k as usize;
        let reach = radii[i] + radii[b] + margin;
        if (centres[b] - ci).length_squared() < reach * reach {
            keys.push(key(b as u32));
        }
    });
    keys.sort_unstable();
    let (mut a, mut b) = (own.iter().peekable(), keys.iter().peekable());
    loop {
        let next = match (a.peek(), b.peek()) {
            (Some(&&j), Some(&&kb)) if key(j) < kb => a.next().copied(),
            (Some(_), Some(_)) | (None, Some(_)) => b.next().map(|&kb| kb as u32),
            (Some(_), None) => a.next().copied(),
            (None, None) => break,
        };
        list.extend(next);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Uniform numbers in [0, 1) from a linear congruential generator seeded with `seed`.
    fn uniform(mut s: u64) -> impl FnMut() -> f64 {
        move || {
            s = s.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (s >> 11) as f64 / (1u64 << 53) as f64
        }
    }

    /// `n` body primitives spread over the 700 x 700 box (radii 40 to 80, in `objects` objects
    /// round robin).
    fn crowd(next: &mut impl FnMut() -> f64, n: usize, objects: u32) -> (Vec<DVec2>, Vec<f64>, Vec<u32>) {
        let centres = (0..n).map(|_| DVec2::new(next() * 700.0, next() * 700.0)).collect();
        (centres, (0..n).map(|i| 40.0 + (i % 5) as f64 * 10.0).collect(), (0..n).map(|i| i as u32 % objects).collect())
    }

    /// `count` bulges after them, each half its parent's radius (one of the first `bodies`)
    /// from it, of three quarters of its radius.
    fn add_bulges(next: &mut impl FnMut() -> f64, (centres, radii, objects): (&mut Vec<DVec2>, &mut Vec<f64>, &mut Vec<u32>), bodies: usize, count: usize) {
        for _ in 0..count {
            let p = (next() * bodies as f64) as usize;
            let a = next() * std::f64::consts::TAU;
            centres.push(centres[p] + DVec2::new(a.cos(), a.sin()) * (0.5 * radii[p]));
            radii.push(0.75 * radii[p]);
            objects.push(objects[p]);
        }
    }

    #[test]
    fn the_rows_within_a_reach_hold_every_item_within_it() {
        let mut next = uniform(777);
        // some centres outside the grid's span fall in its border cells
        let centres: Vec<DVec2> = (0..400).map(|_| DVec2::new(next() * 900.0 - 100.0, next() * 900.0 - 100.0)).collect();
        let mut grid = Grid::default();
        grid.rebuild(&centres, DVec2::ZERO, DVec2::splat(700.0), 37.0);
        let mut seen = vec![0u32; centres.len()];
        for (k, &p) in centres.iter().enumerate().step_by(7) {
            let reach = 10.0 + 2.0 * k as f64 % 150.0;
            seen.iter_mut().for_each(|s| *s = 0);
            let mut visited = 0;
            for row in grid.rows_within(p, reach) {
                for &j in &grid.items()[row] {
                    seen[j as usize] += 1;
                    visited += 1;
                }
            }
            for (j, &q) in centres.iter().enumerate() {
                if (q - p).length() < reach {
                    assert_eq!(seen[j], 1, "item {j} within {reach} of {p} seen {} times", seen[j]);
                }
            }
            assert!(seen.iter().all(|&s| s <= 1), "an item seen twice");
            // the rows are the square's cells, not the whole grid
            assert!(visited < centres.len(), "{visited}");
        }
    }

    #[test]
    fn lists_match_brute_force() {
        let mut next = uniform(12345);
        let centres: Vec<DVec2> = (0..300).map(|_| DVec2::new(next() * 700.0, next() * 700.0)).collect();
        let radii: Vec<f64> = (0..300).map(|i| 40.0 + (i % 5) as f64 * 10.0).collect();
        let objects: Vec<u32> = (0..300).map(|i| (i % 7) as u32).collect();
        let mut g = Grid::default();
        g.rebuild(&centres, DVec2::ZERO, DVec2::splat(700.0), 2.0 * 80.0);
        let mut nb = Neighbours::default();
        nb.rebuild(&g, &centres, &radii, &objects, 300, 0.0);
        for i in 0..300 {
            let mut brute: Vec<u32> = (0..300u32)
                .filter(|&j| (centres[j as usize] - centres[i]).length() < radii[i] + radii[j as usize])
                .collect();
            brute.sort_unstable_by_key(|&j| (objects[j as usize], j));
            assert_eq!(nb.of(i), &brute[..]);
        }
    }

    #[test]
    fn verlet_lists_hold_every_pair_in_reach_until_a_primitive_moves_half_the_skin() {
        let mut next = uniform(987654321);
        let mut centres: Vec<DVec2> = (0..300).map(|_| DVec2::new(next() * 700.0, next() * 700.0)).collect();
        let radii: Vec<f64> = (0..300).map(|i| 40.0 + (i % 5) as f64 * 10.0).collect();
        let objects: Vec<u32> = (0..300).map(|i| (i % 7) as u32).collect();
        let skin = SKIN * 80.0;
        let mut g = Grid::default();
        g.rebuild(&centres, DVec2::ZERO, DVec2::splat(700.0), 2.0 * 80.0 + skin);
        let mut nb = Neighbours::default();
        nb.rebuild(&g, &centres, &radii, &objects, 300, skin);
        assert_eq!(nb.validity(&centres, &radii, &objects, 300), Validity::Valid);
        let built = centres.clone();
        // all of them move three skins together, and each up to 0.45 skin in a direction of
        // its own
        for c in centres.iter_mut() {
            let a = next() * std::f64::consts::TAU;
            *c += DVec2::new(3.0 * skin, -2.0 * skin) + DVec2::new(a.cos(), a.sin()) * (0.45 * skin * next());
        }
        assert_eq!(nb.validity(&centres, &radii, &objects, 300), Validity::Valid);
        let (mut held, mut extra) = (0, 0);
        for i in 0..300 {
            let list = nb.of(i);
            assert!(list.windows(2).all(|w| (objects[w[0] as usize], w[0]) < (objects[w[1] as usize], w[1])), "sorted by (object, index)");
            for j in 0..300 {
                if within_reach(centres[i], radii[i], centres[j], radii[j]) {
                    assert!(list.contains(&(j as u32)), "{j} within reach of {i} but not listed");
                    held += 1;
                }
            }
            extra += list.len();
        }
        assert!(extra > held, "the skin lists pairs out of reach too");
        // one primitive past half the skin, a changed radius, another count: rebuild
        let mut moved = centres.clone();
        moved[17] += DVec2::new(2.0 * skin, 0.0);
        assert_eq!(nb.validity(&moved, &radii, &objects, 300), Validity::Rebuild);
        let mut grown = radii.clone();
        grown[5] += 1.0;
        assert_eq!(nb.validity(&centres, &grown, &objects, 300), Validity::Rebuild);
        assert_eq!(nb.validity(&centres[..299], &radii[..299], &objects[..299], 299), Validity::Rebuild);
        // a changed object: sort again, and the lists hold the same pairs in the new order
        let mut relabelled = objects.clone();
        relabelled[3] = 99;
        relabelled[200] = 0;
        assert_eq!(nb.validity(&centres, &radii, &relabelled, 300), Validity::Resort);
        let before: Vec<Vec<u32>> = (0..300).map(|i| nb.of(i).to_vec()).collect();
        nb.resort(&relabelled);
        assert_eq!(nb.validity(&centres, &radii, &relabelled, 300), Validity::Valid);
        let mut resorted = 0;
        for (i, old) in before.iter().enumerate() {
            let list = nb.of(i);
            assert!(list.windows(2).all(|w| (relabelled[w[0] as usize], w[0]) < (relabelled[w[1] as usize], w[1])), "sorted by the new (object, index)");
            let (mut a, mut b) = (list.to_vec(), old.clone());
            a.sort_unstable();
            b.sort_unstable();
            assert_eq!(a, b, "the same pairs");
            resorted += (list != &old[..]) as usize;
        }
        assert!(resorted > 0, "some lists changed order");
        // as a rebuild from the centres the lists were built for would make them
        let mut fresh = Neighbours::default();
        g.rebuild(&built, DVec2::ZERO, DVec2::splat(700.0), 2.0 * 80.0 + skin);
        fresh.rebuild(&g, &built, &radii, &relabelled, 300, skin);
        assert_eq!((&fresh.start, &fresh.list), (&nb.start, &nb.list));
    }

    #[test]
    fn lists_with_bulges_merged_from_the_bulge_free_ones_hold_what_a_rebuild_holds() {
        let mut next = uniform(55555);
        let (nb_bodies, nb_bulges) = (300, 120);
        let (mut centres, mut radii, mut objects) = crowd(&mut next, nb_bodies, 7);
        let skin = SKIN * 80.0;
        let mut g = Grid::default();
        g.rebuild(&centres, DVec2::ZERO, DVec2::splat(700.0), 2.0 * 80.0 + skin);
        let mut base = Neighbours::default();
        base.rebuild(&g, &centres, &radii, &objects, nb_bodies, skin);
        // the bodies move together and each up to 0.2 skin of its own; bulges come on some
        for c in centres.iter_mut() {
            let a = next() * std::f64::consts::TAU;
            *c += DVec2::new(30.0, -50.0) + DVec2::new(a.cos(), a.sin()) * (0.2 * skin * next());
        }
        add_bulges(&mut next, (&mut centres, &mut radii, &mut objects), nb_bodies, nb_bulges);
        let b = ..nb_bodies;
        let slack = base.slack(&centres[b], &radii[b], &objects[b], nb_bodies).expect("the bulge-free lists still hold their pairs");
        assert!(slack >= 0.5 * skin && slack < skin, "{slack}");
        let mut bulge_grid = Grid::default();
        bulge_grid.rebuild(&centres[nb_bodies..], DVec2::splat(-100.0), DVec2::splat(800.0), 2.0 * 80.0 + skin);
        let mut merged = Neighbours::default();
        merged.merge_bulges(&base, &bulge_grid, &centres, &radii, &objects, nb_bodies, slack);
        let mut full_grid = Grid::default();
        full_grid.rebuild(&centres, DVec2::splat(-100.0), DVec2::splat(800.0), 2.0 * 80.0 + skin);
        let mut rebuilt = Neighbours::default();
        rebuilt.rebuild(&full_grid, &centres, &radii, &objects, nb_bodies, slack);
        let mut bulges_listed = 0;
        for i in 0..nb_bodies {
            let list = merged.of(i);
            assert!(list.windows(2).all(|w| (objects[w[0] as usize], w[0]) < (objects[w[1] as usize], w[1])), "sorted by (object, index)");
            // every pair a rebuild with the slack lists is there, and the pairs within reach
            // come in the same order
            assert!(rebuilt.of(i).iter().all(|j| list.contains(j)), "list {i}");
            let in_reach = |l: &[u32]| l.iter().copied().filter(|&j| within_reach(centres[i], radii[i], centres[j as usize], radii[j as usize])).collect::<Vec<_>>();
            assert_eq!(in_reach(list), in_reach(rebuilt.of(i)), "list {i}");
            bulges_listed += list.iter().filter(|&&j| j as usize >= nb_bodies).count();
        }
        assert!(bulges_listed > nb_bulges, "{bulges_listed} bulge entries");
        // and they stay valid while each primitive moves less than half the slack
        assert_eq!(merged.validity(&centres, &radii, &objects, nb_bodies), Validity::Valid);
    }

    /// Bulges taken into lists built earlier (`insert`, as a step that holds some objects'
    /// bulges places the others') leave out no pair within reach, there and while the lists
    /// stay valid: the primitives drift together and each moves on its own up to the skin's
    /// half before and after the insertion.
    #[test]
    fn bulges_taken_into_valid_lists_miss_no_pair_while_the_lists_stay_valid() {
        let mut next = uniform(9091);
        let (nb_bodies, nb_old, nb_new) = (250, 100, 60);
        let (mut centres, mut radii, mut objects) = crowd(&mut next, nb_bodies, 11);
        add_bulges(&mut next, (&mut centres, &mut radii, &mut objects), nb_bodies, nb_old);
        let skin = SKIN * 80.0;
        let grid_of = |c: &[DVec2], cell: f64| {
            let mut g = Grid::default();
            g.rebuild(c, DVec2::splat(-200.0), DVec2::splat(900.0), cell);
            g
        };
        let mut lists = Neighbours::default();
        lists.rebuild(&grid_of(&centres, 2.0 * 80.0 + skin), &centres, &radii, &objects, nb_bodies, skin);
        // each primitive moves with the others by 30 units and on its own by up to 0.45 skin
        let drift = |centres: &mut Vec<DVec2>, by: DVec2, next: &mut dyn FnMut() -> f64| {
            for c in centres.iter_mut() {
                let a = next() * std::f64::consts::TAU;
                *c += by + DVec2::new(a.cos(), a.sin()) * (0.225 * skin * next());
            }
        };
        drift(&mut centres, DVec2::new(30.0, -20.0), &mut next);
        assert_eq!(lists.validity(&centres, &radii, &objects, nb_bodies), Validity::Valid);
        let first = centres.len();
        add_bulges(&mut next, (&mut centres, &mut radii, &mut objects), nb_bodies, nb_new);
        lists.insert(&grid_of(&centres[first..], 2.0 * 80.0 + 1.5 * skin), &centres, &radii, &objects, first);
        let check = |lists: &Neighbours, centres: &[DVec2]| {
            let rebuilt = {
                let mut nb = Neighbours::default();
                nb.rebuild(&grid_of(centres, 2.0 * 80.0), centres, &radii, &objects, nb_bodies, 0.0);
                nb
            };
            for i in 0..nb_bodies {
                let list = lists.of(i);
                assert!(list.windows(2).all(|w| (objects[w[0] as usize], w[0]) < (objects[w[1] as usize], w[1])), "sorted by (object, index)");
                let in_reach = |l: &[u32]| l.iter().copied().filter(|&j| within_reach(centres[i], radii[i], centres[j as usize], radii[j as usize])).collect::<Vec<_>>();
                assert_eq!(in_reach(list), in_reach(rebuilt.of(i)), "list {i}");
            }
        };
        check(&lists, &centres);
        assert!((first..centres.len()).all(|b| (0..nb_bodies).any(|i| lists.of(i).contains(&(b as u32)))), "every new bulge is listed");
        // the same drift again: every primitive, the new ones too, within half the skin of the
        // common move since it was listed
        drift(&mut centres, DVec2::new(-25.0, 40.0), &mut next);
        assert_eq!(lists.validity(&centres, &radii, &objects, nb_bodies), Validity::Valid);
        check(&lists, &centres);
    }

    /// Lists with some bulges dropped (`retain`, as a step that holds some objects' bulges drops
    /// the others') are the lists a rebuild for the primitives kept makes, and stay valid for
    /// them.
    #[test]
    fn lists_with_bulges_dropped_are_the_lists_built_without_them() {
        let mut next = uniform(4242);
        let (nb_bodies, nb_bulges) = (200, 150);
        let (mut centres, mut radii, mut objects) = crowd(&mut next, nb_bodies, 9);
        add_bulges(&mut next, (&mut centres, &mut radii, &mut objects), nb_bodies, nb_bulges);
        let skin = SKIN * 80.0;
        let build = |centres: &[DVec2], radii: &[f64], objects: &[u32]| {
            let mut g = Grid::default();
            g.rebuild(centres, DVec2::splat(-100.0), DVec2::splat(800.0), 2.0 * 80.0 + skin);
            let mut nb = Neighbours::default();
            nb.rebuild(&g, centres, radii, objects, nb_bodies, skin);
            nb
        };
        let mut lists = build(&centres, &radii, &objects);
        // drop about a third of the bulges, numbering the rest in order after the bodies
        let mut map: Vec<u32> = (0..nb_bodies as u32).collect();
        for _ in 0..nb_bulges {
            let next_index = map.len() as u32 - map.iter().filter(|&&m| m == NONE).count() as u32;
            map.push(if next() < 0.66 { next_index } else { NONE });
        }
        fn keep<T: Copy>(v: &[T], map: &[u32]) -> Vec<T> {
            v.iter().zip(map).filter(|(_, &m)| m != NONE).map(|(x, _)| *x).collect()
        }
        let (centres, radii, objects) = (keep(&centres, &map), keep(&radii, &map), keep(&objects, &map));
        assert!(centres.len() > nb_bodies + 60 && centres.len() < nb_bodies + 130, "{} bulges kept", centres.len() - nb_bodies);
        lists.retain(&map);
        let rebuilt = build(&centres, &radii, &objects);
        assert_eq!((&lists.start, &lists.list), (&rebuilt.start, &rebuilt.list));
        assert_eq!(lists.validity(&centres, &radii, &objects, nb_bodies), Validity::Valid);
    }
}
