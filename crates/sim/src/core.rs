//! The contact core: the centres of two primitives of different objects never pass through each
//! other. The contraction field's reaction is bounded (`-c <= Iso`), so a heavy enough object
//! could crush a light one and sink through it; below `CORE_START` of the sum of their visible
//! radii a pair repels with a linear spring of stiffness `CORE_STIFFNESS x k_c x` the heavier
//! mass, so the core holds whatever the mass ratio (the substep bound counts it where it acts).

use glam::DVec2;

use crate::grid::Neighbours;
use crate::implicit::Couplings;
use crate::state::Primitives;

/// The core starts at this fraction of the sum of the two visible radii.
pub const CORE_START: f64 = 0.5;
/// Core stiffness per unit mass of the heavier primitive, as a multiple of `k_c`.
pub const CORE_STIFFNESS: f64 = 2.0;

/// Adds the core forces between body primitives of different objects to `forces`; returns
/// for each primitive whether its core is engaged (`engaged[i]`) and the largest `k / m` of
/// the pairs it is in (for the substep bound), written into `rate`. With `couplings` (the
/// implicit solve), each engaged pair's spring is added to them too, and every pair's spring
/// takes the heaviest body's mass: its stiffness no longer bounds the substep, and a pair low
/// in a stack carries the load of everything above it (a pair of light primitives under a
/// heavy one gave way under the heavier-of-the-two rule).
pub fn add_core(prims: &Primitives, bodies: usize, nbrs: &Neighbours, kc: f64, forces: &mut [DVec2], rate: &mut [f64], mut couplings: Option<&mut Couplings>) {
    let heaviest = if couplings.is_some() { prims.mass[..bodies].iter().copied().fold(0.0, f64::max) } else { 0.0 };
    for r in rate.iter_mut() {
        *r = 0.0;
    }
    for i in 0..bodies {
        for &j in nbrs.of(i) {
            let j = j as usize;
            if j <= i || j >= bodies || prims.object[j] == prims.object[i] {
                continue;
            }
            let delta = prims.pos[j] - prims.pos[i];
            let d = delta.length();
            let core = CORE_START * 0.5 * (prims.radius[i] + prims.radius[j]);
            if d >= core {
                continue;
            }
            let k = CORE_STIFFNESS * kc * prims.mass[i].max(prims.mass[j]).max(heaviest);
            let n = if d > 1e-12 { delta / d } else { DVec2::X };
            let f = n * (k * (core - d));
            forces[i] -= f;
            forces[j] += f;
            if let Some(c) = couplings.as_deref_mut() {
                c.push(i, -n, k, 0.0, [(j as u32, 1.0)].into_iter());
            }
            rate[i] = rate[i].max(k / prims.mass[i]);
            rate[j] = rate[j].max(k / prims.mass[j]);
        }
    }
}
