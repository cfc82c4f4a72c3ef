//! The steady-state step allocates nothing: every buffer (neighbour lists, seed outputs,
//! objects, loops, contacts, bulges, the guard's snapshot, the influence graph's scratch) is
//! reused between steps. A buffer may still grow when the scene reaches a new high (more
//! contact pieces or bulges than ever before); that is a step with allocations now and then
//! (one per buffer that grows), not allocations every step.
//! Before the buffers were reused, `funnel-36-high` allocated about 460 times a step and
//! `rain-250` about 2,300.

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicU64, Ordering};

use isoblob_sim::scene::VolumeMode;
use isoblob_sim::{World, WorldOptions};

struct Counting;

static ALLOCATIONS: AtomicU64 = AtomicU64::new(0);

// SAFETY: forwards to the system allocator, only counting the calls.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

/// Allocations in each of 20 steps after 600 warm-up steps.
fn allocations_per_step(name: &str, mode: VolumeMode, threads: usize) -> Vec<u64> {
    let mut scene = isoblob_sim::embedded::resolve(name).unwrap();
    scene.volume.mode = mode;
    let mut w = World::new(&scene, WorldOptions { threads, seeds: None }).unwrap();
    // (400 until session 18: with its CFL bound the `rain-250` pile still settles there, its
    // contacts growing and a few primitives' buffers reaching new highs, in 4 steps of 20)
    for _ in 0..600 {
        w.step();
    }
    let mut per = Vec::with_capacity(20);
    for _ in 0..20 {
        let before = ALLOCATIONS.load(Ordering::Relaxed);
        w.step();
        per.push(ALLOCATIONS.load(Ordering::Relaxed) - before);
    }
    per
}

#[test]
fn steady_state_steps_allocate_nothing() {
    // one test function: the counter is global, and tests in one binary run in parallel
    for (name, mode) in [("funnel-36-high", VolumeMode::Off), ("funnel-36-high", VolumeMode::Controlled), ("rain-250", VolumeMode::Off)] {
        for threads in [1, 2] {
            let per = allocations_per_step(name, mode, threads);
            println!("{name} {mode:?} {threads} threads: allocations per step {per:?}");
            // a new high (the most bulges yet) grows every primitive-indexed buffer in one step
            let steps = per.iter().filter(|&&a| a > 0).count();
            assert!(steps <= 3, "{name} {mode:?} {threads} threads: {steps} of 20 steps allocate: {per:?}");
        }
    }
}
