//! Safeguarded root finder for seed migration (paper, section 2.2 and fig. 2).
//!
//! A seed moves along its fixed axis from last step's position (frame coherence) to a root
//! of `h(t) = G(x + t u) - Iso`, positive inside and negative outside. Newton steps are taken
//! while they stay inside the bracket known so far; otherwise the search expands (doubling
//! steps) until a sign change brackets the root, then bisects. The result never leaves
//! `[0, t_hi]`, is never NaN, and is always a point where `h` was evaluated.

/// Where the migration ended.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Ending {
    /// `|h| <= tol`, or the bracket shrank below the length tolerance.
    #[default]
    Root,
    /// Still inside at `t_hi` (an obstacle or the radius of influence stops the seed).
    AtHigh,
    /// Outside even at `t = 0` (the seed is squeezed onto its primitive's centre).
    AtZero,
}

/// Result of one migration: the final `t`, the sample taken there, the evaluation count.
#[derive(Clone, Copy, Debug)]
pub struct Migration<S> {
    pub t: f64,
    pub h: f64,
    pub sample: S,
    pub evals: u32,
    pub ending: Ending,
}

/// Most evaluations of one migration; with bisection as the fallback this is never reached
/// before the bracket is below the length tolerance (64 halvings of `t_hi`).
pub const MAX_EVALS: u32 = 96;

/// Root-finding method of seed migration. The step uses `Safeguarded`; the others exist to be
/// compared with it in the report's work-precision study.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum Method {
    /// Find a bracket by doubling steps, then halve it.
    Bisection,
    /// Secant iterations from the previous position, clamped to `[0, t_hi]`.
    Secant,
    /// Newton iterations from the previous position, clamped to `[0, t_hi]`.
    Newton,
    /// Newton inside the known bracket, doubling steps to find one, bisection as the fallback.
    #[default]
    Safeguarded,
}

impl Method {
    pub const ALL: [Method; 4] = [Method::Bisection, Method::Secant, Method::Newton, Method::Safeguarded];

    pub fn name(self) -> &'static str {
        match self {
            Method::Bisection => "bisection",
            Method::Secant => "secant",
            Method::Newton => "newton",
            Method::Safeguarded => "safeguarded",
        }
    }
}

/// Migrates a seed with the given method (see [`migrate`] for the contract).
///
/// `track` (a distance; `Safeguarded` only, 0 turns it off) is how the step tracks a moving
/// surface: a Newton step of at most `track` from an evaluated point, inside the bracket, is
/// taken without evaluating its end. The seed then lies within about `|h''/h'| track^2 / 2` of
/// the root (quadratic convergence), and the returned `h` and sample are those of the point the
/// step left from; the next substep's migration starts there. With the surface moving a
/// fraction of a unit per substep, most seeds cost one evaluation instead of two or three.
pub fn migrate_with<S: Copy + Default>(method: Method, t_prev: f64, t_hi: f64, tol: f64, track: f64, mut eval: impl FnMut(f64) -> (f64, f64, S)) -> Migration<S> {
    match method {
        Method::Safeguarded => migrate_inner(t_prev, t_hi, tol, track, &mut eval, true),
        Method::Bisection => migrate_inner(t_prev, t_hi, tol, 0.0, &mut eval, false),
        Method::Newton | Method::Secant => {
            let clamp = |t: f64| if t.is_finite() { t.clamp(0.0, t_hi) } else { 0.5 * t_hi };
            let mut t = clamp(t_prev);
            let (mut h, mut dh, mut s) = eval(t);
            let mut evals = 1;
            let (mut t_old, mut h_old) = (f64::NAN, f64::NAN);
            while h.abs() > tol && evals < MAX_EVALS {
                let slope = if method == Method::Newton || !t_old.is_finite() || t == t_old { dh } else { (h - h_old) / (t - t_old) };
                if !(slope.is_finite() && slope != 0.0) {
                    break;
                }
                let next = clamp(t - h / slope);
                if next == t {
                    break;
                }
                t_old = t;
                h_old = h;
                t = next;
                (h, dh, s) = eval(t);
                evals += 1;
            }
            let ending = if h.abs() <= tol {
                Ending::Root
            } else if h > 0.0 && t >= t_hi {
                Ending::AtHigh
            } else if h < 0.0 && t <= 0.0 {
                Ending::AtZero
            } else {
                Ending::Root
            };
            Migration { t, h, sample: s, evals, ending }
        }
    }
}

/// Migrates a seed from `t_prev` to a root in `[0, t_hi]`. `eval(t)` returns
/// `(h, dh/dt, sample)`; `tol` bounds `|h|` at a root.
pub fn migrate<S: Copy + Default>(t_prev: f64, t_hi: f64, tol: f64, mut eval: impl FnMut(f64) -> (f64, f64, S)) -> Migration<S> {
    migrate_inner(t_prev, t_hi, tol, 0.0, &mut eval, true)
}

