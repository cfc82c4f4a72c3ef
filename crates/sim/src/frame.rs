//! The read-only view of a world after a step: what renderers, the UI and reports read.

use glam::DVec2;

use crate::boundary::{BoundaryLoop, Boundaries};
use crate::material::Material;
use crate::contact::Touching;
use crate::obstacle::Obstacles;
use crate::state::{Primitives, Seed};

/// One object: a connected component of the influence graph.
#[derive(Clone, Debug, PartialEq)]
pub struct ObjectInfo {
    /// Stable id (kept across steps while most of its primitives stay together).
    pub id: u32,
    /// Material of its first body primitive.
    pub material: u16,
    /// Indices of its body primitives, ascending.
    pub bodies: Vec<u32>,
    /// Number of bulge primitives attached to it.
    pub bulges: u32,
    /// Area from the seeds (the boundary loops' area, see `boundary`).
    pub area: f64,
    /// Rest area: the sum of its primitives' area shares (conserved by fusion and splitting).
    pub rest_area: f64,
    pub mass: f64,
    /// Centre of mass and its velocity.
    pub centre: DVec2,
    pub velocity: DVec2,
}

/// Contact of one object with another object or with the obstacles, summed over seeds.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Contact {
    pub object: u32,
    pub with: Touching,
    /// Total reaction on `object` from its own squashed seeds.
    pub force: DVec2,
    /// Largest `-c` among those seeds.
    pub max_compression: f64,
    pub seeds: u32,
}

/// Wall-clock time of each phase of the last step, in milliseconds (a phase the scene does not
/// use is never timed and reads 0).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PhaseTimes {
    pub neighbours: f64,
    pub migrate: f64,
    pub forces: f64,
    pub cohesion: f64,
    pub influence: f64,
    pub integrate: f64,
    pub boundary: f64,
    /// Sites, bulge placement and the controller (the seed passes count under `migrate`).
    pub volume: f64,
    /// The bulge update as a whole (see `World::surface`): its seed passes (the bulge-free
    /// pass, the pass with the new bulges, the corrections; also counted under `migrate`), the
    /// contact pieces after them, the neighbour lists and `volume`. 0 in a step without one.
    pub update: f64,
}

/// Figures of the last step.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct StepMetrics {
    pub step: u64,
    pub substeps: u32,
    pub step_ms: f64,
    pub phase_ms: PhaseTimes,
    /// Field evaluations by the root finder over the whole step.
    pub field_evals: u64,
    /// Of `field_evals`, those of the bulge update's passes (`PhaseTimes::update`).
    pub update_evals: u64,
    /// Of `update_evals`, those of the pass with the bulges the update placed (the paper's
    /// second pass) and those of its correction passes (`controlled` mode); the rest are the
    /// bulge-free pass's.
    pub new_bulge_evals: u64,
    pub correction_evals: u64,
    /// The correction passes the bulge update ran (at most `volume::MAX_CORRECTIONS`).
    pub correction_passes: u32,
    /// Seed migrations over the whole step (seeds x substeps, less the kept ones).
    pub seed_migrations: u64,
    /// Seed updates that kept the seed's root instead of migrating it: a rigid root in a substep
    /// (see `migrate`), or in a pass of the bulge update a root that no changed bulge reaches.
    pub seeds_kept: u64,
    /// Rebuilds of the neighbour lists over the whole step (the others reused them; see
    /// `grid::Neighbours`).
    pub neighbour_rebuilds: u32,
    pub evals_per_seed_mean: f64,
    pub evals_per_seed_max: u32,
    pub objects: usize,
    pub contacts: usize,
    pub squashed_seeds: usize,
    pub fusions: u32,
    pub splits: u32,
    pub kinetic_energy: f64,
    /// Bulge primitives at the end of the step.
    pub bulges: usize,
    /// Largest `|area / rest area - 1|` over the objects, from the seed estimate.
    pub area_error_max: f64,
    /// What the step guard caught, if anything (see `guard`).
    pub guard: Option<crate::guard::GuardEvent>,
    /// The substeps each stability bound asked for (all 0 where the scene fixes the count).
    pub bounds: SubstepBounds,
    /// The most conjugate-gradient iterations one substep's implicit solve took (0 without
    /// `solver.implicit`).
    pub solve_iterations: u32,
    /// Whether the step held its bulges instead of running the bulge update (see
    /// `World::hold_bulges`).
    pub bulges_held: bool,
    /// The body primitives whose objects kept the last update's bulges (see
    /// `World::hold_bulges`): every one in a held step, some where only the other objects took
    /// the bulge update.
    pub held_bodies: u32,
}

/// The substep counts of the bounds `World` takes the largest of (capped by
/// `solver.max_substeps`; a step the guard retries takes more).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct SubstepBounds {
    /// `h omega <= solver.omega_h`, `omega^2` the largest contact (Hunt-Crossley: times `1 + lambda
    /// v` at the closing speed `v`), cohesion and core stiffness over mass.
    pub stiffness: u32,
    /// `(h omega)^2 + 2 h gamma` within `DAMPED_BUDGET`, `gamma` the largest contact load and
    /// cohesion damping over mass.
    pub damping: u32,
    /// No primitive moves more than `solver.cfl` times its half radius of influence in a substep
    /// relative to anything it can touch within the step (its closing speed).
    pub cfl: u32,
}

/// Everything a step produced, borrowed from the world.
#[derive(Clone, Copy)]
pub struct Frame<'a> {
    pub step: u64,
    pub time: f64,
    pub size: DVec2,
    pub primitives: &'a Primitives,
    /// Number of body primitives (they come first in `primitives`; bulges follow).
    pub bodies: usize,
    /// Seeds of body primitive `i`: `seeds[i * seeds_per_primitive..][..seeds_per_primitive]`.
    pub seeds: &'a [Seed],
    pub seeds_per_primitive: usize,
    pub axes: &'a [DVec2],
    /// The objects, sorted by id.
    pub objects: &'a [ObjectInfo],
    pub contacts: &'a [Contact],
    pub boundaries: &'a Boundaries,
    pub obstacles: &'a Obstacles,
    pub materials: &'a [Material],
    pub metrics: &'a StepMetrics,
}

impl<'a> Frame<'a> {
    /// World position of seed `k` of body primitive `i`.
    pub fn seed_position(&self, i: usize, k: usize) -> DVec2 {
        self.primitives.pos[i] + self.axes[k] * self.seeds[i * self.seeds_per_primitive + k].t
    }

    pub fn seeds_of(&self, i: usize) -> &'a [Seed] {
        &self.seeds[i * self.seeds_per_primitive..(i + 1) * self.seeds_per_primitive]
    }

    pub fn loops(&self) -> &'a [BoundaryLoop] {
        &self.boundaries.loops
    }

    /// Object `id` (`objects` is sorted by id).
    pub fn object(&self, id: u32) -> Option<&'a ObjectInfo> {
        self.objects.binary_search_by_key(&id, |o| o.id).ok().map(|k| &self.objects[k])
    }
}
