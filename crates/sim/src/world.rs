//! The world and its step: scene -> `World::step()` -> read-only `Frame`.
//!
//! One step is one frame of simulated time (`scene.dt`, 1/60 s by default), made of substeps.
//! Each substep:
//! 1. rebuilds the uniform grid and the neighbour lists, unless the lists built last still hold
//!    every pair within reach (Verlet lists with a skin, see `grid::Neighbours`);
//! 2. migrates every seed (in parallel, a few primitives per task), recording the contact
//!    pieces of the squashed ones (with the experimental `solver.reuse_surface`, only the
//!    primitives that may have come near something new between the first substep and the bulge
//!    update, see `surface_moving`);
//! 3. rebuilds the influence graph from the invalidation and fusion edges (objects);
//! 4. evaluates the contact pieces where the primitives are (`contact`, eq. [6]), adds gravity
//!    and cohesion, and integrates with symplectic Euler, sweeping each centre against the
//!    obstacles so that none can tunnel.
//!
//! Volume preservation (see `volume`; the update is `bulge_update`'s): the last substep of each
//! step is a bulge update. Its first pass migrates every seed without bulges (remembering
//! equilibrium distances and finding the sites), bulges are placed, the seeds they reach are
//! migrated again, and in `controlled` mode one more pass corrects each object's gain when its
//! area is off its goal (the rest area; for an object of several primitives at most its
//! bulge-free area plus the squash its sites see) by more than `volume.tolerance`. Other
//! substeps migrate once, with the bulges of the last update (they ride with their parents).
//!
//! Rest area: each body primitive carries a share of area, like its mass: a lone primitive's is
//! its disc's area, the primitives of an object blended at load share its measured area by
//! mass. An object's rest area is the sum of its primitives' shares, so it is conserved when
//! objects fuse (the sum) or split (each piece keeps its primitives' shares).
//!
//! Substeps: symplectic Euler is stable for `omega h < 2`. Each step takes
//! `n = max(n_stiff, n_damp, n_cfl)` substeps (capped by `solver.max_substeps`):
//! - `n_stiff = ceil(h omega_max / solver.omega_h)`, with `omega_max^2 = max_i k_i / m_i`; the
//!   contact stiffness bound is `k_contact = 4 MAX_SLOPE k_c (1 + lambda v_i)`, `v_i` the fastest
//!   approach to primitive `i` possible within the step (see `closing`; a squashed seed
//!   pushes with `k_c |grad F| delta w`, `|grad F| <= MAX_SLOPE / R`, the contact length is at most
//!   the diameter `R`, and both objects' seeds push the reduced mass `m/2`), and cohesion adds
//!   `6 (1 + CORE_STIFFNESS) k_coh` (six neighbours in a packed object) to primitives of objects
//!   with several of them, and the contact core (see `core`) its `k / m` where it is engaged;
//! - `n_damp`: the least `n` with `(h_n omega_max)^2 + 2 h_n gamma_max <= DAMPED_BUDGET` (3),
//!   `h_n = h / n`, `gamma_max = max_i (k_c lambda L_i + 6 c_coh) / m_i`, `L_i` the contact load
//!   of the last substep: the largest eigenvalue of `sum (-c) w N N^T` over its contact pieces
//!   (the contact damping's largest rate per unit mass and `k_c lambda`; the trace `sum (-c) w`
//!   that session 3 used is up to twice that, for a primitive pressed from all sides, as in the
//!   inside of a pile: the landing `rain-1000` pile took 18.5 substeps, now 14.5, median of frames
//!   120-180). Symplectic Euler with explicit damping,
//!   `v' = v - h (omega^2 x + gamma v)`, `x' = x + h v'`, has the step matrix of trace
//!   `2 - (h omega)^2 - h gamma` and determinant `1 - h gamma`, stable (Jury) for
//!   `(h omega)^2 + 2 h gamma <= 4`; the bound keeps 3/4 of that (session 2 kept `h gamma <= 1`
//!   on its own: 1.4 times the substeps of the landing `rain-1000` pile);
//! - `n_cfl = ceil(h max_i max(v_i / (solver.cfl R_i / 2), w_i / (solver.cfl_obstacle R_i /
//!   2)))`, `v_i` the closing speed above and `w_i` its obstacles' part: no centre moves more
//!   than half its visible radius in a substep relative to any primitive it can touch within the
//!   step, nor more than a quarter of it toward an obstacle. (Until session 17 `v_max` was the
//!   fastest primitive's speed and `R / 2` the smallest: a blob falling with nothing in reach
//!   took the whole rain two or three substeps a step, where its seeds are placed without root
//!   finding and the obstacle sweep keeps it out of the walls, and two blobs meeting head-on at
//!   twice that speed went unresolved. Until session 18 both fractions were a quarter: the
//!   landing `rain-1000` took 2.3 substeps a frame of the bench's window, now 1.5.)

use std::time::Instant;

use glam::DVec2;
use rayon::prelude::*;

use crate::boundary::Boundaries;
use crate::closing::ClosingSpeeds;
use crate::cohesion::{add_cohesion, CORE_STIFFNESS};
use crate::frame::{Contact, Frame, ObjectInfo, StepMetrics, SubstepBounds};
use crate::grid::{Grid, Neighbours, SKIN};
use crate::guard::{GuardEvent, Snapshot, MAX_RETRIES};
use crate::implicit::Couplings;
use crate::influence::{assign_object_ids, IdScratch, UnionFind};
use crate::kernel::{radius_at_level, ISO, MAX_SLOPE};
use crate::material::{BlendTable, Material};
use crate::contact::Touching;
use crate::migrate::{contact_output, migrate_primitive, Ctx, Pass, PrimOut, Scratch};
use crate::obstacle::Obstacles;
use crate::scene::{ContactParams, Scene, SolverParams, VolumeMode, VolumeParams};
use crate::volume::{Controllers, Site};
use crate::scene_file::{validate, SceneError};
use crate::state::{axes, Primitive, Primitives, Seed, NONE};
use crate::tasks;

mod bulge_update;
use bulge_update::{BulgeScratch, SiteBuffer};

/// Bound on `(h omega)^2 + 2 h gamma` of a substep (3/4 of the stability limit 4 of symplectic
/// Euler with explicit damping): the damping bound `n_damp` of `choose_substeps`.
pub const DAMPED_BUDGET: f64 = 3.0;
/// Fastest anything may approach a body, in radii of influence a second, for a step to hold
/// its bulges (see `World::hold_bulges`): 40 units/s for R = 80, where a resting
/// `funnel-36-high` moves at 0.5 (median) to 2.6 (the fastest) and a collision at hundreds.
/// Session 13's 0.125 (10 units/s) was passed, in the steps of a resting funnel that failed
/// to hold, nearly always by one body at 0.13 to 0.5 R/s. With 0.5 the nine funnels hold 35%
/// more steps over 900 (`funnel-36-medium` 247 -> 627, `funnel-4-high` 143 -> 445) for 10%
/// fewer evaluations, with the same largest and 99th-percentile area errors in each; 1.0 and
/// 2.0 hold a few more steps for no fewer evaluations, and without the gate `funnel-36-high`'s
/// worst step rises 0.96% -> 1.10% (session 14).
pub const HOLD_SPEED: f64 = 0.5;
/// How far from its goal, in `volume.tolerance`s, an object may drift while a step holds its
/// bulges (see `World::hold_bulges`): the update steers each object to within one tolerance,
/// and a held step lets it wander to two before the next update (a hysteresis band). The
/// coupled correction (`jacobian`) leaves an object anywhere inside its dead zone, some at its
/// edge, and with a band of one tolerance those drifted out and the resting pile updated again
/// every few steps, each update kicking it. Measured (session 19, with the coupled step's first
/// bounds, `jacobian::STEP_DOWN` 0.7 and `STEP_UP` 1.4; 900 steps, steps 300-900 against
/// `off`): `funnel-18-high` evaluates 2.81 -> 2.34 times as much as without volume
/// preservation, `funnel-36-high` 1.62 -> 1.30, `funnel-36-medium` 1.10 -> 1.04, and their
/// largest area errors at rest go 0.20% -> 0.40%; a band of three tolerances gives 2.30 and 1.17
/// for 0.59%.
pub const HOLD_TOLERANCES: f64 = 2.0;
/// The least share of the body primitives, in objects that nothing approaches faster than
/// `HOLD_SPEED`, for a step to try holding its bulges object by object (see
/// `World::hold_bulges`): below it the step's migration with the bulges it carries would be
/// wasted on most of the primitives, which the bulge update migrates again. Measured (session
/// 35, callgrind, 1 thread, steps 301-600, `controlled` over `off` in instructions): at 0.5
/// `funnel-4-high` 2.102, `funnel-18-high` 2.441, `funnel-36-high` 1.980; at 0.75 2.092,
/// 2.316, 1.984; at 1.0 (the all-or-nothing gate's) 2.092, 2.385, 1.931, where the resting
/// `rain-1000`, about 90% of whose primitives are calm, would never try.
pub const HOLD_SHARE: f64 = 0.75;

