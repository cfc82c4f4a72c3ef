//! Closing speeds for the substeps' contact stiffness bound, and approach speeds for holding
//! the bulges (`World::hold_bulges`).
//!
//! A squashed seed's reaction `R = k_c (-c) (1 - lambda v_n) N w` (eq. [6] with Hunt-Crossley
//! damping) stiffens with the speed `-v_n` at which the two surfaces approach, so the stiffness
//! bound of `World::choose_substeps` carries the factor `1 + lambda v`. Session 5 and before
//! took `v` as the largest speed of any primitive: in a falling rain every blob falls at well
//! over 1,000 units/s while no two of them approach faster than a few hundred, and the bound
//! took 7 or 8 substeps a step where 3 or 4 are stable. Here `v` is per primitive: the
//! largest relative speed `|v_i - v_j|` over every primitive `j` that could reach a seed of `i`
//! within the step (`|x_i - x_j| < R_i + R_j + (|v_i| + |v_j|) h`: a field reaches no farther
//! than its radius of influence and seeds lie within `R_i` of their centre), and the speed along
//! an obstacle's normal toward each obstacle within `R_i + |v_i| h`. An approach speed `-v_n` is
//! the normal part of a relative velocity (a contracting object's field-weighted velocity is a
//! weighted mean of its members'), so it never exceeds that bound.
//!
//! The candidates are the body primitives, each with a radius that covers its bulges
//! (`Candidate::radius`): a bulge moves with its parent at its parent's velocity, so it adds no
//! relative speed its parent does not, and a body whose cover is out of reach has neither
//! itself nor a bulge within reach. Until session 32 every bulge was a candidate of its own:
//! 217 primitives in `funnel-36-high` for 36 bodies, whose searches read about 50 candidates
//! each, where they read about 10 now.

use glam::DVec2;
use rayon::prelude::*;

use crate::grid::Grid;
use crate::obstacle::Obstacles;
use crate::state::Primitives;

/// The per-primitive closing speeds (buffers reused between steps).
#[derive(Clone, Debug, Default)]
pub struct ClosingSpeeds {
    grid: Grid,
    /// For each body primitive, the bound on the approach speed of anything it can touch within
    /// the step.
    pub speed: Vec<f64>,
    /// For each body primitive, its fastest approach to an obstacle within reach (part of
    /// `speed`; the CFL bound holds it to `solver.cfl_obstacle`).
    pub wall: Vec<f64>,
    /// For each body primitive, the fastest approach of the same bodies and obstacles along the
    /// line between the centres (`-d . (v_j - v_i) / |d|`, 0 for those moving apart or passing
    /// side by side; an obstacle's is already normal; until session 32 a bulge's line from its
    /// own centre counted too): what a held bulge update may not miss
    /// (`World::hold_bulges`), where `speed` also counts a blob sliding past another.
    pub approach: Vec<f64>,
    /// Every body primitive's speed `|v_j|`, once a step: each primitive reads its candidates'
    /// from here instead of taking a square root per candidate (about 30 a primitive in a falling
    /// rain).
    norms: Vec<f64>,
    /// Every body primitive's radius covering its bulges (`Candidate::radius`).
    covers: Vec<f64>,
    /// The primitives as the candidates are read, in the grid's cell order (`Grid::items`):
    /// each search reads a few runs of memory instead of one index into four arrays a candidate.
    cells: Vec<Candidate>,
}

/// A body primitive as a closing speed's search reads it.
#[derive(Clone, Copy, Debug, Default)]
struct Candidate {
    pos: DVec2,
    vel: DVec2,
    /// Its radius of influence, or more where a bulge reaches farther from its centre (`|x_b -
    /// x_j| + R_b`): the disc that holds every disc of the body and its bulges.
    radius: f64,
    norm: f64,
    index: usize,
}

