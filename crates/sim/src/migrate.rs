//! One primitive's share of a substep: migrate its seeds to the iso-contour (section 2.2),
//! classify them (valid, eq. [3]; squashed, c < 0), and sum the reaction forces of its
//! squashed seeds (eq. [6]). Each primitive writes only its own seeds and its own output, so
//! the work runs in parallel with results independent of the thread count.

use glam::DVec2;

use crate::contact::{ContactPiece, Pieces};
use crate::jacobian::RowShare;
use crate::field::{for_each_contracting, own_terms_only, seed_sample, seed_sample_gains, GainTerms, SeedSample, OUT_OF_REACH};
use crate::field_pair::{octs, quads, seed_sample_oct, seed_sample_pair, seed_sample_quad};
use crate::obstacle::Rays;
use crate::sector::{Near, Sectors};
use crate::kernel::ISO;
use crate::material::BlendTable;
use crate::obstacle::Obstacles;
use crate::root::{first_point, migrate_with, Ending, Method, Rule, Search};
use crate::grid::{within_reach, Neighbours};
use crate::state::{flags, Primitives, Seed, NONE};

/// A primitive's output for one substep (buffers reused between substeps).
#[derive(Clone, Debug, Default)]
pub struct PrimOut {
    /// Sum of the reactions on this primitive (evaluated from `contacts` in each substep).
    pub force: DVec2,
    /// Equal and opposite reactions on the body primitives of other objects (a bulge's on its
    /// parent, which carries it).
    pub reactions: Vec<(u32, DVec2)>,
    /// Primitives of the same object that invalidate one of its seeds (influence edges).
    pub edges: Vec<u32>,
    /// Body primitives of other objects this one fuses with (contact past the pair's threshold;
    /// a bulge's parent for the bulge, which the influence graph joins to it anyway): indices
    /// that a step holding some objects' bulges, which drops the others' (`World::hold_bulges`),
    /// does not move.
    pub fuse: Vec<u32>,
    /// The contact pieces of its squashed seeds.
    pub contacts: Pieces,
    /// The contact load (sets the damping bound): the largest eigenvalue of the load tensor
    /// `sum (-c) w N N^T` over the valid squashed seeds' contact pieces, the most the contact
    /// damping `k_c lambda (-c) w (v . N) N` can grow per unit of velocity in any direction (at
    /// most its trace `sum (-c) w`, which it equals when all contacts push along one line).
    pub load: f64,
    pub evals: u32,
    pub max_evals: u32,
    /// Seeds that kept their rigid root.
    pub kept: u32,
    /// Its seeds flagged squashed, and whether every seed's distance and contraction are finite,
    /// as its last migration left them (every step migrates every body primitive at least once,
    /// and the guard's snapshot keeps them, and `fan_area`, with the seeds).
    pub squashed: u32,
    pub finite: bool,
    /// The area of its seed polygon, `sum 1/2 t_k t_{k+1} dtheta` (the loop and the area that
    /// `Boundaries` makes for an object of this primitive alone), where every seed is valid;
    /// NaN where one is not. Made with the two above, while the seeds are in the cache: an
    /// object of one primitive's area is this (`World::object_area`).
    pub fan_area: f64,
    /// Whether the last migration left the contact pieces to `contact_output`.
    pub pieces_due: bool,
    /// Whether every seed holds `lone_seed`: its last pass found the primitive alone with no
    /// obstacle within reach, and nothing moved its seeds since (`World::set_motion` clears
    /// it, the guard's rollback restores it with the seeds). A later pass that finds it so again
    /// has nothing to write, and the guard's snapshot nothing to copy.
    pub lone: bool,
    /// Its seeds as the step found them, for the guard to roll back to (`guard::Snapshot`):
    /// copied by the step's first pass that writes them, while they are in the cache, where the
    /// guard's snapshot copied every seed that was not lone before the step (11.5 MB a step in a
    /// rain of 4,000 blobs); `saved_in` is the snapshot they belong to (`Ctx::snapshot`).
    pub saved: Vec<Seed>,
    pub saved_in: u64,
    /// Per seed, the gain terms at its root (`field::GainTerms`), as the passes of the bulge
    /// update that ask for them (`Ctx::gains`) left them; empty after a bulge-free pass (no
    /// bulge reaches any seed there).
    pub gains: Vec<GainTerms>,
    /// Its share of its object's row in the correction passes' Jacobian, from `gains`.
    pub share: RowShare,
    /// Per seed, `t - t0` as the step's bulge-free pass found it, before it wrote them: how far
    /// the bulges had moved the seed off its last bulge-free root, where the pass with the new
    /// bulges starts it (`Pass::start`); empty where the primitive was lone in that pass (no
    /// bulge reached its seeds). In a correction pass, each seed's first-order move under the
    /// pass's gain steps (`predicted_move`), where that pass starts it. Written and read within
    /// one bulge update.
    pub shift: Vec<f64>,
    /// Its obstacle rays, kept while its centre stays where they were cast from.
    rays: Rays,
    /// The changed bulges that may reach a seed (centre, `R^2`), and whether one reaches each
    /// seed where it starts (`Ctx::changed`; reused).
    changed: Vec<(DVec2, f64)>,
    moving: Vec<bool>,
    /// `for_each_contracting`'s member fields (reused).
    weights: Vec<f64>,
}

