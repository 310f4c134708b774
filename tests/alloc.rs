//! The step loop performs no heap allocation after set-up: a counting global allocator (this
//! test binary only) sees zero allocations while the simulation steps with history recording
//! into its pre-sized buffers, and while a case diverges and stops.

use cloe_drone::{Scenario, Simulation};
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::sync::atomic::{AtomicUsize, Ordering};

struct Counting;

// Only allocations of the measuring thread count (the test harness allocates on its own).
thread_local! {
    static COUNTING: Cell<bool> = const { Cell::new(false) };
}
static ALLOCS: AtomicUsize = AtomicUsize::new(0);

fn counting() -> bool {
    COUNTING.with(|c| c.get())
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        if counting() {
            ALLOCS.fetch_add(1, Ordering::Relaxed);
        }
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        if counting() {
            ALLOCS.fetch_add(1, Ordering::Relaxed);
        }
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

/// Allocations made by `f`.
fn allocations(f: impl FnOnce()) -> usize {
    ALLOCS.store(0, Ordering::SeqCst);
    COUNTING.with(|c| c.set(true));
    f();
    COUNTING.with(|c| c.set(false));
    ALLOCS.load(Ordering::SeqCst)
}

#[test]
fn stepping_is_allocation_free() {
    // The paper's three cases, history every 20 steps (the default) over 20 s.
    let mut s = Scenario::paper();
    s.horizon = 20.0;
    let mut sim = Simulation::new(s).unwrap();
    let n = allocations(|| sim.run_to_end());
    assert_eq!(n, 0, "{n} allocations while stepping");
    assert_eq!(sim.history().t.len(), 1001);

    // Recording the drone for re-runs (the page's Playground): the tape is pre-sized too.
    let mut s = Scenario::paper();
    s.horizon = 5.0;
    let mut sim = Simulation::recording(s).unwrap();
    assert!(sim.is_recording());
    assert_eq!(allocations(|| sim.run_to_end()), 0);

    // The Kalman comparators beside the three cases (`compare`).
    let mut s = Scenario::preset("compare").unwrap();
    s.horizon = 2.0;
    let mut sim = Simulation::new(s).unwrap();
    assert_eq!(sim.cases().len(), 5);
    assert_eq!(allocations(|| sim.run_to_end()), 0);

    // The Gauss–Newton law in the three CLOE cases (`robust`), with stabilized forgetting
    // (its information matrix and Cholesky inverse are on the stack).
    let mut s = Scenario::preset("robust").unwrap();
    s.horizon = 2.0;
    for law in s.cases.cloe_laws_mut() {
        law.gauss_newton.as_mut().unwrap().stabilized_forgetting = 0.3;
    }
    let mut sim = Simulation::new(s).unwrap();
    assert_eq!(sim.cases().len(), 3);
    assert_eq!(allocations(|| sim.run_to_end()), 0);

    // Forecasts of every case: their roll-outs and pending forecasts are pre-sized.
    let mut s = Scenario::preset("compare").unwrap();
    s.horizon = 3.0;
    s.forecast = cloe_drone::sim::forecast::ForecastConfig {
        enabled: true,
        every: 0.1,
        horizons: vec![0.1, 0.5, 1.0],
        start: 0.5,
    };
    let mut sim = Simulation::new(s).unwrap();
    assert_eq!(allocations(|| sim.run_to_end()), 0);
    let f = cloe_drone::Report::of(&sim).cases[4]
        .forecast
        .clone()
        .unwrap();
    assert!(f.iter().all(|h| h.forecasts > 0));
    // … and so are the recorded paths of the page's ghost curves (25 issued at 0.5 … 2.9 s).
    for run in sim.cases() {
        let p = run.forecaster.as_ref().unwrap().paths();
        assert_eq!(p.times.len(), 25);
        assert_eq!(p.values.len(), 25 * p.points * 3);
    }

    // History at every step: still pre-sized.
    let mut s = Scenario::preset("case3").unwrap();
    s.horizon = 2.0;
    s.record_every = 1;
    let mut sim = Simulation::new(s).unwrap();
    assert_eq!(allocations(|| sim.run_to_end()), 0);

    // A divergence allocates its message once; the steps before and after do not.
    let mut s = Scenario::paper();
    s.horizon = 3.0;
    s.cases.physics.gamma = [1e7; 9];
    let mut sim = Simulation::new(s).unwrap();
    let n = allocations(|| sim.run_to_end());
    assert!(cloe_drone::Report::of(&sim).cases[0].diverged);
    assert_eq!(
        n, 1,
        "{n} allocations (expected only the divergence message)"
    );
}
