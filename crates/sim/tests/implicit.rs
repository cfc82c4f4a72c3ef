//! The implicit solve of the stiff forces (`solver.implicit`, see `isoblob_sim::implicit`):
//! it lands a rain at rest with only the CFL bound's substeps (momentum and a dropped blob's
//! coming to rest are tested under both steps in `physics.rs`).

use isoblob_sim::{Scene, World, WorldOptions};

/// Four rains of 64 blobs (seeds 1-4), each with the implicit solve and with the explicit step:
/// the implicit one takes only the CFL bound's substeps (a quarter of the explicit step's here)
/// with no guard retry, lands at rest, and makes about the same piles (their mean heights vary
/// by 36 units from seed to seed; the two steps' differ by 5 on average).
#[test]
fn a_rain_lands_at_rest_on_the_cfl_substeps_alone() {
    let run = |s: &Scene| {
        let mut w = World::new(s, WorldOptions { threads: 1, seeds: None }).unwrap();
        let (mut substeps, mut ke) = (0u64, Vec::new());
        for step in 0..900 {
            let m = *w.step();
            assert!(m.guard.is_none(), "step {step}: the guard stepped in: {:?}", m.guard);
            if s.solver.implicit {
                assert_eq!(m.substeps, m.bounds.cfl.max(1), "step {step}: the substeps are the CFL bound's");
            }
            substeps += m.substeps as u64;
            ke.push(m.kinetic_energy);
        }
        assert!(w.is_finite() && w.escaped() == 0);
        let f = w.frame();
        let mean_y = f.primitives.pos[..f.bodies].iter().map(|p| p.y).sum::<f64>() / f.bodies as f64;
        (substeps, ke, mean_y, f.objects.len())
    };
    let (mut n, mut height, mut objects) = ([0u64; 2], [0.0; 2], [0usize; 2]);
    for seed in 1..=4 {
        let rain = isoblob_sim::experiment::rain_scene(64, seed);
        assert!(rain.solver.implicit, "the rain scenes take the implicit solve");
        let explicit = Scene { solver: isoblob_sim::scene::SolverParams { implicit: false, ..rain.solver }, ..rain.clone() };
        for (k, s) in [rain, explicit].iter().enumerate() {
            let (substeps, ke, y, objs) = run(s);
            let peak = ke.iter().copied().fold(0.0, f64::max);
            let late = ke[800..].iter().copied().fold(0.0, f64::max);
            assert!(late < 1e-3 * peak, "seed {seed}, implicit {}: at rest: {late:e} against a peak of {peak:e}", k == 0);
            n[k] += substeps;
            height[k] += y / 4.0;
            objects[k] += objs;
        }
    }
    assert!(3 * n[0] < n[1], "{} substeps against the explicit step's {}", n[0], n[1]);
    assert!((height[0] - height[1]).abs() < 10.0, "mean pile height {:.1} against {:.1}", height[0], height[1]);
    assert!(objects[0].abs_diff(objects[1]) * 10 <= objects[1], "{} objects against {}", objects[0], objects[1]);
}
