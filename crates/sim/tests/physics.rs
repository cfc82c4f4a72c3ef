//! Tests that pin the physics of the core model, each on numbers that could fail.

mod common;

use common::*;
use glam::DVec2;
use isoblob_sim::kernel::{field_and_gradient, wyvill, ISO};
use isoblob_sim::material::{Blend, Material};
use isoblob_sim::scene::VolumeMode;
use isoblob_sim::obstacle::ObstacleSpec;
use isoblob_sim::{flags, Touching};

#[test]
fn lone_primitive_seeds_lie_on_the_iso_contour_at_radius_40() {
    let mut w = world(&free_scene(vec![material("water", Blend::Always)], vec![blob(350.0, 350.0, 0.0, 0.0, "water")]));
    w.step();
    let f = w.frame();
    assert_eq!(f.seeds_per_primitive, 60);
    for k in 0..60 {
        let s = f.seeds_of(0)[k];
        let p = f.seed_position(0, k);
        let r = (p - DVec2::splat(350.0)).length();
        let g = wyvill(r * r / (80.0 * 80.0));
        assert!((g - ISO).abs() < 1e-9, "seed {k}: G - iso = {}", g - ISO);
        assert!((s.t - 40.0).abs() < 1e-6, "seed {k}: t = {}", s.t);
        assert!(s.valid() && !s.squashed());
    }
    // the seed estimate of a lone circle's area is exact
    let area = f.objects[0].area;
    assert!((area / (std::f64::consts::PI * 1600.0) - 1.0).abs() < 1e-9, "area {area}");
}

#[test]
fn blended_pair_invalidates_exactly_where_the_other_field_dominates() {
    // two primitives 60 apart (their cohesion rest distance): one object
    let s = free_scene(vec![material("water", Blend::Always)], vec![blob(320.0, 350.0, 0.0, 0.0, "water"), blob(380.0, 350.0, 0.0, 0.0, "water")]);
    let mut w = world(&s);
    w.step();
    let f = w.frame();
    assert_eq!(f.objects.len(), 1, "the pair blends into one object");
    let (mut valid, mut invalid) = (0, 0);
    for i in 0..2 {
        let j = 1 - i;
        for k in 0..60 {
            let p = f.seed_position(i, k);
            let fi = field_and_gradient(p - f.primitives.pos[i], 80.0, 1.0).0;
            let fj = field_and_gradient(p - f.primitives.pos[j], 80.0, 1.0).0;
            let seed = f.seeds_of(i)[k];
            assert_eq!(seed.valid(), fi >= fj, "primitive {i} seed {k}: F_i {fi}, F_j {fj}");
            // equal primitives: the territories meet on the bisector x = mid
            let mid = 0.5 * (f.primitives.pos[0].x + f.primitives.pos[1].x);
            let beyond = if i == 0 { p.x > mid } else { p.x < mid };
            if (p.x - mid).abs() > 1e-9 {
                assert_eq!(seed.valid(), !beyond, "primitive {i} seed {k} at x {}", p.x);
            }
            if seed.valid() {
                valid += 1;
            } else {
                invalid += 1;
                assert_eq!(seed.dominated_by, j as u32);
            }
            // every seed is on the blended iso-contour, or at the radius of influence
            if seed.flags & flags::AT_MAX == 0 {
                assert!((fi + fj - ISO).abs() < 1e-9);
            }
        }
    }
    assert!(valid > 60 && invalid > 10, "valid {valid}, invalid {invalid}");
}

