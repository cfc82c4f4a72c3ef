//! Every embedded scene runs long, stays finite and keeps every primitive in the box; the step
//! does no work for features a scene does not use; results do not depend on the thread count.

mod common;

use common::*;
use isoblob_sim::material::Blend;
use isoblob_sim::scene::{SolverParams, VolumeMode};
use isoblob_sim::{flags, World, WorldOptions};

#[test]
fn every_embedded_scene_runs_2000_steps_finite_with_nothing_escaped() {
    for (name, _) in isoblob_sim::embedded::SCENES {
        let mut w = embedded_world(name);
        for _ in 0..2000 {
            w.step();
        }
        assert!(w.is_finite(), "{name}: a non-finite value");
        assert_eq!(w.escaped(), 0, "{name}: a primitive escaped the box");
        let f = w.frame();
        for i in 0..f.bodies {
            for s in f.seeds_of(i) {
                assert!(s.t >= 0.0 && s.t <= f.primitives.radius[i], "{name}: seed outside [0, t_max]");
            }
        }
    }
}

#[test]
fn root_finding_averages_at_most_four_evaluations_per_seed_in_funnel_36_medium() {
    let mut w = embedded_world("funnel-36-medium");
    let (mut evals, mut migrations) = (0u64, 0u64);
    for _ in 0..600 {
        let m = w.step();
        evals += m.field_evals;
        migrations += m.seed_migrations;
    }
    let mean = evals as f64 / migrations as f64;
    println!("funnel-36-medium: {mean:.3} field evaluations per seed migration");
    assert!(mean <= 4.0, "{mean}");
    assert!(mean >= 1.0);
}

/// The neighbour lists are Verlet lists: a pile at rest hardly ever rebuilds them without volume
/// preservation, and with it once a step, for the bulges the bulge update places (the bulge-free
/// first pass keeps lists of its own; the new bulges come in the order of their sites' losses,
/// which near-equal losses swap, so a bulge's index seldom sits where it did). That they change
/// no bit is what the pinned hashes show: they were pinned with lists rebuilt every substep.
#[test]
fn a_pile_at_rest_reuses_its_neighbour_lists() {
    for (mode, most) in [(VolumeMode::Off, 0.1), (VolumeMode::Controlled, 1.0)] {
        let mut s = isoblob_sim::embedded::resolve("funnel-36-high").unwrap();
        s.volume.mode = mode;
        // the explicit step, for its several substeps a step (the scene's implicit solve takes one)
        s.solver.implicit = false;
        let mut w = world(&s);
        for _ in 0..600 {
            w.step();
        }
        let (mut rebuilds, mut substeps) = (0, 0);
        for _ in 0..100 {
            let m = w.step();
            rebuilds += m.neighbour_rebuilds;
            substeps += m.substeps;
        }
        let per_step = rebuilds as f64 / 100.0;
        println!("{mode:?}: {per_step} rebuilds a step over {substeps} substeps");
        assert!(per_step <= most, "{mode:?}: {per_step} rebuilds a step");
        assert!(substeps >= 250, "{mode:?}: {substeps} substeps in 100 steps");
    }
}

/// Two copies of the same world after `steps` steps.
fn twins(s: &isoblob_sim::Scene, steps: usize) -> (World, World) {
    let (mut a, mut b) = (world(s), world(s));
    for _ in 0..steps {
        a.step();
        b.step();
    }
    (a, b)
}

/// With `solver.reuse_surface` (experimental, off by default), a pile at rest migrates its
/// seeds in fewer substeps: the contact pieces are carried between (`contact`,
/// `World::surface_moving`), and the result stays close to migrating in every substep: two
/// copies of the pile, one step after one of them stops carrying, differ by a small fraction of
/// a unit at any centre.
#[test]
fn reuse_surface_migrates_a_resting_pile_less_often() {
    let mut s = isoblob_sim::embedded::resolve("funnel-36-high").unwrap();
    // carrying the pieces between substeps is the explicit step's (the implicit solve takes one)
    s.solver.implicit = false;
    s.solver.reuse_surface = true;
    let (mut a, mut b) = twins(&s, 600);
    let (mut passes, mut substeps) = (0u64, 0u64);
    for _ in 0..100 {
        let m = a.step();
        passes += m.seed_migrations + m.seeds_kept;
        substeps += m.substeps as u64;
        b.step();
    }
    let per_step = passes as f64 / (100.0 * 36.0 * 60.0);
    println!("{per_step} passes a step over {substeps} substeps");
    assert!(substeps >= 250, "{substeps} substeps in 100 steps");
    assert!(per_step <= 2.0, "{per_step} migration passes a step");
    b.set_solver(SolverParams { reuse_surface: false, ..s.solver });
    let (ma, mb) = (a.step().seed_migrations + a.frame().metrics.seeds_kept, b.step().seed_migrations + b.frame().metrics.seeds_kept);
    assert!(2 * mb >= 3 * ma, "migrating in every substep: {mb} seed updates against {ma}");
    let (fa, fb) = (a.frame(), b.frame());
    let dx = (0..36).map(|i| (fa.primitives.pos[i] - fb.primitives.pos[i]).length()).fold(0.0, f64::max);
    let dv = (0..36).map(|i| (fa.primitives.vel[i] - fb.primitives.vel[i]).length()).fold(0.0, f64::max);
    println!("carried against migrated in every substep: centres {dx:e}, velocities {dv:e}");
    assert!(dx < 1e-3 && dv < 0.1, "centres {dx}, velocities {dv}");
}

