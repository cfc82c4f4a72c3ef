//! The app's state and its actions, with no window: the running world, the scene it came
//! from, the fixed-rate clock, the grabbed blob, the panel's settings and figures. The panel,
//! the mouse and the keyboard all act through these methods, so tests drive them headless.
//!
//! Spawning and removing a blob rebuild the world from [`scene_of`] the current one (every
//! primitive where it is and moving as it moves, the live volume mode kept).

use std::path::Path;

use glam::DVec2;
use isoblob_render::Overlays;
use isoblob_sim::scene::VolumeMode;
use isoblob_sim::scene::MAX_PRIMITIVES;
use isoblob_sim::scene_file::scene_to_ron;
use isoblob_sim::{Material, PrimitiveSpec, Scene, SceneError, World, WorldOptions};

use super::e2e;
use super::history::AreaHistory;
use super::materials::palette;
use super::snapshot::{ensure_material, free_spot, scene_of, SPAWN_RADIUS};
use super::stats::{RenderTimes, Stats};

/// The scene the app opens with.
pub const DEFAULT_SCENE: &str = "funnel-18-medium";
/// Simulation speed range (simulated seconds per real second).
pub const SPEED_RANGE: std::ops::RangeInclusive<f64> = 0.1..=4.0;
/// Most steps one frame may run; past that the simulation falls behind real time rather than
/// spiralling (each frame taking longer to catch up than the last).
pub const MAX_STEPS_PER_FRAME: u32 = 4;
/// Longest frame the clock counts (a stall, a dragged window) in real seconds.
const MAX_FRAME_S: f64 = 0.25;
/// A grabbed blob's velocity is this rate (1/s) times its distance to the cursor: it closes
/// the gap with a time constant of 1/15 s, and keeps that velocity when released (a throw).
const GRAB_RATE: f64 = 15.0;
/// Fastest a grabbed blob is pulled, in units per second.
const GRAB_MAX_SPEED: f64 = 3000.0;
/// A press hits a primitive within this many visible radii (half its radius of influence) of
/// its centre.
const HIT_REACH: f64 = 1.15;

/// A line the panel shows under the scene picker.
#[derive(Clone, Debug, PartialEq)]
pub enum Message {
    Info(String),
    Error(String),
}

/// A blob held by the mouse: body primitive `index` is pulled toward `target` each step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Grab {
    pub index: usize,
    pub target: DVec2,
}

/// Everything the app is and does, without a window.
pub struct AppState {
    world: World,
    /// The scene as loaded: what Reset returns to.
    loaded: Scene,
    /// Where it came from: an embedded scene's name or a file path.
    source: String,
    options: WorldOptions,
    paused: bool,
    speed: f64,
    /// Simulated seconds owed to the clock, less than one step after each frame.
    accumulator: f64,
    /// Single steps asked for and not run yet.
    pending_steps: u32,
    /// Steps run since the app started (across scenes, resets and rebuilds).
    steps: u64,
    /// Steps and simulated seconds since the current scene was loaded or reset (a spawn or a
    /// removal rebuilds the world, whose own count restarts; these go on).
    scene_steps: u64,
    time: f64,
    grab: Option<Grab>,
    /// The spawn palette and the chosen material's name.
    palette: Vec<Material>,
    material: String,
    pub overlays: Overlays,
    /// Whether the renderer can draw the heat map (the window sets it).
    pub heat_supported: bool,
    /// The panel's path fields.
    pub open_path: String,
    pub save_path: String,
    message: Option<Message>,
    /// The world was changed by hand (spawn, remove, drag) since it was loaded or saved.
    edited: bool,
    /// An action that would discard those changes, waiting for the user to confirm.
    pending: Option<Pending>,
    /// The user confirmed quitting.
    quit: bool,
    pub stats: Stats,
    history: AreaHistory,
    /// What the panel last showed of the statistics and the area plot.
    pub(crate) readout: super::panel::Readout,
}

