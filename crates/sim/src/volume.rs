//! Volume (area) preservation by bulge primitives (paper, sections 3.1-3.4).
//!
//! Once per step the world runs a first seed pass without bulges; there each seed's
//! equilibrium distance `t_eq` is remembered while it is not squashed (section 3.1), and each
//! run of squashed valid seeds of a body primitive yields two *sites*: the first unsquashed
//! valid seeds on either side of the run (section 3.1: "bulging should commence from the first
//! seed that has polygon neighbours squashed"). A bulge primitive is placed on each site's axis
//! at `placement * t0` (inside the surface, section 3.4), with radius of influence
//! `reach * R_parent`, and the seeds it reaches are migrated again (the two-pass scheme of
//! section 3.3). In `controlled` mode two sites on one short free arc become one (see
//! `MERGE_ANGLE`). Each site carries half its run's loss, in two metrics:
//!
//! - `d`: the paper's `sum (t_eq - t)` over the run's seeds (eq. [7]), times `dtheta / r` so
//!   that it does not depend on the seed count or the blob size;
//! - `fan`: the exact lost area of the star-shaped fan, `sum 1/2 (t_eq^2 - t^2) dtheta`.
//!
//! Strengths: `paper` mode uses eq. [8], `alpha f(x) + d^beta`, with `x` the bulge's distance
//! to the surface (`(1 - placement) t0`) measured in the bulge's own kernel. `controlled` mode
//! gives each site `g * fan / a_parent` and solves the objects' gains `g` together by a coupled
//! Newton step on the measured areas (`jacobian`, from the world's correction passes).
//!
//! Runaway (the paper's figs. 7-8) cannot happen: bulges carry no seeds, so they never make
//! sites; they are placed from this step's seeds, inside the surface; their number per primitive
//! (`MAX_RUNS_PER_PRIMITIVE` runs, two sites each) and per object (`max_bulges_per_object`) is
//! bounded, and so is their strength (`MAX_STRENGTH`).

use glam::DVec2;

use crate::kernel::wyvill;
use crate::state::{wrap, Seed};

/// Most squashed runs of one primitive that get sites (the largest losses win).
pub const MAX_RUNS_PER_PRIMITIVE: usize = 4;
/// Least fan loss of a squashed run that gets sites, as a share of its primitive's lone area
/// (`pi (R/2)^2`). Each site's bulge restores about its share of its object's loss, so the
/// bulges of a run that lost less could move the area by about a two-thousandth of the
/// default `volume.tolerance` (0.2%), and every evaluation near them would still visit them.
pub const MIN_RUN_LOSS: f64 = 1e-6;
/// Most correction passes of `controlled` mode in one bulge update: each sets the gains by a
/// coupled Newton step (`jacobian`) from the areas measured after the pass before and
/// re-migrates only the seeds that a bulge whose strength changed reaches. (Over 20 landing
/// steps of `rain-1000` from step 120, 1, 2, 3 and 4 passes left 261, 97, 49 and 38 object-steps
/// of about 3,700 more than 1% off for 1.94, 2.12, 2.19 and 2.21 M evaluations; until session 19
/// the objects stepped alone, and four passes left 202 for 2.53 M.)
pub const MAX_CORRECTIONS: usize = 2;
/// Largest strength of one bulge.
pub const MAX_STRENGTH: f64 = 3.0;
/// Largest controller gain.
pub const MAX_GAIN: f64 = 60.0;
/// Initial controller gain, and the initial sensitivity `dA/dg / L` (area per unit gain, per unit
/// of total fan loss `L`), from the press experiment.
pub const INITIAL_GAIN: f64 = 4.0;
pub const INITIAL_SENSITIVITY: f64 = 0.25;
/// Body ids below this; a bulge's id is `BULGE_ID_BASE + 8 * parent id + slot`.
pub const BULGE_ID_BASE: u32 = 1 << 24;

/// A place for a bulge: the first unsquashed seed next to a squashed run.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Site {
    pub parent: u32,
    /// Seed index on the parent.
    pub k: u32,
    /// The seed's distance in the first (bulge-free) pass.
    pub t0: f64,
    /// Half the run's loss in the paper's metric `d` (eq. [7], normalised).
    pub d: f64,
    /// Half the run's exact fan area loss.
    pub fan: f64,
}

