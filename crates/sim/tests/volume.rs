//! Volume (area) preservation: the paper's Figure 10 made exact, the drop test, the funnel, live
//! switching, runaway protection, and the three area measurements against each other.

mod common;

use common::*;
use glam::DVec2;
use isoblob_sim::area::{monte_carlo_area, reference_area, FieldProbe, MONTE_CARLO_SAMPLES};
use isoblob_sim::experiment::{cut_disc_area, drop, press, Press};
use isoblob_sim::material::Blend;
use isoblob_sim::obstacle::ObstacleSpec;
use isoblob_sim::scene::VolumeMode;
use isoblob_sim::{World, WorldOptions};

const DISC: f64 = std::f64::consts::PI * 1600.0;

#[test]
fn press_without_volume_preservation_loses_area_as_the_geometry_says() {
    let pts = press(Press { mode: VolumeMode::Off, ..Default::default() });
    assert!(pts.len() >= 41);
    for p in &pts {
        let geometry = cut_disc_area(40.0, 40.0 * (1.0 - p.displacement)) / DISC;
        assert!((p.area_fraction - geometry).abs() < 1e-3, "d {}: {} vs {}", p.displacement, p.area_fraction, geometry);
        assert_eq!(p.bulges, 0);
    }
    let half = pts.iter().find(|p| (p.displacement - 0.5).abs() < 1e-12).unwrap();
    let geometry = cut_disc_area(40.0, 20.0) / DISC;
    assert!((half.area_fraction / geometry - 1.0).abs() < 0.01, "{} vs {geometry}", half.area_fraction);
    assert!(half.area_fraction < 0.81, "it does lose area: {}", half.area_fraction);
}

#[test]
fn press_in_paper_mode_stays_within_7_percent_up_to_displacement_0_8() {
    let pts = press(Press { mode: VolumeMode::Paper, ..Default::default() });
    for p in pts.iter().filter(|p| p.displacement <= 0.8 + 1e-12) {
        assert!((p.area_fraction - 1.0).abs() <= 0.07, "d {}: {}", p.displacement, p.area_fraction);
        if p.displacement > 0.05 {
            assert!(p.bulges >= 2, "d {}: {} bulges", p.displacement, p.bulges);
        }
    }
}

#[test]
fn press_in_controlled_mode_stays_within_1_percent_up_to_displacement_0_8() {
    let pts = press(Press { mode: VolumeMode::Controlled, ..Default::default() });
    for p in pts.iter().filter(|p| p.displacement <= 0.8 + 1e-12) {
        assert!((p.area_fraction - 1.0).abs() <= 0.01, "d {}: {}", p.displacement, p.area_fraction);
        // Monte Carlo with 20,000 samples agrees within four standard errors
        assert!((p.area_fraction_mc - p.area_fraction).abs() <= 4.0 * p.area_fraction_mc_stderr, "d {}: mc {} ref {}", p.displacement, p.area_fraction_mc, p.area_fraction);
    }
}

#[test]
fn drop_in_controlled_mode_stays_within_2_percent() {
    let pts = drop(VolumeMode::Controlled, 300.0, 300, 5);
    let worst = pts.iter().map(|p| (p.area_fraction - 1.0).abs()).fold(0.0, f64::max);
    assert!(worst <= 0.02, "{worst}");
    // it did land and squash: without volume preservation the same drop loses more than 2%
    let off = drop(VolumeMode::Off, 300.0, 300, 5);
    let worst_off = off.iter().map(|p| (p.area_fraction - 1.0).abs()).fold(0.0, f64::max);
    assert!(worst_off > 0.02, "{worst_off}");
    assert!(pts.iter().any(|p| p.bulges > 0));
}

#[test]
fn funnel_36_high_in_controlled_mode_keeps_every_object_within_2_percent() {
    let mut s = isoblob_sim::embedded::embedded("funnel-36-high").unwrap().unwrap();
    s.volume.mode = VolumeMode::Controlled;
    let mut w = world(&s);
    let (mut worst, mut bulges) = (0.0f64, 0);
    for _ in 0..1200 {
        let m = w.step();
        worst = worst.max(m.area_error_max);
        bulges = bulges.max(m.bulges);
    }
    assert!(w.is_finite() && w.escaped() == 0);
    assert!(bulges > 36, "the pile squashes: {bulges} bulges");
    assert!(worst <= 0.02, "area_error_max {worst}");
}