/// Keeping rigid roots changes the cost, not the result: two copies of a pile, one step after
/// one of them stops keeping (every seed migrates every substep), differ by less than 1e-5 of
/// a radius at any seed, while the one that keeps skipped a good share of its seed updates,
/// among them seeds whose axis meets a wall within the radius of influence, beyond the root.
#[test]
fn keeping_rigid_roots_moves_no_seed() {
    for mode in [VolumeMode::Off, VolumeMode::Controlled] {
        let mut s = isoblob_sim::embedded::resolve("funnel-36-high").unwrap();
        s.volume.mode = mode;
        let (mut a, mut b) = twins(&s, 300);
        assert_eq!(a.state_hash(), b.state_hash());
        b.set_solver(SolverParams { keep_rigid_roots: false, ..s.solver });
        let (kept, kept_b) = (a.step().seeds_kept, b.step().seeds_kept);
        // b keeps no rigid root; in `controlled` mode a bulge update's passes still keep the
        // seeds that no changed bulge reaches
        if mode == VolumeMode::Off {
            assert_eq!(kept_b, 0);
        }
        let total = a.frame().metrics.seed_migrations + kept;
        assert!(kept.saturating_sub(kept_b) as f64 > 0.2 * total as f64, "{mode:?}: {kept} of {total} seed updates kept, {kept_b} without rigid roots");
        let (fa, fb) = (a.frame(), b.frame());
        let mut worst: f64 = 0.0;
        for i in 0..fa.bodies {
            for (sa, sb) in fa.seeds_of(i).iter().zip(fb.seeds_of(i)) {
                worst = worst.max((sa.t - sb.t).abs() / fa.primitives.radius[i]);
            }
        }
        // the pile's seeds that face a wall within R and kept their root in the last substep, as
        // seen from where that substep found them (the step's integration then moved each
        // primitive by its velocity times the substep: a seed found short of the wall can lie
        // past it as seen from the primitive's new place)
        let (mut facing, mut near) = (0, Vec::new());
        let h = s.dt / fa.metrics.substeps as f64;
        for i in 0..fa.bodies {
            let (x, r) = (fa.primitives.pos[i] - fa.primitives.vel[i] * h, fa.primitives.radius[i]);
            let walls = fa.obstacles.near(x, r, &mut near);
            for (k, seed) in fa.seeds_of(i).iter().enumerate() {
                let Some(hit) = fa.obstacles.ray(x, fa.axes[k], r, walls, &near) else { continue };
                if seed.evals == 0 && seed.flags & flags::RIGID != 0 {
                    assert!(seed.t < hit.t, "{mode:?}: primitive {i} seed {k} kept at {} past the wall at {}", seed.t, hit.t);
                    facing += 1;
                }
            }
        }
        println!("{mode:?}: {kept} of {total} seed updates kept ({facing} facing a wall; {kept_b} without rigid roots), largest difference {worst:.2e} R");
        assert!(worst <= 1e-5, "{mode:?}: {worst:.2e} R");
        // (with bulges the step's last substep is the bulge update, whose passes migrate)
        if mode == VolumeMode::Off {
            // 19 until session 11, a wall anywhere within R made a seed migrate (those were of
            // lone primitives, which need no migration)
            assert!(facing >= 100, "{facing} seeds facing a wall kept their roots");
        }
    }
}

