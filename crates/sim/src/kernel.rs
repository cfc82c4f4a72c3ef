//! The Wyvill "soft object" field kernel (the paper's eq. [2]).
//!
//! For a primitive of radius of influence `R`, with `q = (r/R)^2`:
//!
//! `f(q) = 1 - 22/9 q + 17/9 q^2 - 4/9 q^3` for `q < 1`, `0` otherwise.
//!
//! `f(0) = 1`, `f(1/4) = 1/2` (so with [`ISO`] = 0.5 a lone primitive's surface lies at
//! `r = R/2`), `f(1) = 0`, and the slope is zero at both ends. It is a polynomial in `r^2`,
//! so neither the value nor the gradient needs a square root.

use glam::DVec2;

/// The iso value at which the surface `F(P) = ISO` is extracted (paper, section 2.1).
pub const ISO: f64 = 0.5;

/// Largest magnitude of `df/dr` times `R`: `max |f'(r)| = MAX_SLOPE / R`, reached near `r = 0.503 R`.
pub const MAX_SLOPE: f64 = 1.5833;

/// Kernel value `f(q)` for `q = (r/R)^2`.
#[inline]
pub fn wyvill(q: f64) -> f64 {
    if q >= 1.0 {
        return 0.0;
    }
    // near q = 1 rounding can take the polynomial a hair below zero; the field never is
    (1.0 + q * (-22.0 / 9.0 + q * (17.0 / 9.0 - q * (4.0 / 9.0)))).max(0.0)
}

/// Kernel value and its derivative with respect to `q`: `(f(q), df/dq)`.
#[inline]
pub fn wyvill_dq(q: f64) -> (f64, f64) {
    if q >= 1.0 {
        return (0.0, 0.0);
    }
    let f = (1.0 + q * (-22.0 / 9.0 + q * (17.0 / 9.0 - q * (4.0 / 9.0)))).max(0.0);
    let df = -22.0 / 9.0 + q * (34.0 / 9.0 - q * (12.0 / 9.0));
    (f, df)
}

/// Field of one primitive at offset `d = P - x` (radius of influence `radius`, strength `s`):
/// returns `(F, grad F)`, with `grad F = s f'(q) 2 d / R^2`.
#[inline]
pub fn field_and_gradient(d: DVec2, radius: f64, strength: f64) -> (f64, DVec2) {
    let inv_r2 = 1.0 / (radius * radius);
    field_and_gradient_q(d, d.length_squared() * inv_r2, inv_r2, strength)
}

/// [`field_and_gradient`] with `q = |d|^2 / R^2` and `1 / R^2` already known (the same bits).
#[inline]
pub fn field_and_gradient_q(d: DVec2, q: f64, inv_r2: f64, strength: f64) -> (f64, DVec2) {
    let (f, df) = wyvill_dq(q);
    (strength * f, d * (strength * df * 2.0 * inv_r2))
}

/// Distance from a lone primitive's centre at which its own field equals `level`
/// (`0 < level < strength`), by bisection on the monotone kernel. Used to size things
/// (visible radius, rest areas), not in the step's hot path.
pub fn radius_at_level(radius: f64, strength: f64, level: f64) -> f64 {
    if strength <= level {
        return 0.0;
    }
    let (mut lo, mut hi) = (0.0f64, 1.0f64);
    for _ in 0..80 {
        let mid = 0.5 * (lo + hi);
        if strength * wyvill(mid) > level {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    radius * (0.5 * (lo + hi)).sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn kernel_pins_its_landmarks() {
        assert_eq!(wyvill(0.0), 1.0);
        assert!((wyvill(0.25) - 0.5).abs() < 1e-15);
        assert!(wyvill(1.0).abs() < 1e-15);
        assert!(wyvill_dq(1.0 - 1e-12).1.abs() < 1e-9);
        assert!((radius_at_level(80.0, 1.0, ISO) - 40.0).abs() < 1e-12);
        // regression: rounding near q = 1 once made the field negative, and a seed there
        // "invalid" with no dominating primitive
        for k in 0..10_000 {
            let q = 1.0 - k as f64 * 1e-17;
            assert!(wyvill(q) >= 0.0 && wyvill_dq(q).0 >= 0.0, "q {q}");
        }
    }

    #[test]
    fn gradient_matches_finite_difference() {
        let d = DVec2::new(23.0, -17.0);
        let (_, g) = field_and_gradient(d, 80.0, 0.7);
        let h = 1e-6;
        let fx = (field_and_gradient(d + DVec2::X * h, 80.0, 0.7).0
            - field_and_gradient(d - DVec2::X * h, 80.0, 0.7).0)
            / (2.0 * h);
        let fy = (field_and_gradient(d + DVec2::Y * h, 80.0, 0.7).0
            - field_and_gradient(d - DVec2::Y * h, 80.0, 0.7).0)
            / (2.0 * h);
        assert!((g.x - fx).abs() < 1e-9 && (g.y - fy).abs() < 1e-9);
    }

    #[test]
    fn max_slope_is_the_kernels() {
        let mut best: f64 = 0.0;
        for k in 1..10000 {
            let x = k as f64 / 10000.0;
            let (_, df) = wyvill_dq(x * x);
            best = best.max((df * 2.0 * x).abs());
        }
        assert!((best - MAX_SLOPE).abs() < 1e-3, "{best}");
    }
}