/// Least distance from a centre to an obstacle, as a fraction of its radius of influence.
pub const CLEARANCE: f64 = 0.05;

/// The most compression a seed may gain unseen between two migrations of its primitive (a
/// fiftieth of Iso): the approach a primitive may make between them is this over the steepest
/// kernel slope, `0.01 R / MAX_SLOPE` (half a unit for R = 80), or a CFL fraction of its visible
/// radius if that is less (see `surface_moving`).
pub const UNSEEN_COMPRESSION: f64 = 0.01;

/// The most worker threads a world takes (`WorldOptions::threads`): far more than the step has
/// work for, and far fewer than a machine fails to start (100,000 asked for ran out of memory
/// in the threads' own set-up, which panics there and leaves the pool waiting forever).
pub const MAX_THREADS: usize = 256;

/// Options that are not part of a scene.
#[derive(Clone, Copy, Debug, Default)]
pub struct WorldOptions {
    /// Worker threads (0: one per core, at most `MAX_THREADS`). Results are bit-identical for
    /// any count.
    pub threads: usize,
    /// Overrides the scene's seeds per primitive.
    pub seeds: Option<u32>,
}

/// What `World::each_body` does to each body primitive.
#[derive(Clone, Copy)]
enum Job {
    /// Migrate its seeds.
    Migrate { pass: Pass, subset: Subset },
    /// Make the contact pieces its last migration left for later.
    Pieces,
}

/// Which body primitives and seeds a migration visits.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Subset {
    /// Every seed of every body primitive.
    All,
    /// Every seed of the `affected` primitives.
    Affected,
    /// Of the `affected` primitives, the seeds that a bulge flagged in `bulge_changed` reaches
    /// where they are (`migrate::Ctx::changed`).
    ReachedByChangedBulges,
}

/// A running simulation.
pub struct World {
    pub(crate) scene: Scene,
    pub(crate) materials: Vec<Material>,
    pub(crate) blend: BlendTable,
    pub(crate) fusion_possible: bool,
    pub(crate) prims: Primitives,
    pub(crate) bodies: usize,
    pub(crate) seeds: Vec<Seed>,
    pub(crate) n_seeds: usize,
    pub(crate) axes: Vec<DVec2>,
    pub(crate) obstacles: Obstacles,
    pub(crate) size: DVec2,
    pub(crate) gravity: DVec2,
    pub(crate) dt: f64,
    pub(crate) contact: ContactParams,
    pub(crate) solver: SolverParams,
    pub(crate) grid: Grid,
    /// The bulges' centres alone (`Neighbours::merge_bulges`).
    pub(crate) bulge_grid: Grid,
    pub(crate) nbrs: Neighbours,
    /// The other set of lists: the body primitives' alone while `nbrs` holds the bulges too,
    /// and the other way round. The bulge update's first pass and the other substeps then
    /// each keep their own Verlet lists (see `neighbours`).
    pub(crate) nbrs_other: Neighbours,
    /// Per body primitive, the approach speed the stiffness bound allows for (`closing`).
    pub(crate) closing: ClosingSpeeds,
    pub(crate) outs: Vec<PrimOut>,
    /// Sector lists' scratch, one per migration task.
    pub(crate) sectors: Vec<Scratch>,
    /// The ranges of body primitives of a pass's tasks (`tasks::cut`).
    task_bounds: Vec<usize>,
    pub(crate) forces: Vec<DVec2>,
    /// The implicit solve's couplings and velocity changes (`solver.implicit`; buffers reused).
    couplings: Couplings,
    dv: Vec<DVec2>,
    pub(crate) displacement: Vec<DVec2>,
    /// Largest `k / m` of the contact-core pairs each primitive is in (last substep).
    pub(crate) core_rate: Vec<f64>,
    pub(crate) uf: UnionFind,
    pub(crate) next_object: u32,
    pub(crate) objects: Vec<ObjectInfo>,
    pub(crate) contacts: Vec<Contact>,
    /// The frame's boundary loops, built when a frame is first read after a step (`frame`): the
    /// step itself needs only the objects' areas (`finish_step`), and a headless run (the bench,
    /// the report) no outline points.
    pub(crate) boundaries: std::sync::OnceLock<Boundaries>,
    /// The last outline's buffers and `build_boundaries`' task buffers, kept for the next
    /// build (behind a lock only because `frame` builds through `&self`).
    pub(crate) boundary_scratch: std::sync::Mutex<(Boundaries, Vec<Boundaries>)>,
    pub(crate) metrics: StepMetrics,
    pub(crate) step: u64,
    pub(crate) time: f64,
    /// The step runs inside this pool (one job handed to it per step; the parallel phases
    /// within it then start no further jobs from outside).
    pub(crate) pool: std::sync::Arc<rayon::ThreadPool>,
    pub(crate) threads: usize,
    /// Whether a step keeps one other worker awake (`awake`): with two threads or more, where
    /// the machine runs that many at once (on fewer cores the polling worker would take the
    /// core from the step's own thread).
    awake: bool,
    pub(crate) volume: VolumeParams,
    pub(crate) mode: VolumeMode,
    /// Fade of each mode's bulges, 0..1 (a switch ramps them over `volume.fade_time`).
    pub(crate) fade_paper: f64,
    pub(crate) fade_controlled: f64,
    /// Rest area share of each body primitive.
    pub(crate) rest_share: Vec<f64>,
    pub(crate) controllers: Controllers,
    pub(crate) sites: Vec<Site>,
    /// `find_sites`' buffers and scratch, one a task.
    pub(crate) site_tasks: Vec<SiteBuffer>,
    /// For each bulge this update placed (index - `new_bulges_from`): its site and its
    /// paper-mode strength.
    pub(crate) bulge_sites: Vec<(Site, f64)>,
    pub(crate) affected: Vec<bool>,
    /// Per body primitive, whether its object keeps the last update's bulges this step (all
    /// false in a full bulge update; see `World::hold_bulges`); and `update_unheld`'s flags: of
    /// the held ones, whether a bulge of an object that does not hold reaches it (its seeds
    /// migrate again), then whether that moved its object out of its band.
    pub(crate) holds: Vec<bool>,
    pub(crate) held_reached: Vec<bool>,
    /// Each primitive's index once the bulges of the objects that do not hold are dropped
    /// (`NONE` for those; `update_unheld`).
    pub(crate) bulge_map: Vec<u32>,
    /// The first of the bulges this update placed (the ones before it are held objects').
    pub(crate) new_bulges_from: usize,
    /// The substep of the current step in which each body primitive's seeds last migrated.
    pub(crate) surfaced: Vec<u32>,
    /// For each bulge (index - bodies): whether it is new (second pass) or this correction pass
    /// changed its strength: the seeds it reaches migrate again.
    pub(crate) bulge_changed: Vec<bool>,
    /// For a correction pass, `(object id, new gain / last gain)` of each object whose gain it
    /// stepped, sorted by id (`migrate::Ctx::gain_ratios`).
    pub(crate) gain_ratios: Vec<(u32, f64)>,
    /// Bulges placed so far on each body primitive in this update (their id slot).
    pub(crate) bulge_slots: Vec<u32>,
    pub(crate) bulge_scratch: BulgeScratch,
    pub(crate) id_scratch: IdScratch,
    /// `rebuild_objects`' order of body primitives.
    pub(crate) object_order: Vec<u64>,
    /// The bulges on each body primitive (`count_bulges`).
    pub(crate) bulges_on: Vec<u32>,
    pub(crate) area_scratch: Boundaries,
    /// `couple_pieces`' buffers, one a task.
    pub(crate) coupling_tasks: Vec<Couplings>,
    /// `object_areas`' scratch and areas, one a task.
    pub(crate) area_tasks: Vec<(Boundaries, Vec<f64>)>,
    /// `hold_bulges`' buffers, one a task: an area's scratch and each object's verdict.
    pub(crate) hold_tasks: Vec<(Boundaries, Vec<bool>)>,
    pub(crate) snapshot: Snapshot,
    /// Snapshots taken so far (the guard's; `PrimOut::saved_in` names the one a primitive's
    /// saved seeds belong to).
    pub(crate) snapshots: u64,
}

