//! `ExactSaffSim::step` allocates nothing, on any of its paths (stance, ground break, flight,
//! landing, lift-off). A counting global allocator sees every allocation of this test binary,
//! which holds this one test only.

use saffron_sim::{ExactSaffSim, Ground, SaffParams, SaffState};
use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};

struct Counting;

static ALLOCATIONS: AtomicUsize = AtomicUsize::new(0);

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

#[test]
fn stepping_allocates_nothing() {
    let p = SaffParams::default();
    let (m1, m2, g) = (p.m_trunk, p.m_foot, p.gravity);
    // Hold, then the ground breaks and the foot drops to the lower ground, then a pull lifts it,
    // then a push lands it again.
    let mut policy = |t: f64, _: &SaffState| match t {
        t if t < 0.3 => -m1 * g,
        t if t < 0.35 => 2.0 * m2 * g,
        _ => -m1 * g,
    };
    let ground = Ground::breaking(0.123_456_7, 0.05);
    let mut sim = ExactSaffSim::new(p, ground, 1e-3, SaffState::standing(0.8)).unwrap();
    let (mut landings, mut lift_offs) = (0, 0);
    let before = ALLOCATIONS.load(Ordering::Relaxed);
    for _ in 0..600 {
        let r = sim.step(&mut policy).unwrap();
        landings += usize::from(r.landed);
        lift_offs += usize::from(r.lifted_off);
    }
    let allocations = ALLOCATIONS.load(Ordering::Relaxed) - before;
    assert_eq!((landings, lift_offs), (2, 2), "every event path was taken");
    assert_eq!(allocations, 0);
}