#[test]
fn switching_volume_preservation_every_50_steps_moves_no_seed_more_than_2_units() {
    let mut w = embedded_world("drop-blob");
    for _ in 0..400 {
        w.step(); // at rest on the floor
    }
    let positions = |w: &World| -> Vec<DVec2> { (0..60).map(|k| w.frame().seed_position(0, k)).collect() };
    let mut before = positions(&w);
    let modes = [VolumeMode::Paper, VolumeMode::Off, VolumeMode::Controlled, VolumeMode::Paper, VolumeMode::Controlled, VolumeMode::Off];
    let mut worst: f64 = 0.0;
    for step in 0..600 {
        if step % 50 == 0 {
            w.set_volume_mode(modes[(step / 50) % modes.len()]);
        }
        w.step();
        assert!(w.is_finite(), "step {step}");
        let now = positions(&w);
        for (a, b) in before.iter().zip(&now) {
            worst = worst.max((*a - *b).length());
        }
        before = now;
    }
    assert!(worst <= 2.0, "a seed moved {worst} units in one step");
    // and a busy scene survives the same switching
    let mut w = embedded_world("funnel-36-high");
    for step in 0..900 {
        if step % 50 == 0 {
            w.set_volume_mode(modes[(step / 50) % modes.len()]);
        }
        w.step();
        assert!(w.is_finite(), "funnel step {step}");
    }
    assert_eq!(w.escaped(), 0);
}

#[test]
fn a_violent_collision_cannot_start_the_bulge_cascade() {
    for mode in [VolumeMode::Paper, VolumeMode::Controlled] {
        let mut prims = Vec::new();
        for k in 0..8 {
            let a = k as f64 * std::f64::consts::TAU / 8.0;
            prims.push(blob(350.0 + 200.0 * a.cos(), 350.0 + 200.0 * a.sin(), -3000.0 * a.cos(), -3000.0 * a.sin(), "a"));
        }
        let mut s = boxed(free_scene(vec![material("a", Blend::Never)], prims));
        s.gravity = (0.0, 0.0);
        s.volume.mode = mode;
        let max_per_object = s.volume.max_bulges_per_object as usize;
        let mut w = World::new(&s, WorldOptions::default()).unwrap();
        let mut seen = 0;
        for step in 0..240 {
            w.step();
            let f = w.frame();
            let probe = FieldProbe::new(f);
            for o in f.objects {
                assert!(o.bulges as usize <= max_per_object.min(8 * o.bodies.len()), "{mode:?} step {step}: {} bulges", o.bulges);
            }
            for b in f.bodies..f.primitives.len() {
                seen += 1;
                let parent = f.primitives.bulge_of[b] as usize;
                assert!(f.primitives.strength[b] <= 3.0 && f.primitives.strength[b].is_finite());
                assert!(probe.inside(f.primitives.object[parent], f.primitives.pos[b]), "{mode:?} step {step}: a bulge outside its parent's surface");
            }
        }
        assert!(w.is_finite() && w.escaped() == 0);
        assert!(seen > 100, "{mode:?}: the collision made bulges ({seen})");
    }
}

#[test]
fn the_three_area_measures_agree_with_each_other_and_with_a_lone_circle() {
    let w = world(&free_scene(vec![material("w", Blend::Always)], vec![blob(350.0, 350.0, 0.0, 0.0, "w")]));
    let f = w.frame();
    let id = f.objects[0].id;
    let reference = reference_area(&f, id);
    assert!((reference / DISC - 1.0).abs() < 1e-4, "reference {reference} vs {DISC}");
    assert!((f.objects[0].area / DISC - 1.0).abs() < 1e-9, "seed estimate {}", f.objects[0].area);
    let (mc, se) = monte_carlo_area(&f, id, MONTE_CARLO_SAMPLES, 7);
    assert!((mc - DISC).abs() < 4.0 * se && se < 0.01 * DISC, "mc {mc} ± {se}");
    // a blended pair
    let w = world(&free_scene(vec![material("w", Blend::Always)], vec![blob(320.0, 350.0, 0.0, 0.0, "w"), blob(380.0, 350.0, 0.0, 0.0, "w")]));
    let f = w.frame();
    let id = f.objects[0].id;
    let reference = reference_area(&f, id);
    let seeds = f.objects[0].area;
    let (mc, se) = monte_carlo_area(&f, id, MONTE_CARLO_SAMPLES, 8);
    assert!((seeds / reference - 1.0).abs() < 0.01, "seeds {seeds} reference {reference}");
    assert!((mc - reference).abs() < 4.0 * se, "mc {mc} ± {se}, reference {reference}");
    assert!(reference > 1.6 * DISC && reference < 2.2 * DISC, "{reference}");
    // a blob cut by the floor: the reference matches the circular segment
    let mut s = free_scene(vec![material("w", Blend::Always)], vec![blob(350.0, 25.0, 0.0, 0.0, "w")]);
    s.obstacles = vec![ObstacleSpec::Box];
    let w = world(&s);
    let f = w.frame();
    let reference = reference_area(&f, f.objects[0].id);
    assert!((reference / cut_disc_area(40.0, 25.0) - 1.0).abs() < 1e-4, "{reference}");
}

