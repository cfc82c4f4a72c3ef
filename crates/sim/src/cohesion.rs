//! Cohesion inside an object: a bounded pair force between its body primitives, with a rest
//! distance, a repulsive core and damping (in the spirit of Desbrun & Gascuel 1995). It holds a
//! blended object together and lets it squash; its pull is bounded and fades to zero at the
//! cutoff, so an object pulled harder than `max_force` tears, its influence graph falls apart
//! and it splits.

use glam::DVec2;

use crate::grid::{within_reach, Neighbours};
use crate::implicit::Couplings;
use crate::material::Material;
use crate::state::Primitives;

/// Stiffness of the repulsive core, as a multiple of the spring stiffness.
pub const CORE_STIFFNESS: f64 = 4.0;
/// The core starts at this fraction of the rest distance.
pub const CORE_START: f64 = 0.5;

/// The pull's fade toward the cutoff: 1 up to 60% of the way from `rest` to `cutoff`, then a
/// smoothstep down to 0 at `cutoff`.
fn taper(d: f64, rest: f64, cutoff: f64) -> f64 {
    let fade_start = rest + 0.6 * (cutoff - rest);
    if d <= fade_start {
        1.0
    } else {
        let x = (d - fade_start) / (cutoff - fade_start);
        1.0 - x * x * (3.0 - 2.0 * x)
    }
}

/// Pair force magnitude (positive pulls the pair together) at distance `d`, closing speed
/// `-ds/dt = v_sep` (positive when separating), for combined material parameters.
pub fn pair_force(d: f64, v_sep: f64, rest: f64, cutoff: f64, m: &Material) -> f64 {
    if d >= cutoff {
        return 0.0;
    }
    let c = m.cohesion;
    let e = d - rest;
    let mut f = c.stiffness * e;
    let taper = taper(d, rest, cutoff);
    if e > 0.0 {
        f = f.min(c.max_force) * taper;
    }
    let core = CORE_START * rest;
    if d < core {
        f -= CORE_STIFFNESS * c.stiffness * (core - d);
    }
    f + c.damping * v_sep * taper
}

/// `d pair_force / d d` and `d pair_force / d v_sep` at distance `d` (the taper's own change
/// left out): the pair's stiffness and damping for the implicit solve.
pub fn pair_stiffness(d: f64, rest: f64, cutoff: f64, m: &Material) -> (f64, f64) {
    if d >= cutoff {
        return (0.0, 0.0);
    }
    let c = m.cohesion;
    let taper = taper(d, rest, cutoff);
    let e = d - rest;
    let mut k = if e <= 0.0 { c.stiffness } else if c.stiffness * e < c.max_force { c.stiffness * taper } else { 0.0 };
    if d < CORE_START * rest {
        k += CORE_STIFFNESS * c.stiffness;
    }
    (k, c.damping * taper)
}

/// Adds the cohesion forces of every same-object pair of body primitives to `forces`.
/// Pairs come from the neighbour lists; each pair is visited once (`j > i`). With `couplings`
/// (the implicit solve), each pair's stiffness and damping are added to them too.
pub fn add_cohesion(prims: &Primitives, n_body: usize, nbrs: &Neighbours, materials: &[Material], forces: &mut [DVec2], mut couplings: Option<&mut Couplings>) {
    for i in 0..n_body {
        let obj = prims.object[i];
        let mi = &materials[prims.material[i] as usize];
        for &j in nbrs.of(i) {
            let j = j as usize;
            if j <= i || j >= n_body || prims.object[j] != obj || !within_reach(prims.pos[i], prims.radius[i], prims.pos[j], prims.radius[j]) {
                continue;
            }
            let mj = &materials[prims.material[j] as usize];
            let m = if mi.cohesion.stiffness <= mj.cohesion.stiffness { mi } else { mj };
            let delta = prims.pos[j] - prims.pos[i];
            let d = delta.length();
            if d <= 1e-12 {
                continue;
            }
            let n = delta / d;
            let visible = 0.5 * (prims.radius[i] + prims.radius[j]);
            let v_sep = (prims.vel[j] - prims.vel[i]).dot(n);
            let (rest, cutoff) = (m.cohesion.rest * visible, m.cohesion.cutoff * visible);
            let f = pair_force(d, v_sep, rest, cutoff, m);
            forces[i] += n * f;
            forces[j] -= n * f;
            if let Some(c) = couplings.as_deref_mut() {
                let (k, damping) = pair_stiffness(d, rest, cutoff, m);
                c.push(i, n, k, damping, [(j as u32, 1.0)].into_iter());
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn force_is_bounded_repulsive_inside_and_zero_beyond_cutoff() {
        let m = Material::default_water();
        assert_eq!(pair_force(60.0, 0.0, 60.0, 104.0, &m), 0.0);
        assert!(pair_force(30.0, 0.0, 60.0, 104.0, &m) < 0.0);
        assert!(pair_force(90.0, 0.0, 60.0, 104.0, &m) <= m.cohesion.max_force);
        assert!(pair_force(80.0, 0.0, 60.0, 104.0, &m) > 0.0);
        assert_eq!(pair_force(104.0, 10.0, 60.0, 104.0, &m), 0.0);
        // continuous at the cutoff
        assert!(pair_force(104.0 - 1e-6, 0.0, 60.0, 104.0, &m).abs() < 1e-6);
    }
}