impl PrimOut {
    /// Seed `k`'s `shift`: 0 where the bulge-free pass made none (the primitive was lone there).
    fn shift_of(&self, k: usize) -> f64 {
        self.shift.get(k).copied().unwrap_or(0.0)
    }
}

/// Everything the job reads.
pub struct Ctx<'a> {
    pub prims: &'a Primitives,
    pub nbrs: &'a Neighbours,
    pub axes: &'a [DVec2],
    pub obstacles: &'a Obstacles,
    pub blend: &'a BlendTable,
    pub tolerance: f64,
    pub method: Method,
    /// `solver.track` in a step, 0 elsewhere.
    pub track: f64,
    /// Whether any pair of materials may fuse (else fusion checks are skipped).
    pub fusion: bool,
    /// Whether a seed whose last root was one of its own primitive's terms alone
    /// (`flags::RIGID`) and still is may keep it: true in a substep, false in the passes of a
    /// bulge update (the bulges change there).
    pub reuse: bool,
    /// Whether the migration makes the contact pieces (its output's `contacts`, `load` and
    /// `fuse`). The passes of a bulge update leave them to `contact_output`, once the last pass
    /// has put every seed where the step keeps it: each of those passes used to make them, and
    /// only the last one's were read (session 13).
    pub pieces: bool,
    /// Whether the contact pieces may be evaluated again after the primitives move
    /// (`solver.reuse_surface`, see `contact::Pieces::clear`).
    pub carry_pieces: bool,
    /// The body primitives' count: primitive `j >= bodies` is bulge `j - bodies`.
    pub bodies: usize,
    /// Per bulge, whether the bulge update placed it or changed its strength since the seeds
    /// last migrated; empty where every seed migrates. Where it is given, a seed migrates only
    /// if one of the flagged bulges reaches it where it is: elsewhere no term of its field
    /// changed (a kernel and its gradient are exactly zero outside the disc), so its migration
    /// would end where it starts, and the seed keeps its position and classification.
    pub changed: &'a [bool],
    /// Whether a migrated seed keeps its gain terms (`PrimOut::gains`).
    pub gains: bool,
    /// The guard's snapshots so far (`World::snapshots`): a primitive whose seeds have not been
    /// saved for the last one yet saves them before its pass writes them (`PrimOut::saved`).
    pub snapshot: u64,
    /// In a correction pass, `(object id, new gain / last gain)` of each object whose gain it
    /// stepped, sorted by id; empty elsewhere.
    pub gain_ratios: &'a [(u32, f64)],
}

impl Ctx<'_> {
    /// Object `object`'s gain ratio in this correction pass (`gain_ratios`; 1 where its gain
    /// did not change).
    fn gain_ratio(&self, object: u32) -> f64 {
        self.gain_ratios.binary_search_by_key(&object, |&(o, _)| o).map_or(1.0, |k| self.gain_ratios[k].1)
    }
}

/// Which pass a migration is: the bulge-free first pass starts from and writes `t0` (and
/// remembers `t_eq` where the seed is not squashed, and each seed's `PrimOut::shift`); a pass
/// with bulges starts from `t`, except the pass with the bulges a bulge update just placed,
/// which starts from `t0 + shift`, and a correction pass of `controlled` mode, which starts
/// from `t` plus the seed's predicted move (see `Pass::start`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Pass {
    BulgeFree,
    WithBulges,
    NewBulges,
    Correction,
}

impl Pass {
    /// Where seed `s` starts its migration in this pass, within `[0, t_hi]` (`shift`: its
    /// `PrimOut::shift`). The bulges of a resting object are placed nearly where the last
    /// update placed them, so a seed's root with the new bulges lies about as far off its new
    /// bulge-free root `t0` as its root with the last bulges lay off the last `t0`. Started
    /// from `t0`, as until session 27, a seed that the bulges move by more than the tracking
    /// step took a second or third evaluation. A correction pass scales its objects' bulges,
    /// and its seeds start where their gain terms put the root (`predicted_move`). Started from
    /// `t`, as until session 37, the first correction of a landing `rain-1000` step (from step
    /// 150) made 1.39 evaluations a migrated seed, now 1.11 (both passes over steps 121-240:
    /// 1.18, now 1.06).
    fn start(self, s: &Seed, shift: f64, t_hi: f64) -> f64 {
        match self {
            Pass::BulgeFree => s.t0,
            Pass::WithBulges => s.t,
            Pass::NewBulges => (s.t0 + shift).clamp(0.0, t_hi),
            Pass::Correction => (s.t + shift).clamp(0.0, t_hi),
        }
    }
}

/// The first-order move of a seed's root (gain terms `g` at its root, primitive of radius of
/// influence `r`) when a correction pass scales its own object's gained bulges by `own` and
/// those of the object that contracts it most by `other` (each the ratio of the object's new
/// gain to its last): `dG = (own - 1) g.own - (other - 1) g.other` (eq. [5]: another object's
/// bulges raise its field and so lower `G_i`), `dt = -dG / (dG/dt)`; 0 where the slope is not
/// that of a root crossed outward, and at most `MAX_PREDICTED_MOVE` of `r` either way. It only
/// places the migration's first evaluation, which finds the root to the pass's tolerance.
fn predicted_move(g: &GainTerms, own: f64, other: f64, r: f64) -> f64 {
    // (a NaN slope too)
    if g.slope >= 0.0 || g.slope.is_nan() {
        return 0.0;
    }
    let dg = (own - 1.0) * g.own - (other - 1.0) * g.other;
    let bound = MAX_PREDICTED_MOVE * r;
    (-dg / g.slope).clamp(-bound, bound)
}

