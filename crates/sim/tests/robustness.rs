//! Robustness: random scenes stay finite and consistent; the step guard rolls back a step that
//! blows up.

use glam::DVec2;
use isoblob_sim::material::{Blend, Material};
use isoblob_sim::obstacle::ObstacleSpec;
use isoblob_sim::scene::VolumeMode;
use isoblob_sim::state::NONE;
use isoblob_sim::{PrimitiveSpec, Scene, World, WorldOptions};
use proptest::prelude::*;

fn blend() -> impl Strategy<Value = Blend> {
    prop_oneof![Just(Blend::Always), Just(Blend::Never), (0.0f64..0.5).prop_map(Blend::UnderPressure)]
}

prop_compose! {
    fn random_scene()(
        blends in proptest::collection::vec(blend(), 3),
        prims in proptest::collection::vec((20.0f64..680.0, 20.0f64..680.0, 5.0f64..120.0, 0usize..3, 0.0f64..20_000.0, 0.0f64..std::f64::consts::TAU), 1..9),
        stiffness_decade in 0.0f64..4.0,
        gravity in -1000.0f64..0.0,
        mode in 0usize..3,
        funnel in any::<bool>(),
    ) -> Scene {
        let names = ["a", "b", "c"];
        let materials = (0..3).map(|k| Material { name: names[k].into(), blend_self: blends[k], ..Material::default_water() }).collect();
        let primitives = prims.iter().map(|&(x, y, r, m, speed, dir)| PrimitiveSpec {
            pos: (x, y),
            vel: (speed * dir.cos(), speed * dir.sin()),
            radius: 2.0 * r,
            material: Some(names[m].into()),
        }).collect();
        let mut obstacles = vec![ObstacleSpec::Box];
        if funnel {
            obstacles.push(ObstacleSpec::Funnel(Default::default()));
        }
        let mut s = Scene { name: "random".into(), obstacles, gravity: (0.0, gravity), materials, primitives, ..Scene::default() };
        s.contact.stiffness = 20.0 * 10f64.powf(stiffness_decade);
        s.volume.mode = VolumeMode::ALL[mode];
        s
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 12, ..ProptestConfig::default() })]

    #[test]
    fn random_scenes_stay_finite_inside_and_consistent(scene in random_scene()) {
        let mut w = World::new(&scene, WorldOptions::default()).expect("a valid random scene");
        let mass0: f64 = (0..w.frame().bodies).map(|i| w.frame().primitives.mass[i]).sum();
        for _ in 0..300 {
            w.step();
        }
        let f = w.frame();
        prop_assert!(w.is_finite());
        prop_assert_eq!(w.escaped(), 0);
        let mass: f64 = (0..f.bodies).map(|i| f.primitives.mass[i]).sum();
        prop_assert_eq!(mass, mass0);
        prop_assert_eq!(f.bodies, scene.primitives.len());
        let p = f.primitives;
        for i in 0..f.bodies {
            for s in f.seeds_of(i) {
                prop_assert!(s.t >= 0.0 && s.t <= p.radius[i], "seed t {} outside [0, {}]", s.t, p.radius[i]);
                if s.dominated_by != NONE {
                    prop_assert_eq!(p.object[s.dominated_by as usize], p.object[i], "an invalidation edge crosses objects");
                }
            }
        }
        for b in f.bodies..p.len() {
            prop_assert_eq!(p.object[b], p.object[p.bulge_of[b] as usize], "a bulge outside its parent's object");
        }
        // the objects partition the primitives, and each object's members carry its id
        let mut seen = vec![false; p.len()];
        for o in f.objects {
            for &i in &o.bodies {
                prop_assert_eq!(p.object[i as usize], o.id);
                prop_assert!(!seen[i as usize]);
                seen[i as usize] = true;
            }
        }
        prop_assert!(seen[..f.bodies].iter().all(|&x| x));
    }
}

