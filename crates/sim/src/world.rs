//! The world and its step: scene -> `World::step()` -> read-only `Frame`.
//!
//! One step is one frame of simulated time (`scene.dt`, 1/60 s by default), made of substeps.
//! Each substep:
//! 1. rebuilds the uniform grid and the neighbour lists;
//! 2. migrates every seed (in parallel, one primitive per task) and sums the reactions of the
//!    squashed seeds;
//! 3. rebuilds the influence graph from the invalidation and fusion edges (objects);
//! 4. adds gravity and cohesion, and integrates with symplectic Euler, sweeping each centre
//!    against the obstacles so that none can tunnel.
//!
//! Substeps: symplectic Euler is stable for `omega h < 2`. Each step takes
//! `n = max(n_stiff, n_damp, n_cfl)` substeps (capped by `solver.max_substeps`):
//! - `n_stiff = ceil(h omega_max / solver.omega_h)`, with `omega_max^2 = max_i k_i / m_i`; the
//!   contact stiffness bound is `k_contact = 4 MAX_SLOPE k_c (1 + lambda v_max)` (a squashed seed
//!   pushes with `k_c |grad F| delta w`, `|grad F| <= MAX_SLOPE / R`, the contact length is at most
//!   the diameter `R`, and both objects' seeds push the reduced mass `m/2`), and cohesion adds
//!   `6 (1 + CORE_STIFFNESS) k_coh` (six neighbours in a packed object) to primitives of objects
//!   with several of them;
//! - `n_damp = ceil(h max_i (k_c lambda L_i + 6 c_coh) / m_i)`, `L_i` the contact load
//!   `sum (-c) w` of the last substep (explicit damping is stable for `h c / m < 2`; this keeps 1);
//! - `n_cfl = ceil(h v_max / (solver.cfl r_min))`: no centre moves more than a quarter of its
//!   visible radius in a substep.

use std::time::Instant;

use glam::DVec2;
use rayon::prelude::*;

use crate::boundary::Boundaries;
use crate::cohesion::{add_cohesion, CORE_STIFFNESS};
use crate::frame::{Contact, Frame, ObjectInfo, StepMetrics};
use crate::grid::{Grid, Neighbours};
use crate::influence::{assign_object_ids, UnionFind};
use crate::kernel::{radius_at_level, ISO, MAX_SLOPE};
use crate::material::{BlendTable, Material};
use crate::migrate::{migrate_primitive, Ctx, PrimOut, Touching};
use crate::obstacle::Obstacles;
use crate::scene::{ContactParams, Scene, SolverParams};
use crate::scene_file::{validate, SceneError};
use crate::state::{axes, Primitive, Primitives, Seed, NONE};

/// Options that are not part of a scene.
#[derive(Clone, Copy, Debug, Default)]
pub struct WorldOptions {
    /// Worker threads (0: one per core). Results are bit-identical for any count.
    pub threads: usize,
    /// Overrides the scene's seeds per primitive.
    pub seeds: Option<u32>,
}

/// A running simulation.
pub struct World {
    scene: Scene,
    materials: Vec<Material>,
    blend: BlendTable,
    fusion_possible: bool,
    prims: Primitives,
    bodies: usize,
    seeds: Vec<Seed>,
    n_seeds: usize,
    axes: Vec<DVec2>,
    obstacles: Obstacles,
    size: DVec2,
    gravity: DVec2,
    dt: f64,
    contact: ContactParams,
    solver: SolverParams,
    grid: Grid,
    nbrs: Neighbours,
    outs: Vec<PrimOut>,
    forces: Vec<DVec2>,
    uf: UnionFind,
    next_object: u32,
    objects: Vec<ObjectInfo>,
    contacts: Vec<Contact>,
    boundaries: Boundaries,
    metrics: StepMetrics,
    step: u64,
    time: f64,
    pool: rayon::ThreadPool,
    threads: usize,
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
        let materials = if scene.materials.is_empty() { vec![Material::default_water()] } else { scene.materials.clone() };
        let index_of = |name: &str| materials.iter().position(|m| m.name == name).expect("validated") as u16;
        let pairs: Vec<_> = scene.rules.iter().map(|r| (index_of(&r.a) as usize, index_of(&r.b) as usize, r.blend)).collect();
        let blend = BlendTable::new(&materials, &pairs);
        let size = DVec2::new(scene.size.0, scene.size.1);
        let n_seeds = scene.seeds as usize;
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
        let bodies = prims.len();
        let seeds = (0..bodies)
            .flat_map(|i| std::iter::repeat_n(Seed { t: 0.5 * prims.radius[i], ..Default::default() }, n_seeds))
            .collect();
        let threads = if options.threads == 0 { rayon::current_num_threads() } else { options.threads };
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().map_err(|e| SceneError::Invalid {
            origin: origin.clone(),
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
            next_object: bodies as u32,
            prims,
            bodies,
            seeds,
            n_seeds,
            axes: axes(n_seeds),
            size,
            grid: Grid::default(),
            nbrs: Neighbours::default(),
            outs: vec![PrimOut::default(); bodies],
            forces: vec![DVec2::ZERO; bodies],
            uf: UnionFind::default(),
            objects: Vec::new(),
            contacts: Vec::new(),
            boundaries: Boundaries::default(),
            metrics: StepMetrics::default(),
            step: 0,
            time: 0.0,
            pool,
            threads,
            scene,
        };
        // Settle the seeds and the initial objects (overlapping blendable primitives fuse)
        // without moving anything.
        for _ in 0..8 {
            let before = w.prims.object.clone();
            let mut m = StepMetrics::default();
            w.neighbours(&mut m);
            w.migrate(&mut m);
            w.influence(&mut m);
            if w.prims.object == before {
                break;
            }
        }
        let mut m = StepMetrics::default();
        w.finish_step(&mut m, Instant::now());
        w.metrics = m;
        Ok(w)
    }