/// Largest predicted move of a seed in a correction pass, as a fraction of its primitive's
/// radius of influence: a shallow slope would predict a far root that its own terms bound.
const MAX_PREDICTED_MOVE: f64 = 0.05;

/// Whether primitive `i` is alone: no other primitive of its object is near, and no other
/// object's field can reach `Iso` anywhere within `R_i / 2` of its centre (a bound: each
/// neighbour's field at the nearest such point, summed per object). Then its seeds are those
/// of a lone circle.
fn is_alone(prims: &Primitives, nbrs: &[u32], i: usize) -> bool {
    let obj_i = prims.object[i];
    let reach = 0.5 * prims.radius[i];
    let (mut group, mut bound) = (NONE, 0.0);
    for &j in nbrs {
        let j = j as usize;
        let obj = prims.object[j];
        if obj == obj_i {
            if j != i && within_reach(prims.pos[i], prims.radius[i], prims.pos[j], prims.radius[j]) {
                return false;
            }
            continue;
        }
        if obj != group {
            group = obj;
            bound = 0.0;
        }
        let gap = ((prims.pos[j] - prims.pos[i]).length() - reach).max(0.0);
        let r = prims.radius[j];
        bound += prims.strength[j] * crate::kernel::wyvill(gap * gap / (r * r));
        if bound >= ISO {
            return false;
        }
    }
    true
}

/// `|dF_i/dt|` of primitive `i`'s own field (radius of influence `r`, strength `s`) at distance
/// `t` from its centre: how fast the compression of a seed clamped by an obstacle grows as the
/// primitive comes closer to it, over the cosine between the axis and the wall's normal (the
/// point where the axis meets the wall comes closer by the approach over that cosine).
fn own_slope(t: f64, r: f64, s: f64) -> f64 {
    let (_, df) = crate::kernel::wyvill_dq(t * t / (r * r));
    -s * df * 2.0 * t / (r * r)
}

/// `sum a N N^T` over contact pieces of load `a` and normal `N` (symmetric 2x2).
#[derive(Default)]
struct LoadTensor {
    xx: f64,
    xy: f64,
    yy: f64,
}

impl LoadTensor {
    fn add(&mut self, n: DVec2, a: f64) {
        self.xx += a * n.x * n.x;
        self.xy += a * n.x * n.y;
        self.yy += a * n.y * n.y;
    }

    /// The largest eigenvalue.
    fn largest(&self) -> f64 {
        let (mean, half) = (0.5 * (self.xx + self.yy), 0.5 * (self.xx - self.yy));
        mean + (half * half + self.xy * self.xy).sqrt()
    }
}

/// The `flags::RIGID0` bit of a seed after a pass that set its flags to `new` (from `old`): a
/// bulge-free pass writes `t0`, so it is rigid there as it is now; a pass with bulges leaves
/// `t0`, and the bit, as they were.
fn rigid0(pass: Pass, new: u8, old: u8) -> u8 {
    match pass {
        Pass::BulgeFree if new & flags::RIGID != 0 => flags::RIGID0,
        Pass::BulgeFree => 0,
        Pass::WithBulges | Pass::NewBulges | Pass::Correction => old & flags::RIGID0,
    }
}

/// Marks in `out.moving` the seeds of body primitive `i` that a bulge flagged in `ctx.changed`
/// reaches where the seeds start; returns whether there is one.
fn mark_reached(ctx: &Ctx, i: usize, seeds: &[Seed], pass: Pass, out: &mut PrimOut) -> bool {
    let prims = ctx.prims;
    let x = prims.pos[i];
    // where it is now: a seed that no changed bulge reaches there stays a root
    let start = |s: &Seed| if pass == Pass::BulgeFree { s.t0 } else { s.t };
    // a bulge whose disc misses the one through the farthest start reaches no seed
    let reach = seeds.iter().map(start).fold(0.0, f64::max);
    out.changed.clear();
    for &j in ctx.nbrs.of(i) {
        let j = j as usize;
        if j >= ctx.bodies && ctx.changed[j - ctx.bodies] && within_reach(x, reach, prims.pos[j], prims.radius[j]) {
            out.changed.push((prims.pos[j], prims.radius[j] * prims.radius[j]));
        }
    }
    out.moving.clear();
    let changed = &out.changed;
    out.moving.extend(seeds.iter().zip(ctx.axes).map(|(s, &u)| {
        // as `field::seed_sample` tests a term's reach
        let p = x + u * start(s);
        changed.iter().any(|&(c, r2)| (p - c).length_squared() < r2)
    }));
    out.moving.contains(&true)
}

/// A migration task's scratch (one per task, reused): the sector lists of the primitive at
/// hand and, per seed, what the migration found before the seeds moved (`Plan`) and its
/// search (`Lockstep`).
#[derive(Clone, Debug, Default)]
pub struct Scratch {
    pub sectors: Sectors,
    plan: Vec<Plan>,
    lockstep: Lockstep,
}

