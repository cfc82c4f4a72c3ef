//! The whole state of a world as a JSON document: what `isoblob run --export-state` and the
//! app's "Save" write, and what `isoblob run STATE.json` and the app continue from, exactly
//! (same bits, so the same `state_hash`). It keeps the fields a reader checks (`iso`,
//! `primitives[]` with `id x y vx vy radius strength object material bulge_of`, `objects[]` with
//! `id area`) and adds everything the next step depends on: the scene's settings, every seed,
//! each primitive's mass, area share and last contact load, the controllers and the fades.
//!
//! Files are written atomically: to a temporary file in the same directory, then renamed over
//! the old one, so a crash mid-save leaves the previous file whole.

use std::io::Write;
use std::path::Path;

use glam::DVec2;
use serde::{Deserialize, Serialize};

use crate::kernel::ISO;
use crate::scene::{Scene, VolumeMode};
use crate::scene_file::{validate, SceneError};
use crate::state::{Primitive, Primitives, Seed, NONE};
use crate::volume::Controller;
use crate::world::{World, WorldOptions};

/// The `format` field of a state file.
pub const FORMAT: &str = "isoblob-state";
pub const VERSION: u32 = 1;

#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SavedPrimitive {
    pub id: u32,
    pub x: f64,
    pub y: f64,
    pub vx: f64,
    pub vy: f64,
    /// Radius of influence.
    pub radius: f64,
    pub strength: f64,
    pub object: u32,
    pub material: String,
    /// `null` for a body primitive; the parent's id for a bulge.
    pub bulge_of: Option<u32>,
    pub mass: f64,
    /// Rest area share (body primitives).
    pub rest_share: f64,
    /// Contact load of the last substep (it sets the next step's substeps).
    pub load: f64,
    /// Contact-core rate of the last substep.
    pub core_rate: f64,
}

#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SavedObject {
    pub id: u32,
    /// Its area (the seed estimate; `isoblob run --export-state` writes the reference quadrature).
    pub area: f64,
    pub primitives: Vec<u32>,
}

/// The seeds of one body primitive, one array per field.
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SavedSeeds {
    pub t: Vec<f64>,
    pub t0: Vec<f64>,
    pub t_eq: Vec<f64>,
    pub c: Vec<f64>,
    pub flags: Vec<u8>,
    pub evals: Vec<u8>,
    pub dominated_by: Vec<u32>,
}

#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SavedController {
    pub object: u32,
    pub gain: f64,
    pub sensitivity: f64,
    /// The last bulge update's goal area (0: none; files written before session 12 have none).
    #[serde(default)]
    pub goal: f64,
}

#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SavedState {
    pub format: String,
    pub version: u32,
    pub iso: f64,
    pub step: u64,
    pub time: f64,
    pub volume_mode: VolumeMode,
    pub fade_paper: f64,
    pub fade_controlled: f64,
    pub next_object: u32,
    /// The scene's settings (its `primitives` are the ones it started from, for a reset).
    pub scene: Scene,
    pub primitives: Vec<SavedPrimitive>,
    pub objects: Vec<SavedObject>,
    /// Seeds of each body primitive, in the order of `primitives`.
    pub seeds: Vec<SavedSeeds>,
    pub controllers: Vec<SavedController>,
}

impl World {
    /// The whole state.
    pub fn save_state(&self) -> SavedState {
        let p = &self.prims;
        let n = self.n_seeds;
        let primitives = (0..p.len())
            .map(|i| SavedPrimitive {
                id: p.id[i],
                x: p.pos[i].x,
                y: p.pos[i].y,
                vx: p.vel[i].x,
                vy: p.vel[i].y,
                radius: p.radius[i],
                strength: p.strength[i],
                object: p.object[i],
                material: self.materials[p.material[i] as usize].name.clone(),
                bulge_of: (p.bulge_of[i] != NONE).then(|| p.id[p.bulge_of[i] as usize]),
                mass: p.mass[i],
                rest_share: if i < self.bodies { self.rest_share[i] } else { 0.0 },
                load: if i < self.bodies { self.outs[i].load } else { 0.0 },
                core_rate: if i < self.bodies { self.core_rate[i] } else { 0.0 },
            })
            .collect();
        let seeds = (0..self.bodies)
            .map(|i| {
                let s = &self.seeds[i * n..(i + 1) * n];
                SavedSeeds {
                    t: s.iter().map(|x| x.t).collect(),
                    t0: s.iter().map(|x| x.t0).collect(),
                    t_eq: s.iter().map(|x| x.t_eq).collect(),
                    c: s.iter().map(|x| x.c).collect(),
                    flags: s.iter().map(|x| x.flags).collect(),
                    evals: s.iter().map(|x| x.evals).collect(),
                    dominated_by: s.iter().map(|x| if x.dominated_by == NONE { NONE } else { p.id[x.dominated_by as usize] }).collect(),
                }
            })
            .collect();
        SavedState {
            format: FORMAT.into(),
            version: VERSION,
            iso: ISO,
            step: self.step,
            time: self.time,
            volume_mode: self.mode,
            fade_paper: self.fade_paper,
            fade_controlled: self.fade_controlled,
            next_object: self.next_object,
            scene: self.scene.clone(),
            primitives,
            objects: self.objects.iter().map(|o| SavedObject { id: o.id, area: o.area, primitives: o.bodies.iter().map(|&i| p.id[i as usize]).collect() }).collect(),
            seeds,
            controllers: self.controllers.iter().map(|(object, c)| SavedController { object, gain: c.gain, sensitivity: c.sensitivity, goal: c.goal }).collect(),
        }
    }