impl AppState {
    /// The app on scene `source` (an embedded name, a `.ron` scene or a `.json` state file).
    pub fn new(source: &str, options: WorldOptions) -> Result<AppState, SceneError> {
        let (loaded, world) = open_source(source, options)?;
        let palette = palette(world.frame().materials);
        let material = palette[0].name.clone();
        let mut state = AppState {
            world,
            loaded,
            source: source.to_string(),
            options,
            paused: false,
            speed: 1.0,
            accumulator: 0.0,
            pending_steps: 0,
            steps: 0,
            scene_steps: 0,
            time: 0.0,
            grab: None,
            palette,
            material,
            overlays: Overlays::default(),
            heat_supported: false,
            open_path: String::new(),
            save_path: format!("{}-saved.json", file_stem(source)),
            message: None,
            edited: false,
            pending: None,
            quit: false,
            stats: Stats::default(),
            history: AreaHistory::default(),
            readout: Default::default(),
        };
        state.restarted();
        Ok(state)
    }

    pub fn world(&self) -> &World {
        &self.world
    }

    /// The embedded scene's name or the file path the running scene was loaded from.
    pub fn source(&self) -> &str {
        &self.source
    }

    pub fn message(&self) -> Option<&Message> {
        self.message.as_ref()
    }

    pub fn paused(&self) -> bool {
        self.paused
    }

    pub fn speed(&self) -> f64 {
        self.speed
    }

    /// Steps run since the app started.
    pub fn steps(&self) -> u64 {
        self.steps
    }

    /// Steps since the scene was loaded or reset.
    pub fn scene_steps(&self) -> u64 {
        self.scene_steps
    }

    /// Simulated seconds since the scene was loaded or reset.
    pub fn time(&self) -> f64 {
        self.time
    }

    pub fn grab(&self) -> Option<Grab> {
        self.grab
    }

    pub fn palette(&self) -> &[Material] {
        &self.palette
    }

    /// The material "Spawn blob" uses.
    pub fn material(&self) -> &str {
        &self.material
    }

    pub fn history(&self) -> &AreaHistory {
        &self.history
    }

    /// Whether the world was changed by hand since it was loaded or saved.
    pub fn edited(&self) -> bool {
        self.edited
    }

    /// The action waiting for "discard unsaved changes?", if any.
    pub fn pending(&self) -> Option<&Pending> {
        self.pending.as_ref()
    }

    // --- Actions that discard changes ask first ----------------------------------------

    /// Reset, asking first when the world was edited.
    pub fn request_reset(&mut self) {
        self.ask_or_do(Pending::Reset);
    }

    /// Load a scene, asking first when the world was edited.
    pub fn request_load(&mut self, source: &str) {
        self.ask_or_do(Pending::Load(source.to_string()));
    }

    /// Quit: true when the app may close now. With unsaved edits the first request asks; a
    /// second one (closing again) discards and quits.
    pub fn request_quit(&mut self) -> bool {
        if !self.edited || self.pending == Some(Pending::Quit) {
            return true;
        }
        self.pending = Some(Pending::Quit);
        e2e::log(format_args!("asks before discarding unsaved changes"));
        false
    }

    /// The user chose to discard: carries out the pending action. Returns true when it was
    /// quitting (the window then closes).
    pub fn confirm_discard(&mut self) -> bool {
        match self.pending.take() {
            Some(Pending::Reset) => {
                self.reset();
                false
            }
            Some(Pending::Load(s)) => {
                self.load(&s);
                false
            }
            Some(Pending::Quit) => true,
            None => false,
        }
    }

    /// Marks the app for closing (after a confirmed quit).
    pub fn quit_now(&mut self) {
        self.quit = true;
    }

    /// Whether the window should close.
    pub fn should_quit(&self) -> bool {
        self.quit
    }

    /// The user chose to keep the changes.
    pub fn cancel_discard(&mut self) {
        self.pending = None;
    }

    fn ask_or_do(&mut self, action: Pending) {
        if self.edited {
            self.pending = Some(action);
        } else {
            self.pending = Some(action);
            self.confirm_discard();
        }
    }

    // --- Scenes -------------------------------------------------------------------------