/// The safeguarded migrations of one primitive's seeds, run in lockstep (`migrate_in_lockstep`):
/// per seed its search; per round the points asked for, `(seed, t)` in seed order, and their
/// samples.
#[derive(Clone, Debug, Default)]
struct Lockstep {
    search: Vec<Search<SeedSample>>,
    asked: Vec<(u32, f64)>,
    next: Vec<(u32, f64)>,
    samples: Vec<(f64, f64, SeedSample)>,
}

/// What a seed's migration does, found before any seed moves: the seeds that migrate make
/// their evaluations in rounds, two or four together (`field_pair`, the same bits as one by
/// one) where consecutive ones read one list: their sector's, or the full list outside their
/// windows (`migrate_in_lockstep`).
#[derive(Clone, Copy, Debug)]
enum Plan {
    /// No changed bulge reaches it (`Ctx::changed`).
    Unreached,
    /// It keeps its rigid root (below).
    Keeps,
    /// It migrates from `start` within `[0, t_hi]` (the obstacle its axis meets there, or its
    /// radius of influence: `PrimOut::rays` holds the hit).
    Migrates { t_hi: f64, start: f64 },
}

/// Migrates the seeds of body primitive `i` and computes its contact output.
pub fn migrate_primitive(ctx: &Ctx, i: usize, seeds: &mut [Seed], out: &mut PrimOut, scratch: &mut Scratch, pass: Pass) {
    let Scratch { sectors, plan, lockstep } = scratch;
    let prims = ctx.prims;
    out.edges.clear();
    out.fuse.clear();
    out.contacts.clear(prims.pos[i], ctx.carry_pieces);
    out.load = 0.0;
    out.evals = 0;
    out.max_evals = 0;
    out.kept = 0;
    let x = prims.pos[i];
    let r = prims.radius[i];
    let nbrs = ctx.nbrs.of(i);
    let check_obstacles = out.rays.cast(ctx.obstacles, x, r, ctx.axes);
    let mut load = LoadTensor::default();
    // A primitive alone needs no root finding: its seeds sit where its own field is Iso,
    // f(q) = 1/2 at q = 1/4 (for strength 1: t = R / 2), or where an obstacle stops them first.
    let alone = prims.strength[i] == 1.0 && is_alone(prims, nbrs, i);
    if pass == Pass::BulgeFree {
        out.gains.clear();
        out.share.clear();
    } else if ctx.gains && out.gains.len() != seeds.len() {
        out.gains.clear();
        out.gains.resize(seeds.len(), GainTerms::default());
    }
    let was_lone = std::mem::take(&mut out.lone);
    if alone && !check_obstacles && was_lone {
        // every seed already holds the fixed point this pass would write, and its tally (and
        // its gain terms are none: its share stays empty)
        out.lone = true;
        out.pieces_due = false;
        if pass == Pass::BulgeFree {
            // its seeds are at `t0`, with no bulge (none of its own: it has no squashed seed)
            out.shift.clear();
        }
        return;
    }
    if out.saved_in != ctx.snapshot {
        out.saved.copy_from_slice(seeds);
        out.saved_in = ctx.snapshot;
    }
    if pass == Pass::BulgeFree {
        out.shift.clear();
        out.shift.extend(seeds.iter().map(|s| s.t - s.t0));
    }
    // in a pass of the bulge update, a seed migrates only where a changed bulge reaches it
    // (`Ctx::changed`): `out.moving` marks those seeds (a primitive alone places all of its own)
    let selective = !ctx.changed.is_empty() && !alone;
    let any_reached = !selective || mark_reached(ctx, i, seeds, pass, out);
    if pass == Pass::Correction {
        // the gain ratios looked up once a primitive, and once a run of seeds that one other
        // object contracts most (a search for each seed cost about what the start saves)
        let own = ctx.gain_ratio(prims.object[i]);
        let mut other = (NONE, 1.0);
        out.shift.clear();
        out.shift.resize(seeds.len(), 0.0);
        for (k, (g, shift)) in out.gains.iter().zip(out.shift.iter_mut()).enumerate() {
            // (a seed that stays, or that no gained bulge reaches, does not move)
            if (selective && !out.moving[k]) || (g.own == 0.0 && g.other <= 0.0) {
                continue;
            }
            if g.other > 0.0 && g.other_object != other.0 {
                other = (g.other_object, ctx.gain_ratio(g.other_object));
            }
            *shift = predicted_move(g, own, if g.other > 0.0 { other.1 } else { 1.0 }, r);
        }
    }
    if !alone && any_reached {
        // a seed that keeps its place needs no list (NaN: no window), nor does a sector of such
        let skip = |k: usize| selective && !out.moving[k];
        sectors.build(prims, nbrs, i, x, ctx.axes, |k| if skip(k) { f64::NAN } else { pass.start(&seeds[k], out.shift_of(k), r) }, r);
    }
    let sectors = &*sectors;
    if !alone {
        plan.clear();
        plan.extend(seeds.iter().enumerate().map(|(k, seed)| {
            if selective && !out.moving[k] {
                return Plan::Unreached;
            }
            let u = ctx.axes[k];
            let hit = if check_obstacles { out.rays.hit(k, r) } else { None };
            let t_hi = hit.map_or(r, |h| h.t);
            let start = pass.start(seed, out.shift_of(k), t_hi);
            // A root of the primitive's own field and bulges alone, which ride with its centre,
            // is where it was while nothing else reaches it: the seed keeps it (valid,
            // unsquashed, no edge, no reaction) for the cost of the other objects' terms, where
            // its migration would evaluate every term to re-converge it within the tracking
            // tolerance. In the bulge-free pass the own terms are the primitive's field alone: a
            // seed there keeps its last bulge-free root `t0`, which is then also its root with
            // bulges, unless the second pass migrates it again because a bulge reaches its
            // primitive. An obstacle further along the axis than the root does not move it (the
            // migration would search `[0, t_hi]` and stop at the root): the seed keeps it while
            // it lies short of the obstacle (session 11; until then a wall anywhere within the
            // radius of influence made the seed migrate: `funnel-36-high` at rest evaluated 2,828
            // times a step, now 2,164).
            let rigid = if pass == Pass::BulgeFree { flags::RIGID0 } else { flags::RIGID };
            if ctx.reuse && start < t_hi && seed.flags & rigid != 0 && own_terms_only(sectors.list(k, start), x + u * start) {
                Plan::Keeps
            } else {
                Plan::Migrates { t_hi, start }
            }
        }));
        if ctx.method == Method::Safeguarded {
            migrate_in_lockstep(ctx, x, r, sectors, plan, lockstep);
        }
    }
    let lone = lone_seed(r);
    for (k, seed) in seeds.iter_mut().enumerate() {
        if alone {
            let u = ctx.axes[k];
            let hit = if check_obstacles { out.rays.hit(k, 0.5 * r) } else { None };
            let Some(hit) = hit else {
                // the root of its own field alone, and so of its own terms (it has no bulges),
                // in any pass: where it is alone with the other objects' bulges it is alone
                // without them (they only add to those objects' fields), so its bulge-free root
                // `t0` is the lone circle's too, unsquashed (until session 35 a pass with bulges
                // kept `t0` and `t_eq` as they were, and only a bulge-free pass made a primitive
                // lone: a step that holds an object's bulges runs none on it)
                *seed = lone;
                continue;
            };
            let t = hit.t;
            let c = (ISO - crate::kernel::wyvill(t * t / (r * r))).min(0.0);
            let (t0, t_eq) = match pass {
                Pass::BulgeFree => (t, if c < 0.0 { seed.t_eq } else { t }),
                Pass::WithBulges | Pass::NewBulges | Pass::Correction => (seed.t0, seed.t_eq),
            };
            let squashed = if c < 0.0 { flags::SQUASHED } else { 0 };
            *seed = Seed { t, t0, t_eq, c, flags: flags::VALID | flags::CLAMPED | squashed, evals: 0, dominated_by: NONE, c_obstacle: c, contracted: false };
            // its obstacle piece (it has no other), whether or not the pass leaves pieces for later
            if has_pieces(seed) {
                seed_pieces(ctx, i, seed, u, Some(hit.normal), &[], out, &mut load);
            }
            continue;
        }
        let (hit, t_hi, start) = match plan[k] {
            Plan::Unreached => {
                // none of its terms changed: it stays a root, with its classification and edge
                if !seed.valid() {
                    push_new(&mut out.edges, seed.dominated_by);
                }
                seed.evals = 0;
                out.kept += 1;
                continue;
            }
            Plan::Keeps => {
                if pass == Pass::BulgeFree {
                    let start = seed.t0;
                    *seed = Seed { t: start, t_eq: start, c: 0.0, flags: flags::VALID | flags::KEPT_ROOTS, evals: 0, dominated_by: NONE, c_obstacle: 0.0, contracted: false, ..*seed };
                } else {
                    seed.evals = 0;
                }
                out.kept += 1;
                continue;
            }
            Plan::Migrates { t_hi, start } => (if check_obstacles { out.rays.hit(k, r) } else { None }, t_hi, start),
        };
        let u = ctx.axes[k];
        let (tol, track) = (ctx.tolerance, ctx.track * r);
        let m = if ctx.method == Method::Safeguarded {
            lockstep.search[k].result()
        } else if ctx.gains {
            migrate_with(ctx.method, start, t_hi, tol, track, |t: f64| seed_sample_gains(sectors.list(k, t), x + u * t, u))
        } else {
            migrate_with(ctx.method, start, t_hi, tol, track, |t: f64| seed_sample(sectors.list(k, t), x + u * t, u))
        };
        if ctx.gains {
            out.gains[k] = m.sample.gains;
        }
        out.evals += m.evals;
        out.max_evals = out.max_evals.max(m.evals);
        let s = m.sample;
        let mut f = 0u8;
        let valid = !(s.dominant > s.own && s.dominant_j != NONE);
        if valid {
            f |= flags::VALID;
        } else {
            push_new(&mut out.edges, s.dominant_j);
        }
        let clamped = m.ending == Ending::AtHigh && hit.is_some();
        let c_obstacle = if clamped { (ISO - s.g).min(0.0) } else { 0.0 };
        let c = s.contraction + c_obstacle;
        if c < 0.0 {
            f |= flags::SQUASHED;
        }
        match m.ending {
            Ending::AtHigh if clamped => f |= flags::CLAMPED,
            Ending::AtHigh => f |= flags::AT_MAX,
            Ending::AtZero => f |= flags::COLLAPSED,
            // a root short of any obstacle (else the migration ends `AtHigh`)
            Ending::Root if c == 0.0 && !s.foreign => f |= flags::RIGID,
            Ending::Root => {}
        }
        f |= rigid0(pass, f, seed.flags);
        let (t0, t_eq) = match pass {
            Pass::BulgeFree => (m.t, if c < 0.0 { seed.t_eq } else { m.t }),
            Pass::WithBulges | Pass::NewBulges | Pass::Correction => (seed.t0, seed.t_eq),
        };
        *seed = Seed {
            t: m.t,
            t0,
            t_eq,
            c,
            flags: f,
            evals: m.evals.min(255) as u8,
            dominated_by: if valid { NONE } else { s.dominant_j },
            c_obstacle,
            contracted: s.contraction < 0.0,
        };
        // the others make no call and read no list (the calls that returned at once cost 1% of
        // a landing `rain-1000` step's instructions)
        if ctx.pieces && has_pieces(seed) {
            seed_pieces(ctx, i, seed, u, hit.map(|h| h.normal), sectors.list(k, m.t), out, &mut load);
        }
    }
    out.pieces_due = !ctx.pieces && !alone;
    // every pass writes the whole fixed point
    out.lone = alone && !check_obstacles;
    if ctx.gains {
        out.share.sum(seeds, &out.gains);
    }
    (out.squashed, out.finite, out.fan_area) = seed_tally(seeds);
    out.load = load.largest();
    out.edges.sort_unstable();
    out.edges.dedup();
    out.fuse.sort_unstable();
    out.fuse.dedup();
}