#[test]
fn the_reference_areas_of_a_frame_are_each_objects_own_quadrature() {
    let blobs = vec![blob(200.0, 350.0, 0.0, 0.0, "w"), blob(260.0, 350.0, 0.0, 0.0, "w"), blob(500.0, 350.0, 0.0, 0.0, "w")];
    let w = world(&free_scene(vec![material("w", Blend::Always)], blobs));
    let f = w.frame();
    assert_eq!(f.objects.len(), 2, "a blended pair and a lone blob");
    let each: Vec<u64> = f.objects.iter().map(|o| reference_area(&f, o.id).to_bits()).collect();
    let all: Vec<u64> = w.reference_areas().iter().map(|a| a.to_bits()).collect();
    assert_eq!(all, each);
    let (lone, pair) = (f64::from_bits(each[0].min(each[1])), f64::from_bits(each[0].max(each[1])));
    assert!((lone / DISC - 1.0).abs() < 1e-4 && pair > 1.6 * DISC && pair < 2.2 * DISC, "the lone disc {lone} and the pair {pair}");
}

/// Three water blobs that fuse in flight lose area to blending, which no squash shows: on the
/// floor the controller restores the squash its sites see and no more, so its bulges stay weak
/// instead of growing while they chase the blending loss (in the rain's piles that chase drove
/// gains to `MAX_GAIN`).
#[test]
fn a_fused_object_does_not_chase_the_area_it_lost_to_blending() {
    let prims = vec![blob(280.0, 300.0, 60.0, 0.0, "water"), blob(350.0, 300.0, 0.0, 0.0, "water"), blob(420.0, 300.0, -60.0, 0.0, "water")];
    let mut s = boxed(free_scene(vec![material("water", Blend::Always)], prims));
    s.volume.mode = VolumeMode::Controlled;
    let mut w = world(&s);
    let (mut strongest, mut bulges) = (Vec::new(), 0);
    for step in 0..600 {
        w.step();
        let f = w.frame();
        if step >= 300 {
            strongest.push((f.bodies..f.primitives.len()).map(|b| f.primitives.strength[b]).fold(0.0, f64::max));
            bulges += f.primitives.len() - f.bodies;
        }
    }
    strongest.sort_by(f64::total_cmp);
    let strongest = strongest[strongest.len() * 95 / 100];
    let f = w.frame();
    assert_eq!(f.objects.len(), 1, "the three fused");
    let o = &f.objects[0];
    assert!(o.area < 0.97 * o.rest_area, "blending lost area: {} of {}", o.area, o.rest_area);
    assert!(bulges > 100, "resting on the floor, it is squashed and has bulges ({bulges})");
    // chasing the rest area, the strongest reached 0.14 here (session 3's controller). The
    // 95th percentile of the steps' strongest bulge, not the largest: a site whose bulge hardly
    // moves the surface takes the gain up for a step, and moving one blob's start by 1e-5 to
    // 1e-2 units took the largest from 0.031 to between 0.15 and 0.34, the 95th percentile no
    // further than 0.037 (session 14)
    assert!(strongest < 0.05, "its bulges stay weak: 95th percentile of the strongest {strongest}");
}

