//! The memory a scene is estimated to need before anything is allocated bounds what the
//! engine really allocates, from placing the grains to running them, sparse and dense, and
//! not by so much that a run that fits is refused.

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;

use gdamp_sim::footprint::Footprint;
use gdamp_sim::{Scene, Simulation};

/// Counts the bytes live and the most ever live.
struct Counting;

static LIVE: AtomicUsize = AtomicUsize::new(0);
static PEAK: AtomicUsize = AtomicUsize::new(0);
/// One measurement at a time: the counters are the whole process's.
static ONE_AT_A_TIME: Mutex<()> = Mutex::new(());

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        let p = unsafe { System.alloc(layout) };
        if !p.is_null() {
            let now = LIVE.fetch_add(layout.size(), Ordering::Relaxed) + layout.size();
            PEAK.fetch_max(now, Ordering::Relaxed);
        }
        p
    }
    unsafe fn dealloc(&self, p: *mut u8, layout: Layout) {
        unsafe { System.dealloc(p, layout) };
        LIVE.fetch_sub(layout.size(), Ordering::Relaxed);
    }
}

#[global_allocator]
static ALLOCATOR: Counting = Counting;

/// Bytes the engine allocated at most while placing the scene's grains and running `steps`.
fn peak_of(scene: &Scene, steps: u64) -> usize {
    let _one = ONE_AT_A_TIME.lock().unwrap_or_else(|e| e.into_inner());
    let before = LIVE.load(Ordering::Relaxed);
    PEAK.store(before, Ordering::Relaxed);
    let mut sim = Simulation::new(scene).unwrap();
    sim.steps(steps).unwrap();
    let peak = PEAK.load(Ordering::Relaxed) - before;
    drop(sim);
    peak
}

fn check(set: &[&str], steps: u64) {
    let scene = Scene::seed_with(&set.iter().map(|s| s.to_string()).collect::<Vec<_>>()).unwrap();
    let estimate = Footprint::of(&scene).total();
    let peak = peak_of(&scene, steps) as f64;
    eprintln!(
        "{set:?}: estimated {estimate:.3e} B, allocated at most {peak:.3e} B ({:.2}x)",
        estimate / peak
    );
    assert!(
        estimate >= peak,
        "{set:?}: estimated {estimate:.3e} B, the engine allocated {peak:.3e} B"
    );
    assert!(
        estimate <= 4.0 * peak,
        "{set:?}: estimated {estimate:.3e} B, over 4x the {peak:.3e} B the engine allocated"
    );
}

#[test]
fn estimate_bounds_a_gas_of_many_grains() {
    check(
        &["particles.count=18000", "container.size=[0.3,0.3,0.3]"],
        200,
    );
}

#[test]
fn estimate_bounds_a_dense_box() {
    // random insertion's densest (36%): grains in contact from the start
    check(
        &["particles.count=1800", "container.size=[0.06,0.06,0.06]"],
        200,
    );
}

#[test]
fn estimate_bounds_small_grains_in_a_large_box() {
    // a grid of cells one cutoff wide would have 3e12 cells: the grid is bounded by the grains
    check(
        &[
            "particles.count=500",
            "particles.radius=2e-5",
            "container.size=[0.5,0.5,0.5]",
            "drive.amplitude=0.1",
        ],
        50,
    );
}