#[test]
fn two_drops_fuse_on_contact_and_a_torn_object_splits() {
    let water = || vec![material("water", Blend::Always)];
    let mut w = world(&free_scene(water(), vec![blob(250.0, 350.0, 150.0, 0.0, "water"), blob(450.0, 350.0, -150.0, 0.0, "water")]));
    assert_eq!(w.frame().objects.len(), 2);
    let mut fused_at = None;
    for step in 0..120 {
        w.step();
        if fused_at.is_none() && w.frame().objects.len() == 1 {
            fused_at = Some(step);
        }
    }
    let fused_at = fused_at.expect("the drops fuse");
    // they meet after about (200 - 80) / 300 s = 24 steps
    assert!((15..40).contains(&fused_at), "fused at step {fused_at}");
    assert_eq!(w.frame().objects.len(), 1);

    // one blended object, its two halves thrown apart faster than cohesion can hold
    let mut w = world(&free_scene(water(), vec![blob(320.0, 350.0, -900.0, 0.0, "water"), blob(380.0, 350.0, 900.0, 0.0, "water")]));
    assert_eq!(w.frame().objects.len(), 1);
    for _ in 0..60 {
        w.step();
    }
    assert_eq!(w.frame().objects.len(), 2, "the torn object split");
    let d = w.frame().primitives.pos[1].x - w.frame().primitives.pos[0].x;
    assert!(d > 160.0, "the pieces fly apart, {d}");
}

#[test]
fn oil_and_water_stay_two_objects_after_a_long_contact() {
    let mut s = boxed(free_scene(
        vec![material("water", Blend::Always), material("oil", Blend::Always)],
        vec![blob(350.0, 40.0, 0.0, 0.0, "water"), blob(352.0, 125.0, 0.0, 0.0, "oil")],
    ));
    s.rules.clear(); // different materials with no rule never blend
    // a narrow well keeps the oil stacked on the water
    s.obstacles.push(ObstacleSpec::Segment((306.0, 0.0), (306.0, 300.0)));
    s.obstacles.push(ObstacleSpec::Segment((394.0, 0.0), (394.0, 300.0)));
    let mut w = world(&s);
    let mut contact_steps = 0;
    for _ in 0..3000 {
        w.step();
        let f = w.frame();
        assert_eq!(f.objects.len(), 2);
        if f.contacts.iter().any(|c| matches!(c.with, Touching::Object(_))) {
            contact_steps += 1;
        }
    }
    let f = w.frame();
    assert!(contact_steps > 2900, "in contact for {contact_steps} of 3000 steps");
    assert!(f.primitives.pos[1].y > f.primitives.pos[0].y + 40.0, "oil rests on water");
    assert_ne!(f.primitives.object[0], f.primitives.object[1]);
}

#[test]
fn clay_fuses_only_when_pressed_past_its_threshold() {
    let clay = || vec![material("clay", Blend::UnderPressure(0.12))];
    // resting side by side, pressed by gravity only: contact, no fusion
    let mut w = world(&boxed(free_scene(clay(), vec![blob(310.0, 40.0, 0.0, 0.0, "clay"), blob(389.0, 40.0, 0.0, 0.0, "clay")])));
    let mut max_c: f64 = 0.0;
    for _ in 0..600 {
        w.step();
        for c in w.frame().contacts {
            if matches!(c.with, Touching::Object(_)) {
                max_c = max_c.max(c.max_compression);
            }
        }
        assert_eq!(w.frame().objects.len(), 2);
    }
    assert!(max_c > 0.0 && max_c < 0.12, "light contact: compression {max_c}");

    // thrown together hard: the compression passes 0.12 and they fuse
    let mut w = world(&free_scene(clay(), vec![blob(250.0, 350.0, 700.0, 0.0, "clay"), blob(450.0, 350.0, -700.0, 0.0, "clay")]));
    let mut fused = false;
    let mut max_before: f64 = 0.0;
    for _ in 0..60 {
        w.step();
        let f = w.frame();
        if f.objects.len() == 1 {
            fused = true;
            break;
        }
        for c in f.contacts {
            max_before = max_before.max(c.max_compression);
        }
    }
    assert!(fused, "pressed clay fuses");
    assert!(max_before <= 0.12 + 1e-12, "no fusion is recorded below the threshold ({max_before})");
}