/// A resting pile holds its bulges (`World::hold_bulges`): most steps at rest skip the bulge
/// update and migrate about as often as without volume preservation, each object still within
/// `volume.tolerance` of its goal; no step holds while the pile lands.
#[test]
fn a_resting_pile_holds_its_bulges_within_tolerance() {
    let run = |mode| {
        let mut s = isoblob_sim::embedded::resolve("funnel-36-high").unwrap();
        s.volume.mode = mode;
        let mut w = world(&s);
        let (mut held_landing, mut held, mut evals, mut worst) = (0, 0, Vec::new(), 0.0f64);
        let (mut update_evals, mut passes) = (0, [0u64; 3]);
        for step in 0..900 {
            let m = *w.step();
            // the update's share of the step: none where the step holds (or has no update)
            assert!(m.update_evals <= m.field_evals && m.phase_ms.update <= m.step_ms, "step {step}: {m:?}");
            // and its passes' shares of that
            assert!(m.new_bulge_evals + m.correction_evals <= m.update_evals, "step {step}: {m:?}");
            assert!(m.correction_passes as usize <= isoblob_sim::volume::MAX_CORRECTIONS && (m.correction_passes > 0 || m.correction_evals == 0), "step {step}: {m:?}");
            if m.bulges_held {
                assert_eq!((m.update_evals, m.phase_ms.update, m.correction_passes), (0, 0.0, 0), "step {step} held");
            }
            update_evals += m.update_evals;
            for (sum, e) in passes.iter_mut().zip([m.update_evals - m.new_bulge_evals - m.correction_evals, m.new_bulge_evals, m.correction_evals]) {
                *sum += e;
            }
            if step < 240 {
                held_landing += m.bulges_held as u32;
            } else {
                held += m.bulges_held as u32;
                evals.push(m.field_evals);
                worst = worst.max(m.area_error_max);
            }
        }
        evals.sort_unstable();
        (held_landing, held, evals[evals.len() / 2], worst, update_evals, passes)
    };
    let (landing, held, evals, worst, update_evals, passes) = run(VolumeMode::Controlled);
    let (_, held_off, evals_off, _, update_evals_off, passes_off) = run(VolumeMode::Off);
    assert_eq!((update_evals_off, passes_off), (0, [0; 3]), "no bulge update without volume preservation");
    // the bulge-free pass, the pass with the new bulges and the corrections all evaluate, the
    // pass with the new bulges the most (it migrates nearly every seed of a pressed blob)
    assert!(passes.iter().all(|&e| e > 0) && passes[1] > passes[0] && passes[1] > passes[2], "evaluations by pass {passes:?}");
    assert!(update_evals > 100_000, "the landing's updates evaluate: {update_evals} in 900 steps");
    assert_eq!(landing, 0, "no step holds while the pile lands");
    assert_eq!(held_off, 0, "nothing to hold without volume preservation");
    assert!(held >= 330, "{held} of 660 resting steps held");
    assert!(evals * 10 <= evals_off * 12, "median evaluations a resting step {evals} against {evals_off} without volume preservation");
    assert!(worst <= 0.005, "area_error_max at rest {worst}");
}

/// Object `object`'s bulges in a saved state, `(id, strength bits)` sorted, and its controller's
/// gain and goal bits: what a step that holds the object's bulges keeps to the bit.
fn kept(s: &isoblob_sim::state_file::SavedState, object: u32) -> (Vec<(u32, u64)>, Option<(u64, u64)>) {
    let mut bulges: Vec<(u32, u64)> = s.primitives.iter().filter(|p| p.bulge_of.is_some() && p.object == object).map(|p| (p.id, p.strength.to_bits())).collect();
    bulges.sort_unstable();
    (bulges, s.controllers.iter().find(|c| c.object == object).map(|c| (c.gain.to_bits(), c.goal.to_bits())))
}

