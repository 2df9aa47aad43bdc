//! The hot paths allocate nothing per step and, for a fit to half-sine
//! trials, nothing per objective evaluation: heap allocations counted by
//! a counting allocator, per thread (the test harness runs tests side by
//! side).

use std::{
    alloc::{GlobalAlloc, Layout, System},
    cell::Cell,
};

use headneck::{
    model::Subject,
    sim::simulate,
    testkit::{lab_fit_problem, lab_impact},
};

struct Counting;

thread_local! {
    static ALLOCATIONS: Cell<usize> = const { Cell::new(0) };
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.with(|n| n.set(n.get() + 1));
        unsafe { System.alloc(layout) }
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }

    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        ALLOCATIONS.with(|n| n.set(n.get() + 1));
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static ALLOCATOR: Counting = Counting;

/// Allocations (and reallocations) this thread makes in `f`.
fn allocations<T>(f: impl FnOnce() -> T) -> (usize, T) {
    let before = ALLOCATIONS.with(Cell::get);
    let out = f();
    (ALLOCATIONS.with(Cell::get) - before, out)
}

#[test]
fn a_fit_objective_evaluation_allocates_nothing() {
    let p = lab_fit_problem(&Subject::get(2).unwrap().tensed);
    let q = [20.0, 30.0, 2.8, 3.0];
    let (n, cost) = allocations(|| p.cost(&q));
    assert!(cost.is_finite() && cost > 0.0);
    assert_eq!(n, 0, "allocations in one evaluation of three trials");
}

#[test]
fn a_simulation_allocates_the_same_whatever_its_steps() {
    // The laboratory impact, relaxed, over 0.3 s and 3 s at 10 kHz.
    let spec = |duration: f64| {
        let mut s = lab_impact(10_000.0);
        s.setup.joints = Subject::get(2).unwrap().relaxed;
        s.duration = duration;
        s
    };
    let (short, a) = allocations(|| simulate(&spec(0.3), &|| false).unwrap());
    let (long, b) = allocations(|| simulate(&spec(3.0), &|| false).unwrap());
    assert!(
        b.stats.steps > 3 * a.stats.steps,
        "{:?} {:?}",
        a.stats,
        b.stats
    );
    // The sample times and the trace's columns, each sized once.
    assert_eq!(short, long, "{:?} {:?}", a.stats, b.stats);
    assert!(short <= 10, "{short} allocations");
}