impl World {
    /// Builds a world from a scene (checked first; nothing is built from an invalid scene).
    pub fn new(scene: &Scene, options: WorldOptions) -> Result<World, SceneError> {
        let mut scene = scene.clone();
        if let Some(n) = options.seeds {
            scene.seeds = n;
        }
        let origin = if scene.name.is_empty() { "scene".to_string() } else { scene.name.clone() };
        validate(&scene, &origin)?;
        let materials = scene.resolved_materials();
        let index_of = |name: &str| materials.iter().position(|m| m.name == name).expect("validated") as u16;
        let mut prims = Primitives::default();
        for (k, p) in scene.primitives.iter().enumerate() {
            let material = p.material.as_deref().map_or(0, index_of);
            let visible = radius_at_level(p.radius, 1.0, ISO);
            prims.push(Primitive {
                id: k as u32,
                pos: DVec2::new(p.pos.0, p.pos.1),
                vel: DVec2::new(p.vel.0, p.vel.1),
                mass: materials[material as usize].density * (visible / 40.0).powi(2),
                radius: p.radius,
                strength: 1.0,
                material,
                object: k as u32,
                bulge_of: NONE,
            });
        }
        let n_seeds = scene.seeds as usize;
        let bodies = prims.len();
        let seeds = (0..bodies)
            .flat_map(|i| {
                let r = 0.5 * prims.radius[i];
                std::iter::repeat_n(Seed { t: r, t0: r, t_eq: r, ..Default::default() }, n_seeds)
            })
            .collect();
        let mut w = World::assemble(scene, &origin, prims, bodies, seeds, options)?;
        // Settle the seeds and the initial objects (overlapping blendable primitives fuse)
        // without moving anything.
        for _ in 0..8 {
            let before = w.prims.object.clone();
            let mut m = StepMetrics::default();
            w.surface(false, 0.0, false, &mut m);
            if w.prims.object == before {
                break;
            }
        }
        w.init_rest_shares();
        let mut m = StepMetrics::default();
        if w.volume_active() {
            w.surface(true, 0.0, false, &mut m);
        }
        w.finish_step(&mut m, Instant::now());
        w.metrics = m;
        Ok(w)
    }

    /// Builds the world's structures around given primitives and seeds (bodies first), from a
    /// checked scene; nothing is stepped.
    pub(crate) fn assemble(scene: Scene, origin: &str, prims: Primitives, bodies: usize, seeds: Vec<Seed>, options: WorldOptions) -> Result<World, SceneError> {
        let materials = scene.resolved_materials();
        let index_of = |name: &str| materials.iter().position(|m| m.name == name).expect("validated") as u16;
        let pairs: Vec<_> = scene.rules.iter().map(|r| (index_of(&r.a) as usize, index_of(&r.b) as usize, r.blend)).collect();
        let blend = BlendTable::new(&materials, &pairs);
        let size = DVec2::new(scene.size.0, scene.size.1);
        let n_seeds = scene.seeds as usize;
        if options.threads > MAX_THREADS {
            return Err(SceneError::Invalid {
                origin: origin.to_string(),
                field: "threads".into(),
                msg: format!("{} is out of range: allowed 0..={MAX_THREADS} (0: one per core)", options.threads),
            });
        }
        let threads = if options.threads == 0 { rayon::current_num_threads().min(MAX_THREADS) } else { options.threads };
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().map_err(|e| SceneError::Invalid {
            origin: origin.to_string(),
            field: "threads".into(),
            msg: format!("cannot start {threads} worker threads: {e}"),
        })?;
        let mut w = World {
            obstacles: Obstacles::from_specs(&scene.obstacles, size),
            gravity: DVec2::new(scene.gravity.0, scene.gravity.1),
            dt: scene.dt,
            contact: scene.contact,
            solver: scene.solver,
            fusion_possible: blend.any_fusion(),
            materials,
            blend,
            next_object: prims.len() as u32,
            prims,
            bodies,
            seeds,
            n_seeds,
            axes: axes(n_seeds),
            size,
            grid: Grid::default(),
            bulge_grid: Grid::default(),
            closing: ClosingSpeeds::default(),
            nbrs: Neighbours::default(),
            nbrs_other: Neighbours::default(),
            outs: vec![PrimOut::default(); bodies],
            sectors: Vec::new(),
            task_bounds: Vec::new(),
            forces: vec![DVec2::ZERO; bodies],
            couplings: Couplings::default(),
            dv: Vec::new(),
            displacement: vec![DVec2::ZERO; bodies],
            core_rate: vec![0.0; bodies],
            uf: UnionFind::default(),
            objects: Vec::new(),
            contacts: Vec::new(),
            boundaries: std::sync::OnceLock::new(),
            boundary_scratch: Default::default(),
            metrics: StepMetrics::default(),
            step: 0,
            time: 0.0,
            pool: std::sync::Arc::new(pool),
            threads,
            awake: threads > 1 && std::thread::available_parallelism().is_ok_and(|n| n.get() >= threads),
            volume: scene.volume,
            mode: scene.volume.mode,
            fade_paper: (scene.volume.mode == VolumeMode::Paper) as u8 as f64,
            fade_controlled: (scene.volume.mode == VolumeMode::Controlled) as u8 as f64,
            rest_share: vec![0.0; bodies],
            controllers: Controllers::default(),
            sites: Vec::new(),
            site_tasks: Vec::new(),
            bulge_sites: Vec::new(),
            affected: vec![false; bodies],
            holds: vec![false; bodies],
            held_reached: vec![false; bodies],
            bulge_map: Vec::new(),
            new_bulges_from: bodies,
            surfaced: vec![0; bodies],
            bulge_changed: Vec::new(),
            gain_ratios: Vec::new(),
            bulge_slots: Vec::new(),
            bulge_scratch: BulgeScratch::default(),
            id_scratch: IdScratch::default(),
            object_order: Vec::new(),
            bulges_on: Vec::new(),
            area_scratch: Boundaries::default(),
            area_tasks: Vec::new(),
            hold_tasks: Vec::new(),
            coupling_tasks: Vec::new(),
            snapshot: Snapshot::default(),
            snapshots: 0,
            scene,
        };
        // the seeds' squashed counts and finiteness, as a migration would leave them (a loaded
        // state's frame reads them before any step)
        // (and each primitive's buffer for the guard's rollback, sized once: a step allocates none)
        for (o, seeds) in w.outs.iter_mut().zip(w.seeds.chunks(n_seeds)) {
            (o.squashed, o.finite, o.fan_area) = crate::migrate::seed_tally(seeds);
            o.saved = seeds.to_vec();
        }
        Ok(w)
    }

