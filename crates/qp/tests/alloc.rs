//! Allocation counts per path, with a counting global allocator in its own test binary. The
//! count is per thread, so the test harness's own threads do not disturb it.

mod common;

use common::*;
use saffron_qp::{Allocator, QpSettings, QpStatus};
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

struct Counting;

thread_local! {
    static ALLOCATIONS: Cell<usize> = const { Cell::new(0) };
}

fn bump() {
    // `try_with`: no count during thread teardown.
    let _ = ALLOCATIONS.try_with(|c| c.set(c.get() + 1));
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        bump();
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        bump();
        unsafe { System.alloc_zeroed(layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        bump();
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

fn count<R>(f: impl FnOnce() -> R) -> (R, usize) {
    let before = ALLOCATIONS.with(Cell::get);
    let r = f();
    (r, ALLOCATIONS.with(Cell::get) - before)
}

#[test]
fn allocations_per_path() {
    let mut rng = rng(21);
    for limits in [Limits::Box, Limits::Rows] {
        let (shape, _) = humanoid(&mut rng, limits, 0.1);
        let easy: Vec<_> = (0..50)
            .map(|_| humanoid(&mut rng, limits, 0.05).1)
            .collect();
        let hard: Vec<_> = (0..50).map(|_| humanoid(&mut rng, limits, 3.0).1).collect();
        let mut qp = Allocator::new(shape.clone(), QpSettings::default());

        // Closed-form path: nothing allocated, from the very first solve.
        let (statuses, allocs) = count(|| {
            easy.iter()
                .map(|d| qp.solve(d).1)
                .fold(0, |acc, s| acc + usize::from(s == QpStatus::Unconstrained))
        });
        assert_eq!(
            statuses,
            easy.len(),
            "all easy problems must take the closed form"
        );
        assert_eq!(
            allocs, 0,
            "closed-form path allocated {allocs} times in 50 solves"
        );

        // Invalid data: nothing allocated either.
        let mut bad = easy[0].clone();
        bad.b[0] = f64::NAN;
        let (status, allocs) = count(|| qp.solve(&bad).1);
        assert!(!status.is_optimal());
        assert_eq!(allocs, 0);

        // First constrained cycle: clarabel's setup plus one solve.
        let (status, setup) = count(|| qp.solve(&hard[0]).1);
        assert!(matches!(status, QpStatus::Solved { .. }), "{status:?}");

        // Update path: per solve after construction.
        let mut per_solve = Vec::new();
        let mut iterations = 0;
        for d in &hard[1..] {
            let (status, allocs) = count(|| qp.solve(d).1);
            let QpStatus::Solved { iterations: it, .. } = status else {
                panic!("{status:?}");
            };
            iterations += it;
            per_solve.push(allocs);
        }
        per_solve.sort_unstable();
        let (min, max) = (per_solve[0], per_solve[per_solve.len() - 1]);
        let mean = per_solve.iter().sum::<usize>() as f64 / per_solve.len() as f64;
        let mean_iterations = f64::from(iterations) / per_solve.len() as f64;
        println!(
            "{limits:?} limits ({} constraint rows): closed form 0 allocations; first constrained \
             solve (clarabel setup + solve) {setup}; clarabel update + solve {min}..{max} \
             allocations, mean {mean:.1} ({mean_iterations:.1} iterations)",
            shape.constraint_rows()
        );
        // Clarabel's iterations allocate a little (timers, per-iteration temporaries); a
        // bound, so that a regression to re-building the solver every cycle shows up.
        assert!(
            max < setup,
            "update path ({max}) should allocate less than setup ({setup})"
        );

        // Setup alone (clarabel's DefaultSolver::new plus this crate's ~11 pattern/value Vecs).
        let mut other = Allocator::new(shape.clone(), QpSettings::default());
        let (built, prepare) = count(|| other.prepare_solver(&hard[0]));
        assert!(built.is_ok());
        println!("{limits:?} limits: prepare_solver {prepare} allocations");

        // The closed form stays allocation-free after the solver exists.
        let (_, allocs) = count(|| qp.solve(&easy[1]).1);
        assert_eq!(allocs, 0);
    }
}