    /// Loads an embedded scene by name or a scene file by path. On failure the running scene
    /// keeps going and the error is shown.
    pub fn load(&mut self, source: &str) -> bool {
        let source = source.trim();
        let keep_mode = !source.ends_with(".json");
        let result = open_source(source, self.options).map(|(scene, mut world)| {
            if keep_mode {
                world.set_volume_mode(self.world.volume_mode());
            }
            (scene, world)
        });
        match result {
            Ok((scene, world)) => {
                self.loaded = scene;
                self.world = world;
                self.source = source.to_string();
                self.save_path = format!("{}-saved.json", file_stem(source));
                self.palette = palette(self.world.frame().materials);
                if !self.palette.iter().any(|m| m.name == self.material) {
                    self.material = self.palette[0].name.clone();
                }
                self.message = Some(Message::Info(format!("loaded {source}")));
                self.edited = false;
                self.restarted();
                e2e::log(format_args!("loaded {source}"));
                true
            }
            Err(e) => {
                self.message = Some(Message::Error(e.to_string()));
                false
            }
        }
    }

    /// Loads the `k`-th embedded scene (0-based, menu order).
    pub fn load_index(&mut self, k: usize) -> bool {
        match isoblob_sim::embedded::names().nth(k) {
            Some(name) => self.load(name),
            None => false,
        }
    }

    /// Starts the loaded scene again, keeping the live volume mode.
    pub fn reset(&mut self) {
        let mode = self.world.volume_mode();
        match World::new(&self.loaded, self.options) {
            Ok(mut world) => {
                world.set_volume_mode(mode);
                self.world = world;
                self.message = None;
                self.edited = false;
                self.restarted();
            }
            Err(e) => self.message = Some(Message::Error(e.to_string())),
        }
    }

    /// Saves to `path`, atomically (a temporary file renamed over the old one): a `.json` path
    /// gets the whole state, which `isoblob run` and the app continue from exactly; any other
    /// path a RON scene of the primitives where they are, with the scene's settings and the
    /// volume mode.
    pub fn save(&mut self, path: &str) -> bool {
        let path = path.trim();
        if path.is_empty() {
            self.message = Some(Message::Error("save: give a file path, such as my-scene.json".into()));
            return false;
        }
        let target = std::path::Path::new(path);
        let result = if path.ends_with(".json") {
            isoblob_sim::state_file::save_state_file(target, &self.world.save_state()).map(|()| format!("saved {path} (the whole state, step {})", self.world.step_count()))
        } else {
            let mut scene = scene_of(&self.world);
            if scene.name.is_empty() {
                scene.name = file_stem(path);
            }
            let text = scene_to_ron(&scene);
            isoblob_sim::state_file::write_atomically(target, |w| std::io::Write::write_all(w, text.as_bytes())).map(|()| format!("saved {path} ({} primitives)", scene.primitives.len()))
        };
        match result {
            Ok(msg) => {
                self.message = Some(Message::Info(msg));
                self.edited = false;
                true
            }
            Err(e) => {
                self.message = Some(Message::Error(format!("{path}: cannot write: {e}")));
                false
            }
        }
    }

    // --- Settings -----------------------------------------------------------------------

    pub fn set_volume_mode(&mut self, mode: VolumeMode) {
        self.world.set_volume_mode(mode);
    }

    /// off -> paper -> controlled -> off.
    pub fn cycle_volume_mode(&mut self) {
        let all = VolumeMode::ALL;
        let k = all.iter().position(|m| *m == self.world.volume_mode()).unwrap_or(0);
        self.world.set_volume_mode(all[(k + 1) % all.len()]);
    }

    pub fn set_paused(&mut self, paused: bool) {
        self.paused = paused;
        self.accumulator = 0.0;
    }

    pub fn toggle_pause(&mut self) {
        self.set_paused(!self.paused);
    }

    /// Pauses, and runs one step with the next frame.
    pub fn single_step(&mut self) {
        self.set_paused(true);
        self.pending_steps += 1;
    }

    pub fn set_speed(&mut self, speed: f64) {
        if speed.is_finite() {
            self.speed = speed.clamp(*SPEED_RANGE.start(), *SPEED_RANGE.end());
        }
    }

    /// Chooses the material "Spawn blob" uses (a name from the palette).
    pub fn set_material(&mut self, name: &str) {
        if self.palette.iter().any(|m| m.name == name) {
            self.material = name.to_string();
        }
    }