    /// Rebuilds the frame's derived data (objects, loops, contacts, metrics) from the state,
    /// without changing the state.
    pub(crate) fn refresh_frame(&mut self) {
        let mut m = StepMetrics { step: self.step, ..Default::default() };
        self.finish_step(&mut m, Instant::now());
        self.metrics = m;
    }

    /// Advances one step (one frame of `dt`) and returns its metrics. A step that fails (a
    /// non-finite value, an escape) is rolled back and retried with more substeps (see `guard`).
    pub fn step(&mut self) -> &StepMetrics {
        let (pool, awake) = (self.pool.clone(), self.awake);
        pool.install(|| crate::awake::with_a_worker_awake(awake, || self.step_in_pool()));
        &self.metrics
    }

    fn step_in_pool(&mut self) {
        let start = Instant::now();
        self.advance_fades();
        let (mut n, bounds) = self.choose_substeps();
        let mut snapshot = std::mem::take(&mut self.snapshot);
        self.take_snapshot(&mut snapshot);
        let mut event: Option<GuardEvent> = None;
        let mut m;
        let mut retries = 0;
        loop {
            m = StepMetrics { step: self.step + 1, ..Default::default() };
            let h = self.dt / n as f64;
            let update = self.volume_active();
            for k in 0..n {
                // the bulge update comes last: the step ends on the areas it put back
                let bulges = update && k + 1 == n;
                if k == 0 || bulges || !self.solver.reuse_surface {
                    let held = bulges && self.hold_bulges(&mut m);
                    if !held {
                        self.surface(bulges, self.solver.track, true, &mut m);
                    }
                    self.surfaced.fill(k);
                } else {
                    self.surface_moving(k, k + 1 == n, h, &mut m);
                }
                self.integrate(h, &mut m);
            }
            let Some((i, cause)) = self.fault() else {
                if let Some(e) = event.as_mut() {
                    e.recovered = true;
                }
                break;
            };
            let id = self.prims.id[i];
            self.restore_snapshot(&snapshot);
            retries += 1;
            event = Some(GuardEvent { primitive: id, cause, retries, recovered: false });
            if retries > MAX_RETRIES {
                self.stop_primitive(i);
                self.rebuild_objects();
                break;
            }
            n = (n * 4).min(1024);
        }
        self.snapshot = snapshot;
        m.substeps = n;
        m.bounds = bounds;
        m.guard = event;
        self.step += 1;
        self.time += self.dt;
        self.finish_step(&mut m, start);
        self.metrics = m;
    }

    /// With the experimental `solver.reuse_surface`, a substep between the step's first and its
    /// bulge update: the body primitives that may have come closer to anything they can touch
    /// than the unseen approach allowed (`UNSEEN_COMPRESSION`) since their seeds last migrated
    /// (their closing speed, see `closing`, times the time since) migrate again; the others keep
    /// their seeds, and their contact pieces are carried to where the primitives are (see
    /// `contact`). In the `last` substep a primitive whose centre moved more than a tenth of
    /// that since also migrates, so that the step's seeds, drawn from where its centre ends, lie
    /// near where they were found (a falling blob's clamped seeds would be drawn past the floor
    /// otherwise).
    fn surface_moving(&mut self, k: u32, last: bool, h: f64, m: &mut StepMetrics) {
        self.neighbours(m);
        let mut any = false;
        for i in 0..self.bodies {
            let approach = self.closing.speed[i] * h * (k - self.surfaced[i]) as f64;
            let limit = (self.solver.cfl * 0.5 * self.prims.radius[i]).min(UNSEEN_COMPRESSION * self.prims.radius[i] / MAX_SLOPE);
            let moved = (self.prims.pos[i] - self.outs[i].contacts.at).length();
            self.affected[i] = approach > limit || (last && moved > 0.1 * limit);
            if self.affected[i] {
                self.surfaced[i] = k;
                any = true;
            }
        }
        if any {
            let pass = if self.prims.len() > self.bodies { Pass::WithBulges } else { Pass::BulgeFree };
            self.migrate(pass, Subset::Affected, self.solver.track, true, true, m);
            self.influence(m);
        }
    }

    /// Lets the surface settle where the primitives are, without moving them or advancing time:
    /// one surface update (with the bulge update when volume preservation is on). Used by
    /// experiments that prescribe positions.
    pub fn relax(&mut self) -> &StepMetrics {
        // inside the pool, as a step: each parallel phase's install is then a call, where from
        // outside it hands the phase to the pool and waits (one surface update of the report's
        // pressed blob took 0.030 ms so, against 0.002)
        let pool = self.pool.clone();
        pool.install(|| self.relax_in_pool());
        &self.metrics
    }

    /// The reference quadrature of each object's area (`area::reference_areas`), in the frame's
    /// object order, on the world's threads.
    pub fn reference_areas(&self) -> Vec<f64> {
        self.pool.install(|| crate::area::reference_areas(&self.frame()))
    }

    fn relax_in_pool(&mut self) {
        let start = Instant::now();
        let mut m = StepMetrics { step: self.step, ..Default::default() };
        self.advance_fades();
        self.surface(self.volume_active(), 0.0, false, &mut m);
        // the frame's contact forces, as the next substep would start with
        self.contact_forces();
        self.finish_step(&mut m, start);
        self.metrics = m;
    }

    /// Switches volume preservation; the bulges of the old mode fade out and those of the new
    /// one fade in over `volume.fade_time`.
    pub fn set_volume_mode(&mut self, mode: VolumeMode) {
        self.mode = mode;
    }

    pub fn volume_mode(&self) -> VolumeMode {
        self.mode
    }

    fn advance_fades(&mut self) {
        let rate = if self.volume.fade_time > 0.0 { self.dt / self.volume.fade_time } else { 1.0 };
        let toward = |x: f64, on: bool| if on { (x + rate).min(1.0) } else { (x - rate).max(0.0) };
        self.fade_paper = toward(self.fade_paper, self.mode == VolumeMode::Paper);
        self.fade_controlled = toward(self.fade_controlled, self.mode == VolumeMode::Controlled);
    }

    /// Whether bulges exist or may be placed this step.
    fn volume_active(&self) -> bool {
        self.fade_paper > 0.0 || self.fade_controlled > 0.0 || self.prims.len() > self.bodies
    }

    /// One surface update: neighbours, seed migration (with the bulge update when asked),
    /// influence graph. `track` is the migrations' tracking step (`solver.track` in a step, 0
    /// to converge fully); in the bulge update the second pass (bulges just placed) and the
    /// correction passes track too. (Tracking the second pass saves a quarter of
    /// `funnel-36-high`'s evaluations in `controlled` mode with the same distribution of area
    /// errors. Session 4 found that tracking the corrections as well saved 4% more and
    /// doubled the worst single-step area error, 1.7% to 3.3%; under session 12's implicit
    /// step it saves 16% of `funnel-36-high`'s evaluations over 900 steps with a worst step of
    /// 0.96% against 1.23%, and a quarter of the landing `rain-1000`'s: a tracked seed lies
    /// within about `|h''/h'| track^2 / 2`, 1e-5 R, of its root, far below what moves an area
    /// by `volume.tolerance`.) In a `substep` of a step (not a bulge update), a seed whose
    /// root is rigid keeps it (see `migrate`).
    fn surface(&mut self, bulge_update: bool, track: f64, substep: bool, m: &mut StepMetrics) {
        if bulge_update {
            let (t, evals) = (Instant::now(), m.field_evals);
            self.prims.truncate(self.bodies);
            self.holds.clear();
            self.holds.resize(self.bodies, false);
            self.neighbours(m);
            self.migrate(Pass::BulgeFree, Subset::All, track, substep, false, m);
            self.place_bulges(track, m);
            self.contact_outputs(m);
            m.phase_ms.update += ms(t);
            m.update_evals += m.field_evals - evals;
        } else {
            self.neighbours(m);
            let pass = if self.prims.len() > self.bodies { Pass::WithBulges } else { Pass::BulgeFree };
            self.migrate(pass, Subset::All, track, substep, true, m);
        }
        self.influence(m);
    }