    /// Advances one step (one frame of `dt`) and returns its metrics.
    pub fn step(&mut self) -> &StepMetrics {
        let start = Instant::now();
        let mut m = StepMetrics { step: self.step + 1, ..Default::default() };
        let n = self.choose_substeps();
        let h = self.dt / n as f64;
        for _ in 0..n {
            self.neighbours(&mut m);
            self.migrate(&mut m);
            self.influence(&mut m);
            self.integrate(h, &mut m);
        }
        m.substeps = n;
        self.step += 1;
        self.time += self.dt;
        self.finish_step(&mut m, start);
        self.metrics = m;
        &self.metrics
    }

    /// The read-only view of the current state.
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
            boundaries: &self.boundaries,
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

    /// Overwrites a primitive's centre and velocity (drag, tests, prescribed motion).
    pub fn set_motion(&mut self, i: usize, pos: DVec2, vel: DVec2) {
        self.prims.pos[i] = pos;
        self.prims.vel[i] = vel;
    }

    fn choose_substeps(&self) -> u32 {
        if let Some(n) = self.scene.substeps {
            return n;
        }
        let h = self.dt;
        let mut v_max: f64 = 0.0;
        for i in 0..self.bodies {
            v_max = v_max.max(self.prims.vel[i].length());
        }
        let (kc, lambda) = (self.contact.stiffness, self.contact.damping);
        let k_contact = 4.0 * MAX_SLOPE * kc * (1.0 + lambda * v_max);
        let mut rate2: f64 = 0.0;
        let mut damp: f64 = 0.0;
        let mut r_min = f64::INFINITY;
        for o in &self.objects {
            for &i in &o.bodies {
                let i = i as usize;
                let mat = &self.materials[self.prims.material[i] as usize];
                let m = self.prims.mass[i];
                let multi = o.bodies.len() > 1;
                let k = k_contact + if multi { 6.0 * (1.0 + CORE_STIFFNESS) * mat.cohesion.stiffness } else { 0.0 };
                rate2 = rate2.max(k / m);
                let c = kc * lambda * self.outs[i].load + if multi { 6.0 * mat.cohesion.damping } else { 0.0 };
                damp = damp.max(c / m);
                r_min = r_min.min(0.5 * self.prims.radius[i]);
            }
        }
        let n_stiff = (h * rate2.sqrt() / self.solver.omega_h).ceil();
        let n_damp = (h * damp).ceil();
        let n_cfl = if r_min.is_finite() { (h * v_max / (self.solver.cfl * r_min)).ceil() } else { 1.0 };
        let n = n_stiff.max(n_damp).max(n_cfl).max(1.0);
        (n.min(self.solver.max_substeps as f64)) as u32
    }

    fn neighbours(&mut self, m: &mut StepMetrics) {
        let t = Instant::now();
        let r_max = self.prims.radius.iter().copied().fold(0.0, f64::max);
        let margin = DVec2::splat(r_max);
        self.grid.rebuild(&self.prims.pos, -margin, self.size + margin, 2.0 * r_max.max(1.0));
        self.nbrs.rebuild(&self.grid, &self.prims.pos, &self.prims.radius, &self.prims.object);
        m.phase_ms.neighbours += ms(t);
    }

    fn migrate(&mut self, m: &mut StepMetrics) {
        let t = Instant::now();
        let ctx = Ctx {
            prims: &self.prims,
            nbrs: &self.nbrs,
            axes: &self.axes,
            obstacles: &self.obstacles,
            blend: &self.blend,
            contact: self.contact,
            tolerance: self.solver.tolerance,
            fusion: self.fusion_possible,
        };
        let n = self.n_seeds;
        let seeds = &mut self.seeds;
        let outs = &mut self.outs;
        self.pool.install(|| {
            seeds.par_chunks_mut(n).zip(outs.par_iter_mut()).enumerate().for_each(|(i, (s, o))| migrate_primitive(&ctx, i, s, o));
        });
        for o in &self.outs {
            m.field_evals += o.evals as u64;
            m.evals_per_seed_max = m.evals_per_seed_max.max(o.max_evals);
        }
        m.seed_migrations += (self.bodies * n) as u64;
        m.phase_ms.migrate += ms(t);
    }

