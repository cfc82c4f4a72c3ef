//! `field::seed_sample` at several points over one list at once: seeds of one sector (the same
//! list) starting a migration, their points in the lanes of packed doubles: two with SSE2
//! (which every x86-64 processor has), four with AVX and eight with AVX-512 where the processor
//! has them (found at run time). Each lane runs the very operations of one evaluation in the
//! list's order (the same IEEE operations whatever the width, and no fused multiply-add), and a
//! term that does not reach a lane's point adds an exact `+0` to its sums (which never hold
//! `-0`: they start at `+0`, and in round-to-nearest a sum is `-0` only when both terms are), so
//! each lane's result has the bits of its own evaluation on any processor. A term's data is read
//! once for all the points, and its kernel costs one packed polynomial.

use glam::DVec2;

use crate::field::SeedSample;
use crate::sector::Near;

/// `seed_sample(near, p[k], u[k])` (with the gain terms when `GAINS`, as `seed_sample_gains`),
/// to the bit, into `out[k]` for each `k < out.len()` (at most 2): the lanes write where the
/// caller keeps the samples. (Returned by value until session 34, each width's samples were
/// copied in the lanes' return and again by the caller: 3.3% of the instructions of 3 landing
/// steps of `rain-1000`.) The points past `out.len()` are evaluated and dropped.
#[inline]
pub fn seed_sample_pair<const GAINS: bool>(near: &[Near], p: [DVec2; 2], u: [DVec2; 2], out: &mut [(f64, f64, SeedSample)]) {
    #[cfg(target_arch = "x86_64")]
    {
        // SAFETY: SSE2 is part of x86-64 itself
        unsafe { sse2::lanes::<GAINS>(near, p, u, out) }
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        for (k, o) in out.iter_mut().enumerate() {
            *o = one::<GAINS>(near, p[k], u[k]);
        }
    }
}

/// Whether the processor has every one of these x86-64 features (found at run time; false on
/// other processors).
macro_rules! has_features {
    ($($feature:tt),+) => {{
        #[cfg(target_arch = "x86_64")]
        {
            $(std::arch::is_x86_feature_detected!($feature))&&+
        }
        #[cfg(not(target_arch = "x86_64"))]
        {
            false
        }
    }};
}

/// Whether `seed_sample_quad` evaluates its four points in one pass over the list (AVX);
/// elsewhere it makes two pairs.
pub fn quads() -> bool {
    has_features!("avx")
}

/// `seed_sample_pair` at four points (`out.len()` at most 4), to the bit: in the four lanes of
/// AVX where `quads()` (its caller passes it), else as two pairs.
#[inline]
pub fn seed_sample_quad<const GAINS: bool>(near: &[Near], p: [DVec2; 4], u: [DVec2; 4], quads: bool, out: &mut [(f64, f64, SeedSample)]) {
    #[cfg(target_arch = "x86_64")]
    if quads {
        // SAFETY: the caller found AVX (`quads`)
        return unsafe { avx::lanes::<GAINS>(near, p, u, out) };
    }
    let _ = quads;
    let (a, b) = out.split_at_mut(out.len().min(2));
    seed_sample_pair::<GAINS>(near, [p[0], p[1]], [u[0], u[1]], a);
    if !b.is_empty() {
        seed_sample_pair::<GAINS>(near, [p[2], p[3]], [u[2], u[3]], b);
    }
}

/// Whether `seed_sample_oct` evaluates its eight points in one pass over the list (AVX-512 F
/// and DQ); elsewhere it makes two quads.
pub fn octs() -> bool {
    has_features!("avx512f", "avx512dq")
}