/// In `controlled` mode, two sites of one primitive at most this angle apart (radians), on one
/// free arc between two of its squashed runs, become one bulge (see `find_sites`). A bulge of
/// radius `reach R` placed at `placement t0` reaches the surface over about 120 degrees on
/// either side of its axis, so two bulges a few seeds apart overlap almost wholly: where a blob
/// touches several others, the free arc between two runs carried two bulges where one does.
/// Measured (session 10, with `CORRECTION_RELAX`): `funnel-36-high` steps 300-600, 262 -> 182
/// bulges, area error 0.15% -> 0.16% mean, 0.2% at most in both; 200 steps, 2.278 -> 2.138 G
/// instructions; the landing `rain-1000` pile, 2 steps from step 150, 2,617-2,723 -> 1,653-1,705
/// bulges and 4.354 -> 3.834 G.
pub const MERGE_ANGLE: f64 = 0.2 * std::f64::consts::TAU;

/// Appends the sites of body primitive `parent` (visible radius `r`) from its seeds after the
/// first pass. With `merge`, a site on the same free arc as one of the primitive's earlier sites
/// (those of larger runs come first), at most `MERGE_ANGLE` from it, is folded into the nearest
/// such, which keeps its seed (next to the larger run) and takes both losses: the losses the
/// controller sees are unchanged, and the two ends of one run, across it, never merge. (A
/// merged bulge in the middle of the arc instead let the middle blob of the 1000:1 stack test
/// squeeze past the heavy one: next to the larger contact it props that contact up, as the
/// paper's bulge there does.) `scratch` is reused.
pub fn find_sites(parent: u32, seeds: &[Seed], r: f64, merge: bool, out: &mut Vec<Site>, scratch: &mut Vec<(f64, f64, usize, usize)>) {
    let n = seeds.len();
    let dtheta = std::f64::consts::TAU / n as f64;
    let squashed = |k: usize| seeds[k].valid() && seeds[k].squashed();
    let free = |k: usize| seeds[k].valid() && !seeds[k].squashed();
    let wrap = |k: usize| wrap(k, n);
    if (0..n).all(squashed) || !(0..n).any(squashed) {
        return;
    }
    scratch.clear();
    for k in 0..n {
        if squashed(k) && !squashed(wrap(k + n - 1)) {
            let (mut len, mut d, mut fan) = (0, 0.0, 0.0);
            while squashed(wrap(k + len)) {
                let s = &seeds[wrap(k + len)];
                d += (s.t_eq - s.t0).max(0.0);
                fan += 0.5 * (s.t_eq * s.t_eq - s.t0 * s.t0).max(0.0);
                len += 1;
            }
            // a run that lost nothing (each seed at or past its equilibrium distance) would make
            // bulges of strength 0 in either mode, which every evaluation near them still visits
            // (session 13: in `funnel-36-low`, dozens of them on a fused object), and one that
            // lost next to nothing bulges of next to no strength (session 37: a hair's squash
            // of `funnel-36-low`, 8e-10 at the initial gain)
            if fan * dtheta > MIN_RUN_LOSS * std::f64::consts::PI * r * r {
                scratch.push((fan * dtheta, d * dtheta / r, k, len));
            }
        }
    }
    // (loss, first seed) is unique: the unstable sort orders as a stable one would, in place
    scratch.sort_unstable_by(|a, b| b.0.total_cmp(&a.0).then(a.2.cmp(&b.2)));
    scratch.truncate(MAX_RUNS_PER_PRIMITIVE);
    let first = out.len();
    // the most seeds two merged sites lie apart (a hair over, so that a whole number is exact)
    let within = (MERGE_ANGLE / dtheta + 1e-9).floor() as usize;
    for &(fan, d, k, len) in scratch.iter() {
        for side in [wrap(k + n - 1), wrap(k + len)] {
            let t0 = seeds[side].t0;
            if !(free(side) && t0 > 0.0) {
                continue;
            }
            let site = Site { parent, k: side as u32, t0, d: 0.5 * d, fan: 0.5 * fan };
            // the nearest earlier site on the same free arc (every seed between them valid and
            // unsquashed), at most `within` seeds away
            let mut near: Option<(usize, usize)> = None;
            for (x, o) in out[first..].iter().enumerate().filter(|_| merge) {
                let (ahead, back) = (wrap(o.k as usize + n - side), wrap(side + n - o.k as usize));
                let (gap, from) = if ahead <= back { (ahead, side) } else { (back, o.k as usize) };
                if gap <= within && near.is_none_or(|(_, g)| gap < g) && (1..gap).all(|j| free(wrap(from + j))) {
                    near = Some((x, gap));
                }
            }
            let Some((x, _)) = near else {
                out.push(site);
                continue;
            };
            // one bulge, at the earlier site (next to the larger run), with both losses
            let o = &mut out[first + x];
            o.d += site.d;
            o.fan += site.fan;
        }
    }
}

