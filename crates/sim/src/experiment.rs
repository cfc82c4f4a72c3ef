//! The paper's volume experiments (section 4.1, Figure 10), made exact, shared by the CLI, the
//! report and the tests.

use glam::DVec2;
use serde::Serialize;

use crate::area::{monte_carlo_area, reference_area, MONTE_CARLO_SAMPLES};
use crate::obstacle::ObstacleSpec;
use crate::scene::{PrimitiveSpec, Scene, VolumeMode};
use crate::world::{World, WorldOptions};

/// One displacement of the press experiment.
#[derive(Clone, Copy, Debug, Serialize)]
pub struct PressPoint {
    /// Fraction of the radius displaced: 0 touching the floor, 1 the centre on the floor line.
    pub displacement: f64,
    /// Area over the original area, by the reference quadrature.
    pub area_fraction: f64,
    /// The same by Monte Carlo with 20,000 samples.
    pub area_fraction_mc: f64,
    /// Standard error of the Monte Carlo fraction.
    pub area_fraction_mc_stderr: f64,
    pub bulges: usize,
}

/// Press settings.
#[derive(Clone, Copy, Debug)]
pub struct Press {
    pub mode: VolumeMode,
    /// Displacements from 0 to 1 (at least 40 intervals).
    pub intervals: usize,
    /// Surface updates at each displacement before measuring.
    pub settle: usize,
    pub seeds: u32,
}

impl Default for Press {
    fn default() -> Self {
        Press { mode: VolumeMode::Off, intervals: 40, settle: 12, seeds: 60 }
    }
}

/// The blob of the experiments: radius of influence 80 (visible radius 40) on a floor.
fn blob_scene(y: f64, gravity: f64, mode: VolumeMode) -> Scene {
    let mut s = Scene {
        name: "press".into(),
        obstacles: vec![ObstacleSpec::Box],
        gravity: (0.0, gravity),
        primitives: vec![PrimitiveSpec::at(350.0, y)],
        ..Scene::default()
    };
    s.volume.mode = mode;
    s
}

/// Presses one blob onto the floor by prescribing its centre's height, from touching to the
/// centre on the floor line, letting the surface settle at each displacement.
pub fn press(p: Press) -> Vec<PressPoint> {
    let r = 40.0;
    let mut world = World::new(&blob_scene(r, 0.0, p.mode), WorldOptions { threads: 0, seeds: Some(p.seeds) }).expect("the press scene is valid");
    let original = reference_area(&world.frame(), world.frame().objects[0].id);
    let mut out = Vec::new();
    for k in 0..=p.intervals {
        let d = k as f64 / p.intervals as f64;
        world.set_motion(0, DVec2::new(350.0, r * (1.0 - d)), DVec2::ZERO);
        for _ in 0..p.settle {
            world.relax();
        }
        let f = world.frame();
        let id = f.objects.iter().find(|o| o.bodies.contains(&0)).expect("the blob").id;
        let a = reference_area(&f, id);
        let (mc, se) = monte_carlo_area(&f, id, MONTE_CARLO_SAMPLES, 1000 + k as u64);
        out.push(PressPoint {
            displacement: d,
            area_fraction: a / original,
            area_fraction_mc: mc / original,
            area_fraction_mc_stderr: se / original,
            bulges: f.primitives.len() - f.bodies,
        });
    }
    out
}

/// The area of a disc of radius `r` cut by a line at distance `h` below its centre
/// (`-r <= h <= r`): the geometry of a blob pressed onto the floor without volume preservation.
pub fn cut_disc_area(r: f64, h: f64) -> f64 {
    let h = h.clamp(-r, r);
    // area below the chord at distance h from the centre is the circular segment
    let segment = r * r * (h / r).acos() - h * (r * r - h * h).sqrt();
    std::f64::consts::PI * r * r - segment
}

/// One sample of the drop experiment.
#[derive(Clone, Copy, Debug, Serialize)]
pub struct DropPoint {
    pub step: u64,
    pub time: f64,
    pub height: f64,
    pub area_fraction: f64,
    pub bulges: usize,
}

/// A blob dropped from `height` onto the floor under gravity, its area measured by the reference
/// quadrature every `every` steps for `steps` steps.
pub fn drop(mode: VolumeMode, height: f64, steps: u64, every: u64) -> Vec<DropPoint> {
    let mut world = World::new(&blob_scene(height, -500.0, mode), WorldOptions::default()).expect("the drop scene is valid");
    let original = std::f64::consts::PI * 40.0 * 40.0;
    let mut out = Vec::new();
    for s in 0..=steps {
        if s % every.max(1) == 0 {
            let f = world.frame();
            let id = f.objects[0].id;
            out.push(DropPoint {
                step: s,
                time: f.time,
                height: f.primitives.pos[0].y,
                area_fraction: reference_area(&f, id) / original,
                bulges: f.primitives.len() - f.bodies,
            });
        }
        if s < steps {
            world.step();
        }
    }
    out
}

/// A rain of `n` blobs (radius of influence 80) into a box scaled to keep the funnel scenes'
/// density (36 blobs in 700 x 700): side `700 sqrt(n / 36)`. Blobs start on a jittered lattice in
/// the upper part of the box, falling, half of them blendable water and half non-blending oil
/// (`seed` makes the jitter), with `solver.implicit`. Used by the cost-growth study and the
/// `rain-*` scenes.
pub fn rain_scene(n: usize, seed: u64) -> Scene {
    use crate::material::{Blend, Material};
    use rand::{Rng, SeedableRng};
    let side = 700.0 * (n as f64 / 36.0).sqrt();
    let mut rng = rand_pcg::Pcg64::seed_from_u64(seed);
    let cols = ((side - 80.0) / 90.0).floor().max(1.0) as usize;
    let mut primitives = Vec::with_capacity(n);
    for k in 0..n {
        let (r, c) = (k / cols, k % cols);
        let x = 45.0 + 90.0 * c as f64 + rng.random_range(-4.0..4.0);
        let y = side - 45.0 - 90.0 * r as f64 + rng.random_range(-4.0..4.0);
        let material = if rng.random_bool(0.5) { "water" } else { "oil" };
        primitives.push(PrimitiveSpec { pos: (x, y.max(45.0)), vel: (rng.random_range(-60.0..60.0), -200.0), radius: 80.0, material: Some(material.into()) });
    }
    let oil = Material { name: "oil".into(), color: (0.93, 0.72, 0.18), density: 0.8, blend_self: Blend::Never, ..Material::default_water() };
    Scene {
        name: format!("rain-{n}"),
        description: format!("{n} blobs raining into a {side:.0} x {side:.0} box"),
        size: (side, side),
        obstacles: vec![ObstacleSpec::Box],
        materials: vec![Material::default_water(), oil],
        primitives,
        // a pile of like masses, landing: the stiff forces by the implicit solve, so the
        // substeps are the CFL bound's (the funnels and stacks keep the explicit step)
        solver: crate::scene::SolverParams { implicit: true, ..Default::default() },
        ..Scene::default()
    }
}