    fn influence(&mut self, m: &mut StepMetrics) {
        let t = Instant::now();
        let n = self.prims.len();
        let before = self.objects.len();
        self.uf.reset(n);
        for (i, o) in self.outs.iter().enumerate() {
            for &j in o.edges.iter().chain(o.fuse.iter()) {
                self.uf.union(i as u32, j);
            }
        }
        for i in self.bodies..n {
            self.uf.union(i as u32, self.prims.bulge_of[i]);
        }
        let mut fused_pairs = 0;
        for o in &self.outs {
            fused_pairs += o.fuse.len() as u32;
        }
        let count = assign_object_ids(&mut self.uf, &mut self.prims.object, &mut self.next_object);
        if fused_pairs > 0 && count < before {
            m.fusions += (before - count) as u32;
        }
        if count > before && before > 0 {
            m.splits += (count - before) as u32;
        }
        self.rebuild_objects();
        m.phase_ms.influence += ms(t);
    }

    fn integrate(&mut self, h: f64, m: &mut StepMetrics) {
        let t = Instant::now();
        for i in 0..self.bodies {
            self.forces[i] = self.outs[i].force;
        }
        for o in &self.outs {
            for &(j, f) in &o.reactions {
                self.forces[j as usize] += f;
            }
        }
        m.phase_ms.forces += ms(t);
        if self.objects.iter().any(|o| o.bodies.len() > 1) {
            let t = Instant::now();
            add_cohesion(&self.prims, self.bodies, &self.nbrs, &self.materials, &mut self.forces);
            m.phase_ms.cohesion += ms(t);
        }
        let t = Instant::now();
        let g = self.gravity;
        let sweep = !self.obstacles.is_empty();
        for i in 0..self.bodies {
            let inv_m = 1.0 / self.prims.mass[i];
            let mut v = self.prims.vel[i] + (self.forces[i] * inv_m + g) * h;
            let from = self.prims.pos[i];
            let mut to = from + v * h;
            if sweep {
                let (end, normal) = self.obstacles.sweep(from, to, 1e-6 * self.prims.radius[i]);
                if let Some(n) = normal {
                    v -= n * v.dot(n).min(0.0);
                }
                to = end;
            }
            self.prims.vel[i] = v;
            self.prims.pos[i] = to;
        }
        m.phase_ms.integrate += ms(t);
    }

    fn rebuild_objects(&mut self) {
        let mut order: Vec<u32> = (0..self.prims.len() as u32).collect();
        order.sort_by_key(|&i| (self.prims.object[i as usize], i));
        self.objects.clear();
        for &i in &order {
            let i = i as usize;
            let id = self.prims.object[i];
            if self.objects.last().is_none_or(|o| o.id != id) {
                self.objects.push(ObjectInfo {
                    id,
                    material: self.prims.material[i],
                    bodies: Vec::new(),
                    bulges: 0,
                    area: 0.0,
                    mass: 0.0,
                    centre: DVec2::ZERO,
                    velocity: DVec2::ZERO,
                });
            }
            let o = self.objects.last_mut().expect("pushed");
            if i < self.bodies {
                o.bodies.push(i as u32);
                o.mass += self.prims.mass[i];
                o.centre += self.prims.pos[i] * self.prims.mass[i];
                o.velocity += self.prims.vel[i] * self.prims.mass[i];
            } else {
                o.bulges += 1;
            }
        }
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
        let members: Vec<(u32, Vec<u32>)> = self.objects.iter().map(|o| (o.id, o.bodies.clone())).collect();
        self.boundaries.rebuild(&self.prims, &self.seeds, self.n_seeds, &self.axes, &members);
        for o in &mut self.objects {
            o.area = 0.0;
        }
        for l in &self.boundaries.loops {
            if let Some(o) = self.objects.iter_mut().find(|o| o.id == l.object) {
                o.area += l.area;
            }
        }
        m.phase_ms.boundary += ms(t);
        // contacts of the last substep, per (object, what it touches)
        let mut map: std::collections::BTreeMap<(u32, Touching), Contact> = std::collections::BTreeMap::new();
        for (i, o) in self.outs.iter().enumerate() {
            let obj = self.prims.object[i];
            for p in &o.contacts {
                let c = map.entry((obj, p.with)).or_insert(Contact { object: obj, with: p.with, force: DVec2::ZERO, max_compression: 0.0, seeds: 0 });
                c.force += p.force;
                c.max_compression = c.max_compression.max(p.compression);
                c.seeds += 1;
            }
        }
        self.contacts = map.into_values().collect();
        m.squashed_seeds = self.seeds.iter().filter(|s| s.squashed()).count();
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

fn ms(t: Instant) -> f64 {
    t.elapsed().as_secs_f64() * 1e3
}
