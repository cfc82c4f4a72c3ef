//! Criterion benches of the hot paths: the kernel (eq. [2]) and its gradient, one seed's root
//! finding on a blended field (section 2.2), the field sample over a neighbour list (eqs. [1],
//! [4], [5]), and one whole step of `funnel-36-high` and `rain-1000` (volume preservation
//! `controlled`, 2 threads). `cargo bench -p isoblob-sim --bench step`.

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, BatchSize, Criterion};
use glam::DVec2;
use isoblob_sim::kernel::{field_and_gradient, wyvill};
use isoblob_sim::root::{migrate_with, Method};
use isoblob_sim::scene::VolumeMode;
use isoblob_sim::{World, WorldOptions};

fn kernel(c: &mut Criterion) {
    let qs: Vec<f64> = (0..1024).map(|k| k as f64 / 1024.0).collect();
    c.bench_function("kernel/wyvill x1024", |b| b.iter(|| qs.iter().map(|&q| wyvill(black_box(q))).sum::<f64>()));
    let ds: Vec<DVec2> = (0..1024).map(|k| DVec2::new((k % 32) as f64 * 2.5 - 40.0, (k / 32) as f64 * 2.5 - 40.0)).collect();
    c.bench_function("kernel/field_and_gradient x1024", |b| {
        b.iter(|| ds.iter().fold(DVec2::ZERO, |acc, &d| acc + field_and_gradient(black_box(d), 80.0, 1.0).1))
    });
}

/// Two blended primitives 50 apart (radius 80): a seed of the first on an axis 30 degrees off
/// the line of centres, its field as the step sees it, from a start 5 units off its root.
fn root_finder(c: &mut Criterion) {
    let (x0, x1) = (DVec2::ZERO, DVec2::new(50.0, 0.0));
    let u = DVec2::from_angle(30f64.to_radians());
    let g = move |t: f64| {
        let p = x0 + u * t;
        let (f0, g0) = field_and_gradient(p - x0, 80.0, 1.0);
        let (f1, g1) = field_and_gradient(p - x1, 80.0, 1.0);
        (f0 + f1 - isoblob_sim::ISO, (g0 + g1).dot(u), ())
    };
    let root = migrate_with(Method::Safeguarded, 40.0, 80.0, 1e-10, 0.0, g).t;
    for method in Method::ALL {
        c.bench_function(&format!("root/{}", method.name()), |b| b.iter(|| migrate_with(method, black_box(root - 5.0), 80.0, 1e-10, 0.0, g)));
    }
}

fn step(c: &mut Criterion) {
    let mut group = c.benchmark_group("step");
    group.sample_size(20);
    for name in ["funnel-36-high", "rain-1000"] {
        let mut scene = isoblob_sim::embedded::resolve(name).expect("embedded scene");
        scene.volume.mode = VolumeMode::Controlled;
        let mut world = World::new(&scene, WorldOptions { threads: 2, seeds: None }).expect("valid scene");
        for _ in 0..120 {
            world.step();
        }
        // each sample steps a copy of the same state, so every iteration times the same step
        let state = world.save_state();
        group.bench_function(name, |b| {
            b.iter_batched_ref(
                || World::from_state(&state, "bench", WorldOptions { threads: 2, seeds: None }).expect("state"),
                |w| {
                    w.step();
                },
                BatchSize::LargeInput,
            )
        });
    }
    group.finish();
}

criterion_group!(benches, kernel, root_finder, step);
criterion_main!(benches);