/// The safeguarded migrations of the seeds that `plan` migrates (primitive at `x`, radius of
/// influence `r`), each ending in its `lockstep.search`: every search makes its first
/// evaluation where its migration starts (`root::first_point`), then each round asks each
/// unfinished search for its next point and evaluates the round's points together
/// (`evaluate_points`). Each search takes the steps `root::migrate_with(Method::Safeguarded,
/// ..)` would, on evaluations with the same bits, so each seed ends where it would alone.
/// (Until session 29 only the first evaluations were made together: in the landing
/// `rain-1000` each step made about 67,000 later ones one by one, 85% of them in groups of
/// three or four of one sector.)
fn migrate_in_lockstep(ctx: &Ctx, x: DVec2, r: f64, sectors: &Sectors, plan: &[Plan], lockstep: &mut Lockstep) {
    let Lockstep { search, asked, next, samples } = lockstep;
    search.resize(plan.len(), Search::default());
    asked.clear();
    asked.extend(plan.iter().enumerate().filter_map(|(k, p)| match *p {
        Plan::Migrates { t_hi, start } => Some((k as u32, first_point(start, t_hi))),
        _ => None,
    }));
    evaluate_points(ctx.axes, ctx.gains, x, sectors, asked, samples);
    let rule = Rule { tol: ctx.tolerance, track: ctx.track * r, newton: true };
    next.clear();
    for (&(k, _), first) in asked.iter().zip(samples.iter()) {
        let Plan::Migrates { t_hi, start } = plan[k as usize] else { unreachable!("only migrating seeds are asked") };
        let s = &mut search[k as usize];
        s.restart(start, t_hi, first);
        if let Some(t) = s.next(&rule) {
            next.push((k, t));
        }
    }
    while !next.is_empty() {
        std::mem::swap(asked, next);
        evaluate_points(ctx.axes, ctx.gains, x, sectors, asked, samples);
        next.clear();
        for (&(k, _), sample) in asked.iter().zip(samples.iter()) {
            let s = &mut search[k as usize];
            s.feed(sample);
            if let Some(t) = s.next(&rule) {
                next.push((k, t));
            }
        }
    }
}

