//! The step guard: a step that would leave a non-finite value, a speed above `MAX_SPEED` (the
//! numerics have blown up: no scene starts faster than 1e6), or a centre outside the box walls,
//! is rolled back and retried with four times the substeps (up to `MAX_RETRIES` times);
//! if it still fails, the world goes back to the state before the step and the offending
//! primitive stops (its velocity is zeroed). The world never holds a non-finite value, and
//! the metrics say which primitive was caught and why.


use glam::DVec2;
use rayon::prelude::*;

use crate::migrate::lone_seed;
use crate::state::Primitives;
use crate::volume::Controllers;
use crate::world::World;

/// Speed above which a step is taken to have blown up.
pub const MAX_SPEED: f64 = 1e7;

/// Retries with more substeps before giving up on a step.
pub const MAX_RETRIES: u32 = 3;

/// Least primitives a job of the guard's scan takes: a small scene's runs as one job on the
/// calling thread.
const PRIMS_PER_JOB: usize = 256;

/// Why a step was rolled back.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum GuardCause {
    NonFinite,
    Runaway,
    Escaped,
}

impl GuardCause {
    pub fn describe(self) -> &'static str {
        match self {
            GuardCause::NonFinite => "a non-finite value",
            GuardCause::Runaway => "a runaway speed",
            GuardCause::Escaped => "its centre left the box",
        }
    }
}

/// What the guard did in a step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GuardEvent {
    /// Id of the first offending primitive.
    pub primitive: u32,
    pub cause: GuardCause,
    /// Rolled-back attempts.
    pub retries: u32,
    /// Whether a retry succeeded (else the step was undone and the primitive stopped).
    pub recovered: bool,
}

/// The state a step can be rolled back to. The seeds are not here: each primitive's pass saves
/// its own the first time the step writes them (`PrimOut::saved`, in `World::snapshots`'
/// count), and a primitive that no pass wrote keeps its seeds; a lone one's are `lone_seed`.
#[derive(Clone, Debug, Default)]
pub(crate) struct Snapshot {
    prims: Primitives,
    /// `World::snapshots` when it was taken.
    count: u64,
    lone: Vec<bool>,
    loads: Vec<f64>,
    tally: Vec<(u32, bool, f64)>,
    core_rate: Vec<f64>,
    controllers: Controllers,
    next_object: u32,
}

impl World {
    pub(crate) fn take_snapshot(&mut self, s: &mut Snapshot) {
        s.prims.clone_from(&self.prims);
        self.snapshots += 1;
        s.count = self.snapshots;
        s.lone.clear();
        s.lone.extend(self.outs.iter().map(|o| o.lone));
        s.loads.clear();
        s.loads.extend(self.outs.iter().map(|o| o.load));
        s.tally.clear();
        s.tally.extend(self.outs.iter().map(|o| (o.squashed, o.finite, o.fan_area)));
        s.core_rate.clone_from(&self.core_rate);
        s.controllers.clone_from(&self.controllers);
        s.next_object = self.next_object;
    }

    pub(crate) fn restore_snapshot(&mut self, s: &Snapshot) {
        self.prims.clone_from(&s.prims);
        let n = self.n_seeds;
        for (i, ((o, &l), &(q, f, a))) in self.outs.iter_mut().zip(&s.loads).zip(&s.tally).enumerate() {
            o.load = l;
            (o.squashed, o.finite, o.fan_area) = (q, f, a);
            o.lone = s.lone[i];
            let seeds = &mut self.seeds[i * n..(i + 1) * n];
            if o.lone {
                seeds.fill(lone_seed(self.prims.radius[i]));
            } else if o.saved_in == s.count {
                seeds.copy_from_slice(&o.saved);
            }
        }
        self.core_rate.clone_from(&s.core_rate);
        self.controllers.clone_from(&s.controllers);
        self.next_object = s.next_object;
    }