/// A step holds bulges object by object (`World::hold_bulges`): in `funnel-36-high`, where
/// some blobs of the resting pile stay within tolerance of their goals while others do not, the
/// ones within keep their bulges (ids and strengths to the bit), gains and goals, and the
/// others alone take the bulge update, for a fraction of a full update's evaluations, with the
/// areas still within the pile's tolerance.
#[test]
fn a_step_holds_the_bulges_of_the_objects_at_their_goals_and_updates_the_others() {
    let mut s = isoblob_sim::embedded::resolve("funnel-36-high").unwrap();
    s.volume.mode = VolumeMode::Controlled;
    let mut w = world(&s);
    let bodies = w.frame().bodies;
    let (mut partial, mut partial_evals, mut full_evals, mut worst) = (0, Vec::new(), Vec::new(), 0.0f64);
    let mut before = w.save_state();
    for step in 0..900 {
        let m = *w.step();
        let after = w.save_state();
        let held = m.held_bodies as usize;
        assert!(held <= bodies && m.bulges_held == (held == bodies), "step {step}: {held} of {bodies} held, bulges_held {}", m.bulges_held);
        if held > 0 && held < bodies {
            partial += 1;
            partial_evals.push(m.update_evals);
            // the bodies of the objects whose bulges, gain and goal are the step before's: the
            // held ones, and any other that got no bulges before or after
            let same: usize = after.objects.iter().filter(|o| kept(&before, o.id) == kept(&after, o.id)).map(|o| o.primitives.len()).sum();
            assert!(same >= held, "step {step}: {same} bodies kept their bulges, {held} held");
        } else if held == 0 && step >= 240 && m.update_evals > 0 {
            full_evals.push(m.update_evals);
        }
        if step >= 240 {
            worst = worst.max(m.area_error_max);
        }
        before = after;
    }
    partial_evals.sort_unstable();
    full_evals.sort_unstable();
    let (p, f) = (partial_evals[partial_evals.len() / 2], full_evals[full_evals.len() / 2]);
    println!("{partial} steps held some objects, median update {p} evaluations; full updates at rest {} (median {f})", full_evals.len());
    // (138 such steps until session 37, whose correction passes start each seed at its predicted
    // root: more steps hold every object, 485 -> 547 of the 900, and 98 hold some)
    assert!(partial >= 80, "{partial} steps held some objects' bulges");
    assert!(2 * p <= f, "a step holding some objects updates for {p} evaluations against a full update's {f}");
    assert!(worst <= 0.005, "area_error_max at rest {worst}");
}

/// An object at or over its goal without bulges (blendable blobs fused in a pile, which
/// blending or a stretch took over their rest area) gets no bulges in `controlled` mode: its
/// gain is spent, exactly 0. Until session 13 such an object took bulges at its gain, which the
/// corrections stepped down by 30% a pass, pass after pass, leaving bulges of next to no
/// strength that every evaluation near it still visited.
#[test]
fn an_object_over_its_goal_gets_no_bulges() {
    let mut s = isoblob_sim::embedded::resolve("funnel-36-low").unwrap();
    s.volume.mode = VolumeMode::Controlled;
    let mut w = world(&s);
    let (mut spent, mut bulges, mut weakest) = (0, 0, f64::INFINITY);
    for _ in 0..600 {
        w.step();
        let f = w.frame();
        for b in f.bodies..f.primitives.len() {
            weakest = weakest.min(f.primitives.strength[b]);
            bulges += 1;
        }
        let state = w.save_state();
        spent += state.controllers.iter().filter(|c| c.gain == 0.0 && f.objects.iter().any(|o| o.id == c.object)).count();
    }
    assert!(spent > 0, "some fused object is over its goal");
    assert!(bulges > 1000, "the pile has bulges ({bulges})");
    assert!(weakest > 1e-9, "no bulge is left with next to no strength: weakest {weakest:e}");
}