/// Loss `d` below which the `alpha f(x)` term of eq. [8] is faded in linearly.
pub const ALPHA_ONSET: f64 = 0.05;

/// Eq. [8]: `alpha f(x) + d^beta`, with `x = (1 - placement) t0` measured by the bulge's kernel
/// of radius `reach_radius`. One change from the paper: the `alpha f(x)` term is multiplied by
/// `min(1, d / ALPHA_ONSET)`, so a bulge grows from zero as a seed starts to be squashed. As
/// printed, eq. [8] gives a bulge of strength `alpha f(x)` for the slightest squash, and a blob
/// resting on the floor chatters: the bulge lifts it, the contact and the bulge vanish, it falls.
pub fn paper_strength(site: &Site, alpha: f64, beta: f64, placement: f64, reach_radius: f64) -> f64 {
    let x = (1.0 - placement) * site.t0;
    let fx = wyvill(x * x / (reach_radius * reach_radius));
    (alpha * fx * (site.d / ALPHA_ONSET).min(1.0) + site.d.powf(beta)).min(MAX_STRENGTH)
}

/// Where the bulge of a site goes: on the site's axis at `placement * t0` from the parent's centre.
pub fn bulge_position(centre: DVec2, axis: DVec2, site: &Site, placement: f64) -> DVec2 {
    centre + axis * (placement * site.t0)
}

/// Per-object controller state of `controlled` mode.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Controller {
    /// Gain `g`: a site's strength is `g * fan / a_parent`.
    pub gain: f64,
    /// Measured `dA/dg` divided by the object's total fan loss.
    pub sensitivity: f64,
    /// The area the last bulge update steered the object to (0 where that update placed it no
    /// bulge): what a held step checks it against (see `World::hold_bulges`).
    pub goal: f64,
}

impl Default for Controller {
    fn default() -> Self {
        Controller { gain: INITIAL_GAIN, sensitivity: INITIAL_SENSITIVITY, goal: 0.0 }
    }
}

/// The controllers of the objects that have one, sorted by object id. A sorted vector rather
/// than a map: the step guard copies it into its snapshot every step, and a vector's copy
/// reuses the snapshot's memory.
#[derive(Debug, Default, PartialEq)]
pub struct Controllers(Vec<(u32, Controller)>);

impl Clone for Controllers {
    fn clone(&self) -> Self {
        Controllers(self.0.clone())
    }

    fn clone_from(&mut self, source: &Self) {
        self.0.clone_from(&source.0);
    }
}

impl Controllers {
    /// Object `id`'s controller, made with the initial gain if it has none yet.
    pub fn get_or_insert(&mut self, id: u32) -> &mut Controller {
        let k = match self.position(id) {
            Ok(k) => k,
            Err(k) => {
                self.0.insert(k, (id, Controller::default()));
                k
            }
        };
        &mut self.0[k].1
    }

    fn position(&self, id: u32) -> Result<usize, usize> {
        self.0.binary_search_by_key(&id, |e| e.0)
    }

    pub fn get(&self, id: u32) -> Option<&Controller> {
        self.position(id).ok().map(|k| &self.0[k].1)
    }

    pub fn get_mut(&mut self, id: u32) -> Option<&mut Controller> {
        self.position(id).ok().map(|k| &mut self.0[k].1)
    }

    pub fn insert(&mut self, id: u32, c: Controller) {
        *self.get_or_insert(id) = c;
    }