/// Where a migration from `t_prev` makes its first evaluation (`t_prev` within `[0, t_hi]`).
pub fn first_point(t_prev: f64, t_hi: f64) -> f64 {
    if t_prev.is_finite() {
        t_prev.clamp(0.0, t_hi)
    } else {
        0.5 * t_hi
    }
}

/// A migration with its evaluations made one by one (`Search`'s loop).
#[inline(always)]
fn migrate_inner<S: Copy + Default>(t_prev: f64, t_hi: f64, tol: f64, track: f64, eval: &mut impl FnMut(f64) -> (f64, f64, S), use_newton: bool) -> Migration<S> {
    let mut search = Search::default();
    search.restart(t_prev, t_hi, &eval(first_point(t_prev, t_hi)));
    let rule = Rule { tol, track, newton: use_newton };
    loop {
        match search.next(&rule) {
            None => return search.result(),
            Some(t) => search.feed(&eval(t)),
        }
    }
}

/// A safeguarded migration one evaluation at a time: `next` says where to evaluate, or that the
/// search is done (its `result`), and the caller evaluates there and `feed`s the sample.
/// `migrate_inner` is this loop with its evaluations made one by one; the step's seeds of one
/// primitive run theirs in lockstep (`migrate::migrate_in_lockstep`), so that each round's
/// evaluations of one sector share a pass over its list (`field_pair`). The same steps either
/// way, so the same bits.
/// (Its methods are inlined, as `migrate_inner` was into each caller since session 24: a seed's
/// sample, up to 72 bytes with the gain terms, then moves without the copies of a call.)
#[derive(Clone, Copy, Debug, Default)]
pub struct Search<S> {
    t: f64,
    h: f64,
    dh: f64,
    sample: S,
    evals: u32,
    /// Bracket ends: `inside` has h > 0, `outside` h < 0.
    inside: Option<f64>,
    outside: Option<f64>,
    step: f64,
    t_hi: f64,
    ending: Ending,
}

/// What a search stops at and how it steps: `|h| <= tol` is a root, a Newton step of at most
/// `track` is taken unevaluated (`migrate_with`), and without `newton` it only brackets and
/// halves.
#[derive(Clone, Copy, Debug)]
pub struct Rule {
    pub tol: f64,
    pub track: f64,
    pub newton: bool,
}

impl<S: Copy> Search<S> {
    /// Makes this the search from `t_prev` within `[0, t_hi]` given its first evaluation, at
    /// `first_point(t_prev, t_hi)`: field by field, from where the caller keeps the sample.
    /// (Built as a new value and moved into its slot, the sample went through the stack in
    /// stores that the slot's loads straddled, one stall of the store buffer a seed: 4.5% of
    /// `migrate_primitive`'s samples in `perf` over landing steps of `rain-1000`.)
    #[inline(always)]
    pub fn restart(&mut self, t_prev: f64, t_hi: f64, first: &(f64, f64, S)) {
        self.t = first_point(t_prev, t_hi);
        self.feed(first);
        self.evals = 1;
        (self.inside, self.outside) = (None, None);
        self.step = 0.02 * t_hi;
        self.t_hi = t_hi;
        self.ending = Ending::Root;
    }

    /// The evaluation at the point the last `next` asked for.
    #[inline(always)]
    pub fn feed(&mut self, e: &(f64, f64, S)) {
        self.h = e.0;
        self.dh = e.1;
        self.sample = e.2;
        self.evals += 1;
    }

    /// The migration found, once `next` has returned `None`.
    #[inline(always)]
    pub fn result(&self) -> Migration<S> {
        Migration { t: self.t, h: self.h, sample: self.sample, evals: self.evals, ending: self.ending }
    }

    /// The search's step from its last evaluation: the point to evaluate next, or `None` where
    /// the search ends (at `t`, or a tracked Newton step past it).
    #[inline(always)]
    pub fn next(&mut self, rule: &Rule) -> Option<f64> {
        let (t, h, evals, t_hi) = (self.t, self.h, self.evals, self.t_hi);
        if h.abs() <= rule.tol {
            return self.end(Ending::Root);
        }
        if h > 0.0 {
            if t >= t_hi {
                return self.end(Ending::AtHigh);
            }
            self.inside = Some(t);
        } else {
            if t <= 0.0 {
                return self.end(Ending::AtZero);
            }
            self.outside = Some(t);
        }
        if let (Some(a), Some(b)) = (self.inside, self.outside) {
            if (b - a).abs() <= 1e-12 * t_hi.max(1.0) || evals >= MAX_EVALS {
                return self.end(Ending::Root);
            }
        } else if evals >= MAX_EVALS {
            // Unreachable in practice: doubling steps reach an end of [0, t_hi] long before.
            return self.end(if h > 0.0 { Ending::AtHigh } else { Ending::AtZero });
        }
        let dh = self.dh;
        let newton = if rule.newton && dh < 0.0 && dh.is_finite() { t - h / dh } else { f64::NAN };
        let next = match (self.inside, self.outside) {
            (Some(a), Some(b)) => {
                let (lo, hi) = if a < b { (a, b) } else { (b, a) };
                if newton > lo && newton < hi {
                    newton
                } else {
                    0.5 * (a + b)
                }
            }
            (Some(a), None) => {
                let n = if newton > a { newton.min(a + 0.25 * t_hi) } else { f64::NAN };
                let n = if n.is_finite() { n } else { a + self.step };
                self.step *= 2.0;
                n.min(t_hi)
            }
            (None, Some(b)) => {
                let n = if newton < b { newton.max(b - 0.25 * t_hi) } else { f64::NAN };
                let n = if n.is_finite() { n } else { b - self.step };
                self.step *= 2.0;
                n.max(0.0)
            }
            (None, None) => unreachable!("every evaluated point sets one end"),
        };
        if next == newton && (next - t).abs() <= rule.track {
            // the tracked step's end, with the sample of the point it left from
            self.t = next;
            return self.end(Ending::Root);
        }
        self.t = next;
        Some(next)
    }

