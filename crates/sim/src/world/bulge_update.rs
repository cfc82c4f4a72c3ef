//! The bulge update of volume preservation (paper, sections 3.1-3.4; see `volume`), as the
//! world runs it in a step's last substep after the bulge-free pass: the sites of the squashed
//! seeds, the bulges placed on them, the pass with the new bulges, and in `controlled` mode
//! the correction passes on the objects' gains (`jacobian`); and the step that holds the last
//! update's bulges instead, where nothing approaches and every area is near its goal.

use std::time::Instant;

use glam::DVec2;
use rayon::prelude::*;

use crate::frame::{ObjectInfo, StepMetrics};
use crate::grid::{within_reach, Validity};
use crate::jacobian::{GainSystem, Row};
use crate::migrate::Pass;
use crate::state::{Primitive, NONE};
use crate::volume::{bulge_position, find_sites, paper_strength, Site, BULGE_ID_BASE, MAX_CORRECTIONS, MAX_STRENGTH};

use super::{in_tasks, ms, Subset, World, HOLD_SHARE, HOLD_SPEED, HOLD_TOLERANCES};

impl World {
    /// In `controlled` mode (faded in), a step whose objects that nothing approaches faster
    /// than `HOLD_SPEED` (its approach speed, see `closing`; automatic substeps) hold at least
    /// `HOLD_SHARE` of the body primitives first migrates with the bulges it carries, which
    /// ride with their parents. Each of those objects that is then within `HOLD_TOLERANCES`
    /// tolerances of the goal the last bulge update set it (its rest area where that update
    /// gave it no bulge, if it is one primitive), or over its goal with a spent gain (bulges
    /// cannot take an area down), keeps those bulges and its gain; the others take the bulge
    /// update (`update_unheld`). Where every object keeps its bulges the step skips the update;
    /// where none does it runs the update as a step that tries no hold. Returns whether the
    /// step's surface is done (held, wholly or in part). A resting pile then migrates as
    /// without volume preservation, its seeds keeping their rigid roots, with the bulges' terms
    /// in its evaluations. An object of several primitives that has no goal (the update gave it
    /// no bulge) holds only while none of its seeds is squashed: what it lost is not known
    /// without the bulge-free pass, and without a squashed seed it has no site. (Session 9
    /// tried holding under the explicit step, deciding on the areas alone: the areas alternated
    /// and the piles kept 3 to 10 times the kinetic energy. Until session 35 a step held all
    /// or nothing, and only where nothing approached faster than `HOLD_SPEED`: a resting
    /// `rain-1000` pile, whose fused water objects flow, never held.)
    pub(super) fn hold_bulges(&mut self, m: &mut StepMetrics) -> bool {
        if self.fade_controlled < 1.0 || self.fade_paper > 0.0 || self.prims.len() == self.bodies || self.scene.substeps.is_some() {
            return false;
        }
        // the approach speeds of the step (`choose_substeps`): a blob sliding along the floor,
        // which nothing stops (there is no friction), approaches nothing, nor do two sliding
        // past each other (until session 13 the gate read the closing speed, the relative speed
        // `|v_i - v_j|`: `funnel-4-high`, whose blobs slide on the floor, held 1 step of 600)
        // `holds` first marks the calm objects, then those of them within their bands
        self.holds.clear();
        self.holds.resize(self.bodies, false);
        let mut held = 0;
        for o in self.objects.iter().filter(|o| o.bodies.iter().all(|&i| self.closing.approach[i as usize] <= HOLD_SPEED * self.prims.radius[i as usize])) {
            for &i in &o.bodies {
                self.holds[i as usize] = true;
            }
            held += o.bodies.len();
        }
        if (held as f64) < HOLD_SHARE * self.bodies as f64 {
            return false;
        }
        // the step's migration with the bulges it carries; the objects are the last influence
        // graph's, which the step builds again once it has decided
        self.neighbours(m);
        self.migrate(Pass::WithBulges, Subset::All, self.solver.track, true, true, m);
        // which calm objects left their bands, decided in tasks, each measuring an area only
        // where `within_goal` asks for one (one by one they took 1% of a resting `rain-1000`'s
        // step on its main thread)
        let mut tasks = std::mem::take(&mut self.hold_tasks);
        let this = &*self;
        let decided = in_tasks(&this.pool, this.threads, this.objects.len(), &mut tasks, |range, (b, out)| {
            out.clear();
            out.extend(this.objects[range].iter().map(|o| this.holds[o.bodies[0] as usize] && !this.within_goal(o, || this.object_area(b, &o.bodies))));
        });
        for (k, _) in decided.iter().flat_map(|(_, out)| out).enumerate().filter(|&(_, &out)| out) {
            for &i in &self.objects[k].bodies {
                self.holds[i as usize] = false;
            }
            held -= self.objects[k].bodies.len();
        }
        self.hold_tasks = tasks;
        m.held_bodies = held as u32;
        m.bulges_held = held == self.bodies;
        if held == 0 {
            return false;
        }
        if held < self.bodies {
            self.update_unheld(m);
        } else {
            self.influence(m);
        }
        true
    }

