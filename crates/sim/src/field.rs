//! Field evaluation at a point, over a primitive's neighbour list.
//!
//! The field seen by a seed of primitive `i` in object `A` (eqs. [1], [4], [5]):
//!
//! `G_i(P) = sum_{j in A} F_j(P) + sum_{B != A} c_B(P)`, with `c_B(P) = min(0, Iso - F_B(P))`
//!
//! and `F_B` the blended field of object `B`. Its root `G_i = Iso` is the free surface of `A`,
//! or the contact line `F_A = F_B` where `A` is pressed against `B`.

use glam::DVec2;

use crate::kernel::{field_and_gradient, ISO};
use crate::state::{Primitives, NONE};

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
}

/// Evaluates `G_i` at `p` and its derivative along the axis `u`: `(G - Iso, dG/dt, sample)`.
/// `nbrs` is `i`'s neighbour list, sorted by object.
#[inline]
pub fn seed_sample(prims: &Primitives, nbrs: &[u32], i: usize, p: DVec2, u: DVec2) -> (f64, f64, SeedSample) {
    let obj_i = prims.object[i];
    let mut s = SeedSample { dominant_j: NONE, ..Default::default() };
    let mut own_sum = 0.0;
    let mut own_d = 0.0;
    let mut c_sum = 0.0;
    let mut c_d = 0.0;
    let mut group = NONE;
    let mut acc = 0.0;
    let mut acc_d = 0.0;
    for &j in nbrs {
        let j = j as usize;
        let obj = prims.object[j];
        if obj != group {
            if acc > ISO {
                c_sum += ISO - acc;
                c_d -= acc_d;
            }
            group = obj;
            acc = 0.0;
            acc_d = 0.0;
        }
        let d = p - prims.pos[j];
        let r = prims.radius[j];
        if d.length_squared() >= r * r {
            continue;
        }
        let (f, grad) = field_and_gradient(d, r, prims.strength[j]);
        let fd = grad.dot(u);
        if obj == obj_i {
            own_sum += f;
            own_d += fd;
            if j == i {
                s.own = f;
            } else if f > s.dominant && prims.bulge_of[j] == NONE {
                s.dominant = f;
                s.dominant_j = j as u32;
            }
        } else {
            acc += f;
            acc_d += fd;
        }
    }
    if group != obj_i && acc > ISO {
        c_sum += ISO - acc;
        c_d -= acc_d;
    }
    s.g = own_sum + c_sum;
    s.contraction = c_sum;
    (s.g - ISO, own_d + c_d, s)
}

/// One object that contracts a seed at `P`: its blended field there, the field's gradient, its
/// field-weighted velocity, its strongest primitive, and its members in the neighbour list.
#[derive(Clone, Copy, Debug)]
pub struct Contracting<'a> {
    pub object: u32,
    pub field: f64,
    pub gradient: DVec2,
    pub velocity: DVec2,
    pub strongest: u32,
    pub members: &'a [u32],
}

/// Calls `f` for each object other than `i`'s whose field exceeds `Iso` at `p`.
pub fn for_each_contracting<'a>(prims: &Primitives, nbrs: &'a [u32], i: usize, p: DVec2, mut f: impl FnMut(Contracting<'a>)) {
    let obj_i = prims.object[i];
    let mut k = 0;
    while k < nbrs.len() {
        let obj = prims.object[nbrs[k] as usize];
        let mut e = k;
        while e < nbrs.len() && prims.object[nbrs[e] as usize] == obj {
            e += 1;
        }
        if obj != obj_i {
            let members = &nbrs[k..e];
            let (mut field, mut gradient, mut vel) = (0.0, DVec2::ZERO, DVec2::ZERO);
            let (mut best, mut strongest) = (0.0, NONE);
            for &j in members {
                let j = j as usize;
                let (fj, gj) = field_and_gradient(p - prims.pos[j], prims.radius[j], prims.strength[j]);
                field += fj;
                gradient += gj;
                vel += prims.vel[j] * fj;
                if fj > best {
                    best = fj;
                    strongest = j as u32;
                }
            }
            if field > ISO {
                f(Contracting { object: obj, field, gradient, velocity: vel / field, strongest, members });
            }
        }
        k = e;
    }
}
