//! `field::seed_sample` at two points over one list at once: two seeds of one sector (the same
//! list) starting a migration, their points in the two lanes of packed doubles (SSE2, which
//! every x86-64 processor has). Each lane runs the very operations of one evaluation in the
//! list's order, and a term that does not reach a lane's point adds an exact `+0` to its sums
//! (which never hold `-0`: they start at `+0`, and in round-to-nearest a sum is `-0` only when
//! both terms are), so each lane's result has the bits of its own evaluation. A term's data is
//! read once for both points, and its kernel costs one packed polynomial instead of two.

use glam::DVec2;

use crate::field::SeedSample;
use crate::sector::Near;

/// `[seed_sample(near, p[0], u[0]), seed_sample(near, p[1], u[1])]` (with the gain terms when
/// `GAINS`, as `seed_sample_gains`), to the bit.
#[inline]
pub fn seed_sample_pair<const GAINS: bool>(near: &[Near], p: [DVec2; 2], u: [DVec2; 2]) -> [(f64, f64, SeedSample); 2] {
    #[cfg(target_arch = "x86_64")]
    {
        // SAFETY: SSE2 is part of x86-64 itself
        unsafe { sse2::pair::<GAINS>(near, p, u) }
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        let one = |k: usize| if GAINS { crate::field::seed_sample_gains(near, p[k], u[k]) } else { crate::field::seed_sample(near, p[k], u[k]) };
        [one(0), one(1)]
    }
}

#[cfg(target_arch = "x86_64")]
mod sse2 {
    use std::arch::x86_64::*;

    use glam::DVec2;

    use crate::field::{GainTerms, SeedSample};
    use crate::kernel::ISO;
    use crate::sector::{Kind, Near};
    use crate::state::NONE;

    #[target_feature(enable = "sse2")]
    fn lanes(v: __m128d) -> [f64; 2] {
        let mut out = [0.0; 2];
        // SAFETY: `out` holds two doubles
        unsafe { _mm_storeu_pd(out.as_mut_ptr(), v) };
        out
    }

    #[target_feature(enable = "sse2")]
    fn pair2(a: f64, b: f64) -> __m128d {
        _mm_set_pd(b, a)
    }

    /// An object's group closes: where its blended field passed Iso in a lane, that lane's
    /// contraction (and, with `GAINS`, its largest contracting group).
    #[target_feature(enable = "sse2")]
    #[allow(clippy::too_many_arguments)]
    fn close<const GAINS: bool>(
        acc: __m128d,
        acc_d: __m128d,
        group_b: __m128d,
        group_obj: u32,
        c_sum: &mut __m128d,
        c_d: &mut __m128d,
        best_b: &mut __m128d,
        best_obj: &mut [u32; 2],
    ) {
        let over = _mm_cmpgt_pd(acc, _mm_set1_pd(ISO));
        *c_sum = _mm_add_pd(*c_sum, _mm_and_pd(over, _mm_sub_pd(_mm_set1_pd(ISO), acc)));
        *c_d = _mm_sub_pd(*c_d, _mm_and_pd(over, acc_d));
        if GAINS {
            let better = _mm_and_pd(over, _mm_cmpgt_pd(group_b, *best_b));
            let mask = _mm_movemask_pd(better);
            *best_b = _mm_or_pd(_mm_and_pd(better, group_b), _mm_andnot_pd(better, *best_b));
            for (k, obj) in best_obj.iter_mut().enumerate() {
                if mask & (1 << k) != 0 {
                    *obj = group_obj;
                }
            }
        }
    }