    /// The bulge update of the objects that do not hold (`holds` false), after the step's
    /// migration with the bulges it carries: their bulges go, their seeds migrate without them
    /// (the held objects' bulges are the other objects' terms there), their sites get bulges and
    /// their gains the correction passes (`bulge_update`), and the held primitives that a
    /// bulge gone or placed reaches migrate again from where they are (`Pass::WithBulges`; a
    /// seed that no changed term reaches ends where it starts). The held objects keep their
    /// gains and goals, but for those that this took out of their band, which then take a
    /// round of the update of their own. Then the contact pieces and the influence graph.
    fn update_unheld(&mut self, m: &mut StepMetrics) {
        let (t, evals) = (Instant::now(), m.field_evals);
        self.update_round(m);
        // the held objects whose migration again (`affected`) took them out of their band, kicked
        // by the new bulges of a neighbour, take an update of their own, the others keeping
        // theirs (until the next step those objects would stay off: in a resting `rain-1000`
        // the single blobs' largest error went 0.27% -> 0.94% without it)
        let mut scratch = std::mem::take(&mut self.area_scratch);
        let mut kicked = false;
        for o in &self.objects {
            let (holds, affected) = (&self.holds, &self.affected);
            let moved = holds[o.bodies[0] as usize] && o.bodies.iter().any(|&i| affected[i as usize]);
            let out = moved && !self.within_goal(o, || self.object_area(&mut scratch, &o.bodies));
            kicked |= out;
            if out {
                m.held_bodies -= o.bodies.len() as u32;
            }
            for &i in &o.bodies {
                self.held_reached[i as usize] = out;
            }
        }
        self.area_scratch = scratch;
        if kicked {
            // the objects the first round updated keep their new bulges
            for (h, &k) in self.holds.iter_mut().zip(&self.held_reached) {
                *h = !k;
            }
            self.update_round(m);
        }
        self.contact_outputs(m);
        m.phase_ms.update += ms(t);
        m.update_evals += m.field_evals - evals;
        self.influence(m);
    }

    /// One round of `update_unheld`: the objects that do not hold drop their bulges and take the
    /// update; the held primitives a dropped or new bulge reaches are left `affected`.
    fn update_round(&mut self, m: &mut StepMetrics) {
        let track = self.solver.track;
        let mut reached = std::mem::take(&mut self.held_reached);
        self.mark_reached_by_unheld_bulges(&mut reached, |_| false);
        self.held_reached = reached;
        // their bulges go, from the primitives and from the lists, which stay valid for the rest
        let (holds, bodies) = (&self.holds, self.bodies);
        let mut kept = bodies as u32;
        self.bulge_map.clear();
        self.bulge_map.extend(0..bodies as u32);
        self.bulge_map.extend(self.prims.bulge_of[bodies..].iter().map(|&parent| {
            if holds[parent as usize] {
                kept += 1;
                kept - 1
            } else {
                NONE
            }
        }));
        self.prims.retain(&self.bulge_map);
        self.nbrs.retain(&self.bulge_map);
        self.neighbours(m);
        for (a, &h) in self.affected.iter_mut().zip(&self.holds) {
            *a = !h;
        }
        self.migrate(Pass::BulgeFree, Subset::Affected, track, true, false, m);
        self.place_bulges(track, m);
        let mut affected = std::mem::take(&mut self.affected);
        self.mark_reached_by_unheld_bulges(&mut affected, |i| self.held_reached[i]);
        self.affected = affected;
        self.migrate(Pass::WithBulges, Subset::Affected, track, true, false, m);
    }

