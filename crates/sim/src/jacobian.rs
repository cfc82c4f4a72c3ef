//! The correction passes' coupled Newton step on the objects' controller gains (`controlled`
//! mode; the paper sets each bulge's strength once, by eq. [8]).
//!
//! An object `A`'s bulges have strengths `g_A fan / a_parent` (see `volume`), so its area
//! `A(g)` answers its own gain and, where it is pressed, the gains of the objects that contract
//! its seeds: their bulges raise their fields `F_B`, which lowers `G_A` through
//! `c_B = min(0, Iso - F_B)` (eqs. [4], [5]) and moves the contact line toward `A`. Each seed's
//! root `G(t) = Iso` moves by `dt = -dG / (dG/dt)` when a gain moves `G` by `dG`, and the seed
//! polygon's area by `dA/dt_k = 1/2 sin(dtheta) (t_{k-1} + t_{k+1})`, so one migration pass
//! gives the Jacobian
//!
//! `dA/dg_A = sum_k dA/dt_k (own_k / g_A) / -(dG/dt)_k`,
//! `dA/dg_B = sum_k dA/dt_k (other_k / g_B) / (dG/dt)_k` over the seeds `B` contracts,
//!
//! from each seed's gain terms at its root (`field::GainTerms`). The step solves
//! `J dg = target - area` over the objects being corrected by Gauss-Seidel sweeps in row order
//! (the same bits on any thread count), with each object's step bounded (`STEP_DOWN`,
//! `STEP_UP`) and a dead zone: an object whose remaining residual, after
//! its neighbours' steps, is within its tolerance keeps its gain (its bulges then need no
//! migration).
//!
//! Until session 19 each object stepped alone, a secant on its own measured response: in a
//! pile, where two pressed objects each see the other's push as their own shortfall, it took
//! four passes and still left 791 object-steps of 3,703 more than `volume.tolerance` off over 20
//! landing steps of `rain-1000` (202 more than 1% off); the coupled step leaves 113 (45) after two.

use crate::field::GainTerms;
use crate::state::{flags, Seed, NONE};
use crate::volume::MAX_GAIN;

/// The most a correction pass moves a gain: down to `STEP_DOWN g`, up to `STEP_UP g + 1`. The
/// step is taken from the measured Jacobian, so the bounds only catch a linearisation that a
/// changed contact broke; session 16's controller, which stepped on a learnt sensitivity, kept
/// `0.7 g` and `1.4 g + 1` (as `Controller::next_gain` still does). Measured over 20 landing
/// steps of `rain-1000` from step 120 (object-steps more than 1% / more than the tolerance off
/// after the update, evaluations): those bounds 97 / 209, 2.12 M; `0.5 g` to `2 g + 1` 59 / 133,
/// 2.09 M; these 45 / 113, 2.07 M; none 51 / 132, 2.08 M. The resting `funnel-36-high` pile
/// (900 steps) settles to a median kinetic energy of 0.16 over steps 600-900 against 9.9, in
/// 1.24 M evaluations against 1.29 M.
pub const STEP_DOWN: f64 = 0.3;
pub const STEP_UP: f64 = 3.0;

/// Gauss-Seidel sweeps of one solve. The coupling is weak beside the diagonal (a contact moves
/// less of `A`'s area than `A`'s own bulges), and the steps stop changing after a few.
pub const SWEEPS: usize = 8;

/// One object's row: its Jacobian diagonal `dA/dg_A`, its residual `target - area`, the
/// tolerance of its dead zone, its gain, and the step the solve gives it.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Row {
    pub object: u32,
    pub diagonal: f64,
    pub residual: f64,
    pub tolerance: f64,
    pub gain: f64,
    /// Where `diagonal` is 0 (no bulge term of its own reaches a root: its bulges are at
    /// `MAX_STRENGTH`, or its gain is 0), the step the caller set, which the solve keeps.
    pub step: f64,
}

/// One body primitive's share of its object's row, per unit of gain, from its seeds' gain
/// terms (`field::GainTerms`) as its last pass with them left them: `sum_k dA/dt_k own_k /
/// -(dG/dt)_k`, and per contracting object `B` `sum_k dA/dt_k other_k / (dG/dt)_k` (negative).
/// Made where the seeds were migrated (in parallel, while they are in the cache); the rows
/// divide by the gains.
#[derive(Clone, Debug, Default)]
pub struct RowShare {
    pub own: f64,
    pub couplings: Vec<(u32, f64)>,
}

impl RowShare {
    pub fn clear(&mut self) {
        self.own = 0.0;
        self.couplings.clear();
    }