#[test]
fn a_scene_runs_only_the_machinery_it_needs() {
    // one blob in free space: no obstacles, no cohesion partner, nothing to fuse with
    let mut w = world(&free_scene(vec![material("a", Blend::Never)], vec![blob(350.0, 350.0, 10.0, 0.0, "a")]));
    for _ in 0..10 {
        let m = w.step();
        assert_eq!(m.phase_ms.cohesion, 0.0, "no cohesion pass for a lone primitive");
        assert_eq!(m.contacts, 0);
        assert_eq!(m.squashed_seeds, 0);
        // a lone blob at 10 units/s with the default contact stiffness: the stiffness bound alone
        assert!(m.substeps <= 3, "substeps {}", m.substeps);
    }
    // a blended pair does run cohesion
    let mut w = world(&free_scene(vec![material("a", Blend::Always)], vec![blob(330.0, 350.0, 0.0, 0.0, "a"), blob(390.0, 350.0, 0.0, 0.0, "a")]));
    assert!(w.step().phase_ms.cohesion > 0.0);
}

#[test]
fn the_same_scene_gives_the_same_bits_on_one_and_two_threads() {
    let s = isoblob_sim::embedded::embedded("funnel-36-high").unwrap().unwrap();
    let mut hashes = Vec::new();
    for threads in [1, 2, 1] {
        let mut w = World::new(&s, WorldOptions { threads, seeds: None }).unwrap();
        for _ in 0..200 {
            w.step();
        }
        hashes.push(w.state_hash());
    }
    assert_eq!(hashes[0], hashes[1]);
    assert_eq!(hashes[0], hashes[2]);
}

#[test]
fn seeds_per_primitive_is_configurable_and_checked() {
    let s = isoblob_sim::embedded::embedded("drop-blob").unwrap().unwrap();
    for n in [8, 720] {
        let mut w = World::new(&s, WorldOptions { threads: 1, seeds: Some(n) }).unwrap();
        w.step();
        assert_eq!(w.frame().seeds_per_primitive, n as usize);
        let a = w.frame().objects[0].area;
        assert!((a / (std::f64::consts::PI * 1600.0) - 1.0).abs() < 0.02, "{n} seeds: area {a}");
    }
    for n in [0, 7, 721] {
        let e = World::new(&s, WorldOptions { threads: 1, seeds: Some(n) }).err().expect("rejected");
        assert!(e.to_string().contains("seeds") && e.to_string().contains("8..=720"), "{e}");
    }
}

#[test]
fn rain_250_gives_the_same_bits_on_one_and_two_threads() {
    let s = isoblob_sim::embedded::embedded("rain-250").unwrap().unwrap();
    let run = |threads| {
        let mut w = World::new(&s, WorldOptions { threads, seeds: None }).unwrap();
        for _ in 0..500 {
            w.step();
        }
        assert!(w.frame().metrics.bulges > 0 || !w.frame().contacts.is_empty(), "the rain landed");
        w.state_hash()
    };
    let hash = run(1);
    assert_eq!(hash, run(2));
    // pinned too: the rain is where the substep bounds and the controller's fused objects show
    assert_eq!(hash, RAIN_250_PINNED, "rain-250's hash changed: 0x{hash:016x}");
}

const RAIN_250_PINNED: u64 = 0x03b1dba15c87c4b6;

#[test]
fn a_frames_boundaries_built_in_tasks_are_those_built_in_one() {
    // rain-250 has hundreds of objects: the world builds their loops in tasks, appended in order
    let s = isoblob_sim::embedded::embedded("rain-250").unwrap().unwrap();
    let mut w = World::new(&s, WorldOptions { threads: 2, seeds: None }).unwrap();
    for _ in 0..200 {
        w.step();
    }
    let f = w.frame();
    assert!(f.objects.len() >= 128, "{} objects", f.objects.len());
    let mut one = isoblob_sim::boundary::Boundaries::default();
    one.rebuild(f.primitives, f.seeds, f.seeds_per_primitive, f.axes, f.objects.iter().map(|o| (o.id, &o.bodies[..])));
    let bits = |b: &isoblob_sim::boundary::Boundaries| {
        let points: Vec<u64> = b.points.iter().flat_map(|p| [p.x.to_bits(), p.y.to_bits()]).collect();
        let loops: Vec<(u32, u32, u32, u64)> = b.loops.iter().map(|l| (l.object, l.start, l.len, l.area.to_bits())).collect();
        (points, loops)
    };
    assert_eq!(bits(f.boundaries), bits(&one));
    assert!(f.boundaries.loops.len() >= f.objects.len());
    // the step measures each object's area without the outline, which the first read of the
    // frame builds (an object of one primitive: from the polygon its last migration summed,
    // `PrimOut::fan_area`): the same bits as its loops' areas summed in order
    for o in f.objects {
        let from_loops = f.boundaries.loops.iter().filter(|l| l.object == o.id).fold(0.0, |a, l| a + l.area);
        assert_eq!(o.area.to_bits(), from_loops.to_bits(), "object {}", o.id);
    }
    assert!(std::ptr::eq(w.frame().boundaries, f.boundaries), "a second read reuses the outline");
}