    /// Whether object `o` is within `HOLD_TOLERANCES` tolerances of the goal the last bulge
    /// update set it (its rest area where that update gave it no bulge, if it is one primitive),
    /// or over that goal with a spent gain, from its seeds as they are (`area`: their estimate of
    /// its area, asked for where it counts); an object of several primitives without a goal,
    /// while none of its seeds is squashed.
    fn within_goal(&self, o: &ObjectInfo, area: impl FnOnce() -> f64) -> bool {
        let tolerance = HOLD_TOLERANCES * self.volume.tolerance;
        match self.controllers.get(o.id).filter(|c| c.goal > 0.0) {
            Some(c) => {
                let area = area();
                // over its goal with a gain of 0 (it falls by at most 30% a pass, so below
                // 1e-6), the update could not bring it nearer either
                (c.gain < 1e-6 && area > c.goal) || (area - c.goal).abs() <= tolerance * c.goal
            }
            None if o.bodies.len() == 1 => {
                let goal = self.rest_share[o.bodies[0] as usize];
                (area() - goal).abs() <= tolerance * goal
            }
            // no site without a squashed seed: the update would give it no bulge either
            None => o.bodies.iter().all(|&i| self.outs[i as usize].squashed == 0),
        }
    }

    /// Sets `out[i]` for each body primitive `i` to `also(i)` or whether it is reached by the
    /// bulges of the objects that do not hold (`reached_by_unheld_bulges`), in parallel (a pass
    /// over every body's list: one by one, 2% of a resting `rain-1000`'s step on its main
    /// thread).
    fn mark_reached_by_unheld_bulges(&self, out: &mut [bool], also: impl Fn(usize) -> bool + Sync) {
        let mark = |(i, o): (usize, &mut bool)| *o = also(i) || self.reached_by_unheld_bulges(i);
        self.pool.install(|| out[..self.bodies].par_iter_mut().enumerate().with_min_len(256).for_each(mark));
    }

    /// Whether body primitive `i` holds and a bulge of an object that does not (by its parent)
    /// is in its neighbour list within its reach.
    fn reached_by_unheld_bulges(&self, i: usize) -> bool {
        let (prims, bodies, x, r) = (&self.prims, self.bodies, self.prims.pos[i], self.prims.radius[i]);
        self.holds[i]
            && self.nbrs.of(i).iter().any(|&j| {
                let j = j as usize;
                j >= bodies && !self.holds[prims.bulge_of[j] as usize] && within_reach(x, r, prims.pos[j], prims.radius[j])
            })
    }

    /// The bulge update after the bulge-free first pass: sites, bulges, second pass, and in
    /// `controlled` mode the gain correction pass.
    pub(super) fn place_bulges(&mut self, track: f64, m: &mut StepMetrics) {
        if self.fade_paper <= 0.0 && self.fade_controlled <= 0.0 {
            return;
        }
        // the per-object buffers are the world's, lent out for the update and given back
        let mut s = std::mem::take(&mut self.bulge_scratch);
        self.bulge_update(track, m, &mut s);
        self.bulge_scratch = s;
    }