    /// Keeps the controllers of the objects `keep` says yes to.
    pub fn retain(&mut self, mut keep: impl FnMut(u32) -> bool) {
        self.0.retain(|e| keep(e.0));
    }

    /// `(object id, controller)` in ascending id.
    pub fn iter(&self) -> impl Iterator<Item = (u32, &Controller)> {
        self.0.iter().map(|(id, c)| (*id, c))
    }
}

impl Controller {
    /// One safeguarded Newton step toward `area = target` on the learnt sensitivity, given the
    /// total fan loss `loss`, for an object the coupled step (`jacobian`) has no diagonal for:
    /// the gain grows by at most 40% (plus one) or falls by at most 30% per pass, so a badly
    /// learnt sensitivity can not throw it far. (Session 4 let it double or halve: in a pile, where
    /// each object's area also answers its neighbours' gains, the per-object steps overshot
    /// each other, and the landing of `funnel-36-high` ended 2.6% off; with these bounds and
    /// one more pass, 1.6%.)
    pub fn next_gain(&self, area: f64, target: f64, loss: f64) -> f64 {
        let slope = (self.sensitivity * loss).max(1e-9);
        let g = self.gain - (area - target) / slope;
        g.clamp(0.7 * self.gain, 1.4 * self.gain + 1.0).clamp(0.0, MAX_GAIN)
    }

    /// Takes in a measured `area` at the present gain: learns the sensitivity from `last`, the
    /// object's previous measurement in this update, and makes this one `last`. The sensitivity
    /// steps an object whose own bulges reach no root they move (`next_gain`; the Jacobian of
    /// `jacobian` has no diagonal for it), and the bulge update takes in the areas after its last
    /// pass too, so that the next step starts from what that pass taught.
    pub fn observe(&mut self, last: &mut Option<(f64, f64)>, area: f64, loss: f64) {
        if let Some((g_prev, a_prev)) = *last {
            self.learn(g_prev, a_prev, self.gain, area, loss);
        }
        *last = Some((self.gain, area));
    }