/// `seed_sample` (or `seed_sample_gains`, with `gains`) of each seed `k` (axis `axes[k]`, centre
/// `x`) at its `t` in `points` (in seed order), into `out`: consecutive points that read one
/// list there (their sector's, or the full list outside their windows) eight together where the
/// processor takes octs (five to eight take an oct, the last point in the lanes past them: the
/// lanes are independent), four where it takes quads (three take a quad), else two, else one by
/// one. (Most rounds' runs are a whole wedge of 12 seeds: in 20 landing steps of `rain-1000`
/// 1,286,856 of 2,080,443 points were in runs of 12, 8 + 4 where they were 4 + 4 + 4; with
/// AVX-512 on this project's VM (AMD EPYC, its 512-bit operations taken as two halves) the
/// migrations took 7% less time in steps alternating with quads alone, the steps 4%.)
fn evaluate_points(axes: &[DVec2], gains: bool, x: DVec2, sectors: &Sectors, points: &[(u32, f64)], out: &mut Vec<(f64, f64, SeedSample)>) {
    out.resize(points.len(), Default::default());
    // (a processor with AVX-512 has AVX: runs of three or four never fall to one by one)
    let wide = quads();
    let wider = wide && octs();
    let most = match (wider, wide) {
        (true, _) => 8,
        (false, true) => 4,
        (false, false) => 2,
    };
    let mut j = 0;
    while j < points.len() {
        let (k, a) = (points[j].0 as usize, points[j].1);
        let list = sectors.list(k, a);
        let mut m = 1;
        while m < most && j + m < points.len() {
            let (b, t) = (points[j + m].0 as usize, points[j + m].1);
            if !std::ptr::eq(list, sectors.list(b, t)) {
                break;
            }
            m += 1;
        }
        // lanes past the run's repeat its last point (the lanes are independent)
        let lane = |l: usize| points[j + l.min(m - 1)];
        let axis = |l: usize| axes[lane(l).0 as usize];
        let point = |l: usize| x + axis(l) * lane(l).1;
        match m {
            5..=8 => {
                let (p, v) = (std::array::from_fn(point), std::array::from_fn(axis));
                let out = &mut out[j..j + m];
                if gains {
                    seed_sample_oct::<true>(list, p, v, true, out)
                } else {
                    seed_sample_oct::<false>(list, p, v, true, out)
                }
            }
            3 | 4 if wide => {
                let (p, v) = (std::array::from_fn(point), std::array::from_fn(axis));
                let out = &mut out[j..j + m];
                if gains {
                    seed_sample_quad::<true>(list, p, v, true, out)
                } else {
                    seed_sample_quad::<false>(list, p, v, true, out)
                }
            }
            // (without quads the run stops at two)
            2 => {
                let (p, v) = ([point(0), point(1)], [axis(0), axis(1)]);
                let out = &mut out[j..j + 2];
                if gains {
                    seed_sample_pair::<true>(list, p, v, out)
                } else {
                    seed_sample_pair::<false>(list, p, v, out)
                }
            }
            _ => out[j] = if gains { seed_sample_gains(list, point(0), axis(0)) } else { seed_sample(list, point(0), axis(0)) },
        }
        j += m;
    }
}