    #[inline]
    #[target_feature(enable = "sse2")]
    pub(super) fn pair<const GAINS: bool>(near: &[Near], p: [DVec2; 2], u: [DVec2; 2]) -> [(f64, f64, SeedSample); 2] {
        let zero = _mm_setzero_pd();
        let iso = _mm_set1_pd(ISO);
        let (px, py, ux, uy) = (pair2(p[0].x, p[1].x), pair2(p[0].y, p[1].y), pair2(u[0].x, u[1].x), pair2(u[0].y, u[1].y));
        let mut s = [SeedSample { dominant_j: NONE, ..Default::default() }; 2];
        let (mut own_b, mut group_b, mut best_b) = (zero, zero, zero);
        let (mut group_obj, mut best_obj) = (NONE, [NONE; 2]);
        let (mut own_sum, mut own_d, mut c_sum, mut c_d, mut acc, mut acc_d) = (zero, zero, zero, zero, zero, zero);
        let (c1, c2, c3) = (_mm_set1_pd(-22.0 / 9.0), _mm_set1_pd(17.0 / 9.0), _mm_set1_pd(4.0 / 9.0));
        let (d1, d2c) = (_mm_set1_pd(34.0 / 9.0), _mm_set1_pd(12.0 / 9.0));
        let (one, two) = (_mm_set1_pd(1.0), _mm_set1_pd(2.0));
        for n in near {
            if n.new_group {
                close::<GAINS>(acc, acc_d, group_b, group_obj, &mut c_sum, &mut c_d, &mut best_b, &mut best_obj);
                acc = zero;
                acc_d = zero;
                if GAINS {
                    (group_b, group_obj) = (zero, n.object);
                }
            }
            let dx = _mm_sub_pd(px, _mm_set1_pd(n.pos.x));
            let dy = _mm_sub_pd(py, _mm_set1_pd(n.pos.y));
            let d2 = _mm_add_pd(_mm_mul_pd(dx, dx), _mm_mul_pd(dy, dy));
            // where `d2 >= R^2` the evaluation skips the term (a NaN distance does not)
            let reached = _mm_cmpnge_pd(d2, _mm_set1_pd(n.r2));
            let reached_bits = _mm_movemask_pd(reached);
            if reached_bits == 0 {
                continue;
            }
            let inv_r2 = _mm_set1_pd(n.inv_r2);
            let q = _mm_mul_pd(d2, inv_r2);
            // `kernel::wyvill_dq`: (0, 0) where `q >= 1`
            let inside = _mm_and_pd(reached, _mm_cmpnge_pd(q, one));
            let f = _mm_max_pd(_mm_add_pd(one, _mm_mul_pd(q, _mm_add_pd(c1, _mm_mul_pd(q, _mm_sub_pd(c2, _mm_mul_pd(q, c3)))))), zero);
            let df = _mm_add_pd(c1, _mm_mul_pd(q, _mm_sub_pd(d1, _mm_mul_pd(q, d2c))));
            let (f, df) = (_mm_and_pd(inside, f), _mm_and_pd(inside, df));
            // `kernel::field_and_gradient_q`, then the gradient along the axis
            let strength = _mm_set1_pd(n.strength);
            let f = _mm_mul_pd(strength, f);
            let g = _mm_mul_pd(_mm_mul_pd(_mm_mul_pd(strength, df), two), inv_r2);
            let fd = _mm_add_pd(_mm_mul_pd(_mm_mul_pd(dx, g), ux), _mm_mul_pd(_mm_mul_pd(dy, g), uy));
            // a lane the term does not reach adds +0
            let fd = _mm_and_pd(reached, fd);
            let gained = if GAINS && n.gained { f } else { zero };
            match n.kind {
                Kind::Other => {
                    acc = _mm_add_pd(acc, f);
                    acc_d = _mm_add_pd(acc_d, fd);
                    group_b = _mm_add_pd(group_b, gained);
                }
                kind => {
                    own_sum = _mm_add_pd(own_sum, f);
                    own_d = _mm_add_pd(own_d, fd);
                    own_b = _mm_add_pd(own_b, gained);
                    // (an own bulge neither makes the point foreign nor can invalidate it)
                    if kind == Kind::OwnBulge {
                        continue;
                    }
                    let f = lanes(f);
                    for (k, s) in s.iter_mut().enumerate().filter(|&(k, _)| reached_bits & (1 << k) != 0) {
                        s.foreign |= matches!(kind, Kind::SameBody | Kind::SameBulge);
                        if kind == Kind::Own {
                            s.own = f[k];
                        } else if kind == Kind::SameBody && f[k] > s.dominant {
                            s.dominant = f[k];
                            s.dominant_j = n.j;
                        }
                    }
                }
            }
        }
        close::<GAINS>(acc, acc_d, group_b, group_obj, &mut c_sum, &mut c_d, &mut best_b, &mut best_obj);
        let g = _mm_add_pd(own_sum, c_sum);
        let slope = lanes(_mm_add_pd(own_d, c_d));
        let (g, c, h) = (lanes(g), lanes(c_sum), lanes(_mm_sub_pd(g, iso)));
        let (own_b, best_b) = (lanes(own_b), lanes(best_b));
        std::array::from_fn(|k| {
            let mut s = s[k];
            s.g = g[k];
            s.contraction = c[k];
            if GAINS {
                s.gains = GainTerms { slope: slope[k], own: own_b[k], other: best_b[k], other_object: best_obj[k] };
            }
            (h[k], slope[k], s)
        })
    }
}