    /// Ends the search with `ending` at its `t`.
    #[inline(always)]
    fn end(&mut self, ending: Ending) -> Option<f64> {
        self.ending = ending;
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn circle(t: f64) -> (f64, f64, ()) {
        // h(t) = 40 - t, a linear root at 40
        (0.01 * (40.0 - t), -0.01, ())
    }

    #[test]
    fn newton_hits_a_linear_root_in_two_evaluations() {
        let m = migrate(30.0, 80.0, 1e-12, circle);
        assert_eq!(m.ending, Ending::Root);
        assert!((m.t - 40.0).abs() < 1e-9);
        assert_eq!(m.evals, 2);
    }

    #[test]
    fn clamps_at_either_end() {
        let m = migrate(10.0, 30.0, 1e-12, circle);
        assert_eq!(m.ending, Ending::AtHigh);
        assert_eq!(m.t, 30.0);
        let m = migrate(10.0, 80.0, 1e-12, |t| (-1.0 - t, -1.0, ()));
        assert_eq!(m.ending, Ending::AtZero);
        assert_eq!(m.t, 0.0);
    }

    #[test]
    fn every_method_finds_a_curved_root() {
        // h(t) = f(t^2/80^2) - 0.5: the lone blob, root at 40
        let h = |t: f64| {
            let (f, df) = crate::kernel::wyvill_dq(t * t / 6400.0);
            (f - 0.5, df * 2.0 * t / 6400.0, ())
        };
        for m in Method::ALL {
            let r = migrate_with(m, 35.0, 80.0, 1e-12, 0.0, h);
            assert!((r.t - 40.0).abs() < 1e-8, "{m:?}: {}", r.t);
            assert_eq!(r.ending, Ending::Root);
        }
        let bis = migrate_with(Method::Bisection, 35.0, 80.0, 1e-12, 0.0, h).evals;
        let safe = migrate_with(Method::Safeguarded, 35.0, 80.0, 1e-12, 0.0, h).evals;
        assert!(safe < bis, "safeguarded {safe} vs bisection {bis}");
    }

    #[test]
    fn tracking_takes_a_short_newton_step_unchecked_and_a_long_one_checked() {
        let h = |t: f64| {
            let (f, df) = crate::kernel::wyvill_dq(t * t / 6400.0);
            (f - 0.5, df * 2.0 * t / 6400.0, ())
        };
        // 0.3 off: one evaluation, and quadratic convergence leaves it within 1e-3 of the root
        let m = migrate_with(Method::Safeguarded, 39.7, 80.0, 1e-12, 0.4, h);
        assert_eq!((m.evals, m.ending), (1, Ending::Root));
        assert!((m.t - 40.0).abs() < 1e-3 && (m.t - 40.0).abs() > 0.0, "{}", m.t);
        // its sample is the point it left from
        assert_eq!(m.h, h(39.7).0);
        // 5 off: the first step is longer than `track`, so its end is evaluated; the search
        // stops one evaluation short of the full one
        let far = migrate_with(Method::Safeguarded, 35.0, 80.0, 1e-12, 0.4, h);
        let full = migrate(35.0, 80.0, 1e-12, h);
        assert!(far.evals >= 2 && far.evals < full.evals, "{} vs {}", far.evals, full.evals);
        assert!((far.t - 40.0).abs() < 1e-3, "{}", far.t);
        // no tracking: the full search
        assert_eq!(migrate_with(Method::Safeguarded, 35.0, 80.0, 1e-12, 0.0, h).t, full.t);
    }

    #[test]
    fn survives_a_flat_or_wrong_signed_derivative() {
        // derivative lies (always zero): bracketing and bisection still converge
        let m = migrate(1.0, 80.0, 1e-12, |t| (0.01 * (40.0 - t), 0.0, ()));
        assert_eq!(m.ending, Ending::Root);
        assert!((m.t - 40.0).abs() < 1e-8, "{}", m.t);
        assert!(m.evals <= MAX_EVALS);
        let m = migrate(f64::NAN, 80.0, 1e-12, |t| (0.01 * (40.0 - t), 5.0, ()));
        assert!((m.t - 40.0).abs() < 1e-8);
    }
}