/// Blobs sliding on the frictionless floor approach nothing, and hold their bulges while they
/// slide (the gate reads the approach along the line between two primitives, not their
/// relative speed: until session 13 `funnel-4-high` held 1 of these 660 steps; 134 in session
/// 13, 430 since session 14's hold speed, 612 with session 16's controller). Since session 35
/// a step holds object by object: a step counts as holding the sliding blob where that blob
/// kept its bulges (ids and strengths to the bit), its gain and its goal.
#[test]
fn blobs_sliding_on_the_floor_hold_their_bulges() {
    let mut s = isoblob_sim::embedded::resolve("funnel-4-high").unwrap();
    s.volume.mode = VolumeMode::Controlled;
    let mut w = world(&s);
    let (mut held, mut sliding, mut slid, mut worst) = (0, 0, 0, 0.0f64);
    let mut before = w.save_state();
    for step in 0..900 {
        let m = *w.step();
        let after = w.save_state();
        if step >= 240 {
            let f = w.frame();
            // the fastest object, in radii of influence a second (each is one blob)
            let speed = |o: &isoblob_sim::frame::ObjectInfo| o.velocity.length() / f.primitives.radius[o.bodies[0] as usize];
            let fastest = f.objects.iter().max_by(|a, b| speed(a).total_cmp(&speed(b))).unwrap();
            let fast = speed(fastest) > isoblob_sim::world::HOLD_SPEED;
            slid += fast as u32;
            let (bulges, controller) = kept(&after, fastest.id);
            let held_it = m.held_bodies > 0 && !bulges.is_empty() && (bulges, controller) == kept(&before, fastest.id);
            sliding += (fast && held_it) as u32;
            if m.bulges_held {
                held += 1;
                worst = worst.max(m.area_error_max);
            }
        }
        before = after;
    }
    println!("{held} held, {sliding} steps holding a blob that slid; {slid} steps with one");
    assert!(held >= 300, "{held} of 660 steps held");
    // a gate on the relative speed would hold none of these: many steps with a blob sliding
    // faster than the hold speed hold (114 held in session 14; 77 of 121 in session 16, whose
    // controller settles the landing closer to the goals and holds 612 steps in all; 43 of 85
    // held the sliding blob in session 35, the others updating it alone where it had drifted
    // out of its band)
    assert!(slid >= 60, "steps with a blob sliding faster than the hold speed: {slid}");
    assert!(3 * sliding >= slid, "held steps with a blob sliding faster than the hold speed: {sliding} of {slid} ({held} held in all)");
    assert!(worst <= 0.005, "area_error_max in held steps {worst}");
}

/// A resting pile in which a blob still creeps (`funnel-36-medium`: its water blobs fuse and
/// settle slowly) holds most of its steps, and a median resting step migrates about as often as
/// without volume preservation. Under session 13's hold speed (0.125 R/s, passed by one body at
/// 0.13 to 0.5 R/s) it held 88 of these 300 steps and its median step evaluated twice as often.
#[test]
fn a_pile_with_a_creeping_blob_holds_its_bulges() {
    let run = |mode| {
        let mut s = isoblob_sim::embedded::resolve("funnel-36-medium").unwrap();
        s.volume.mode = mode;
        let mut w = world(&s);
        let (mut held, mut evals) = (0, Vec::new());
        for step in 0..600 {
            let m = *w.step();
            if step >= 300 {
                held += m.bulges_held as u32;
                evals.push(m.field_evals);
            }
        }
        evals.sort_unstable();
        (held, evals[evals.len() / 2])
    };
    let (held, evals) = run(VolumeMode::Controlled);
    let (_, evals_off) = run(VolumeMode::Off);
    assert!(held >= 200, "{held} of 300 resting steps held");
    assert!(evals * 10 <= evals_off * 12, "median evaluations a resting step {evals} against {evals_off} without volume preservation");
}

/// The passes of a bulge update migrate only the seeds that a bulge placed or changed in the
/// pass reaches where they are (`migrate::Ctx::changed`): elsewhere no term of a seed's field
/// changed, so it keeps its root. After `relax` (every migration converged to the tolerance,
/// no rigid roots kept) every seed on a root is still within the tolerance of one, though some
/// of them never migrated with the bulges (session 14; before, each pass migrated every seed of
/// a primitive that a changed bulge's disc met). Relaxed from each of ten landing steps (the
/// seeds kept move from step to step: 38 to 998 of 2,160 over steps 120-150 in session 35).
#[test]
fn a_bulge_update_migrates_only_the_seeds_its_bulges_reach() {
    let mut s = isoblob_sim::embedded::resolve("funnel-36-high").unwrap();
    s.volume.mode = VolumeMode::Controlled;
    let mut w = world(&s);
    let (mut kept, mut relaxed) = (0, 0);
    for step in 0..150 {
        w.step();
        if step < 140 {
            continue;
        }
        let mut r = World::from_state(&w.save_state(), "landing", WorldOptions::default()).unwrap();
        let m = *r.relax();
        assert!(m.bulges > 100, "step {step}: the landing pile has bulges ({})", m.bulges);
        kept += m.seeds_kept;
        relaxed += 36 * 60;
        let worst = r.seed_residuals().into_iter().fold(0.0, f64::max);
        assert!(worst <= s.solver.tolerance, "step {step}: largest |G - Iso| {worst:e}");
    }
    assert!(kept * 10 >= relaxed, "{kept} of the {relaxed} seeds kept their roots in the passes with bulges");
}