    /// The first primitive that is non-finite (centre, velocity or a seed), faster than
    /// `MAX_SPEED`, or, with box walls, outside the box. Scanned in parallel on the current rayon
    /// pool (`find_first`: the same primitive as a scan in order). A body primitive's seeds are
    /// judged by its last migration's `PrimOut::finite`: a scan of every seed read 13 MB in a
    /// rain of 4,000 blobs, 0.9 ms of its 30 ms falling step.
    pub(crate) fn fault(&self) -> Option<(usize, GuardCause)> {
        let finite = |i: usize| self.prims.pos[i].is_finite() && self.prims.vel[i].is_finite() && self.prims.strength[i].is_finite() && (i >= self.bodies || self.outs[i].finite);
        let runaway = |i: usize| self.prims.vel[i].length() > MAX_SPEED;
        if let Some(i) = (0..self.prims.len()).into_par_iter().with_min_len(PRIMS_PER_JOB).find_first(|&i| !finite(i) || runaway(i)) {
            return Some((i, if finite(i) { GuardCause::Runaway } else { GuardCause::NonFinite }));
        }
        let w = self.obstacles.walls?;
        let outside = |i: usize| {
            let p = self.prims.pos[i];
            p.x < 0.0 || p.y < 0.0 || p.x > w.x || p.y > w.y
        };
        (0..self.bodies).into_par_iter().with_min_len(PRIMS_PER_JOB).find_first(|&i| outside(i)).map(|i| (i, GuardCause::Escaped))
    }

    /// Stops a primitive after the guard gave up on it.
    pub(crate) fn stop_primitive(&mut self, i: usize) {
        let i = self.prims.body_of(i);
        self.prims.vel[i] = DVec2::ZERO;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::world::WorldOptions;

    #[test]
    fn a_step_the_guard_gives_up_on_leaves_every_seed_as_it_found_it() {
        // a falling rain: most blobs are lone (no pass writes their seeds, none saves them), a few
        // are not (each saves its seeds in the step's first pass that writes them)
        let scene = crate::embedded::embedded("rain-250").unwrap().unwrap();
        let mut w = World::new(&scene, WorldOptions { threads: 2, seeds: None }).unwrap();
        for _ in 0..30 {
            w.step();
        }
        let lone = w.outs.iter().filter(|o| o.lone).count();
        assert!(lone > 100 && lone < w.bodies, "{lone} of {} lone", w.bodies);
        let (seeds, flags) = (w.seeds.clone(), w.outs.iter().map(|o| o.lone).collect::<Vec<_>>());
        // a primitive that is not lone gets a speed no retry cures: every attempt writes seeds
        // (its neighbours' too, from its non-finite centre), every rollback must undo them
        let i = flags.iter().position(|&l| !l).unwrap();
        w.prims.vel[i] = DVec2::new(f64::NAN, 0.0);
        let e = w.step().guard.expect("the guard caught it");
        assert_eq!((e.primitive, e.cause, e.recovered), (w.prims.id[i], GuardCause::NonFinite, false));
        let same = w.seeds.iter().zip(&seeds).all(|(a, b)| format!("{a:?}") == format!("{b:?}"));
        assert!(same, "the seeds are restored to the bit");
        assert_eq!(w.outs.iter().map(|o| o.lone).collect::<Vec<_>>(), flags);
        // and a lone primitive's seeds are the lone circle's
        let i = flags.iter().position(|&l| l).unwrap();
        let n = w.n_seeds;
        assert!(w.seeds[i * n..(i + 1) * n].iter().all(|s| format!("{s:?}") == format!("{:?}", lone_seed(w.prims.radius[i]))));
        // the next step runs from there
        w.step();
        assert!(w.is_finite());
    }

    #[test]
    fn a_lone_primitives_pass_that_writes_nothing_leaves_the_bits_of_one_that_writes_all() {
        // the same falling rain twice, one forgetting after every step that any primitive is
        // lone (so that every pass writes every seed and its tally)
        let scene = crate::embedded::embedded("rain-250").unwrap().unwrap();
        let mut kept = World::new(&scene, WorldOptions { threads: 2, seeds: None }).unwrap();
        let mut written = World::new(&scene, WorldOptions { threads: 2, seeds: None }).unwrap();
        let mut lone = 0;
        for step in 0..120 {
            kept.step();
            lone += kept.outs.iter().filter(|o| o.lone).count();
            for o in &mut written.outs {
                o.lone = false;
            }
            written.step();
            assert_eq!(kept.state_hash(), written.state_hash(), "step {step}");
            assert!(kept.seeds == written.seeds, "step {step}: every seed field");
        }
        assert!(lone > 120 * 100, "{lone} lone primitive-steps");
    }
}
