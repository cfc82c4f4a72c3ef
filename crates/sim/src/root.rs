//! Safeguarded root finder for seed migration (paper, section 2.2 and fig. 2).
//!
//! A seed moves along its fixed axis from last step's position (frame coherence) to a root
//! of `h(t) = G(x + t u) - Iso`, positive inside and negative outside. Newton steps are taken
//! while they stay inside the bracket known so far; otherwise the search expands (doubling
//! steps) until a sign change brackets the root, then bisects. The result never leaves
//! `[0, t_hi]`, is never NaN, and is always a point where `h` was evaluated.

/// Where the migration ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Ending {
    /// `|h| <= tol`, or the bracket shrank below the length tolerance.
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
pub fn migrate_with<S: Copy>(method: Method, t_prev: f64, t_hi: f64, tol: f64, track: f64, mut eval: impl FnMut(f64) -> (f64, f64, S)) -> Migration<S> {
    match method {
        Method::Safeguarded => migrate_inner(t_prev, t_hi, tol, track, None, &mut eval, true),
        Method::Bisection => migrate_inner(t_prev, t_hi, tol, 0.0, None, &mut eval, false),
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
pub fn migrate<S: Copy>(t_prev: f64, t_hi: f64, tol: f64, mut eval: impl FnMut(f64) -> (f64, f64, S)) -> Migration<S> {
    migrate_inner(t_prev, t_hi, tol, 0.0, None, &mut eval, true)
}

/// Where a migration from `t_prev` makes its first evaluation (`t_prev` within `[0, t_hi]`).
pub fn first_point(t_prev: f64, t_hi: f64) -> f64 {
    if t_prev.is_finite() {
        t_prev.clamp(0.0, t_hi)
    } else {
        0.5 * t_hi
    }
}

/// `migrate_with(Method::Safeguarded, ..)` given its first evaluation, `eval(first_point(t_prev,
/// t_hi))`, made already (seeds of one sector evaluated together, `field_pair`): the same
/// migration, one evaluation fewer to make.
pub fn migrate_safeguarded_from<S: Copy>(t_prev: f64, t_hi: f64, tol: f64, track: f64, first: (f64, f64, S), mut eval: impl FnMut(f64) -> (f64, f64, S)) -> Migration<S> {
    migrate_inner(t_prev, t_hi, tol, track, Some(first), &mut eval, true)
}

/// Inlined into each caller (session 24): a seed's sample (up to 72 bytes with the gain terms)
/// then moves from its first evaluation to the seed without the copies of a call, and the
/// migration costs about 80 instructions less (`funnel-36-high`: 5.0 M over 64,600 migrations;
/// callgrind, 3.1% of 30 steps, and 4.0% of 5 landing `rain-1000` steps).
#[inline(always)]
fn migrate_inner<S: Copy>(t_prev: f64, t_hi: f64, tol: f64, track: f64, first: Option<(f64, f64, S)>, eval: &mut impl FnMut(f64) -> (f64, f64, S), use_newton: bool) -> Migration<S> {
    let tol_t = 1e-12 * t_hi.max(1.0);
    let mut t = first_point(t_prev, t_hi);
    let (mut h, mut dh, mut s) = match first {
        Some(sample) => sample,
        None => eval(t),
    };
    let mut evals = 1;
    // Bracket ends: `inside` has h > 0, `outside` h < 0.
    let mut inside: Option<f64> = None;
    let mut outside: Option<f64> = None;
    let mut step = 0.02 * t_hi;
    loop {
        if h.abs() <= tol {
            return Migration { t, h, sample: s, evals, ending: Ending::Root };
        }
        if h > 0.0 {
            if t >= t_hi {
                return Migration { t, h, sample: s, evals, ending: Ending::AtHigh };
            }
            inside = Some(t);
        } else {
            if t <= 0.0 {
                return Migration { t, h, sample: s, evals, ending: Ending::AtZero };
            }
            outside = Some(t);
        }
        if let (Some(a), Some(b)) = (inside, outside) {
            if (b - a).abs() <= tol_t || evals >= MAX_EVALS {
                return Migration { t, h, sample: s, evals, ending: Ending::Root };
            }
        } else if evals >= MAX_EVALS {
            // Unreachable in practice: doubling steps reach an end of [0, t_hi] long before.
            let ending = if h > 0.0 { Ending::AtHigh } else { Ending::AtZero };
            return Migration { t, h, sample: s, evals, ending };
        }
        let newton = if use_newton && dh < 0.0 && dh.is_finite() { t - h / dh } else { f64::NAN };
        let next = match (inside, outside) {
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
                let n = if n.is_finite() { n } else { a + step };
                step *= 2.0;
                n.min(t_hi)
            }
            (None, Some(b)) => {
                let n = if newton < b { newton.max(b - 0.25 * t_hi) } else { f64::NAN };
                let n = if n.is_finite() { n } else { b - step };
                step *= 2.0;
                n.max(0.0)
            }
            (None, None) => unreachable!("every evaluated point sets one end"),
        };
        if next == newton && (next - t).abs() <= track {
            return Migration { t: next, h, sample: s, evals, ending: Ending::Root };
        }
        t = next;
        (h, dh, s) = eval(t);
        evals += 1;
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