    /// Continues from a saved state; `origin` names it in errors. Everything is checked first.
    pub fn from_state(state: &SavedState, origin: &str, options: WorldOptions) -> Result<World, SceneError> {
        let bad = |field: String, msg: String| SceneError::Invalid { origin: origin.to_string(), field, msg };
        if state.format != FORMAT {
            return Err(bad("format".into(), format!("'{}' is not an isoblob state (expected '{FORMAT}')", state.format)));
        }
        if state.version != VERSION {
            return Err(bad("version".into(), format!("{} is not supported (this build reads version {VERSION})", state.version)));
        }
        if let Some(n) = options.seeds {
            if n != state.scene.seeds {
                return Err(bad("seeds".into(), format!("a saved state keeps its {} seeds per primitive; --seeds {n} cannot change them", state.scene.seeds)));
            }
        }
        validate(&state.scene, origin)?;
        let scene = state.scene.clone();
        let materials = scene.resolved_materials();
        let n = scene.seeds as usize;
        let fin = |x: f64| x.is_finite();
        let bodies = state.primitives.iter().take_while(|p| p.bulge_of.is_none()).count();
        if state.primitives[bodies..].iter().any(|p| p.bulge_of.is_none()) {
            return Err(bad("primitives".into(), "body primitives must come before bulges".into()));
        }
        if bodies > crate::scene::MAX_PRIMITIVES {
            return Err(bad("primitives".into(), format!("{bodies} body primitives: at most {}", crate::scene::MAX_PRIMITIVES)));
        }
        if state.seeds.len() != bodies {
            return Err(bad("seeds".into(), format!("{} seed lists for {bodies} body primitives", state.seeds.len())));
        }
        let index_of_id = |id: u32| state.primitives[..bodies].iter().position(|p| p.id == id);
        let mut prims = Primitives::default();
        for (k, p) in state.primitives.iter().enumerate() {
            let f = |x: &str| format!("primitives[{k}].{x}");
            for (name, v) in [("x", p.x), ("y", p.y), ("vx", p.vx), ("vy", p.vy), ("strength", p.strength), ("mass", p.mass), ("rest_share", p.rest_share), ("load", p.load), ("core_rate", p.core_rate)] {
                if !fin(v) {
                    return Err(bad(f(name), format!("{v} must be finite")));
                }
            }
            if !crate::scene::RADIUS_RANGE.contains(&p.radius) && p.bulge_of.is_none() {
                return Err(bad(f("radius"), format!("{} is out of range: allowed {:?}", p.radius, crate::scene::RADIUS_RANGE)));
            }
            if !(p.radius > 0.0 && p.radius.is_finite() && p.strength >= 0.0) {
                return Err(bad(f("radius"), format!("{} must be positive and the strength non-negative", p.radius)));
            }
            if k < bodies && (p.mass.is_nan() || p.mass <= 0.0) {
                return Err(bad(f("mass"), format!("{} must be positive", p.mass)));
            }
            let material = materials.iter().position(|m| m.name == p.material).ok_or_else(|| bad(f("material"), format!("unknown material '{}'", p.material)))? as u16;
            let bulge_of = match p.bulge_of {
                None => NONE,
                Some(id) => index_of_id(id).ok_or_else(|| bad(f("bulge_of"), format!("no body primitive has id {id}")))? as u32,
            };
            prims.push(Primitive { id: p.id, pos: DVec2::new(p.x, p.y), vel: DVec2::new(p.vx, p.vy), mass: p.mass, radius: p.radius, strength: p.strength, material, object: p.object, bulge_of });
        }
        let mut seeds = Vec::with_capacity(bodies * n);
        for (i, s) in state.seeds.iter().enumerate() {
            let lens = [s.t.len(), s.t0.len(), s.t_eq.len(), s.c.len(), s.flags.len(), s.evals.len(), s.dominated_by.len()];
            if lens.iter().any(|&l| l != n) {
                return Err(bad(format!("seeds[{i}]"), format!("every array must hold {n} seeds (the scene's seeds per primitive)")));
            }
            let r = prims.radius[i];
            for k in 0..n {
                let inside = |x: f64| fin(x) && (0.0..=r).contains(&x);
                if !(inside(s.t[k]) && inside(s.t0[k]) && fin(s.t_eq[k]) && fin(s.c[k])) {
                    return Err(bad(format!("seeds[{i}]"), format!("seed {k} must be finite with t in [0, {r}]")));
                }
                let dominated_by = if s.dominated_by[k] == NONE {
                    NONE
                } else {
                    index_of_id(s.dominated_by[k]).ok_or_else(|| bad(format!("seeds[{i}].dominated_by"), format!("no body primitive has id {}", s.dominated_by[k])))? as u32
                };
                // the contact pieces' parts are written by the next migration before they are read
                seeds.push(Seed { t: s.t[k], t0: s.t0[k], t_eq: s.t_eq[k], c: s.c[k], flags: s.flags[k], evals: s.evals[k], dominated_by, ..Default::default() });
            }
        }
        for (name, v) in [("fade_paper", state.fade_paper), ("fade_controlled", state.fade_controlled)] {
            if !(fin(v) && (0.0..=1.0).contains(&v)) {
                return Err(bad(name.into(), format!("{v} must be in [0, 1]")));
            }
        }
        if !(fin(state.time) && state.time >= 0.0) {
            return Err(bad("time".into(), format!("{} must be finite and not negative", state.time)));
        }
        let mut w = World::assemble(scene, origin, prims, bodies, seeds, options)?;
        w.step = state.step;
        w.time = state.time;
        w.mode = state.volume_mode;
        w.fade_paper = state.fade_paper;
        w.fade_controlled = state.fade_controlled;
        w.next_object = state.next_object.max(state.primitives.iter().map(|p| p.object + 1).max().unwrap_or(0));
        for (i, p) in state.primitives[..bodies].iter().enumerate() {
            w.rest_share[i] = p.rest_share;
            w.outs[i].load = p.load;
            w.core_rate[i] = p.core_rate;
        }
        for c in &state.controllers {
            if fin(c.gain) && fin(c.sensitivity) && fin(c.goal) {
                w.controllers.insert(c.object, Controller { gain: c.gain, sensitivity: c.sensitivity, goal: c.goal.max(0.0) });
            }
        }
        w.refresh_frame();
        Ok(w)
    }
}

