//! `PaperController::torques` allocates nothing: counted by a global allocator.

use nalgebra::{Matrix3, Vector3};
use softgrasp_contact::FingertipKinematics;
use softgrasp_control::{ControlInput, Controller, PaperController, PaperGains, Terms};
use softgrasp_testkit::allocations;

#[test]
fn torques_do_not_allocate() {
    let mut controller =
        PaperController::new(PaperGains::table_ii(Matrix3::identity()), Terms::ALL).expect("gains");
    let mut tips = vec![FingertipKinematics::zeros(18); 3];
    for (i, t) in tips.iter_mut().enumerate() {
        t.p_W = Vector3::new(i as f64, 0.5, -0.2);
        t.jacobian_linear.fill(0.3);
        t.jacobian_angular.fill(-0.1);
    }
    let (q, q_dot, mut u) = (vec![0.1; 18], vec![0.2; 18], vec![0.0; 18]);
    let attitude = softgrasp_spatial::so3::exp(&Vector3::new(0.3, -0.2, 0.1));
    let input = ControlInput { t: 0.0, q: &q, q_dot: &q_dot, fingertips: &tips, R_WO: attitude };
    let before = allocations();
    for _ in 0..10 {
        controller.torques(&input, &mut u).expect("torques");
    }
    assert_eq!(allocations() - before, 0);
    assert!(u.iter().any(|x| *x != 0.0));
}