/// Under the explicit step to rounding; under the implicit solve to its residual (every
/// coupling's terms on its primitive and on its group sum to zero), which takes the place of
/// the stiffness and damping bounds.
#[test]
fn momentum_is_conserved_in_an_isolated_two_object_collision() {
    for (implicit, drift) in [(false, 1e-9), (true, 1e-6)] {
        let mut s = free_scene(
            vec![material("a", Blend::Never), material("b", Blend::Never)],
            vec![blob(200.0, 350.0, 400.0, 30.0, "a"), blob(420.0, 370.0, -50.0, 0.0, "b"), blob(480.0, 375.0, -50.0, 0.0, "b")],
        );
        s.materials[1].blend_self = Blend::Always;
        s.solver.implicit = implicit;
        let mut w = world(&s);
        let p0 = w.momentum();
        let (mut touched, mut iterations) = (0, 0);
        for _ in 0..300 {
            let m = w.step();
            if implicit {
                assert_eq!((m.bounds.stiffness, m.bounds.damping), (0, 0), "no stiffness or damping bound under the implicit solve");
            }
            iterations = iterations.max(m.solve_iterations);
            if !w.frame().contacts.is_empty() {
                touched += 1;
            }
        }
        let p = w.momentum();
        assert!(touched > 5, "implicit {implicit}: the objects collided ({touched} steps in contact)");
        assert_eq!(iterations > 1, implicit, "the solve iterated ({iterations}) only under the implicit solve");
        let v0 = w.frame().primitives.vel[0];
        assert!(v0.x < 300.0, "implicit {implicit}: the collision changed the first object's velocity: {v0}");
        let rel = (p - p0).length() / p0.length();
        assert!(rel < drift, "implicit {implicit}: momentum drift {rel:e} ({p0} -> {p})");
    }
}

#[test]
fn a_blob_dropped_on_the_floor_comes_to_rest_without_jitter_growth() {
    // under the scene's explicit step and under the implicit solve
    for implicit in [false, true] {
        let mut s = isoblob_sim::embedded::resolve("drop-blob").unwrap();
        s.solver.implicit = implicit;
        let mut w = world(&s);
        let mut ke = Vec::new();
        for _ in 0..1500 {
            ke.push(w.step().kinetic_energy);
        }
        let peak = ke.iter().copied().fold(0.0, f64::max);
        let late = |a: usize, b: usize| ke[a..b].iter().copied().fold(0.0, f64::max);
        assert!(peak > 1e4, "implicit {implicit}: it fell: peak kinetic energy {peak}");
        assert!(late(600, 700) < 1e-6 * peak, "implicit {implicit}: at rest by 10 s: {} vs peak {peak}", late(600, 700));
        assert!(late(1400, 1500) <= late(600, 700).max(1e-12 * peak), "implicit {implicit}: no jitter growth: {} then {}", late(600, 700), late(1400, 1500));
        let f = w.frame();
        let y = f.primitives.pos[0].y;
        assert!(y > 30.0 && y < 40.0, "implicit {implicit}: rests on the floor, slightly squashed: centre at {y}");
        assert!(f.contacts.iter().any(|c| c.with == Touching::Obstacle));
    }
}

/// Two light blobs under one 1000 times denser, in a slot (the report's section 3b stack):
/// the contact core holds, the order stays, nothing is crushed to nothing. It guards the
/// substep choice: an implicit contact damping that dropped the damping bound was tried, and
/// with its fewer substeps the heavy blob sank through both light ones.
#[test]
fn a_stack_under_a_1000_times_heavier_blob_keeps_its_order() {
    for ratio in [100.0, 1000.0] {
        let heavy = Material { density: ratio, ..material("heavy", Blend::Never) };
        let mut s = boxed(free_scene(
            vec![material("light", Blend::Never), heavy],
            vec![blob(350.0, 40.0, 0.0, 0.0, "light"), blob(350.0, 125.0, 0.0, 0.0, "light"), blob(350.0, 210.0, 0.0, 0.0, "heavy")],
        ));
        s.obstacles.push(ObstacleSpec::Segment((306.0, 0.0), (306.0, 400.0)));
        s.obstacles.push(ObstacleSpec::Segment((394.0, 0.0), (394.0, 400.0)));
        s.volume.mode = VolumeMode::Controlled;
        let mut w = world(&s);
        for step in 0..600 {
            w.step();
            let y = &w.frame().primitives.pos;
            assert!(y[0].y < y[1].y && y[1].y < y[2].y, "{ratio}:1, step {step}: order lost at {:.1} {:.1} {:.1}", y[0].y, y[1].y, y[2].y);
        }
        let bottom = w.frame().seeds_of(0).iter().map(|s| s.t).fold(f64::INFINITY, f64::min);
        assert!(w.is_finite() && w.escaped() == 0);
        assert!(bottom > 2.0, "{ratio}:1: the bottom blob is crushed to {bottom}");
    }
}