    /// The read-only view of the current state. The first call after a step builds the
    /// frame's outline (`boundaries`); later ones read it.
    pub fn frame(&self) -> Frame<'_> {
        Frame {
            step: self.step,
            time: self.time,
            size: self.size,
            primitives: &self.prims,
            bodies: self.bodies,
            seeds: &self.seeds,
            seeds_per_primitive: self.n_seeds,
            axes: &self.axes,
            objects: &self.objects,
            contacts: &self.contacts,
            boundaries: self.boundaries.get_or_init(|| self.build_boundaries()),
            obstacles: &self.obstacles,
            materials: &self.materials,
            metrics: &self.metrics,
        }
    }

    pub fn scene(&self) -> &Scene {
        &self.scene
    }

    pub fn threads(&self) -> usize {
        self.threads
    }

    pub fn step_count(&self) -> u64 {
        self.step
    }

    /// Replaces the numerical parameters (root finder, tolerance, substep bounds).
    pub fn set_solver(&mut self, solver: SolverParams) {
        self.solver = solver;
    }

    /// `|G - Iso|` at every valid seed that ended on a root (not clamped, collapsed or at the
    /// radius of influence), for the primitives where they are now: meaningful right after
    /// `relax`, before anything moves.
    pub fn seed_residuals(&self) -> Vec<f64> {
        let n = self.n_seeds;
        let mut out = Vec::new();
        let mut near = Vec::new();
        for i in 0..self.bodies {
            crate::sector::gather(&self.prims, self.nbrs.of(i), i, &mut near);
            for k in 0..n {
                let s = &self.seeds[i * n + k];
                if s.flags & (crate::state::flags::CLAMPED | crate::state::flags::COLLAPSED | crate::state::flags::AT_MAX) != 0 {
                    continue;
                }
                let u = self.axes[k];
                let (h, _, _) = crate::field::seed_sample(&near, self.prims.pos[i] + u * s.t, u);
                out.push(h.abs());
            }
        }
        out
    }

    /// Overwrites a primitive's centre and velocity (drag, tests, prescribed motion). Values that
    /// are not finite, or a centre outside the box when it has walls, are refused (false).
    pub fn set_motion(&mut self, i: usize, pos: DVec2, vel: DVec2) -> bool {
        let inside = self.obstacles.walls.is_none_or(|w| pos.x >= 0.0 && pos.y >= 0.0 && pos.x <= w.x && pos.y <= w.y);
        if i >= self.bodies || !pos.is_finite() || !vel.is_finite() || !inside {
            return false;
        }
        self.prims.pos[i] = pos;
        self.prims.vel[i] = vel;
        // its bulges stay where they were until the next bulge update: its seeds' roots move
        for s in &mut self.seeds[i * self.n_seeds..(i + 1) * self.n_seeds] {
            s.flags &= !crate::state::flags::KEPT_ROOTS;
        }
        self.outs[i].lone = false;
        true
    }

    /// The step's substeps, and what each bound asked for.
    fn choose_substeps(&mut self) -> (u32, SubstepBounds) {
        let h = self.dt;
        // the closing speeds set the stiffness bound, and with `reuse_surface` which primitives
        // migrate between the step's first substep and its last
        if self.scene.substeps.is_none() || self.solver.reuse_surface {
            self.closing.update(&self.prims, self.bodies, &self.obstacles, self.size, h);
        }
        if let Some(n) = self.scene.substeps {
            return (n, SubstepBounds::default());
        }
        let (kc, lambda) = (self.contact.stiffness, self.contact.damping);
        let mut rate2: f64 = 0.0;
        let mut damp: f64 = 0.0;
        let mut cfl_rate: f64 = 0.0;
        for o in &self.objects {
            for &i in &o.bodies {
                let i = i as usize;
                let mat = &self.materials[self.prims.material[i] as usize];
                let m = self.prims.mass[i];
                let multi = o.bodies.len() > 1;
                let k_contact = 4.0 * MAX_SLOPE * kc * (1.0 + lambda * self.closing.speed[i]);
                let k = k_contact + if multi { 6.0 * (1.0 + CORE_STIFFNESS) * mat.cohesion.stiffness } else { 0.0 };
                rate2 = rate2.max(k / m + self.core_rate[i]);
                let c = kc * lambda * self.outs[i].load + if multi { 6.0 * mat.cohesion.damping } else { 0.0 };
                damp = damp.max(c / m);
                // `speed` holds the obstacles' approach too, so toward an obstacle the smaller of
                // the two fractions holds
                let half = 0.5 * self.prims.radius[i];
                cfl_rate = cfl_rate.max(self.closing.speed[i] / (self.solver.cfl * half)).max(self.closing.wall[i] / (self.solver.cfl_obstacle * half));
            }
        }
        if self.solver.implicit {
            // the stiff forces are the solve's: only the CFL bound is left
            (rate2, damp) = (0.0, 0.0);
        }
        let n_stiff = (h * rate2.sqrt() / self.solver.omega_h).ceil();
        // symplectic Euler with explicit damping is stable for (h omega)^2 + 2 h gamma <= 4;
        // the damping bound keeps that within DAMPED_BUDGET, with omega the stiffness bound's
        let (hg, hw2) = (h * damp, h * h * rate2);
        let n_damp = ((hg + (hg * hg + DAMPED_BUDGET * hw2).sqrt()) / DAMPED_BUDGET).ceil();
        let n_cfl = (h * cfl_rate).ceil();
        let n = n_stiff.max(n_damp).max(n_cfl).max(1.0);
        // (`as` saturates: an infinite bound reads u32::MAX, and the cap above takes it)
        let bounds = SubstepBounds { stiffness: n_stiff as u32, damping: n_damp as u32, cfl: n_cfl as u32 };
        ((n.min(self.solver.max_substeps as f64)) as u32, bounds)
    }

    fn neighbours(&mut self, m: &mut StepMetrics) {
        let t = Instant::now();
        // lists with bulges and lists without are kept apart, so the bulge update's bulge-free
        // pass reuses its own lists (the lists with bulges are rebuilt after it: the new bulges
        // come in the order of their sites' losses, and seldom at the same index)
        if self.nbrs.holds_bulges() != (self.prims.len() > self.bodies) {
            std::mem::swap(&mut self.nbrs, &mut self.nbrs_other);
        }
        let prims = &self.prims;
        if !self.nbrs.refresh(&prims.pos, &prims.radius, &prims.object, self.bodies) {
            let r_max = prims.radius.iter().copied().fold(0.0, f64::max);
            let skin = SKIN * r_max;
            let margin = DVec2::splat(r_max);
            let (cell, bodies) = ((2.0 * r_max + skin).max(1.0), self.bodies);
            // lists with bulges: the bodies' pairs from the bulge-free lists where they still
            // hold them with half their skin or more, and only the bulges searched
            let slack = if prims.len() > bodies {
                let b = ..bodies;
                // (sorted again if a fusion changed their order; where they no longer hold the
                // pairs, `slack` finds none)
                self.nbrs_other.refresh(&prims.pos[b], &prims.radius[b], &prims.object[b], bodies);
                self.nbrs_other.slack(&prims.pos[b], &prims.radius[b], &prims.object[b], bodies).filter(|&s| s >= 0.5 * skin)
            } else {
                None
            };
            if let Some(slack) = slack {
                self.bulge_grid.rebuild(&prims.pos[bodies..], -margin, self.size + margin, cell);
                let (nbrs, other, grid) = (&mut self.nbrs, &self.nbrs_other, &self.bulge_grid);
                self.pool.install(|| nbrs.merge_bulges(other, grid, &prims.pos, &prims.radius, &prims.object, bodies, slack));
            } else {
                self.grid.rebuild(&prims.pos, -margin, self.size + margin, cell);
                let (nbrs, grid) = (&mut self.nbrs, &self.grid);
                self.pool.install(|| nbrs.rebuild(grid, &prims.pos, &prims.radius, &prims.object, bodies, skin));
            }
            m.neighbour_rebuilds += 1;
        }
        m.phase_ms.neighbours += ms(t);
    }

    /// Migrates the seeds of `subset`; with `pieces` false their contact pieces are left to
    /// `contact_outputs`. Returns the field evaluations it made (also counted in `m`).
    #[allow(clippy::too_many_arguments)]
    fn migrate(&mut self, pass: Pass, subset: Subset, track: f64, reuse: bool, pieces: bool, m: &mut StepMetrics) -> u64 {
        let t = Instant::now();
        self.each_body(Job::Migrate { pass, subset }, track, reuse, pieces);
        let (n, mut evals) = (self.n_seeds, 0);
        for (i, o) in self.outs.iter().enumerate() {
            if subset == Subset::All || self.affected[i] {
                evals += o.evals as u64;
                m.evals_per_seed_max = m.evals_per_seed_max.max(o.max_evals);
                m.seed_migrations += (n - o.kept as usize) as u64;
                m.seeds_kept += o.kept as u64;
            }
        }
        m.field_evals += evals;
        m.phase_ms.migrate += ms(t);
        evals
    }

    /// The contact pieces of the body primitives whose last migration left them for later (the
    /// passes of a bulge update: `migrate::Ctx::pieces`), from their seeds as the update ends.
    fn contact_outputs(&mut self, m: &mut StepMetrics) {
        let t = Instant::now();
        self.each_body(Job::Pieces, 0.0, false, true);
        m.phase_ms.migrate += ms(t);
    }

    /// Runs `job` on the body primitives in parallel: tasks of consecutive primitives cut to
    /// about equal work (`tasks`), each with one sector scratch (its buffers settle at the
    /// largest neighbourhood of its primitives instead of growing per primitive). Each primitive
    /// writes only its own seeds and output. A pass over every primitive weighs each by what
    /// its last migration did (evaluations and seeds migrated, plus its fixed share; a lone one,
    /// whose pass writes nothing, next to nothing), one over a
    /// subset by whether it is in it: cut by length, the pile's primitives bunched in one or
    /// two tasks and the landing's correction passes ran on one thread (session 21).
    fn each_body(&mut self, job: Job, track: f64, reuse: bool, pieces: bool) {
        let ctx = Ctx {
            prims: &self.prims,
            nbrs: &self.nbrs,
            axes: &self.axes,
            obstacles: &self.obstacles,
            blend: &self.blend,
            tolerance: self.solver.tolerance,
            method: self.solver.root,
            track,
            fusion: self.fusion_possible,
            reuse: reuse && self.solver.keep_rigid_roots,
            pieces,
            carry_pieces: self.solver.reuse_surface,
            bodies: self.bodies,
            changed: if matches!(job, Job::Migrate { subset: Subset::ReachedByChangedBulges, .. }) { &self.bulge_changed } else { &[] },
            gains: self.fade_controlled > 0.0 && matches!(job, Job::Migrate { subset: Subset::ReachedByChangedBulges, .. }),
            snapshot: self.snapshots,
            gain_ratios: if matches!(job, Job::Migrate { pass: Pass::Correction, .. }) { &self.gain_ratios } else { &[] },
        };
        let n = self.n_seeds;
        let (affected, outs) = (&self.affected, &mut self.outs);
        // about eight tasks a thread (a pass over every primitive: ranges of at most 64
        // primitives), one on one thread (cut without weighing)
        let tasks = match job {
            _ if self.threads == 1 => 1,
            Job::Migrate { subset: Subset::All, .. } => self.bodies.div_ceil(self.bodies.div_ceil(8 * self.threads).clamp(1, 64)),
            _ => 8 * self.threads,
        };
        match job {
            Job::Migrate { subset: Subset::All, .. } => tasks::cut(&mut self.task_bounds, self.bodies, tasks, |i| if outs[i].lone { 1 } else { 8 + outs[i].evals as u64 + (n as u64 - outs[i].kept as u64) }),
            Job::Migrate { .. } => tasks::cut(&mut self.task_bounds, self.bodies, tasks, |i| affected[i] as u64),
            Job::Pieces => tasks::cut(&mut self.task_bounds, self.bodies, tasks, |i| outs[i].pieces_due as u64),
        }
        let bounds = &self.task_bounds;
        if self.sectors.len() < bounds.len() - 1 {
            self.sectors.resize_with(bounds.len() - 1, Default::default);
        }
        let (seeds, sectors) = (&mut self.seeds, &mut self.sectors);
        self.pool.install(|| {
            tasks::run(bounds, n, seeds, outs, sectors, &|first, s: &mut [Seed], o: &mut [PrimOut], sc: &mut Scratch| {
                for (k, (s, o)) in s.chunks_mut(n).zip(o.iter_mut()).enumerate() {
                    let i = first + k;
                    match job {
                        Job::Migrate { pass, subset } if subset == Subset::All || affected[i] => migrate_primitive(&ctx, i, s, o, sc, pass),
                        Job::Pieces if o.pieces_due => contact_output(&ctx, i, s, o, &mut sc.sectors),
                        _ => {}
                    }
                }
            });
        });
    }

    /// Every object's boundary loops, in the order of `objects`: built in tasks (`in_tasks`) and
    /// appended in order (the loops, points and areas of one object after another, whatever the
    /// thread count), into the last outline's buffers.
    fn build_boundaries(&self) -> Boundaries {
        let (prims, seeds, axes, n, objects) = (&self.prims, &self.seeds, &self.axes, self.n_seeds, &self.objects);
        // a panic elsewhere while the lock was held left nothing half-built: the buffers are
        // cleared before use
        let mut scratch = self.boundary_scratch.lock().unwrap_or_else(|e| e.into_inner());
        let (out, tasks) = &mut *scratch;
        let built = in_tasks(&self.pool, self.threads, objects.len(), tasks, |range, b| {
            b.rebuild(prims, seeds, n, axes, objects[range].iter().map(|o| (o.id, &o.bodies[..])));
        });
        let mut outline = std::mem::take(out);
        outline.points.clear();
        outline.loops.clear();
        for b in built {
            outline.append(b);
        }
        outline
    }

    /// The seed estimate of the area of the object of body primitives `bodies`
    /// (`Boundaries::object_area`, built in `scratch`): for one primitive whose seeds are all
    /// valid, the area its last migration left (`PrimOut::fan_area`, the same bits), without
    /// reading its seeds again (in the falling `rain-4000` the objects' areas read 13 MB of seeds
    /// a step).
    fn object_area(&self, scratch: &mut Boundaries, bodies: &[u32]) -> f64 {
        match bodies {
            &[i] if !self.outs[i as usize].fan_area.is_nan() => self.outs[i as usize].fan_area,
            _ => scratch.object_area(&self.prims, &self.seeds, self.n_seeds, &self.axes, bodies),
        }
    }

    /// Every object's area, the sum of its loops' (`Boundaries::object_area`, the loops
    /// `build_boundaries` would make for it), measured in tasks (`in_tasks`).
    fn measure_object_areas(&mut self) {
        let mut tasks = std::mem::take(&mut self.area_tasks);
        let this = &*self;
        let measured = in_tasks(&this.pool, this.threads, this.objects.len(), &mut tasks, |range, (b, areas)| {
            areas.clear();
            areas.extend(this.objects[range].iter().map(|o| this.object_area(b, &o.bodies)));
        });
        for (o, &area) in self.objects.iter_mut().zip(measured.iter().flat_map(|(_, areas)| areas)) {
            o.area = area;
        }
        self.area_tasks = tasks;
    }

    fn init_rest_shares(&mut self) {
        let n = self.n_seeds;
        for o in &self.objects {
            if o.bodies.len() == 1 {
                let i = o.bodies[0] as usize;
                let r = radius_at_level(self.prims.radius[i], self.prims.strength[i], ISO);
                self.rest_share[i] = std::f64::consts::PI * r * r;
            } else {
                let area = self.area_scratch.object_area(&self.prims, &self.seeds, n, &self.axes, &o.bodies);
                for &i in &o.bodies {
                    self.rest_share[i as usize] = area * self.prims.mass[i as usize] / o.mass;
                }
            }
        }
    }

    fn influence(&mut self, m: &mut StepMetrics) {
        let t = Instant::now();
        let before = self.objects.len();
        // over the body primitives: the edges and fusions name bodies, and a bulge joins its
        // parent's component alone, under the parent's root (a union by size of it and the
        // parent's tree, ties to the smaller index, keeps that root), so its object is its
        // parent's; in the votes it counts with its parent (`assign_object_ids`). (Until session
        // 36 the union-find, the votes and `rebuild_objects` took the bulges in one by one: at
        // rest `funnel-36-high` has 189 bulges on 36 bodies, and 2% of its step went to them.)
        self.uf.reset(self.bodies);
        for (i, o) in self.outs.iter().enumerate() {
            for &j in o.edges.iter().chain(o.fuse.iter()) {
                self.uf.union(i as u32, j);
            }
        }
        let mut fused_pairs = 0;
        for o in &self.outs {
            fused_pairs += o.fuse.len() as u32;
        }
        self.count_bulges();
        let count = assign_object_ids(&mut self.uf, &mut self.prims.object[..self.bodies], &self.bulges_on, &mut self.next_object, &mut self.id_scratch);
        let (object, bulge_of) = (&mut self.prims.object, &self.prims.bulge_of);
        for b in self.bodies..object.len() {
            object[b] = object[bulge_of[b] as usize];
        }
        if fused_pairs > 0 && count < before {
            m.fusions += (before - count) as u32;
        }
        if count > before && before > 0 {
            m.splits += (count - before) as u32;
        }
        self.rebuild_objects();
        m.phase_ms.influence += ms(t);
    }

    /// Evaluates every body primitive's contact pieces where the primitives are (eq. [6]).
    fn contact_forces(&mut self) {
        let (prims, kc, lambda) = (&self.prims, self.contact.stiffness, self.contact.damping);
        self.pool.install(|| {
            self.outs.par_iter_mut().enumerate().for_each(|(i, o)| {
                o.reactions.clear();
                o.force = o.contacts.evaluate(prims, i, kc, lambda, &mut o.reactions);
            })
        });
    }

    fn integrate(&mut self, h: f64, m: &mut StepMetrics) {
        let t = Instant::now();
        self.contact_forces();
        for i in 0..self.bodies {
            self.forces[i] = self.outs[i].force;
        }
        for o in &self.outs {
            for &(j, f) in &o.reactions {
                self.forces[j as usize] += f;
            }
        }
        let implicit = self.solver.implicit;
        let mut couplings = std::mem::take(&mut self.couplings);
        couplings.clear();
        if implicit {
            self.couple_pieces(&mut couplings);
        }
        m.phase_ms.forces += ms(t);
        if self.objects.len() > 1 {
            let t = Instant::now();
            crate::core::add_core(&self.prims, self.bodies, &self.nbrs, self.contact.stiffness, &mut self.forces, &mut self.core_rate, implicit.then_some(&mut couplings));
            m.phase_ms.forces += ms(t);
        }
        if self.objects.iter().any(|o| o.bodies.len() > 1) {
            let t = Instant::now();
            add_cohesion(&self.prims, self.bodies, &self.nbrs, &self.materials, &mut self.forces, implicit.then_some(&mut couplings));
            m.phase_ms.cohesion += ms(t);
        }
        let t = Instant::now();
        let g = self.gravity;
        let bodies = self.bodies;
        let mut dv = std::mem::take(&mut self.dv);
        if implicit {
            let its = couplings.solve(&self.prims.mass[..bodies], &self.prims.vel[..bodies], &self.forces, g, h, &mut dv);
            m.solve_iterations = m.solve_iterations.max(its);
        } else {
            dv.clear();
            dv.extend(self.forces.iter().zip(&self.prims.mass).map(|(&f, &mass)| (f * (1.0 / mass) + g) * h));
        }
        self.couplings = couplings;
        let sweep = !self.obstacles.is_empty();
        for (i, &dv) in dv.iter().enumerate() {
            let mut v = self.prims.vel[i] + dv;
            let from = self.prims.pos[i];
            let mut to = from + v * h;
            if sweep {
                to = self.obstacles.sweep(from, to, CLEARANCE * self.prims.radius[i], &mut v);
            }
            self.prims.vel[i] = v;
            self.prims.pos[i] = to;
            self.displacement[i] = to - from;
        }
        for b in self.bodies..self.prims.len() {
            let p = self.prims.bulge_of[b] as usize;
            self.prims.pos[b] += self.displacement[p];
            self.prims.vel[b] = self.prims.vel[p];
        }
        self.dv = dv;
        m.phase_ms.integrate += ms(t);
    }

    /// The contact pieces' couplings for the implicit solve, primitive after primitive (their
    /// stiffness and damping as `contact_forces` left them; their members are bodies, each with
    /// its bulges' share, see `Pieces::push_object`). Made in tasks (`in_tasks`), one buffer
    /// each, appended in order: the couplings of one primitive after another, whatever the thread
    /// count.
    fn couple_pieces(&mut self, couplings: &mut Couplings) {
        let outs = &self.outs;
        let made = in_tasks(&self.pool, self.threads, self.bodies, &mut self.coupling_tasks, |range, buffer| {
            buffer.clear();
            for i in range {
                for p in &outs[i].contacts.pieces {
                    let members = outs[i].contacts.members(p).iter().filter(|&&(_, fj)| fj > 0.0).map(|&(j, fj)| (j, fj / p.field));
                    let members = if let Touching::Object(_) = p.with { Some(members) } else { None };
                    buffer.push(i, p.normal, p.kappa, p.delta, members.into_iter().flatten());
                }
            }
        });
        for buffer in made {
            couplings.append(buffer);
        }
    }

    /// Counts the bulges on each body primitive into `bulges_on`.
    fn count_bulges(&mut self) {
        self.bulges_on.clear();
        self.bulges_on.resize(self.bodies, 0);
        for (b, &parent) in self.prims.bulge_of.iter().enumerate().skip(self.bodies) {
            debug_assert_eq!(self.prims.object[b], self.prims.object[parent as usize], "a bulge of another object than its parent's");
            self.bulges_on[parent as usize] += 1;
        }
    }

    /// Rebuilds `objects` from the body primitives' object ids (a bulge counts in its parent's
    /// object), reusing the entries (and their lists' memory) that are already there.
    fn rebuild_objects(&mut self) {
        self.count_bulges();
        let order = &mut self.object_order;
        order.clear();
        // (object, index) packed in one key, unique: the unstable sort orders as a stable one
        // would; a bulge is of its parent's object and counts there (`bulges_on`)
        order.extend(self.prims.object[..self.bodies].iter().enumerate().map(|(i, &o)| (o as u64) << 32 | i as u64));
        order.sort_unstable();
        let mut count = 0;
        for &key in order.iter() {
            let (id, i) = ((key >> 32) as u32, (key & 0xffff_ffff) as usize);
            if count == 0 || self.objects[count - 1].id != id {
                let fresh = ObjectInfo {
                    id,
                    material: self.prims.material[i],
                    bodies: Vec::new(),
                    bulges: 0,
                    area: 0.0,
                    rest_area: 0.0,
                    mass: 0.0,
                    centre: DVec2::ZERO,
                    velocity: DVec2::ZERO,
                };
                match self.objects.get_mut(count) {
                    Some(o) => {
                        let mut bodies = std::mem::take(&mut o.bodies);
                        bodies.clear();
                        *o = ObjectInfo { bodies, ..fresh };
                    }
                    None => self.objects.push(fresh),
                }
                count += 1;
            }
            let o = &mut self.objects[count - 1];
            o.bodies.push(i as u32);
            o.bulges += self.bulges_on[i];
            o.rest_area += self.rest_share[i];
            o.mass += self.prims.mass[i];
            o.centre += self.prims.pos[i] * self.prims.mass[i];
            o.velocity += self.prims.vel[i] * self.prims.mass[i];
        }
        self.objects.truncate(count);
        for o in &mut self.objects {
            if o.mass > 0.0 {
                o.centre /= o.mass;
                o.velocity /= o.mass;
            }
        }
    }

    fn finish_step(&mut self, m: &mut StepMetrics, start: Instant) {
        self.rebuild_objects();
        let t = Instant::now();
        // the last outline's buffers wait for the next frame's
        if let Some(outline) = self.boundaries.take() {
            self.boundary_scratch.get_mut().unwrap_or_else(|e| e.into_inner()).0 = outline;
        }
        self.measure_object_areas();
        m.phase_ms.boundary += ms(t);
        // contacts of the last substep, per (object, what it touches): object by object (sorted
        // by id, each with its bodies in index order), each piece summed into its object's entry
        // for what it touches in the order the pieces came in, and each object's entries sorted
        // by what they touch (unique keys). Until session 13 one sort of every piece by (object,
        // touching, index) did this, 3.5% of a resting `funnel-36-high` step's instructions, and
        // until session 32 a sort of each object's pieces by (touching, index): the order, and so
        // every sum, is the same. (A piece mostly touches what the piece before it touched: the
        // last entry is tried first.)
        self.contacts.clear();
        for o in &self.objects {
            let first = self.contacts.len();
            let mut last = first;
            for &i in &o.bodies {
                for p in &self.outs[i as usize].contacts.pieces {
                    let same = |c: &Contact| c.with == p.with;
                    let at = if self.contacts.get(last).is_some_and(same) { Some(last) } else { self.contacts[first..].iter().position(same).map(|k| first + k) };
                    match at {
                        Some(k) => {
                            let c = &mut self.contacts[k];
                            c.force += p.force;
                            c.max_compression = c.max_compression.max(p.compression);
                            c.seeds += 1;
                            last = k;
                        }
                        None => {
                            last = self.contacts.len();
                            self.contacts.push(Contact { object: o.id, with: p.with, force: p.force, max_compression: 0.0f64.max(p.compression), seeds: 1 });
                        }
                    }
                }
            }
            self.contacts[first..].sort_unstable_by_key(|c| c.with);
        }
        let objects = &self.objects;
        self.controllers.retain(|id| objects.binary_search_by_key(&id, |o| o.id).is_ok());
        m.bulges = self.prims.len() - self.bodies;
        m.area_error_max = self.objects.iter().filter(|o| o.rest_area > 0.0).map(|o| (o.area / o.rest_area - 1.0).abs()).fold(0.0, f64::max);
        // each primitive's migration counts its own (a pass over all 240,000 seeds of a rain of
        // 4,000 blobs took 0.9 ms of its 30 ms falling step)
        m.squashed_seeds = self.outs.iter().map(|o| o.squashed as usize).sum();
        m.objects = self.objects.len();
        m.contacts = self.contacts.len();
        m.evals_per_seed_mean = if m.seed_migrations > 0 { m.field_evals as f64 / m.seed_migrations as f64 } else { 0.0 };
        m.kinetic_energy = (0..self.bodies).map(|i| 0.5 * self.prims.mass[i] * self.prims.vel[i].length_squared()).sum();
        m.step_ms = ms(start);
    }

    /// A hash of the exact bits of the state (step count, every centre, velocity, object id and
    /// seed distance): equal hashes mean bit-identical runs.
    pub fn state_hash(&self) -> u64 {
        let mut h = crate::hash::Fnv::default();
        h.u64(self.step);
        for i in 0..self.prims.len() {
            h.u32(self.prims.id[i]);
            h.vec(self.prims.pos[i]);
            h.vec(self.prims.vel[i]);
            h.f64(self.prims.strength[i]);
            h.u32(self.prims.object[i]);
        }
        for s in &self.seeds {
            h.f64(s.t);
            h.u64(s.flags as u64);
        }
        h.finish()
    }

    /// Whether every position, velocity and seed is finite.
    pub fn is_finite(&self) -> bool {
        self.prims.pos.iter().chain(self.prims.vel.iter()).all(|v| v.is_finite()) && self.seeds.iter().all(|s| s.t.is_finite() && s.c.is_finite())
    }

    /// Number of primitives whose centre is outside the box.
    pub fn escaped(&self) -> usize {
        self.prims.pos.iter().filter(|p| !(p.x >= 0.0 && p.y >= 0.0 && p.x <= self.size.x && p.y <= self.size.y)).count()
    }

    /// Total momentum of the body primitives.
    pub fn momentum(&self) -> DVec2 {
        (0..self.bodies).map(|i| self.prims.vel[i] * self.prims.mass[i]).sum()
    }
}