    // --- Blobs --------------------------------------------------------------------------

    /// Adds a blob of the chosen material at `at` (world coordinates), or at a free place near
    /// the top of the box when `None`. A point outside the box is refused.
    pub fn spawn(&mut self, at: Option<DVec2>) -> bool {
        let material = self.material.clone();
        self.spawn_material(&material, at)
    }

    /// As [`AppState::spawn`], with a material of the palette by name.
    pub fn spawn_material(&mut self, material: &str, at: Option<DVec2>) -> bool {
        let Some(mat) = self.palette.iter().find(|m| m.name == material).cloned() else {
            self.message = Some(Message::Error(format!("spawn: no material '{material}' in the palette")));
            return false;
        };
        let mut scene = scene_of(&self.world);
        let (w, h) = scene.size;
        let pos = match at {
            Some(p) if p.is_finite() && p.x >= 0.0 && p.x <= w && p.y >= 0.0 && p.y <= h => p,
            Some(_) => return false,
            None => free_spot(&scene, SPAWN_RADIUS),
        };
        if scene.primitives.len() >= MAX_PRIMITIVES {
            self.message = Some(Message::Error(format!("spawn: the scene already holds {} primitives, the most a scene may; remove some first", scene.primitives.len())));
            return false;
        }
        let name = ensure_material(&mut scene, &mat);
        scene.primitives.push(PrimitiveSpec { material: Some(name), ..PrimitiveSpec::at(pos.x, pos.y) });
        let done = self.rebuild(&scene);
        self.edited |= done;
        done
    }

    /// The body primitive whose visible disc holds world point `p` (the nearest centre, as a
    /// fraction of its radius, when several do).
    pub fn primitive_at(&self, p: DVec2) -> Option<usize> {
        let f = self.world.frame();
        let prims = f.primitives;
        (0..f.bodies)
            .map(|i| (i, (prims.pos[i] - p).length() / (0.5 * prims.radius[i])))
            .filter(|(_, d)| *d <= HIT_REACH)
            .min_by(|a, b| a.1.total_cmp(&b.1))
            .map(|(i, _)| i)
    }

    /// Removes the blob (body primitive) at world point `p`, if any.
    pub fn remove_at(&mut self, p: DVec2) -> bool {
        let Some(i) = self.primitive_at(p) else { return false };
        let mut scene = scene_of(&self.world);
        scene.primitives.remove(i);
        let done = self.rebuild(&scene);
        self.edited |= done;
        done
    }

    /// Grabs the blob at world point `p`, if any; it is pulled toward `p` from the next step.
    pub fn grab_at(&mut self, p: DVec2) -> bool {
        self.grab = self.primitive_at(p).map(|index| Grab { index, target: self.clamp_target(index, p) });
        if let Some(g) = self.grab {
            let q = self.world.frame().primitives.pos[g.index];
            e2e::log(format_args!("grab {} at {:.1} {:.1}", g.index, q.x, q.y));
            self.edited = true;
        }
        self.grab.is_some()
    }

    /// Moves the grab's target to world point `p`.
    pub fn drag_to(&mut self, p: DVec2) {
        if let Some(g) = self.grab {
            self.grab = Some(Grab { target: self.clamp_target(g.index, p), ..g });
        }
    }

    /// Lets go of the grabbed blob: it keeps its velocity (a throw) and falls.
    pub fn release(&mut self) {
        if let Some(g) = self.grab.take() {
            let f = self.world.frame();
            let (q, v) = (f.primitives.pos[g.index], f.primitives.vel[g.index]);
            e2e::log(format_args!("release {} at {:.1} {:.1} velocity {:.1} {:.1}", g.index, q.x, q.y, v.x, v.y));
        }
    }

    /// `p` kept far enough inside the box that primitive `i`'s visible disc stays in it.
    fn clamp_target(&self, i: usize, p: DVec2) -> DVec2 {
        let f = self.world.frame();
        let r = (0.5 * f.primitives.radius[i]).min(0.25 * f.size.min_element());
        p.clamp(DVec2::splat(r), f.size - DVec2::splat(r))
    }