/// The state hash of an embedded scene after 120 steps (in volume mode `mode` where given), and
/// the most bulges it had on the way.
fn after_120_steps(name: &str, mode: Option<VolumeMode>) -> (u64, usize) {
    let mut s = isoblob_sim::embedded::resolve(name).unwrap();
    if let Some(mode) = mode {
        s.volume.mode = mode;
    }
    let mut w = world(&s);
    let mut bulges = 0;
    for _ in 0..120 {
        bulges = bulges.max(w.step().bulges);
    }
    (w.state_hash(), bulges)
}

/// One pinned hash per scene after 120 steps: a change of the numerics, however small, shows
/// up here (re-pin deliberately, saying why, when the model changes).
#[test]
fn each_scene_ends_on_its_pinned_hash() {
    let pinned: &[(&str, u64)] = PINNED;
    let mut wrong = Vec::new();
    for &(name, hash) in pinned {
        let (got, _) = after_120_steps(name, None);
        if got != hash {
            wrong.push(format!("(\"{name}\", 0x{got:016x}),"));
        }
    }
    assert!(wrong.is_empty(), "hashes changed:\n{}", wrong.join("\n"));
    assert_eq!(pinned.len(), isoblob_sim::embedded::SCENES.len());
}

/// The same for volume preservation, which no embedded scene starts with: bulges, the
/// controller, and (clay) objects of several primitives.
#[test]
fn volume_preservation_ends_on_its_pinned_hashes() {
    let mut wrong = Vec::new();
    for &(name, mode, hash) in PINNED_VOLUME {
        let (got, bulges) = after_120_steps(name, Some(mode));
        assert!(bulges > 0, "{name} {mode:?} made bulges");
        if got != hash {
            wrong.push(format!("(\"{name}\", VolumeMode::{mode:?}, 0x{got:016x}),"));
        }
    }
    assert!(wrong.is_empty(), "hashes changed:\n{}", wrong.join("\n"));
}

const PINNED_VOLUME: &[(&str, VolumeMode, u64)] = &[
    ("funnel-36-high", VolumeMode::Controlled, 0x5105651e8c92f44d),
    ("funnel-36-high", VolumeMode::Paper, 0x4ca408a059c6c6d3),
    ("clay", VolumeMode::Controlled, 0x2d85d9392e5761a4),
];

const PINNED: &[(&str, u64)] = &[
    ("drop-blob", 0xfb2989685cc59fc7),
    ("oil-water", 0xce840485ded15f5e),
    ("clay", 0xdaed9c9c52ae3c54),
    ("funnel-4-low", 0x0c1751f0e673dbbd),
    ("funnel-4-medium", 0x54c3b71333fd8615),
    ("funnel-4-high", 0xaa96b2ebfb61f92c),
    ("funnel-18-low", 0x56adb1d749f69fa8),
    ("funnel-18-medium", 0x45b120f671c1f01e),
    ("funnel-18-high", 0xf3e2be6b565d1977),
    ("funnel-36-low", 0x2a3e8cb87d04dc4e),
    ("funnel-36-medium", 0x5861419fae908d87),
    ("funnel-36-high", 0x2eaa846927a81a06),
];

/// The frame's squashed-seed count, which each primitive's migration now counts for its own
/// seeds, is the count over the seeds: in the rain (tasks on 2 threads), in a resting pile with
/// volume preservation (held steps, bulge updates), and in a world made from a saved state
/// before its first step.
#[test]
fn the_squashed_count_is_the_seeds_count() {
    let count = |f: &isoblob_sim::Frame| f.seeds.iter().filter(|s| s.squashed()).count();
    let mut rain = World::new(&isoblob_sim::embedded::embedded("rain-250").unwrap().unwrap(), WorldOptions { threads: 2, seeds: None }).unwrap();
    let mut s = isoblob_sim::embedded::resolve("funnel-36-high").unwrap();
    s.volume.mode = VolumeMode::Controlled;
    let mut pile = world(&s);
    let (mut squashed, mut held) = (0, 0);
    for step in 0..400 {
        for w in [&mut rain, &mut pile] {
            let m = *w.step();
            assert_eq!(m.squashed_seeds, count(&w.frame()), "step {step}");
            squashed += m.squashed_seeds;
            held += (m.held_bodies > 0) as u32;
        }
    }
    assert!(squashed > 10_000 && held > 20, "{squashed} squashed seed-steps, {held} steps that held bulges");
    let loaded = World::from_state(&pile.save_state(), "saved", WorldOptions::default()).unwrap();
    assert!(count(&loaded.frame()) > 100);
    assert_eq!(loaded.frame().metrics.squashed_seeds, count(&loaded.frame()));
}
