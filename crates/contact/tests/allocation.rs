//! `compute_contacts` and `check_contacts` allocate nothing: counted by a global allocator.

mod common;

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};

use common::Scenario;
use softgrasp_contact::{ContactData, check_contacts, compute_contacts};

struct Counting;

static ALLOCATIONS: AtomicUsize = AtomicUsize::new(0);

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::SeqCst);
        // SAFETY: forwarded unchanged to the system allocator.
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: `ptr` came from `System.alloc` with this layout.
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

#[test]
fn the_hot_path_does_not_allocate() {
    let s = Scenario::random(7);
    let tips = s.kinematics(&s.q, &s.qd);
    let mut data = ContactData::new(&s.model, s.n());
    let before = ALLOCATIONS.load(Ordering::SeqCst);
    for _ in 0..10 {
        compute_contacts(&s.model, &mut data, &s.object, &tips).expect("compute");
        check_contacts(&s.model, &data, 0.0).expect("admissible");
    }
    assert_eq!(ALLOCATIONS.load(Ordering::SeqCst) - before, 0);
    // The counter works: a Vec allocates.
    let v: Vec<f64> = Vec::with_capacity(4);
    assert!(ALLOCATIONS.load(Ordering::SeqCst) > before && v.capacity() >= 4);
}
