//! The step guard: a step that would leave a non-finite value, a speed above `MAX_SPEED` (the
//! numerics have blown up: no scene starts faster than 1e6), or a centre outside the box walls,
//! is rolled back and retried with four times the substeps (up to `MAX_RETRIES` times);
//! if it still fails, the world goes back to the state before the step and the offending
//! primitive stops (its velocity is zeroed). The world never holds a non-finite value, and
//! the metrics say which primitive was caught and why.


use glam::DVec2;

use crate::state::{Primitives, Seed};
use crate::volume::Controllers;
use crate::world::World;

/// Speed above which a step is taken to have blown up.
pub const MAX_SPEED: f64 = 1e7;

/// Retries with more substeps before giving up on a step.
pub const MAX_RETRIES: u32 = 3;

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

/// The state a step can be rolled back to.
#[derive(Clone, Debug, Default)]
pub(crate) struct Snapshot {
    prims: Primitives,
    seeds: Vec<Seed>,
    loads: Vec<f64>,
    core_rate: Vec<f64>,
    controllers: Controllers,
    next_object: u32,
}

impl World {
    pub(crate) fn take_snapshot(&self, s: &mut Snapshot) {
        s.prims.clone_from(&self.prims);
        s.seeds.clone_from(&self.seeds);
        s.loads.clear();
        s.loads.extend(self.outs.iter().map(|o| o.load));
        s.core_rate.clone_from(&self.core_rate);
        s.controllers.clone_from(&self.controllers);
        s.next_object = self.next_object;
    }

    pub(crate) fn restore_snapshot(&mut self, s: &Snapshot) {
        self.prims.clone_from(&s.prims);
        self.seeds.clone_from(&s.seeds);
        for (o, &l) in self.outs.iter_mut().zip(&s.loads) {
            o.load = l;
        }
        self.core_rate.clone_from(&s.core_rate);
        self.controllers.clone_from(&s.controllers);
        self.next_object = s.next_object;
    }

    /// The first primitive that is non-finite (centre, velocity or a seed), faster than
    /// `MAX_SPEED`, or, with box walls, outside the box.
    pub(crate) fn fault(&self) -> Option<(usize, GuardCause)> {
        let n = self.n_seeds;
        for i in 0..self.prims.len() {
            let finite = self.prims.pos[i].is_finite()
                && self.prims.vel[i].is_finite()
                && self.prims.strength[i].is_finite()
                && (i >= self.bodies || self.seeds[i * n..(i + 1) * n].iter().all(|s| s.t.is_finite() && s.c.is_finite()));
            if !finite {
                return Some((i, GuardCause::NonFinite));
            }
            if self.prims.vel[i].length() > MAX_SPEED {
                return Some((i, GuardCause::Runaway));
            }
        }
        if let Some(w) = self.obstacles.walls {
            for i in 0..self.bodies {
                let p = self.prims.pos[i];
                if p.x < 0.0 || p.y < 0.0 || p.x > w.x || p.y > w.y {
                    return Some((i, GuardCause::Escaped));
                }
            }
        }
        None
    }

    /// Stops a primitive after the guard gave up on it.
    pub(crate) fn stop_primitive(&mut self, i: usize) {
        let i = self.prims.body_of(i);
        self.prims.vel[i] = DVec2::ZERO;
    }
}