impl ClosingSpeeds {
    /// Computes the speeds of the first `bodies` primitives of `prims` (bulges move with their
    /// parents and widen their parents' reach, see `Candidate::radius`) for a step of `dt`, on the
    /// current rayon pool.
    pub fn update(&mut self, prims: &Primitives, bodies: usize, obstacles: &Obstacles, size: DVec2, dt: f64) {
        self.covers.clear();
        self.covers.extend_from_slice(&prims.radius[..bodies]);
        for b in bodies..prims.len() {
            let p = prims.bulge_of[b] as usize;
            self.covers[p] = self.covers[p].max((prims.pos[b] - prims.pos[p]).length() + prims.radius[b]);
        }
        let (mut r_max, mut v_max) = (0.0f64, 0.0f64);
        self.norms.clear();
        for k in 0..bodies {
            let norm = prims.vel[k].length();
            r_max = r_max.max(self.covers[k]);
            v_max = v_max.max(norm);
            self.norms.push(norm);
        }
        // each primitive visits the cells within its own largest reach `R_i + R_max + (|v_i| +
        // v_max) h`, in cells of half the largest pair's: in a falling rain a 3 x 3 block of cells
        // of the largest reach visited about 2.9 times the candidates within it, 1.6 to 2 now
        let cell = (r_max + v_max * dt).max(1.0);
        let margin = DVec2::splat(r_max);
        self.grid.rebuild(&prims.pos[..bodies], -margin, size + margin, cell);
        self.cells.clear();
        self.cells.extend(self.grid.items().iter().map(|&j| {
            let j = j as usize;
            Candidate { pos: prims.pos[j], vel: prims.vel[j], radius: self.covers[j], norm: self.norms[j], index: j }
        }));
        self.speed.resize(bodies, 0.0);
        self.approach.resize(bodies, 0.0);
        self.wall.resize(bodies, 0.0);
        let (grid, norms, cells) = (&self.grid, &self.norms, &self.cells);
        self.speed.par_iter_mut().zip(self.approach.par_iter_mut()).zip(self.wall.par_iter_mut()).enumerate().for_each(|(i, ((s, a), w))| {
            let (x, v, r) = (prims.pos[i], prims.vel[i], prims.radius[i]);
            let moves = norms[i] * dt;
            let (mut fastest, mut nearing): (f64, f64) = (0.0, 0.0);
            // (the largest speeds are order-free: the same bits for any set of candidates that
            // holds every one within reach)
            for row in grid.rows_within(x, r + r_max + moves + v_max * dt) {
                for c in &cells[row] {
                    let reach = r + c.radius + moves + c.norm * dt;
                    let d = c.pos - x;
                    let d2 = d.length_squared();
                    if c.index != i && d2 < reach * reach {
                        let relative = c.vel - v;
                        fastest = fastest.max(relative.length());
                        nearing = nearing.max(if d2 > 0.0 { -d.dot(relative) / d2.sqrt() } else { relative.length() });
                    }
                }
            }
            let wall = obstacles.approach_speed(x, v, r + moves);
            *s = fastest.max(wall);
            *a = nearing.max(wall);
            *w = wall;
        });
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::state::{Primitive, NONE};

    fn blob(x: f64, y: f64, vx: f64, vy: f64) -> Primitive {
        Primitive { id: 0, pos: DVec2::new(x, y), vel: DVec2::new(vx, vy), mass: 1.0, radius: 80.0, strength: 1.0, material: 0, object: 0, bulge_of: NONE }
    }

    #[test]
    fn blobs_falling_together_close_at_their_relative_speed() {
        let mut p = Primitives::default();
        for (k, b) in [blob(500.0, 900.0, 0.0, -1500.0), blob(590.0, 900.0, 30.0, -1500.0), blob(1500.0, 900.0, 0.0, -1400.0), blob(500.0, 100.0, 0.0, -1500.0)].into_iter().enumerate() {
            p.push(Primitive { id: k as u32, object: k as u32, ..b });
        }
        let walls = Obstacles::from_specs(&[crate::obstacle::ObstacleSpec::Box], DVec2::splat(2000.0));
        let mut c = ClosingSpeeds::default();
        c.update(&p, 4, &walls, DVec2::splat(2000.0), 1.0 / 60.0);
        // the pair side by side: 30 apart in speed; the far one falls alone; the low one is
        // 100 above the floor (within R + |v| h = 105) and meets it at its full fall speed
        assert_eq!(c.speed[0], 30.0);
        assert_eq!(c.speed[1], 30.0);
        assert_eq!(c.speed[2], 0.0);
        assert_eq!(c.speed[3], 1500.0);
        assert_eq!((c.wall[0], c.wall[3]), (0.0, 1500.0));
        // the pair side by side does not come nearer; the low one nears the floor
        assert_eq!(c.approach[..2], [0.0, 0.0]);
        assert_eq!(c.approach[3], 1500.0);
        // 1000 apart and 2 x 33,000 units/s apart in speed: within reach in the step
        let mut q = Primitives::default();
        q.push(blob(500.0, 1000.0, 0.0, -33_000.0));
        q.push(Primitive { id: 1, object: 1, ..blob(500.0, 2000.0, 0.0, 33_000.0) });
        c.update(&q, 2, &Obstacles::default(), DVec2::splat(4000.0), 1.0 / 60.0);
        assert_eq!(c.speed, vec![66_000.0, 66_000.0]);
        // (they move apart, which the bound does not ask; head-on they approach as fast)
        assert_eq!(c.approach, vec![0.0, 0.0]);
        q.vel.iter_mut().for_each(|v| *v = -*v);
        c.update(&q, 2, &Obstacles::default(), DVec2::splat(4000.0), 1.0 / 60.0);
        assert_eq!(c.approach, vec![66_000.0, 66_000.0]);
        // two blobs passing each other 100 apart at 30 units/s each way: 60 apart in speed,
        // nearing at 60 times the cosine of the line between them, and leaving once past
        let mut q = Primitives::default();
        q.push(blob(500.0, 500.0, 30.0, 0.0));
        q.push(Primitive { id: 1, object: 1, ..blob(560.0, 580.0, -30.0, 0.0) });
        c.update(&q, 2, &Obstacles::default(), DVec2::splat(4000.0), 1.0 / 60.0);
        assert_eq!(c.speed, vec![60.0, 60.0]);
        assert!((c.approach[0] - 60.0 * 0.6).abs() < 1e-12 && (c.approach[1] - 36.0).abs() < 1e-12, "{:?}", c.approach);
        q.pos[1].x = 440.0;
        c.update(&q, 2, &Obstacles::default(), DVec2::splat(4000.0), 1.0 / 60.0);
        assert_eq!(c.approach, vec![0.0, 0.0]);
    }

    #[test]
    fn a_bulge_widens_its_parents_reach() {
        // two blobs 165 apart, out of each other's reach (80 + 80 and 10 units/s for a 60th of a
        // second), closing at 10 units/s
        let mut p = Primitives::default();
        p.push(blob(500.0, 500.0, 0.0, 0.0));
        p.push(Primitive { id: 1, object: 1, ..blob(665.0, 500.0, -10.0, 0.0) });
        let mut c = ClosingSpeeds::default();
        c.update(&p, 2, &Obstacles::default(), DVec2::splat(2000.0), 1.0 / 60.0);
        assert_eq!((c.speed.clone(), c.approach.clone()), (vec![0.0, 0.0], vec![0.0, 0.0]));
        // a bulge of the first, 30 units toward the second with a radius of 60, reaches 90 from
        // the first's centre, past the second's seeds' nearest (85): the second closes at 10,
        // along the line between the centres. The first's seeds (within 80 of its centre) are
        // still out of the second's reach; the bulge itself gets no speed
        p.push(Primitive { id: crate::volume::BULGE_ID_BASE, mass: 0.0, radius: 60.0, bulge_of: 0, ..blob(530.0, 500.0, 0.0, 0.0) });
        c.update(&p, 2, &Obstacles::default(), DVec2::splat(2000.0), 1.0 / 60.0);
        assert_eq!((c.speed.clone(), c.approach.clone()), (vec![0.0, 10.0], vec![0.0, 10.0]));
        // one within the first's disc (30 + 40 from its centre) widens nothing
        p.radius[2] = 40.0;
        c.update(&p, 2, &Obstacles::default(), DVec2::splat(2000.0), 1.0 / 60.0);
        assert_eq!(c.speed, vec![0.0, 0.0]);
    }
}
