//! The correction passes' Jacobian (`jacobian`) against the response it predicts, measured by
//! migrating the pile again with one object's gain changed (a child of `world`, whose state it
//! reads).

use super::bulge_update::ObjectBulges;
use super::*;

/// Object `ob`'s area as the update measures it.
fn area(w: &World, ob: &ObjectBulges) -> f64 {
    let mut scratch = Boundaries::default();
    w.object_area(&mut scratch, &w.objects[ob.index.expect("an object")].bodies)
}

/// `dA/dg` of object `row`'s area for object `col`'s gain, from its primitives' shares.
fn predicted(w: &World, row: &ObjectBulges, col: u32) -> f64 {
    let gain = w.controllers.get(col).expect("a controller").gain;
    let shares = w.objects[row.index.expect("an object")].bodies.iter().map(|&i| &w.outs[i as usize].share);
    shares.map(|s| if row.object == col { s.own } else { s.couplings.iter().filter(|c| c.0 == col).map(|c| c.1).sum() }).sum::<f64>() / gain
}

#[test]
fn the_jacobian_predicts_a_pressed_piles_response_to_one_gain() {
    let mut scene = crate::embedded::resolve("funnel-36-high").expect("embedded");
    scene.volume.mode = VolumeMode::Controlled;
    let mut w = World::new(&scene, WorldOptions { threads: 1, ..Default::default() }).expect("valid");
    for _ in 0..150 {
        w.step();
    }
    // one converged update (every root within the root finder's tolerance)
    w.relax();
    let objects: Vec<ObjectBulges> =
        w.bulge_scratch.objects.iter().copied().filter(|o| o.loss > 0.0 && o.index.is_some() && w.controllers.get(o.object).is_some_and(|c| c.gain > 0.0)).collect();
    // the pressed pair with the largest coupling: B's area for A's gain
    let (mut best, mut pair) = (0.0, None);
    for a in &objects {
        for b in objects.iter().filter(|b| b.object != a.object) {
            let c = predicted(&w, b, a.object);
            if c < best {
                (best, pair) = (c, Some((*a, *b)));
            }
        }
    }
    let (a, b) = pair.expect("a pressed pair");
    let (daa, dba) = (predicted(&w, &a, a.object), predicted(&w, &b, a.object));
    assert!(daa > 0.0 && dba < 0.0, "own {daa}, coupling {dba}");
    let (area_a, area_b) = (area(&w, &a), area(&w, &b));
    // A's gain 2% up, and every seed its bulges reach migrated to convergence
    let g = w.controllers.get(a.object).expect("a controller").gain;
    let dg = 0.02 * g;
    w.set_gain(a.first, a.end, w.fade_paper, g + dg);
    w.controllers.get_mut(a.object).expect("a controller").gain = g + dg;
    w.bulge_changed.clear();
    w.bulge_changed.resize(w.prims.len() - w.bodies, false);
    w.bulge_changed[a.first - w.bodies..a.end - w.bodies].fill(true);
    w.mark_affected();
    let mut m = StepMetrics::default();
    w.migrate(Pass::WithBulges, Subset::ReachedByChangedBulges, 0.0, false, false, &mut m);
    let (measured_a, measured_b) = ((area(&w, &a) - area_a) / dg, (area(&w, &b) - area_b) / dg);
    // measured (session 19): 57.80 predicted and 57.89 measured, -6.976 and -6.986
    assert!((measured_a / daa - 1.0).abs() < 0.02, "dA/dg_A {daa} predicted, {measured_a} measured");
    assert!((measured_b / dba - 1.0).abs() < 0.05, "dB/dg_A {dba} predicted, {measured_b} measured");
}