    fn bulge_update(&mut self, track: f64, m: &mut StepMetrics, scratch: &mut BulgeScratch) {
        let BulgeScratch { objects: per_object, last, measured, areas, system, rows } = scratch;
        per_object.clear();
        let t = Instant::now();
        let n = self.n_seeds;
        // the goals of the objects that take the update (a held one keeps its own; a controller
        // of no object here goes when the step ends)
        for o in self.objects.iter().filter(|o| !self.holds[o.bodies[0] as usize]) {
            if let Some(c) = self.controllers.get_mut(o.id) {
                c.goal = 0.0;
            }
        }
        self.sites.clear();
        self.bulge_sites.clear();
        self.new_bulges_from = self.prims.len();
        // merging is `controlled` mode's: `paper` mode keeps the paper's two sites a run
        let merge = self.fade_paper <= 0.0;
        // found in tasks, appended in order (the sort below orders them by a unique key anyway)
        let (prims, seeds, outs, holds) = (&self.prims, &self.seeds, &self.outs, &self.holds);
        let found = in_tasks(&self.pool, self.threads, self.bodies, &mut self.site_tasks, |range, (sites, scratch)| {
            sites.clear();
            // a primitive without a squashed seed has no site: its seeds stay unread (the
            // bulge-free pass counted them; in a falling rain most blobs touch nothing)
            for i in range.filter(|&i| outs[i].squashed > 0 && !holds[i]) {
                find_sites(i as u32, &seeds[i * n..(i + 1) * n], 0.5 * prims.radius[i], merge, sites, scratch);
            }
        });
        for (sites, _) in found {
            self.sites.extend_from_slice(sites);
        }
        if self.sites.is_empty() {
            m.phase_ms.volume += ms(t);
            return;
        }
        let object = &self.prims.object;
        // (object, loss, parent, seed) is unique: the unstable sort orders as a stable one would
        self.sites.sort_unstable_by(|a, b| {
            object[a.parent as usize].cmp(&object[b.parent as usize]).then(b.fan.total_cmp(&a.fan)).then(a.parent.cmp(&b.parent)).then(a.k.cmp(&b.k))
        });
        let (v, fp, fc) = (self.volume, self.fade_paper, self.fade_controlled);
        // each object with sites: its index in `objects` (sorted by id, see `rebuild_objects`), and
        // in `controlled` mode its bulge-free area, measured in parallel
        measured.clear();
        let mut k = 0;
        while k < self.sites.len() {
            let obj = self.prims.object[self.sites[k].parent as usize];
            measured.push(self.objects.binary_search_by_key(&obj, |o| o.id).ok());
            while k < self.sites.len() && self.prims.object[self.sites[k].parent as usize] == obj {
                k += 1;
            }
        }
        if fc > 0.0 {
            self.object_areas(measured, areas);
        } else {
            areas.clear();
            areas.resize(measured.len(), 0.0);
        }
        let mut objects_with_sites = measured.iter().copied().zip(areas.iter().copied());
        // per object: bound the count, place
        let mut k = 0;
        self.bulge_slots.clear();
        self.bulge_slots.resize(self.bodies, 0);
        while k < self.sites.len() {
            let obj = self.prims.object[self.sites[k].parent as usize];
            let mut e = k;
            while e < self.sites.len() && self.prims.object[self.sites[e].parent as usize] == obj {
                e += 1;
            }
            let keep = (e - k).min(v.max_bulges_per_object as usize);
            let (index, area0) = objects_with_sites.next().expect("one entry an object with sites");
            let bodies: &[u32] = index.map_or(&[], |x| &self.objects[x].bodies);
            let rest: f64 = bodies.iter().map(|&i| self.rest_share[i as usize]).sum();
            let loss: f64 = self.sites[k..k + keep].iter().map(|s| s.fan).sum();
            // the area the bulges restore: the rest area, or for an object of several primitives
            // at most the squash they can see (bulge-free area plus the sites' fan loss). An
            // object fused in flight lost area to blending, not to a squash, and no site
            // restores that: chasing it drove gains to MAX_GAIN and strengths toward
            // MAX_STRENGTH in the rain's piles
            let goal = if bodies.len() > 1 { rest.min(area0 + loss) } else { rest };
            let target = area0 + fc * (goal - area0);
            if fc > 0.0 {
                self.controllers.get_or_insert(obj).goal = target;
            }
            // In `controlled` mode an object at or over its goal without bulges gets none (they
            // only add area), and its gain is spent (0, what the corrections would take it to at
            // 30% a pass); so does one with a spent gain within tolerance below it (its bulges
            // would have no strength). Until session 13 it took bulges at its gain and the
            // corrections stepped that gain down in every pass, re-migrating its seeds and its
            // neighbours' for no gain in area. (Skipping every object within tolerance below
            // its goal left them at its edge, and no resting pile held its bulges.)
            let gain = self.controllers.get_or_insert(obj).gain;
            if fp <= 0.0 && fc > 0.0 && (area0 >= target || (gain == 0.0 && area0 >= target - v.tolerance * goal)) {
                self.controllers.get_or_insert(obj).gain = 0.0;
                k = e;
                continue;
            }
            let first = self.prims.len();
            for s_index in k..k + keep {
                let site = self.sites[s_index];
                let p = site.parent as usize;
                let reach = v.reach * self.prims.radius[p];
                let sp = paper_strength(&site, v.alpha, v.beta, v.placement, reach);
                let strength = (fp * sp + if fc > 0.0 { gain * site.fan / self.rest_share[p] } else { 0.0 }).min(MAX_STRENGTH);
                let slot = self.bulge_slots[p];
                self.prims.push(Primitive {
                    id: BULGE_ID_BASE + 8 * self.prims.id[p] + slot,
                    pos: bulge_position(self.prims.pos[p], self.axes[site.k as usize], &site, v.placement),
                    vel: self.prims.vel[p],
                    mass: 0.0,
                    radius: reach,
                    strength,
                    material: self.prims.material[p],
                    object: obj,
                    bulge_of: site.parent,
                });
                self.bulge_slots[p] += 1;
                self.bulge_sites.push((site, sp));
            }
            per_object.push(ObjectBulges { object: obj, index, first, end: self.prims.len(), loss, area0, goal });
            k = e;
        }
        m.phase_ms.volume += ms(t);
        // second pass: the seeds the bulges reach, each from where the last bulges had moved it
        // off its bulge-free root (`Pass::start`)
        self.lists_with_new_bulges(m);
        self.bulge_changed.clear();
        self.bulge_changed.resize(self.prims.len() - self.bodies, true);
        self.bulge_changed[..self.new_bulges_from - self.bodies].fill(false);
        self.mark_affected();
        m.new_bulge_evals += self.migrate(Pass::NewBulges, Subset::ReachedByChangedBulges, track, false, false, m);
        if fc <= 0.0 {
            return;
        }
        // correction passes: a coupled Newton step on the gains (`jacobian`) from the areas
        // measured after the last pass and the gain terms its seeds left. An object whose
        // residual, less its neighbours' steps, is within tolerance keeps its gain, and a pass
        // re-migrates only the seeds that a bulge whose strength changed reaches (session 4
        // re-ran every seed near any bulge, and re-set gains that had not changed: three passes
        // a step in `funnel-36-high` where one is needed). The last pass's gains stand, and the
        // areas measured after it teach the sensitivities that an object without a diagonal
        // steps on (`Controller::next_gain`): until session 16 one more pass went back to each
        // object's best measured gain, unmeasured, and in a pile that gain had been measured
        // against the neighbours' earlier bulges (`rain-1000`'s landing, 10 steps: 461
        // object-steps over 1% off after the update, against 248 keeping the last pass's gains)
        last.clear();
        last.resize(per_object.len(), None);
        for pass in 0..=MAX_CORRECTIONS {
            let t = Instant::now();
            // every corrected object's area, in parallel
            measured.clear();
            measured.extend(per_object.iter().map(|ob| ob.index.filter(|_| ob.loss > 0.0)));
            self.object_areas(measured, areas);
            system.clear();
            rows.clear();
            for (idx, ob) in per_object.iter().enumerate() {
                let Some(index) = ob.index.filter(|_| ob.loss > 0.0) else { continue };
                let target = ob.area0 + fc * (ob.goal - ob.area0);
                let c = self.controllers.get_mut(ob.object).expect("inserted above");
                c.observe(&mut last[idx], areas[idx], ob.loss);
                if pass == MAX_CORRECTIONS {
                    continue;
                }
                let (residual, tolerance, gain) = (target - areas[idx], v.tolerance * ob.goal, c.gain);
                // the step of an object whose own bulges reach no root they can move
                let step = if residual.abs() <= tolerance { 0.0 } else { c.next_gain(areas[idx], target, ob.loss) - gain };
                let (outs, controllers) = (&self.outs, &self.controllers);
                let shares = self.objects[index].bodies.iter().map(|&i| &outs[i as usize].share);
                system.add_row(Row { object: ob.object, diagonal: 0.0, residual, tolerance, gain, step }, shares, |o| controllers.get(o).map_or(0.0, |c| c.gain));
                rows.push(idx);
            }
            if pass == MAX_CORRECTIONS {
                m.phase_ms.volume += ms(t);
                break;
            }
            system.solve();
            let mut changed = false;
            self.bulge_changed.clear();
            self.bulge_changed.resize(self.prims.len() - self.bodies, false);
            self.gain_ratios.clear();
            for (row, &idx) in system.rows().iter().zip(rows.iter()) {
                if row.step == 0.0 {
                    continue;
                }
                let ObjectBulges { object, first, end, .. } = per_object[idx];
                let g1 = row.gain + row.step;
                if row.gain > 0.0 {
                    self.gain_ratios.push((object, g1 / row.gain));
                }
                self.controllers.get_mut(object).expect("inserted above").gain = g1;
                self.set_gain(first, end, fp, g1);
                self.bulge_changed[first - self.bodies..end - self.bodies].fill(true);
                changed = true;
            }
            m.phase_ms.volume += ms(t);
            if !changed {
                break;
            }
            self.gain_ratios.sort_unstable_by_key(|&(o, _)| o);
            self.mark_affected();
            m.correction_evals += self.migrate(Pass::Correction, Subset::ReachedByChangedBulges, track, false, false, m);
            m.correction_passes += 1;
        }
    }