/// A seed of a primitive of strength 1 alone, with no obstacle within reach, after a bulge-free
/// pass: where its own field is `Iso`, `f(q) = 1/2` at `q = 1/4`, `t = R / 2` (valid, rigid in
/// both passes, no contraction).
pub fn lone_seed(r: f64) -> Seed {
    let t = 0.5 * r;
    Seed { t, t0: t, t_eq: t, c: 0.0, flags: flags::VALID | flags::RIGID | flags::RIGID0, evals: 0, dominated_by: NONE, c_obstacle: 0.0, contracted: false }
}

/// A primitive's seeds flagged squashed, whether all their distances and contractions are
/// finite, and the area of their polygon where all are valid (`PrimOut::squashed`,
/// `PrimOut::finite`, `PrimOut::fan_area`).
pub fn seed_tally(seeds: &[Seed]) -> (u32, bool, f64) {
    let n = seeds.len();
    let dtheta = std::f64::consts::TAU / n as f64;
    let (mut squashed, mut finite, mut valid, mut area) = (0, true, true, 0.0);
    // one pass; the fans summed as `Boundaries` sums a closed run's, from the first seed on
    // (each seed with the next, the last with the first: no index wraps, no division a seed)
    for (s, next) in seeds.iter().zip(seeds.iter().skip(1).chain(seeds.first())) {
        squashed += s.squashed() as u32;
        finite &= s.t.is_finite() && s.c.is_finite();
        valid &= s.valid();
        area += 0.5 * s.t * next.t * dtheta;
    }
    (squashed, finite, if valid { area } else { f64::NAN })
}

/// Appends `j` to `list` unless it is the last entry: a run of invalid seeds is mostly dominated
/// by one primitive (and a run of pressed seeds fuses with one), so the edges and fusions sorted
/// and deduplicated at the end of a pass are a few, not one a seed (the same set).
#[inline]
fn push_new(list: &mut Vec<u32>, j: u32) {
    if list.last() != Some(&j) {
        list.push(j);
    }
}

/// Whether seed `s` has contact pieces (`seed_pieces`): valid, with a `c` that is not at least 0
/// (squashed, or NaN for the guard to find).
fn has_pieces(s: &Seed) -> bool {
    s.valid() && (s.c < 0.0 || s.c.is_nan())
}

/// The contact pieces of seed `seed` of body primitive `i`, one that `has_pieces` (axis `u`, the
/// normal of the obstacle its axis meets within reach, if any), from what its migration left in
/// it, over a list of neighbours holding every one that reaches it (see `field::seed_sample`).
/// The callers pass only such seeds.
#[allow(clippy::too_many_arguments)]
fn seed_pieces(ctx: &Ctx, i: usize, seed: &Seed, u: DVec2, wall: Option<DVec2>, near: &[Near], out: &mut PrimOut, load: &mut LoadTensor) {
    let prims = ctx.prims;
    let (x, r) = (prims.pos[i], prims.radius[i]);
    // Contact pieces of a squashed seed, for its reaction (eq. [6], evaluated in `contact`):
    // R = k_c (-c) (1 - lambda v_n) N w, w the arc length of its equilibrium position (with the
    // squashed arc, a seed pressed to its centre would stop pushing just when it should push
    // hardest)
    let w = seed.t_eq.max(seed.t) * (std::f64::consts::TAU / ctx.axes.len() as f64);
    if let Some(n) = wall.filter(|_| seed.flags & flags::CLAMPED != 0) {
        load.add(n, -seed.c_obstacle * w);
        out.contacts.pieces.push(ContactPiece::obstacle(n, w, -seed.c_obstacle, own_slope(seed.t, r, prims.strength[i]) / (-u.dot(n)).max(0.1)));
    }
    if seed.contracted {
        let p = x + u * seed.t;
        for_each_contracting(near, p, &mut out.weights, |b, weights| {
            let gl = b.gradient.length();
            if gl <= 0.0 {
                return;
            }
            let n = -b.gradient / gl;
            let cb = b.field - ISO;
            load.add(n, w * cb);
            let members = b.members.iter().zip(weights).filter(|&(_, &fj)| fj != OUT_OF_REACH).map(|(m, &fj)| (m.j, fj));
            out.contacts.push_object(prims, b.object, n, w, cb, 0.5 * gl, b.field, members);
            if ctx.fusion {
                let rule = ctx.blend.rule(prims.material[i], prims.material[b.strongest as usize]);
                if rule.fusion_threshold().is_some_and(|th| cb > th) {
                    push_new(&mut out.fuse, prims.body_of(b.strongest as usize) as u32);
                }
            }
        });
    }
}