/// `seed_sample_quad` at eight points (`out.len()` at most 8), to the bit: in the eight lanes of
/// AVX-512 where `octs()` (its caller passes it), else as two quads.
#[inline]
pub fn seed_sample_oct<const GAINS: bool>(near: &[Near], p: [DVec2; 8], u: [DVec2; 8], octs: bool, out: &mut [(f64, f64, SeedSample)]) {
    #[cfg(target_arch = "x86_64")]
    if octs {
        // SAFETY: the caller found AVX-512 F and DQ (`octs`)
        return unsafe { avx512::lanes::<GAINS>(near, p, u, out) };
    }
    let _ = octs;
    let wide = quads();
    let (a, b) = out.split_at_mut(out.len().min(4));
    seed_sample_quad::<GAINS>(near, [p[0], p[1], p[2], p[3]], [u[0], u[1], u[2], u[3]], wide, a);
    if !b.is_empty() {
        seed_sample_quad::<GAINS>(near, [p[4], p[5], p[6], p[7]], [u[4], u[5], u[6], u[7]], wide, b);
    }
}

#[cfg(not(target_arch = "x86_64"))]
fn one<const GAINS: bool>(near: &[Near], p: DVec2, u: DVec2) -> (f64, f64, SeedSample) {
    if GAINS {
        crate::field::seed_sample_gains(near, p, u)
    } else {
        crate::field::seed_sample(near, p, u)
    }
}