    /// The neighbour lists once this update's bulges are placed: where held objects' bulges came
    /// before them and the lists still hold every pair within reach for those (a step that holds
    /// some objects), the new ones are taken in (`Neighbours::insert`); else built again
    /// (`neighbours`).
    fn lists_with_new_bulges(&mut self, m: &mut StepMetrics) {
        let (first, bodies, prims) = (self.new_bulges_from, self.bodies, &self.prims);
        let valid = || self.nbrs.validity(&prims.pos[..first], &prims.radius[..first], &prims.object[..first], bodies) == Validity::Valid;
        if first == bodies || !self.nbrs.holds_bulges() || !valid() {
            self.neighbours(m);
            return;
        }
        let t = Instant::now();
        // cells that hold every pair within `R_i + R_b + 1.5 skin`, the lists' own skin
        let r_max = prims.radius.iter().copied().fold(0.0, f64::max);
        let margin = DVec2::splat(r_max);
        self.bulge_grid.rebuild(&prims.pos[first..], -margin, self.size + margin, (2.0 * r_max + 1.5 * self.nbrs.skin()).max(1.0));
        self.nbrs.insert(&self.bulge_grid, &prims.pos, &prims.radius, &prims.object, first);
        m.phase_ms.neighbours += ms(t);
    }