#[cfg(test)]
mod tests {
    use proptest::prelude::*;

    use super::*;
    use crate::field::{seed_sample, seed_sample_gains};
    use crate::sector::Kind;

    /// A gathered list as `sector::gather` makes one: groups by object, the own object's first.
    fn list(terms: &[(f64, f64, f64, f64, u8, bool)]) -> Vec<Near> {
        let mut near: Vec<Near> = terms
            .iter()
            .enumerate()
            .map(|(j, &(x, y, r, strength, who, gained))| {
                let (kind, object) = match who % 5 {
                    0 if j == 0 => (Kind::Own, 0),
                    0 | 1 => (Kind::SameBody, 0),
                    2 => (Kind::OwnBulge, 0),
                    3 => (Kind::SameBulge, 0),
                    _ => (Kind::Other, 1 + (who / 5) as u32 % 3),
                };
                Near { pos: DVec2::new(x, y), r2: r * r, inv_r2: 1.0 / (r * r), strength, radius: r, j: j as u32, object, kind, gained, new_group: false }
            })
            .collect();
        near.sort_by_key(|n| (n.object, n.j));
        for k in 0..near.len() {
            near[k].new_group = k == 0 || near[k].object != near[k - 1].object;
        }
        near
    }

    fn bits(r: &(f64, f64, SeedSample)) -> Vec<u64> {
        let (h, dh, s) = r;
        let g = s.gains;
        vec![
            h.to_bits(),
            dh.to_bits(),
            s.g.to_bits(),
            s.own.to_bits(),
            s.dominant.to_bits(),
            s.dominant_j as u64,
            s.contraction.to_bits(),
            s.foreign as u64,
            g.slope.to_bits(),
            g.own.to_bits(),
            g.other.to_bits(),
            g.other_object as u64,
        ]
    }

    proptest! {
        /// Each lane of a pair has the bits of its own evaluation, with and without gain terms.
        #[test]
        fn a_pair_gives_each_points_own_bits(
            terms in prop::collection::vec((-60.0..60.0f64, -60.0..60.0f64, 10.0..80.0f64, 0.0..3.0f64, 0u8..20, any::<bool>()), 1..30),
            points in prop::collection::vec((-70.0..70.0f64, -70.0..70.0f64, 0.0..std::f64::consts::TAU), 2),
        ) {
            let near = list(&terms);
            let p = [DVec2::new(points[0].0, points[0].1), DVec2::new(points[1].0, points[1].1)];
            let u = [DVec2::from_angle(points[0].2), DVec2::from_angle(points[1].2)];
            let pair = seed_sample_pair::<false>(&near, p, u);
            let gains = seed_sample_pair::<true>(&near, p, u);
            for k in 0..2 {
                prop_assert_eq!(bits(&pair[k]), bits(&seed_sample(&near, p[k], u[k])));
                prop_assert_eq!(bits(&gains[k]), bits(&seed_sample_gains(&near, p[k], u[k])));
            }
        }
    }

    #[test]
    fn both_points_on_one_term_and_one_past_its_reach() {
        let near = list(&[(0.0, 0.0, 50.0, 1.0, 0, false), (30.0, 0.0, 20.0, 2.0, 4, true)]);
        let (p, u) = ([DVec2::new(25.0, 0.0), DVec2::new(-49.0, 0.0)], [DVec2::X, DVec2::NEG_X]);
        let pair = seed_sample_pair::<true>(&near, p, u);
        for k in 0..2 {
            assert_eq!(bits(&pair[k]), bits(&seed_sample_gains(&near, p[k], u[k])));
        }
        // the first point lies in the other object's disc and is contracted, the second is not
        assert!(pair[0].2.contraction < 0.0 && pair[1].2.contraction == 0.0);
    }
}
