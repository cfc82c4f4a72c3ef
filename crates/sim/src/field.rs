//! Field evaluation at a point, over a primitive's neighbour list.
//!
//! The field seen by a seed of primitive `i` in object `A` (eqs. [1], [4], [5]):
//!
//! `G_i(P) = sum_{j in A} F_j(P) + sum_{B != A} c_B(P)`, with `c_B(P) = min(0, Iso - F_B(P))`
//!
//! and `F_B` the blended field of object `B`. Its root `G_i = Iso` is the free surface of `A`,
//! or the contact line `F_A = F_B` where `A` is pressed against `B`.

use glam::DVec2;

use crate::kernel::{field_and_gradient_q, ISO};
use crate::sector::{group_end, Kind, Near};
use crate::state::NONE;

/// What one evaluation tells about the point, besides `G` itself.
#[derive(Clone, Copy, Debug, Default)]
pub struct SeedSample {
    /// `G_i(P)`.
    pub g: f64,
    /// `F_i(P)`, the seed's own primitive's field.
    pub own: f64,
    /// Largest `F_j(P)` over the other body primitives of the same object, and that `j`:
    /// the seed is invalid when it exceeds `own` (eq. [3]). Bulges never invalidate.
    pub dominant: f64,
    pub dominant_j: u32,
    /// `sum_B c_B(P) <= 0`.
    pub contraction: f64,
    /// Whether another body primitive of the object, or a bulge of one, reaches `P` (with no
    /// contraction either, `G_i(P)` is then the primitive's own field and bulges alone).
    pub foreign: bool,
    /// With the gain terms asked for (`seed_sample_gains`): what the bulges' strengths add to
    /// `G_i(P)`, for the controller's Jacobian (see `World::bulge_update`).
    pub gains: GainTerms,
}

/// The bulge terms of `G_i(P)` whose strengths the controller sets (bulges below
/// `MAX_STRENGTH`), and `dG/dt` along the seed's axis: a gain `g_A` scales its object's
/// bulges, so `dG/dg_A = own / g_A`; a bulge of a contracting object `B` lowers `G` as it
/// raises `F_B` (eq. [5]), so `dG/dg_B = -other / g_B`.
#[derive(Clone, Copy, Debug)]
pub struct GainTerms {
    pub slope: f64,
    /// Sum of the seed's own object's bulge fields.
    pub own: f64,
    /// The bulge fields of the contracting object whose bulges add most, and that object.
    pub other: f64,
    pub other_object: u32,
}

impl Default for GainTerms {
    fn default() -> Self {
        GainTerms { slope: 0.0, own: 0.0, other: 0.0, other_object: NONE }
    }
}

/// Evaluates `G_i` at `p` and its derivative along the axis `u`: `(G - Iso, dG/dt, sample)`,
/// over gathered neighbours (see `sector`): all of `i`'s, or those of the seed's sector. The
/// sum runs in list order, object by object, so any list that keeps every neighbour reaching
/// `p` (in order) gives the same bits.
#[inline]
pub fn seed_sample(near: &[Near], p: DVec2, u: DVec2) -> (f64, f64, SeedSample) {
    sample::<false>(near, p, u)
}

/// `seed_sample` with the sample's `gains` filled in (the same `G` and `dG/dt`, in the same bits).
#[inline]
pub fn seed_sample_gains(near: &[Near], p: DVec2, u: DVec2) -> (f64, f64, SeedSample) {
    sample::<true>(near, p, u)
}