    /// Sums the share of a primitive with these seeds and their gain terms (none: no pass with
    /// gain terms migrated them since the bulge-free pass, which leaves no bulge term).
    pub fn sum(&mut self, seeds: &[Seed], gains: &[GainTerms]) {
        self.clear();
        let n = seeds.len();
        if gains.len() != n {
            return;
        }
        let half_sin = 0.5 * (std::f64::consts::TAU / n as f64).sin();
        for (k, (s, g)) in seeds.iter().zip(gains).enumerate() {
            // no gained bulge reaches it; a seed on an obstacle or at an end of its axis does
            // not move with `G`, nor does an invalid one count in the area
            if (g.own == 0.0 && g.other == 0.0) || !s.valid() || s.flags & (flags::CLAMPED | flags::COLLAPSED | flags::AT_MAX) != 0 || g.slope >= 0.0 || g.slope.is_nan() {
                continue;
            }
            let (prev, next) = (if k == 0 { n - 1 } else { k - 1 }, if k + 1 == n { 0 } else { k + 1 });
            let w = half_sin * (seeds[prev].t + seeds[next].t) / -g.slope;
            self.own += w * g.own;
            if g.other_object == NONE || g.other <= 0.0 {
                continue;
            }
            match self.couplings.iter_mut().find(|e| e.0 == g.other_object) {
                Some(e) => e.1 -= w * g.other,
                None => self.couplings.push((g.other_object, -w * g.other)),
            }
        }
    }
}

/// The linearised system of one correction pass (buffers reused between passes and steps).
#[derive(Debug, Default)]
pub struct GainSystem {
    rows: Vec<Row>,
    /// `(row, object B, dA/dg_B)`, row by row.
    entries: Vec<(u32, u32, f64)>,
    /// `(object, row)` sorted by object, and the entries whose `B` has a row: `(row, column,
    /// dA/dg_B)`.
    columns: Vec<(u32, u32)>,
    coupled: Vec<(u32, u32, f64)>,
}

impl GainSystem {
    pub fn clear(&mut self) {
        self.rows.clear();
        self.entries.clear();
    }

    pub fn rows(&self) -> &[Row] {
        &self.rows
    }