#[test]
fn the_step_guard_rolls_back_a_step_that_blows_up() {
    // a contact far too stiff for one substep per frame: the first collision blows up
    let mut s = Scene {
        name: "stiff".into(),
        gravity: (0.0, 0.0),
        materials: vec![Material { blend_self: Blend::Never, ..Material::default_water() }],
        primitives: vec![PrimitiveSpec { pos: (300.0, 350.0), vel: (200.0, 0.0), radius: 80.0, material: None }, PrimitiveSpec::at(400.0, 350.0)],
        ..Scene::default()
    };
    s.contact.stiffness = 1e9;
    s.contact.damping = 0.0;
    s.substeps = Some(1);
    let mut w = World::new(&s, WorldOptions::default()).unwrap();
    let mut caught = None;
    for _ in 0..120 {
        let m = *w.step();
        assert!(w.is_finite());
        for i in 0..2 {
            assert!(w.frame().primitives.vel[i].length() <= isoblob_sim::guard::MAX_SPEED);
        }
        if caught.is_none() {
            caught = m.guard;
        }
    }
    let e = caught.expect("the guard caught the blow-up");
    assert!(e.primitive <= 1 && e.retries >= 1, "{e:?}");
    // and a drag to a place that is not a number is refused
    assert!(!w.set_motion(0, DVec2::new(f64::NAN, 1.0), DVec2::ZERO));
    assert!(!w.set_motion(0, DVec2::ZERO, DVec2::new(f64::INFINITY, 0.0)));
    assert!(w.is_finite());
}

/// The guard names the first offending primitive in index order whatever the thread count: its
/// scan runs in parallel jobs of at least 256 primitives (`guard::fault`), and here the two
/// runaways lie in different jobs. The step it gives up on leaves the squashed-seed count of the
/// state it went back to (each primitive's migration counts its own; the snapshot keeps them).
#[test]
fn the_guard_names_the_first_runaway_on_any_thread_count() {
    let mut primitives: Vec<PrimitiveSpec> = (0..600).map(|k| PrimitiveSpec { pos: (20.0 + 22.0 * (k % 30) as f64, 20.0 + 30.0 * (k / 30) as f64), vel: (0.0, 0.0), radius: 8.0, material: None }).collect();
    // 300 and 301 pressed together, away from the rest: squashed seeds before the step
    primitives[300] = PrimitiveSpec { pos: (200.0, 800.0), radius: 40.0, vel: (0.0, 0.0), material: None };
    primitives[301] = PrimitiveSpec { pos: (235.0, 800.0), radius: 40.0, vel: (0.0, 0.0), material: None };
    // no walls: one would stop them; nothing blends, so that pressed primitives squash
    let materials = vec![Material { blend_self: Blend::Never, ..Material::default_water() }];
    let s = Scene { name: "runaways".into(), size: (700.0, 900.0), gravity: (0.0, 0.0), obstacles: vec![], materials, primitives, ..Scene::default() };
    for threads in [1, 2] {
        let mut w = World::new(&s, WorldOptions { threads, seeds: None }).unwrap();
        let before = w.frame().metrics.squashed_seeds;
        assert!(before > 0);
        // the later one faster: a scan that took whichever it met first could name either
        assert!(w.set_motion(500, DVec2::new(350.0, 400.0), DVec2::new(0.0, 3e7)));
        let at = w.frame().primitives.pos[300];
        assert!(w.set_motion(300, at, DVec2::new(2e7, 0.0)));
        let m = *w.step();
        let e = m.guard.expect("the guard caught the runaways");
        assert_eq!((e.primitive, e.cause), (300, isoblob_sim::guard::GuardCause::Runaway), "{threads} threads: {e:?}");
        assert!(w.is_finite());
        // the step was undone, its counts too (300 flew off 301 in the undone attempt)
        assert_eq!(m.squashed_seeds, w.frame().seeds.iter().filter(|s| s.squashed()).count());
        assert_eq!(m.squashed_seeds, before);
    }
}

/// More worker threads than `MAX_THREADS` are refused with an error naming the field, before any
/// thread starts (100,000 once ran the machine out of memory in the threads' own set-up).
#[test]
fn too_many_threads_are_refused() {
    let scene = isoblob_sim::embedded::resolve("drop-blob").unwrap();
    let max = isoblob_sim::world::MAX_THREADS;
    let err = World::new(&scene, WorldOptions { threads: max + 1, ..Default::default() }).err().expect("refused").to_string();
    assert!(err.contains("threads") && err.contains(&format!("{}", max + 1)), "{err}");
    assert!(World::new(&scene, WorldOptions { threads: 2, ..Default::default() }).is_ok());
}