/// The lanes' evaluation, written once for every width: `$w` lanes of `V`, the vector ops
/// (`zero`, `splat`, `add`, ...) those of `lane_ops` in the module that expands it.
#[cfg(target_arch = "x86_64")]
macro_rules! lane_evaluation {
    ($feature:literal, $w:literal) => {
        use glam::DVec2;

        use crate::field::{GainTerms, SeedSample};
        use crate::kernel::ISO;
        use crate::sector::{Kind, Near};
        use crate::state::NONE;

        /// An object's group closes: where its blended field passed Iso in a lane, that lane's
        /// contraction (and, with `GAINS`, its largest contracting group).
        #[target_feature(enable = $feature)]
        #[allow(clippy::too_many_arguments)]
        fn close<const GAINS: bool>(acc: V, acc_d: V, group_b: V, group_obj: u32, c_sum: &mut V, c_d: &mut V, best_b: &mut V, best_obj: &mut [u32; $w]) {
            let over = gt(acc, splat(ISO));
            *c_sum = add(*c_sum, and(over, sub(splat(ISO), acc)));
            *c_d = sub(*c_d, and(over, acc_d));
            if GAINS {
                let better = and(over, gt(group_b, *best_b));
                let mask = mask(better);
                *best_b = or(and(better, group_b), andnot(better, *best_b));
                for (k, obj) in best_obj.iter_mut().enumerate() {
                    if mask & (1 << k) != 0 {
                        *obj = group_obj;
                    }
                }
            }
        }

        #[inline]
        #[target_feature(enable = $feature)]
        pub(super) fn lanes<const GAINS: bool>(near: &[Near], p: [DVec2; $w], u: [DVec2; $w], out: &mut [(f64, f64, SeedSample)]) {
            let z = zero();
            let iso = splat(ISO);
            let (px, py, ux, uy) = (load(p.map(|p| p.x)), load(p.map(|p| p.y)), load(u.map(|u| u.x)), load(u.map(|u| u.y)));
            let mut s = [SeedSample { dominant_j: NONE, ..Default::default() }; $w];
            let (mut own_b, mut group_b, mut best_b) = (z, z, z);
            let (mut group_obj, mut best_obj) = (NONE, [NONE; $w]);
            let (mut own_sum, mut own_d, mut c_sum, mut c_d, mut acc, mut acc_d) = (z, z, z, z, z, z);
            let (c1, c2, c3) = (splat(-22.0 / 9.0), splat(17.0 / 9.0), splat(4.0 / 9.0));
            let (d1, d2c) = (splat(34.0 / 9.0), splat(12.0 / 9.0));
            let (one, two) = (splat(1.0), splat(2.0));
            for n in near {
                if n.new_group {
                    close::<GAINS>(acc, acc_d, group_b, group_obj, &mut c_sum, &mut c_d, &mut best_b, &mut best_obj);
                    acc = z;
                    acc_d = z;
                    if GAINS {
                        (group_b, group_obj) = (z, n.object);
                    }
                }
                let dx = sub(px, splat(n.pos.x));
                let dy = sub(py, splat(n.pos.y));
                let d2 = add(mul(dx, dx), mul(dy, dy));
                // where `d2 >= R^2` the evaluation skips the term (a NaN distance does not)
                let reached = nge(d2, splat(n.r2));
                let reached_bits = mask(reached);
                if reached_bits == 0 {
                    continue;
                }
                let inv_r2 = splat(n.inv_r2);
                let q = mul(d2, inv_r2);
                // `kernel::wyvill_dq`: (0, 0) where `q >= 1`
                let inside = and(reached, nge(q, one));
                let f = max(add(one, mul(q, add(c1, mul(q, sub(c2, mul(q, c3)))))), z);
                let df = add(c1, mul(q, sub(d1, mul(q, d2c))));
                let (f, df) = (and(inside, f), and(inside, df));
                // `kernel::field_and_gradient_q`, then the gradient along the axis
                let strength = splat(n.strength);
                let f = mul(strength, f);
                let g = mul(mul(mul(strength, df), two), inv_r2);
                let fd = add(mul(mul(dx, g), ux), mul(mul(dy, g), uy));
                // a lane the term does not reach adds +0
                let fd = and(reached, fd);
                let gained = if GAINS && n.gained { f } else { z };
                match n.kind {
                    Kind::Other => {
                        acc = add(acc, f);
                        acc_d = add(acc_d, fd);
                        group_b = add(group_b, gained);
                    }
                    kind => {
                        own_sum = add(own_sum, f);
                        own_d = add(own_d, fd);
                        own_b = add(own_b, gained);
                        // (an own bulge neither makes the point foreign nor can invalidate it)
                        if kind == Kind::OwnBulge {
                            continue;
                        }
                        let f = store(f);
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
            let g = add(own_sum, c_sum);
            let slope = store(add(own_d, c_d));
            let (g, c, h) = (store(g), store(c_sum), store(sub(g, iso)));
            let (own_b, best_b) = (store(own_b), store(best_b));
            for (k, o) in out.iter_mut().enumerate() {
                let mut s = s[k];
                s.g = g[k];
                s.contraction = c[k];
                if GAINS {
                    s.gains = GainTerms { slope: slope[k], own: own_b[k], other: best_b[k], other_object: best_obj[k] };
                }
                *o = (h[k], slope[k], s);
            }
        }
    };
}

/// The vector ops `lane_evaluation` reads, each one intrinsic with `$feature`: the binary ones
/// as `name = intrinsic`.
#[cfg(target_arch = "x86_64")]
macro_rules! lane_ops {
    ($feature:literal, $w:literal, $v:ty, load = $load:ident, store = $store:ident, zero = $zero:ident, splat = $splat:ident, mask = $mask:ident; $($name:ident = $op:expr),*) => {
        type V = $v;

        #[target_feature(enable = $feature)]
        fn load(x: [f64; $w]) -> V {
            // SAFETY: `x` holds one double a lane
            unsafe { $load(x.as_ptr()) }
        }
        #[target_feature(enable = $feature)]
        fn store(v: V) -> [f64; $w] {
            let mut out = [0.0; $w];
            // SAFETY: `out` holds one double a lane
            unsafe { $store(out.as_mut_ptr(), v) };
            out
        }
        #[target_feature(enable = $feature)]
        fn zero() -> V {
            $zero()
        }
        #[target_feature(enable = $feature)]
        fn splat(x: f64) -> V {
            $splat(x)
        }
        #[target_feature(enable = $feature)]
        fn mask(v: V) -> i32 {
            $mask(v)
        }
        $(
            #[target_feature(enable = $feature)]
            fn $name(a: V, b: V) -> V {
                $op(a, b)
            }
        )*
    };
}

/// Two lanes: SSE2. `gt` is `a > b` (false for NaN), `nge` is `!(a >= b)` (true for NaN).
#[cfg(target_arch = "x86_64")]
mod sse2 {
    use std::arch::x86_64::*;

    lane_ops!("sse2", 2, __m128d, load = _mm_loadu_pd, store = _mm_storeu_pd, zero = _mm_setzero_pd, splat = _mm_set1_pd, mask = _mm_movemask_pd;
        add = _mm_add_pd, sub = _mm_sub_pd, mul = _mm_mul_pd, max = _mm_max_pd, and = _mm_and_pd, or = _mm_or_pd, andnot = _mm_andnot_pd, gt = _mm_cmpgt_pd, nge = _mm_cmpnge_pd);
    lane_evaluation!("sse2", 2);
}

/// Four lanes: AVX, its comparisons SSE2's (`cmpgt` is `GT_OS`, `cmpnge` is `NGE_US`).
#[cfg(target_arch = "x86_64")]
mod avx {
    use std::arch::x86_64::*;

    lane_ops!("avx", 4, __m256d, load = _mm256_loadu_pd, store = _mm256_storeu_pd, zero = _mm256_setzero_pd, splat = _mm256_set1_pd, mask = _mm256_movemask_pd;
        add = _mm256_add_pd, sub = _mm256_sub_pd, mul = _mm256_mul_pd, max = _mm256_max_pd, and = _mm256_and_pd, or = _mm256_or_pd, andnot = _mm256_andnot_pd,
        gt = _mm256_cmp_pd::<_CMP_GT_OS>, nge = _mm256_cmp_pd::<_CMP_NGE_US>);
    lane_evaluation!("avx", 4);
}

/// Eight lanes: AVX-512. Its comparisons give bit masks, widened here to lanes of all ones or
/// zeros (DQ's `movm`) so that the ops are those of the narrower widths (the same predicates).
#[cfg(target_arch = "x86_64")]
mod avx512 {
    use std::arch::x86_64::*;

    #[target_feature(enable = "avx512f,avx512dq")]
    fn widen(k: __mmask8) -> __m512d {
        _mm512_castsi512_pd(_mm512_movm_epi64(k))
    }
    #[target_feature(enable = "avx512f,avx512dq")]
    fn cmp_gt(a: __m512d, b: __m512d) -> __m512d {
        widen(_mm512_cmp_pd_mask::<_CMP_GT_OS>(a, b))
    }
    #[target_feature(enable = "avx512f,avx512dq")]
    fn cmp_nge(a: __m512d, b: __m512d) -> __m512d {
        widen(_mm512_cmp_pd_mask::<_CMP_NGE_US>(a, b))
    }
    #[target_feature(enable = "avx512f,avx512dq")]
    fn sign_bits(v: __m512d) -> i32 {
        _mm512_movepi64_mask(_mm512_castpd_si512(v)) as i32
    }

    lane_ops!("avx512f,avx512dq", 8, __m512d, load = _mm512_loadu_pd, store = _mm512_storeu_pd, zero = _mm512_setzero_pd, splat = _mm512_set1_pd, mask = sign_bits;
        add = _mm512_add_pd, sub = _mm512_sub_pd, mul = _mm512_mul_pd, max = _mm512_max_pd, and = _mm512_and_pd, or = _mm512_or_pd, andnot = _mm512_andnot_pd,
        gt = cmp_gt, nge = cmp_nge);
    lane_evaluation!("avx512f,avx512dq", 8);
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
        /// Each lane of a pair, of a quad (in AVX's four lanes where the processor has it, and as
        /// two pairs) and of an oct (in AVX-512's eight lanes where it has them, and as two quads)
        /// has the bits of its own evaluation, with and without gain terms.
        #[test]
        fn packed_lanes_give_each_points_own_bits(
            terms in prop::collection::vec((-60.0..60.0f64, -60.0..60.0f64, 10.0..80.0f64, 0.0..3.0f64, 0u8..20, any::<bool>()), 1..30),
            points in prop::collection::vec((-70.0..70.0f64, -70.0..70.0f64, 0.0..std::f64::consts::TAU), 8),
        ) {
            let near = list(&terms);
            let p: [DVec2; 8] = std::array::from_fn(|k| DVec2::new(points[k].0, points[k].1));
            let u: [DVec2; 8] = std::array::from_fn(|k| DVec2::from_angle(points[k].2));
            // (without and with gain terms) per width: the pair, the quads, the octs
            let (p4, u4) = ([p[0], p[1], p[2], p[3]], [u[0], u[1], u[2], u[3]]);
            // each width into every length of `out` it takes, each into fresh samples
            let mut lanes = Vec::new();
            for m in 1..=8 {
                let mut run = |eval: &dyn Fn(&mut [(f64, f64, SeedSample)], &mut [(f64, f64, SeedSample)])| {
                    let (mut plain, mut gains) = (vec![Default::default(); m], vec![Default::default(); m]);
                    eval(&mut plain, &mut gains);
                    lanes.push((plain, gains));
                };
                if m <= 2 {
                    run(&|a, b| {
                        seed_sample_pair::<false>(&near, [p[0], p[1]], [u[0], u[1]], a);
                        seed_sample_pair::<true>(&near, [p[0], p[1]], [u[0], u[1]], b);
                    });
                }
                for wide in [quads(), false].into_iter().filter(|_| m <= 4) {
                    run(&|a, b| {
                        seed_sample_quad::<false>(&near, p4, u4, wide, a);
                        seed_sample_quad::<true>(&near, p4, u4, wide, b);
                    });
                }
                for wide in [octs(), false] {
                    run(&|a, b| {
                        seed_sample_oct::<false>(&near, p, u, wide, a);
                        seed_sample_oct::<true>(&near, p, u, wide, b);
                    });
                }
            }
            for (plain, gains) in &lanes {
                for k in 0..plain.len() {
                    prop_assert_eq!(bits(&plain[k]), bits(&seed_sample(&near, p[k], u[k])));
                    prop_assert_eq!(bits(&gains[k]), bits(&seed_sample_gains(&near, p[k], u[k])));
                }
            }
        }
    }

    #[test]
    fn both_points_on_one_term_and_one_past_its_reach() {
        let near = list(&[(0.0, 0.0, 50.0, 1.0, 0, false), (30.0, 0.0, 20.0, 2.0, 4, true)]);
        let (p, u) = ([DVec2::new(25.0, 0.0), DVec2::new(-49.0, 0.0)], [DVec2::X, DVec2::NEG_X]);
        let mut pair = [Default::default(); 2];
        seed_sample_pair::<true>(&near, p, u, &mut pair);
        for k in 0..2 {
            assert_eq!(bits(&pair[k]), bits(&seed_sample_gains(&near, p[k], u[k])));
        }
        // the first point lies in the other object's disc and is contracted, the second is not
        assert!(pair[0].2.contraction < 0.0 && pair[1].2.contraction == 0.0);
        // and in a quad, with a point at the disc's edge (d2 = R^2 exactly, skipped) and a NaN
        let p = [p[0], p[1], DVec2::new(10.0, 0.0), DVec2::new(f64::NAN, 0.0)];
        let u = [u[0], u[1], DVec2::Y, DVec2::Y];
        let mut quad = [Default::default(); 4];
        seed_sample_quad::<true>(&near, p, u, quads(), &mut quad);
        for k in 0..4 {
            assert_eq!(bits(&quad[k]), bits(&seed_sample_gains(&near, p[k], u[k])));
        }
        // and in an oct, with an infinite point and one at the first term's centre
        let p = [p[0], p[1], p[2], p[3], DVec2::new(f64::INFINITY, 0.0), DVec2::ZERO, DVec2::new(0.0, 50.0), DVec2::new(31.0, 0.5)];
        let u = [u[0], u[1], u[2], u[3], DVec2::X, DVec2::Y, DVec2::NEG_Y, DVec2::X];
        let mut oct = [Default::default(); 8];
        seed_sample_oct::<true>(&near, p, u, octs(), &mut oct);
        for k in 0..8 {
            assert_eq!(bits(&oct[k]), bits(&seed_sample_gains(&near, p[k], u[k])));
        }
    }
}