#[test]
fn the_cfl_bound_takes_half_a_radius_toward_a_primitive_and_a_quarter_toward_an_obstacle() {
    // two blobs (R = 80, visible radius 40) 200 apart closing at 6,000 units/s: within the
    // step's reach (160 + 6,000 h), they may close by 100, half a visible radius (20) five times
    let pair = free_scene(vec![material("water", Blend::Always)], vec![blob(250.0, 350.0, 3000.0, 0.0, "water"), blob(450.0, 350.0, -3000.0, 0.0, "water")]);
    assert_eq!((pair.solver.cfl, pair.solver.cfl_obstacle), (0.5, 0.25));
    assert_eq!(world(&pair).step().bounds.cfl, 5);
    // one blob 100 above the floor falling at 3,000 units/s (no gravity): it may come 50
    // nearer the floor, a quarter of a visible radius (10) five times
    let mut floor = free_scene(vec![material("water", Blend::Always)], vec![blob(350.0, 100.0, 0.0, -3000.0, "water")]);
    floor.obstacles = vec![ObstacleSpec::Box];
    assert_eq!(world(&floor).step().bounds.cfl, 5);
    // each fraction is its own: with the obstacles' fraction at a half the floor's bound is 3
    floor.solver.cfl_obstacle = 0.5;
    assert_eq!(world(&floor).step().bounds.cfl, 3);
    let mut tight = pair.clone();
    tight.solver.cfl = 0.25;
    assert_eq!(world(&tight).step().bounds.cfl, 10);
}

#[test]
fn the_substeps_are_the_largest_stability_bound() {
    // a lone blob in free fall, far from the walls: nothing can touch it within the step, so
    // the stiffness bound is the resting contact's, ceil(h sqrt(4 MAX_SLOPE k_c / m) / omega_h)
    let s = boxed(free_scene(vec![material("water", Blend::Always)], vec![blob(350.0, 600.0, 0.0, 0.0, "water")]));
    let mut w = world(&s);
    let m = *w.step();
    let mass = w.frame().primitives.mass[0];
    let omega = (4.0 * isoblob_sim::kernel::MAX_SLOPE * s.contact.stiffness / mass).sqrt();
    let expected = (s.dt * omega / s.solver.omega_h).ceil() as u32;
    assert!(expected >= 2, "the test needs a bound above 1: {expected}");
    assert_eq!(m.bounds.stiffness, expected, "{m:?}");
    // no load: the damping bound is the stiffness bound's share of the budget, below it
    assert!(m.bounds.damping <= m.bounds.stiffness, "{:?}", m.bounds);
    assert_eq!(m.substeps, m.bounds.stiffness.max(m.bounds.damping).max(m.bounds.cfl).max(1));
    let free_fall = m.bounds.damping;
    // a funnel filling up under the explicit step (the funnels take the implicit solve, whose
    // only bound is the CFL one): every step takes the largest bound (capped), and the contact
    // load of the pile raises the damping bound above the free fall's
    let mut funnel = isoblob_sim::embedded::resolve("funnel-18-high").unwrap();
    funnel.solver.implicit = false;
    let mut w = world(&funnel);
    let cap = w.scene().solver.max_substeps;
    let mut damping_max = 0;
    for _ in 0..240 {
        let m = *w.step();
        if m.guard.is_none() {
            assert_eq!(m.substeps, m.bounds.stiffness.max(m.bounds.damping).max(m.bounds.cfl).max(1).min(cap), "step {}: {m:?}", m.step);
        }
        damping_max = damping_max.max(m.bounds.damping);
    }
    assert!(damping_max > free_fall, "the pile's load never raised the damping bound above the free fall's {free_fall}: {damping_max}");
    // a scene that fixes its substeps reports no bounds
    let mut fixed = s.clone();
    fixed.substeps = Some(3);
    let mut w = world(&fixed);
    let m = *w.step();
    assert_eq!((m.substeps, m.bounds), (3, isoblob_sim::SubstepBounds::default()));
}