/// The items (primitives or objects) a task of `in_tasks` takes (the bulge update's sites and
/// areas, the contact pieces' couplings, the frame's boundaries): about
/// eight tasks a thread, of at least `MIN_PER_TASK` and at most 64 items; all of them (one task,
/// on the calling thread) where fewer than two such tasks would come.
fn task_size(len: usize, threads: usize) -> usize {
    if len < 2 * MIN_PER_TASK {
        return len.max(1);
    }
    len.div_ceil(8 * threads).clamp(MIN_PER_TASK, 64)
}

/// Runs `job` over the items `0..len` in tasks of consecutive items (`task_size`), each with its
/// own scratch from `scratch` (grown as needed and kept, so the steady step does not allocate):
/// in parallel on `pool`, or on the calling thread where there is one task. Returns the tasks'
/// scratches in the order of their items, for the caller to read or append.
fn in_tasks<'s, S: Send + Default>(pool: &rayon::ThreadPool, threads: usize, len: usize, scratch: &'s mut Vec<S>, job: impl Fn(std::ops::Range<usize>, &mut S) + Sync) -> &'s [S] {
    let per = task_size(len, threads);
    let tasks = len.div_ceil(per);
    if scratch.len() < tasks {
        scratch.resize_with(tasks, Default::default);
    }
    let scratch = &mut scratch[..tasks];
    match scratch {
        [] => {}
        [one] => job(0..len, one),
        _ => pool.install(|| scratch.par_iter_mut().enumerate().for_each(|(c, s)| job(c * per..((c + 1) * per).min(len), s))),
    }
    scratch
}

/// The fewest items a task of `task_size` takes: an object's area takes about a microsecond, and
/// `funnel-36-high`'s 36 objects in 3 tasks took no less time on 2 threads than on one (the
/// update's area work over 240 steps: 12.1 ms against 11.3).
const MIN_PER_TASK: usize = 32;

fn ms(t: Instant) -> f64 {
    t.elapsed().as_secs_f64() * 1e3
}

#[cfg(test)]
mod jacobian_check;