#[inline(always)]
fn sample<const GAINS: bool>(near: &[Near], p: DVec2, u: DVec2) -> (f64, f64, SeedSample) {
    let mut s = SeedSample { dominant_j: NONE, ..Default::default() };
    // the gain terms: the own object's, the open group's and the largest contracting group's
    let (mut own_b, mut group_b, mut group_obj, mut best_b, mut best_obj) = (0.0, 0.0, NONE, 0.0, NONE);
    let mut own_sum = 0.0;
    let mut own_d = 0.0;
    let mut c_sum = 0.0;
    let mut c_d = 0.0;
    let mut acc = 0.0;
    let mut acc_d = 0.0;
    for n in near {
        if n.new_group {
            if acc > ISO {
                c_sum += ISO - acc;
                c_d -= acc_d;
                if GAINS && group_b > best_b {
                    (best_b, best_obj) = (group_b, group_obj);
                }
            }
            acc = 0.0;
            acc_d = 0.0;
            if GAINS {
                (group_b, group_obj) = (0.0, n.object);
            }
        }
        let d = p - n.pos;
        let d2 = d.length_squared();
        if d2 >= n.r2 {
            continue;
        }
        let (f, grad) = field_and_gradient_q(d, d2 * n.inv_r2, n.inv_r2, n.strength);
        let fd = grad.dot(u);
        let gained = if GAINS && n.gained { f } else { 0.0 };
        match n.kind {
            Kind::Other => {
                acc += f;
                acc_d += fd;
                group_b += gained;
            }
            kind => {
                own_sum += f;
                own_d += fd;
                own_b += gained;
                s.foreign |= matches!(kind, Kind::SameBody | Kind::SameBulge);
                if kind == Kind::Own {
                    s.own = f;
                } else if kind == Kind::SameBody && f > s.dominant {
                    s.dominant = f;
                    s.dominant_j = n.j;
                }
            }
        }
    }
    if acc > ISO {
        c_sum += ISO - acc;
        c_d -= acc_d;
        if GAINS && group_b > best_b {
            (best_b, best_obj) = (group_b, group_obj);
        }
    }
    s.g = own_sum + c_sum;
    s.contraction = c_sum;
    if GAINS {
        s.gains = GainTerms { slope: own_d + c_d, own: own_b, other: best_b, other_object: best_obj };
    }
    (s.g - ISO, own_d + c_d, s)
}

/// Whether `G_i(P)` is the primitive's own field and bulges alone, over gathered neighbours as
/// in `seed_sample`: no other body primitive of the object nor a bulge of one reaches `P`, and
/// no other object's blended field exceeds `Iso` there. (`seed_sample` would then sum the
/// same terms as where nothing else is near; this costs the other objects' terms only.)
#[inline]
pub fn own_terms_only(near: &[Near], p: DVec2) -> bool {
    let mut acc = 0.0;
    for n in near {
        if n.new_group {
            acc = 0.0;
        }
        // the own terms are allowed wherever they reach: no distance needed
        if matches!(n.kind, Kind::Own | Kind::OwnBulge) {
            continue;
        }
        let d2 = (p - n.pos).length_squared();
        if d2 >= n.r2 {
            continue;
        }
        // another body of the object or a bulge of one reaches P
        if n.kind != Kind::Other {
            return false;
        }
        // the kernel is never negative: once over Iso, the group's sum stays over
        acc += crate::kernel::wyvill(d2 * n.inv_r2) * n.strength;
        if acc > ISO {
            return false;
        }
    }
    true
}

/// `for_each_contracting`'s weight of a member whose disc does not hold the point.
pub const OUT_OF_REACH: f64 = -1.0;

/// One object that contracts a seed at `P`: its blended field there, the field's gradient, its
/// strongest primitive, and its members in the neighbour list. (The pieces take the members'
/// field-weighted velocity where they are evaluated, `contact::Pieces`; until session 26 this
/// summed it too, at every piece, for no reader.)
#[derive(Clone, Copy, Debug)]
pub struct Contracting<'a> {
    pub object: u32,
    pub field: f64,
    pub gradient: DVec2,
    pub strongest: u32,
    pub members: &'a [Near],
}

/// Calls `f` for each object other than `i`'s whose field exceeds `Iso` at `p`, over gathered
/// neighbours (all of `i`'s, or a list keeping every one that reaches `p`; see `seed_sample`),
/// with each member's field `F_j(p)` (in `weights`, a reused buffer; `OUT_OF_REACH` where it does
/// not reach, so that a member in reach with a field of 0 can be told from one out of reach).
pub fn for_each_contracting<'a>(near: &'a [Near], p: DVec2, weights: &mut Vec<f64>, mut f: impl FnMut(Contracting<'a>, &[f64])) {
    let mut k = 0;
    while k < near.len() {
        let e = group_end(near, k);
        if near[k].kind == Kind::Other {
            let members = &near[k..e];
            let (mut field, mut gradient) = (0.0, DVec2::ZERO);
            let (mut best, mut strongest) = (0.0, NONE);
            weights.clear();
            for n in members {
                let d = p - n.pos;
                let q = d.length_squared() * n.inv_r2;
                if q >= 1.0 {
                    weights.push(OUT_OF_REACH);
                    continue; // the kernel is exactly zero there
                }
                let (fj, gj) = field_and_gradient_q(d, q, n.inv_r2, n.strength);
                weights.push(fj);
                field += fj;
                gradient += gj;
                if fj > best {
                    best = fj;
                    strongest = n.j;
                }
            }
            if field > ISO {
                f(Contracting { object: members[0].object, field, gradient, strongest, members }, weights);
            }
        }
        k = e;
    }
}