/// Reads a state file.
pub fn load_state_file(path: &Path) -> Result<World, SceneError> {
    load_state_file_with(path, WorldOptions::default())
}

/// Reads a state file with options (threads; seeds must match the file's).
pub fn load_state_file_with(path: &Path, options: WorldOptions) -> Result<World, SceneError> {
    let shown = path.display().to_string();
    let text = std::fs::read_to_string(path).map_err(|source| SceneError::Io { path: shown.clone(), source })?;
    let state: SavedState = serde_json::from_str(&text).map_err(|e| SceneError::Parse { origin: shown.clone(), line: e.line(), col: e.column(), msg: e.to_string() })?;
    World::from_state(&state, &shown, options)
}

/// Writes `state` as JSON to `path` atomically.
pub fn save_state_file(path: &Path, state: &SavedState) -> std::io::Result<()> {
    write_atomically(path, |w| serde_json::to_writer_pretty(w, state).map_err(std::io::Error::other))
}

/// Writes a file atomically: `write` fills a temporary file beside `path`, which is then
/// flushed to disk and renamed over `path`. If `write` fails (or the process dies before the
/// rename), `path` keeps its old content and the temporary file is removed when possible.
pub fn write_atomically(path: &Path, write: impl FnOnce(&mut std::io::BufWriter<std::fs::File>) -> std::io::Result<()>) -> std::io::Result<()> {
    let dir = path.parent().filter(|d| !d.as_os_str().is_empty()).unwrap_or(Path::new("."));
    let name = path.file_name().ok_or_else(|| std::io::Error::new(std::io::ErrorKind::InvalidInput, "no file name"))?;
    let tmp = dir.join(format!(".{}.tmp-{}", name.to_string_lossy(), std::process::id()));
    let result = (|| {
        let mut f = std::io::BufWriter::new(std::fs::File::create(&tmp)?);
        write(&mut f)?;
        f.flush()?;
        f.get_ref().sync_all()?;
        Ok(())
    })();
    match result {
        Ok(()) => std::fs::rename(&tmp, path).inspect_err(|_| {
            let _ = std::fs::remove_file(&tmp);
        }),
        Err(e) => {
            let _ = std::fs::remove_file(&tmp);
            Err(e)
        }
    }
}