    /// Adds object `row.object`'s row, its diagonal and couplings summed from the shares of its
    /// body primitives (`RowShare`, as their last pass left them). `gain_of` gives another
    /// object's gain.
    pub fn add_row<'a>(&mut self, mut row: Row, shares: impl Iterator<Item = &'a RowShare>, gain_of: impl Fn(u32) -> f64) {
        let r = self.rows.len() as u32;
        let first = self.entries.len();
        let mut diagonal = 0.0;
        for share in shares {
            diagonal += share.own;
            for &(b, value) in &share.couplings {
                let gb = gain_of(b);
                if gb <= 0.0 {
                    continue;
                }
                match self.entries[first..].iter_mut().find(|e| e.1 == b) {
                    Some(e) => e.2 += value / gb,
                    None => self.entries.push((r, b, value / gb)),
                }
            }
        }
        row.diagonal = if row.gain > 0.0 { diagonal / row.gain } else { 0.0 };
        if row.diagonal > 0.0 {
            // the solve sets it; until its row's first sweep its neighbours read none
            row.step = 0.0;
        }
        self.rows.push(row);
    }

    /// The Gauss-Seidel solve: each row with a diagonal takes the step that zeroes its
    /// residual less its neighbours' steps' share (`sum_B dA/dg_B dg_B`), or none within its
    /// tolerance, bounded to `[STEP_DOWN g, STEP_UP g + 1]` and `[0, MAX_GAIN]`.
    pub fn solve(&mut self) {
        self.columns.clear();
        self.columns.extend(self.rows.iter().enumerate().map(|(r, row)| (row.object, r as u32)));
        self.columns.sort_unstable();
        self.coupled.clear();
        for &(r, object, value) in &self.entries {
            if let Ok(c) = self.columns.binary_search_by_key(&object, |e| e.0) {
                self.coupled.push((r, self.columns[c].1, value));
            }
        }
        for _ in 0..SWEEPS {
            let mut e = 0;
            for r in 0..self.rows.len() {
                let mut s = self.rows[r].residual;
                while e < self.coupled.len() && self.coupled[e].0 as usize == r {
                    let (_, c, value) = self.coupled[e];
                    s -= value * self.rows[c as usize].step;
                    e += 1;
                }
                let row = &mut self.rows[r];
                if row.diagonal <= 0.0 {
                    continue;
                }
                let g = row.gain;
                let g1 = if s.abs() <= row.tolerance { g } else { (g + s / row.diagonal).clamp(STEP_DOWN * g, STEP_UP * g + 1.0).clamp(0.0, MAX_GAIN) };
                row.step = g1 - g;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(object: u32, diagonal: f64, residual: f64, gain: f64) -> Row {
        Row { object, diagonal, residual, tolerance: 0.1, gain, step: 0.0 }
    }

    /// Two pressed objects, each losing to the other's gain half of what its own gain gives it.
    fn pair(system: &mut GainSystem, ra: f64, rb: f64) {
        system.clear();
        system.rows.extend([row(3, 10.0, ra, 4.0), row(7, 10.0, rb, 4.0)]);
        system.entries.extend([(0, 7, -5.0), (1, 3, -5.0)]);
    }

    #[test]
    fn a_coupled_pair_takes_the_steps_that_solve_both_rows() {
        let mut s = GainSystem::default();
        // both 6 short: alone each would step 0.6 and each would end 3 short; together they
        // solve 10 a - 5 b = 6, 10 b - 5 a = 6: a = b = 1.2
        pair(&mut s, 6.0, 6.0);
        s.solve();
        for r in s.rows() {
            assert!((r.step - 1.2).abs() < 2e-3, "{r:?}");
        }
        // one short, one right: the right one steps up too, against the other's push
        pair(&mut s, 6.0, 0.0);
        s.solve();
        let (a, b) = (s.rows()[0].step, s.rows()[1].step);
        assert!((a - 0.8).abs() < 2e-3 && (b - 0.4).abs() < 2e-3, "{a} {b}");
    }

    #[test]
    fn the_dead_zone_and_the_bounds_hold() {
        let mut s = GainSystem::default();
        // within tolerance, and its neighbour within tolerance: no step
        pair(&mut s, 0.05, -0.05);
        s.solve();
        assert!(s.rows().iter().all(|r| r.step == 0.0));
        // far short: at most 3 g + 1 (4 -> 13); far over: at least 0.3 g (4 -> 1.2)
        s.clear();
        s.rows.extend([row(1, 10.0, 1000.0, 4.0), row(2, 10.0, -1000.0, 4.0)]);
        s.solve();
        assert!((s.rows()[0].step - 9.0).abs() < 1e-12 && (s.rows()[1].step + 2.8).abs() < 1e-12, "{:?}", s.rows());
        // a row without a diagonal keeps the step it was given, and its neighbour answers it
        s.clear();
        s.rows.extend([row(1, 10.0, 0.0, 4.0), Row { step: 1.0, ..row(2, 0.0, 3.0, 4.0) }]);
        s.entries.push((0, 2, -5.0));
        s.solve();
        assert_eq!(s.rows()[1].step, 1.0);
        assert!((s.rows()[0].step - 0.5).abs() < 1e-12);
    }

    #[test]
    fn a_row_sums_its_seeds_and_merges_its_couplings() {
        let n = 60;
        let valid = Seed { t: 20.0, flags: flags::VALID, ..Default::default() };
        let mut seeds = vec![valid; n];
        let mut gains = vec![GainTerms { slope: -0.05, own: 0.1, ..Default::default() }; n];
        // two seeds contracted by object 9 (gain 2), one clamped (skipped)
        for k in [3, 4] {
            gains[k].other = 0.2;
            gains[k].other_object = 9;
        }
        seeds[10].flags |= flags::CLAMPED;
        let mut share = RowShare::default();
        share.sum(&seeds, &gains);
        let w = 0.5 * (std::f64::consts::TAU / n as f64).sin() * 40.0 / 0.05;
        assert!((share.own - 59.0 * w * 0.1).abs() < 1e-9);
        assert_eq!(share.couplings.len(), 1);
        // two primitives' shares: the diagonal over the gain, the coupling over B's
        let mut s = GainSystem::default();
        s.add_row(row(1, 0.0, 1.0, 4.0), [&share, &share].into_iter(), |o| if o == 9 { 2.0 } else { 0.0 });
        assert!((s.rows()[0].diagonal - 2.0 * 59.0 * w * 0.1 / 4.0).abs() < 1e-9);
        assert_eq!(s.entries.len(), 1);
        assert!((s.entries[0].2 + 2.0 * 2.0 * w * 0.2 / 2.0).abs() < 1e-9);
        // a primitive no pass with gain terms migrated shares nothing
        share.sum(&seeds, &[]);
        assert_eq!((share.own, share.couplings.len()), (0.0, 0));
    }
}