    // --- The clock ----------------------------------------------------------------------

    /// Runs the steps that `real_s` seconds of real time at the current speed are worth (at
    /// most [`MAX_STEPS_PER_FRAME`]; the remainder carries over), plus any single step asked
    /// for. Returns the steps run.
    pub fn advance(&mut self, real_s: f64) -> u32 {
        let dt = self.world.scene().dt;
        let mut n = std::mem::take(&mut self.pending_steps);
        if !self.paused && real_s.is_finite() {
            self.accumulator += real_s.clamp(0.0, MAX_FRAME_S) * self.speed;
            let due = (self.accumulator / dt).floor();
            let run = due.min(MAX_STEPS_PER_FRAME as f64);
            self.accumulator = if due > run { 0.0 } else { self.accumulator - run * dt };
            n += run as u32;
        }
        for _ in 0..n {
            self.step_world();
        }
        n
    }

    /// The frame's time and steps, for the statistics.
    pub fn record_frame(&mut self, frame_ms: f64, steps: u32) {
        self.stats.record_frame(frame_ms, steps);
    }

    pub fn record_render(&mut self, times: RenderTimes) {
        self.stats.record_render(times);
    }

    fn step_world(&mut self) {
        if let Some(g) = self.grab {
            let f = self.world.frame();
            let p = f.primitives.pos[g.index];
            let v = ((g.target - p) * GRAB_RATE).clamp_length_max(GRAB_MAX_SPEED);
            self.world.set_motion(g.index, p, v);
        }
        let m = *self.world.step();
        if let Some(g) = m.guard {
            let how = if g.recovered { format!("recovered with more substeps after {} retries", g.retries) } else { "the step was undone and the primitive stopped".to_string() };
            self.message = Some(Message::Error(format!("step guard: primitive {}: {}; {how}", g.primitive, g.cause.describe())));
        }
        self.steps += 1;
        self.scene_steps += 1;
        self.time += self.world.scene().dt;
        self.stats.record_step(&m);
        let f = self.world.frame();
        self.history.push(self.time, f.objects);
        if e2e::enabled() && self.scene_steps.is_multiple_of(30) && f.bodies <= 8 {
            for i in 0..f.bodies {
                let q = f.primitives.pos[i];
                e2e::log(format_args!("step {} primitive {i} at {:.1} {:.1}", self.scene_steps, q.x, q.y));
            }
        }
    }

    /// Replaces the world by one built from `scene` with the live volume mode; on failure the
    /// running world stays and the error is shown.
    fn rebuild(&mut self, scene: &Scene) -> bool {
        let mode = self.world.volume_mode();
        match World::new(scene, self.options) {
            Ok(mut world) => {
                world.set_volume_mode(mode);
                self.world = world;
                self.grab = None;
                self.palette = palette(self.world.frame().materials);
                self.history.clear();
                true
            }
            Err(e) => {
                self.message = Some(Message::Error(e.to_string()));
                false
            }
        }
    }

    /// After a load or a reset: no grab, no owed time, fresh figures and plot.
    fn restarted(&mut self) {
        self.grab = None;
        self.accumulator = 0.0;
        self.pending_steps = 0;
        self.scene_steps = 0;
        self.time = 0.0;
        self.history.clear();
        self.stats.restart(self.world.frame().metrics);
    }
}

/// The file name of `source` without directories and extension (`a/b/c.ron` -> `c`).
/// An action that discards hand-made changes, waiting for confirmation.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Pending {
    Reset,
    Load(String),
    Quit,
}

/// A scene and a world from an embedded name, a `.ron` scene file or a `.json` state file (the
/// scene it started from is what a reset goes back to).
fn open_source(source: &str, options: WorldOptions) -> Result<(isoblob_sim::Scene, World), SceneError> {
    if source.ends_with(".json") {
        let world = isoblob_sim::state_file::load_state_file_with(std::path::Path::new(source), options)?;
        return Ok((world.scene().clone(), world));
    }
    let scene = isoblob_sim::embedded::resolve(source)?;
    let world = World::new(&scene, options)?;
    Ok((scene, world))
}

