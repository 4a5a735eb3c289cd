//! The inverse-dynamics cycle allocates nothing after construction on its closed-form path,
//! in double support and in flight (on one foot of the nominal crouch the CoM is not over the
//! sole: the CoP rows bind and clarabel answers, whose solve allocates). A counting global allocator sees every
//! allocation of this test binary; the one test in it runs alone.

mod common;

use common::{biped, controller};
use nalgebra::DVector;
use saffron_multibody::Data;
use saffron_qp::QpStatus;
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
fn closed_form_cycles_allocate_nothing_in_double_support_and_in_flight() {
    let robot = biped();
    let model = &robot.model;
    let mut data = Data::new(model);
    let mut c = controller(&robot, &mut data);
    let v = DVector::from_fn(model.nv(), |i, _| if i < 6 { 0.0 } else { 0.01 });
    for active in [[true, true], [false, false]] {
        c.set_active_contacts(&active).unwrap();
        let before = ALLOCATIONS.load(Ordering::Relaxed);
        for _ in 0..10 {
            c.compute(model, &mut data, robot.q.as_slice(), v.as_slice())
                .unwrap();
        }
        let allocations = ALLOCATIONS.load(Ordering::Relaxed) - before;
        assert_eq!(*c.status(), QpStatus::Unconstrained, "{active:?}");
        assert_eq!(allocations, 0, "{active:?}: {allocations} allocations");
    }
}