    /// The seed estimate of each object `objects[q]` indexes (`Boundaries::object_area`; 0 for
    /// `None`) into `out`, measured in tasks (`in_tasks`). Each area is one object's sum: the
    /// same bits on any thread count.
    fn object_areas(&mut self, objects: &[Option<usize>], out: &mut Vec<f64>) {
        let mut tasks = std::mem::take(&mut self.area_tasks);
        let this = &*self;
        let measured = in_tasks(&this.pool, this.threads, objects.len(), &mut tasks, |range, (b, areas)| {
            areas.clear();
            areas.extend(objects[range].iter().map(|x| x.map_or(0.0, |x| this.object_area(b, &this.objects[x].bodies))));
        });
        out.clear();
        for (_, areas) in measured {
            out.extend_from_slice(areas);
        }
        self.area_tasks = tasks;
    }

    /// Sets the strengths of bulges `first..end` (one object's) for controller gain `gain`.
    pub(super) fn set_gain(&mut self, first: usize, end: usize, fade_paper: f64, gain: f64) {
        for b in first..end {
            let (site, sp) = self.bulge_sites[b - self.new_bulges_from];
            self.prims.strength[b] = (fade_paper * sp + gain * site.fan / self.rest_share[site.parent as usize]).min(MAX_STRENGTH);
        }
    }

    /// Marks the body primitives of the objects that take the update (`holds` false) whose
    /// neighbour lists hold a bulge flagged in `bulge_changed` (every new bulge for the second
    /// pass, those whose strength changed for a correction pass).
    pub(super) fn mark_affected(&mut self) {
        let (bodies, changed) = (self.bodies, &self.bulge_changed);
        for i in 0..bodies {
            if self.holds[i] {
                self.affected[i] = false;
                continue;
            }
            let (x, r) = (self.prims.pos[i], self.prims.radius[i]);
            self.affected[i] = self.nbrs.of(i).iter().any(|&j| {
                let j = j as usize;
                j >= bodies && changed[j - bodies] && within_reach(x, r, self.prims.pos[j], self.prims.radius[j])
            });
        }
    }
}

/// One object's share of a bulge update: its index in `objects` (its body primitives), its
/// bulges `first..end`, its total fan loss, its bulge-free area and its rest area.
#[derive(Clone, Copy, Debug)]
pub(super) struct ObjectBulges {
    pub(super) object: u32,
    pub(super) index: Option<usize>,
    pub(super) first: usize,
    pub(super) end: usize,
    pub(super) loss: f64,
    area0: f64,
    /// The area the controller steers the object's area toward (its rest area, or less; see
    /// `bulge_update`).
    goal: f64,
}

/// The bulge update's per-object buffers, kept between steps.
#[derive(Debug, Default)]
pub(crate) struct BulgeScratch {
    pub(super) objects: Vec<ObjectBulges>,
    /// `(gain, area)` last measured, per object (see `Controller::correct`).
    last: Vec<Option<(f64, f64)>>,
    /// The objects (`World::objects` indices) whose areas a pass measures, and their areas.
    measured: Vec<Option<usize>>,
    areas: Vec<f64>,
    /// The correction passes' linearised system, and each row's index in `objects`.
    system: GainSystem,
    rows: Vec<usize>,
}

/// One task's sites and `find_sites`' scratch.
pub(super) type SiteBuffer = (Vec<Site>, Vec<(f64, f64, usize, usize)>);

