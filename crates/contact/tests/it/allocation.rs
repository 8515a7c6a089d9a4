//! `compute_contacts` and `check_contacts` allocate nothing: counted by a global allocator.

use crate::common::Scenario;
use softgrasp_contact::{ContactData, check_contacts, compute_contacts};
use softgrasp_testkit::allocations;

#[test]
fn the_hot_path_does_not_allocate() {
    let s = Scenario::random(7);
    let tips = s.kinematics(&s.q, &s.qd);
    let mut data = ContactData::new(&s.model, s.n());
    let before = allocations();
    for _ in 0..10 {
        compute_contacts(&s.model, &mut data, &s.object, &tips).expect("compute");
        check_contacts(&s.model, &data, 0.0).expect("admissible");
    }
    assert_eq!(allocations() - before, 0);
    // The counter works: a Vec allocates.
    let v: Vec<f64> = Vec::with_capacity(4);
    assert!(allocations() > before && v.capacity() >= 4);
}