    /// Learns the sensitivity from two measurements, keeping it within sane bounds.
    pub fn learn(&mut self, g0: f64, a0: f64, g1: f64, a1: f64, loss: f64) {
        if (g1 - g0).abs() > 1e-6 && loss > 0.0 {
            let s = (a1 - a0) / (g1 - g0) / loss;
            if s.is_finite() && s > 0.0 {
                // one measurement moves the estimate at most by a factor of two: a pass in which
                // a contact changed says little about the gain
                self.sensitivity = s.clamp(0.5 * self.sensitivity, 2.0 * self.sensitivity).clamp(0.02, 5.0);
            }
        }
        self.gain = g1;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::state::flags;

    fn seed(t0: f64, t_eq: f64, squashed: bool) -> Seed {
        Seed { t: t0, t0, t_eq, c: if squashed { -0.1 } else { 0.0 }, flags: flags::VALID | if squashed { flags::SQUASHED } else { 0 }, ..Default::default() }
    }

    #[test]
    fn a_squashed_run_gets_a_site_at_each_end_with_half_its_loss() {
        let mut seeds: Vec<Seed> = (0..60).map(|_| seed(40.0, 40.0, false)).collect();
        for s in &mut seeds[40..50] {
            *s = seed(30.0, 40.0, true);
        }
        let (mut out, mut scratch) = (Vec::new(), Vec::new());
        find_sites(3, &seeds, 40.0, false, &mut out, &mut scratch);
        assert_eq!(out.len(), 2);
        assert_eq!((out[0].k, out[1].k), (39, 50));
        let dtheta = std::f64::consts::TAU / 60.0;
        assert!((out[0].fan - 0.5 * 10.0 * 0.5 * (1600.0 - 900.0) * dtheta).abs() < 1e-9);
        assert!((out[0].d - 0.5 * 10.0 * 10.0 * dtheta / 40.0).abs() < 1e-12);
        // a squashed run that lost nothing (its seeds at their equilibrium distance): no sites
        let mut pressed = seeds.clone();
        for s in &mut pressed[40..50] {
            *s = seed(40.0, 40.0, true);
        }
        out.clear();
        find_sites(3, &pressed, 40.0, false, &mut out, &mut scratch);
        assert!(out.is_empty(), "{out:?}");
        find_sites(3, &seeds, 40.0, false, &mut out, &mut scratch);
        // nothing squashed, or everything: no sites
        let flat: Vec<Seed> = (0..60).map(|_| seed(40.0, 40.0, false)).collect();
        find_sites(0, &flat, 40.0, false, &mut out, &mut scratch);
        assert_eq!(out.len(), 2);
    }

    #[test]
    fn merged_sites_keep_the_losses_and_sit_on_an_unsquashed_seed() {
        // runs 40..50 (the larger) and 52..55: the free arc between them holds seeds 50 and 51
        let mut seeds: Vec<Seed> = (0..60).map(|_| seed(40.0, 40.0, false)).collect();
        for s in &mut seeds[40..50] {
            *s = seed(30.0, 40.0, true);
        }
        for s in &mut seeds[52..55] {
            *s = seed(35.0, 40.0, true);
        }
        let (mut apart, mut merged, mut scratch) = (Vec::new(), Vec::new(), Vec::new());
        find_sites(3, &seeds, 40.0, false, &mut apart, &mut scratch);
        find_sites(3, &seeds, 40.0, true, &mut merged, &mut scratch);
        let ks = |v: &[Site]| v.iter().map(|s| s.k).collect::<Vec<_>>();
        assert_eq!(ks(&apart), [39, 50, 51, 55]);
        // 51 folds into 50 (the end of the larger run); 55 is across the second run, 39 across
        // the first: they stay
        assert_eq!(ks(&merged), [39, 50, 55]);
        assert!((merged[1].fan - apart[1].fan - apart[2].fan).abs() < 1e-12);
        let total = |v: &[Site]| (v.iter().map(|s| s.fan).sum::<f64>(), v.iter().map(|s| s.d).sum::<f64>());
        let (a, m) = (total(&apart), total(&merged));
        assert!((a.0 - m.0).abs() < 1e-9 * a.0 && (a.1 - m.1).abs() < 1e-12, "{a:?} {m:?}");
        for s in &merged {
            assert!(!seeds[s.k as usize].squashed());
        }
        // runs 10..20 and 26..36 (the same loss: the first seed orders them): the arc 20..25 (6
        // seeds) keeps the first run's site 20; the arc from 36 round to 9 (34 seeds, 204
        // degrees) keeps its two
        let mut seeds: Vec<Seed> = (0..60).map(|_| seed(40.0, 40.0, false)).collect();
        for k in (10..20).chain(26..36) {
            seeds[k] = seed(30.0, 40.0, true);
        }
        merged.clear();
        find_sites(3, &seeds, 40.0, true, &mut merged, &mut scratch);
        let mut k = ks(&merged);
        k.sort_unstable();
        assert_eq!(k, [9, 20, 36]);
    }

    #[test]
    fn observing_learns_from_the_last_measurement() {
        let loss = 100.0;
        let mut c = Controller::default();
        let mut last = None;
        // the first measurement teaches nothing
        c.observe(&mut last, 980.0, loss);
        assert_eq!((c, last), (Controller::default(), Some((INITIAL_GAIN, 980.0))));
        // a step up that gained 10: dA/dg / L = 10 / 1 / 100
        c.gain = INITIAL_GAIN + 1.0;
        c.observe(&mut last, 990.0, loss);
        assert!((c.sensitivity - 0.1_f64.max(0.5 * INITIAL_SENSITIVITY)).abs() < 1e-12, "{}", c.sensitivity);
        assert_eq!(last, Some((INITIAL_GAIN + 1.0, 990.0)));
    }

    #[test]
    fn controller_steps_toward_the_target_and_learns() {
        let mut c = Controller::default();
        let g = c.next_gain(900.0, 1000.0, 100.0);
        assert!(g > c.gain);
        c.learn(4.0, 900.0, g, 1000.0, 100.0);
        let learnt = 100.0 / (g - 4.0) / 100.0;
        assert!((c.sensitivity - learnt.clamp(0.5 * INITIAL_SENSITIVITY, 2.0 * INITIAL_SENSITIVITY)).abs() < 1e-12);
        assert_eq!(c.next_gain(1000.0, 1000.0, 100.0), c.gain);
    }
}