/// The contact pieces, load and fusions of body primitive `i` from its seeds as a migration
/// that left them for later (`Ctx::pieces` false) put them: the very pieces, in the same
/// order, that the migration would have made. `sectors` is scratch.
pub fn contact_output(ctx: &Ctx, i: usize, seeds: &[Seed], out: &mut PrimOut, sectors: &mut Sectors) {
    let prims = ctx.prims;
    let (x, r) = (prims.pos[i], prims.radius[i]);
    out.contacts.clear(x, ctx.carry_pieces);
    out.fuse.clear();
    out.pieces_due = false;
    // no squashed seed, no piece: its lists would be built for nothing
    if out.squashed == 0 {
        out.load = 0.0;
        return;
    }
    let check_obstacles = out.rays.cast(ctx.obstacles, x, r, ctx.axes);
    // lists of the contracting objects at the squashed seeds alone: full sector lists cost
    // more to build than the pieces save (callgrind, 240 steps of `funnel-36-high`)
    sectors.build_contracting(prims, ctx.nbrs.of(i), i, x, ctx.axes, |k| if seeds[k].contracted && seeds[k].valid() && seeds[k].c < 0.0 { seeds[k].t } else { f64::NAN }, r);
    let mut load = LoadTensor::default();
    for (k, seed) in seeds.iter().enumerate() {
        if !has_pieces(seed) {
            continue;
        }
        let u = ctx.axes[k];
        let wall = if check_obstacles && seed.flags & flags::CLAMPED != 0 { out.rays.hit(k, r).map(|h| h.normal) } else { None };
        seed_pieces(ctx, i, seed, u, wall, sectors.list(k, seed.t), out, &mut load);
    }
    out.load = load.largest();
    out.fuse.sort_unstable();
    out.fuse.dedup();
}

#[cfg(test)]
mod tests {
    use proptest::prelude::*;

    use super::*;
    use crate::sector::{crowd, WINDOW};
    use crate::state::axes;

    proptest! {
        /// Points evaluated together (`evaluate_points`) give each seed's own evaluation at its
        /// point over the list it reads there, for any seeds asked (in seed order), inside their
        /// windows or outside (the full list), with and without the gain terms.
        #[test]
        fn points_evaluated_together_give_each_seeds_own_bits(
            others in prop::collection::vec((-150.0..150.0f64, -150.0..150.0f64, 20.0..80.0f64, 0u32..4, any::<bool>()), 12..40),
            starts in prop::collection::vec(0.0..80.0f64, 60),
            asked in prop::collection::vec((any::<bool>(), -2.0..2.0f64), 60),
            gains in any::<bool>(),
        ) {
            let (p, nbrs) = crowd(&others);
            let ax = axes(60);
            let mut s = Sectors::default();
            s.build(&p, &nbrs, 0, DVec2::ZERO, &ax, |k| starts[k], 80.0);
            let points: Vec<(u32, f64)> = (0..60).filter(|&k| asked[k].0).map(|k| (k as u32, (starts[k] + asked[k].1 * WINDOW * 80.0).clamp(0.0, 80.0))).collect();
            let mut out = Vec::new();
            evaluate_points(&ax, gains, DVec2::ZERO, &s, &points, &mut out);
            prop_assert_eq!(out.len(), points.len());
            for (&(k, t), got) in points.iter().zip(&out) {
                let (list, u) = (s.list(k as usize, t), ax[k as usize]);
                let own = if gains { seed_sample_gains(list, u * t, u) } else { seed_sample(list, u * t, u) };
                // `Debug` writes each float's shortest round trip: equal text, equal bits
                prop_assert_eq!(format!("{got:?}"), format!("{own:?}"));
            }
        }
    }

    #[test]
    fn the_load_is_the_load_tensors_largest_eigenvalue() {
        // pressed from above and below: all the load acts along one line
        let mut t = LoadTensor::default();
        t.add(DVec2::Y, 2.0);
        t.add(-DVec2::Y, 3.0);
        assert!((t.largest() - 5.0).abs() < 1e-12);
        // pressed equally from four sides: half the trace in every direction
        let mut t = LoadTensor::default();
        for n in [DVec2::X, DVec2::Y, -DVec2::X, -DVec2::Y] {
            t.add(n, 1.0);
        }
        assert!((t.largest() - 2.0).abs() < 1e-12);
        // one piece along a diagonal: its load, whatever the direction
        let mut t = LoadTensor::default();
        t.add(DVec2::new(0.6, 0.8), 1.5);
        assert!((t.largest() - 1.5).abs() < 1e-12);
    }
}