fn file_stem(source: &str) -> String {
    Path::new(source).file_stem().map_or_else(|| "scene".to_string(), |s| s.to_string_lossy().into_owned())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn app(scene: &str) -> AppState {
        AppState::new(scene, WorldOptions { threads: 1, ..Default::default() }).unwrap()
    }

    #[test]
    fn the_clock_runs_scene_steps_at_the_speed_asked() {
        let mut a = app("drop-blob");
        let dt = a.world().scene().dt;
        // Ten frames of 1/120 s: five steps at speed 1.
        let n: u32 = (0..10).map(|_| a.advance(dt / 2.0)).sum();
        assert_eq!(n, 5);
        a.set_speed(2.0);
        let n: u32 = (0..10).map(|_| a.advance(dt / 2.0)).sum();
        assert_eq!(n, 10);
        // A long stall runs at most a few steps and drops the rest.
        assert_eq!(a.advance(10.0), MAX_STEPS_PER_FRAME);
        assert_eq!(a.advance(0.0), 0);
        a.set_speed(100.0);
        assert_eq!(a.speed(), *SPEED_RANGE.end());
    }

    #[test]
    fn pause_stops_the_clock_and_single_steps_run_one() {
        let mut a = app("drop-blob");
        a.set_paused(true);
        assert_eq!(a.advance(1.0), 0);
        a.single_step();
        assert_eq!(a.advance(1.0), 1);
        assert!(a.paused());
        assert_eq!(a.steps(), 1);
    }

    #[test]
    fn spawn_and_remove_rebuild_the_world_keeping_state_and_mode() {
        let mut a = app("drop-blob");
        a.set_volume_mode(VolumeMode::Paper);
        for _ in 0..20 {
            a.advance(1.0 / 60.0);
        }
        let before = a.world().frame().primitives.pos[0];
        assert!(a.spawn(Some(DVec2::new(150.0, 500.0))));
        assert_eq!(a.scene_steps(), 20, "the scene's count goes on over a rebuild");
        let f = a.world().frame();
        assert_eq!(f.bodies, 2);
        assert_eq!(f.primitives.pos[0], before);
        assert_eq!(f.primitives.pos[1], DVec2::new(150.0, 500.0));
        assert_eq!(a.world().volume_mode(), VolumeMode::Paper);
        assert!(!a.spawn(Some(DVec2::new(-5.0, 500.0))), "outside the box");
        a.set_material("oil");
        assert!(a.spawn(None));
        let f = a.world().frame();
        assert_eq!(f.materials[f.primitives.material[2] as usize].name, "oil");
        assert!(a.remove_at(DVec2::new(155.0, 505.0)));
        assert_eq!(a.world().frame().bodies, 2);
        assert!(!a.remove_at(DVec2::new(690.0, 10.0)), "nothing there");
        // Remove every blob: an empty box still runs.
        while a.world().frame().bodies > 0 {
            assert!(a.remove_at(a.world().frame().primitives.pos[0]));
        }
        a.advance(1.0 / 30.0);
    }

    #[test]
    fn a_grabbed_blob_follows_the_cursor_and_keeps_its_velocity() {
        let mut a = app("drop-blob");
        let start = a.world().frame().primitives.pos[0];
        assert!(a.grab_at(start + DVec2::new(10.0, 0.0)));
        assert!(!AppState::grab_at(&mut app("drop-blob"), DVec2::new(5.0, 5.0)));
        let goal = DVec2::new(150.0, 600.0);
        a.drag_to(goal);
        for _ in 0..60 {
            a.advance(1.0 / 60.0);
        }
        let f = a.world().frame();
        assert!((f.primitives.pos[0] - goal).length() < 5.0, "{}", f.primitives.pos[0]);
        // Thrown: drag right quickly, release, and it keeps moving right.
        a.drag_to(goal + DVec2::new(300.0, 0.0));
        a.advance(1.0 / 60.0);
        a.release();
        assert!(a.grab().is_none());
        let x = a.world().frame().primitives.pos[0].x;
        a.advance(1.0 / 60.0);
        assert!(a.world().frame().primitives.pos[0].x > x + 1.0);
        // The target stays inside the box.
        assert!(a.grab_at(a.world().frame().primitives.pos[0]));
        a.drag_to(DVec2::new(-1000.0, 5000.0));
        assert_eq!(a.grab().unwrap().target, DVec2::new(40.0, 660.0));
    }

    #[test]
    fn a_bad_file_keeps_the_running_scene_and_says_why() {
        let mut a = app("drop-blob");
        let dir = std::env::temp_dir().join(format!("isoblob-app-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let bad = dir.join("bad.ron");
        std::fs::write(&bad, "Scene(primitives: [(pos: (1, 2)),").unwrap();
        assert!(!a.load(bad.to_str().unwrap()));
        match a.message() {
            Some(Message::Error(e)) => assert!(e.contains("bad.ron:1:"), "{e}"),
            m => panic!("{m:?}"),
        }
        assert_eq!(a.source(), "drop-blob");
        assert_eq!(a.advance(1.0 / 60.0), 1);
        assert!(!a.load("no-such-scene"));

        // Save, then load what was saved.
        a.spawn(Some(DVec2::new(100.0, 300.0)));
        a.set_volume_mode(VolumeMode::Controlled);
        let saved = dir.join("saved.ron");
        assert!(a.save(saved.to_str().unwrap()));
        assert!(a.load(saved.to_str().unwrap()));
        assert_eq!(a.world().frame().bodies, 2);
        assert_eq!(a.world().scene().volume.mode, VolumeMode::Controlled);
        assert!(!a.save(dir.join("no/such/dir.ron").to_str().unwrap()));

        // A .json save is the whole state: `isoblob run` continues it with the same bits as the app.
        a.advance(0.5);
        let state = dir.join("saved.json");
        assert!(a.save(state.to_str().unwrap()));
        let mut resumed = isoblob_sim::state_file::load_state_file(&state).unwrap();
        assert_eq!(resumed.state_hash(), a.world().state_hash());
        let steps = a.world().step_count();
        while a.world().step_count() < steps + 30 {
            a.advance(1.0 / 60.0);
        }
        for _ in 0..30 {
            resumed.step();
        }
        assert_eq!(resumed.state_hash(), a.world().state_hash());
        assert!(a.load(state.to_str().unwrap()));
        assert_eq!(a.world().step_count(), steps);
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn discarding_hand_made_changes_asks_first() {
        let mut a = app("drop-blob");
        // nothing edited: reset and quit go ahead
        a.request_reset();
        assert!(a.pending().is_none());
        assert!(a.request_quit());
        // a spawned blob is an edit: reset, a scene switch and quit all ask
        assert!(a.spawn(None));
        assert!(a.edited());
        a.request_reset();
        assert_eq!(a.pending(), Some(&Pending::Reset));
        a.cancel_discard();
        assert_eq!(a.world().frame().bodies, 2, "cancel keeps the changes");
        a.request_load("oil-water");
        assert_eq!(a.pending(), Some(&Pending::Load("oil-water".into())));
        assert!(!a.confirm_discard());
        assert_eq!(a.source(), "oil-water");
        assert!(!a.edited());
        assert!(a.spawn(None));
        assert!(!a.request_quit(), "the first close asks");
        assert!(a.request_quit(), "closing again quits");
        // saving clears the edit
        let dir = std::env::temp_dir().join(format!("isoblob-discard-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        a.cancel_discard();
        assert!(a.save(dir.join("s.json").to_str().unwrap()));
        assert!(!a.edited());
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn reset_and_scene_keys_restart_and_volume_cycles() {
        let mut a = app("drop-blob");
        a.spawn(None);
        a.advance(0.1);
        a.cycle_volume_mode();
        assert_eq!(a.world().volume_mode(), VolumeMode::Paper);
        a.reset();
        assert_eq!(a.world().frame().bodies, 1);
        assert_eq!((a.scene_steps(), a.time()), (0, 0.0));
        assert_eq!(a.world().volume_mode(), VolumeMode::Paper);
        a.cycle_volume_mode();
        a.cycle_volume_mode();
        assert_eq!(a.world().volume_mode(), VolumeMode::Off);
        assert!(a.load_index(1));
        assert_eq!(a.source(), "oil-water");
        assert!(!a.load_index(99));
    }
}
