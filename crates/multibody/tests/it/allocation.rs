//! No algorithm allocates after `Data::new`, with and without mimic joints (the mimic ABA
//! factorizes `H` in `Data`'s own storage).

use crate::common::{Rng, models, state};
use nalgebra::{Matrix3xX, Vector3};
use softgrasp_multibody::{self as mb, Data, FrameId};
use softgrasp_testkit::allocations;

#[test]
fn algorithms_allocate_nothing() {
    let g = Vector3::new(0.0, 0.0, -9.81);
    let models = models();
    assert!(
        models.iter().any(|(_, m)| m.has_mimics()) && models.iter().any(|(_, m)| !m.has_mimics())
    );
    for (name, model) in models {
        let nv = model.nv();
        let mut data = Data::new(&model);
        let (q, v, a) = state(&mut Rng::new(5), nv);
        let (mut jl, mut ja) = (Matrix3xX::zeros(nv), Matrix3xX::zeros(nv));
        let f = FrameId(model.frames.len() - 1);
        let p = Vector3::new(0.1, 0.0, 0.0);
        let before = allocations();
        mb::forward_kinematics(&model, &mut data, &q).unwrap();
        mb::forward_kinematics_velocity(&model, &mut data, &q, &v).unwrap();
        mb::point_jacobian(&model, &data, f, &p, &mut jl, &mut ja).unwrap();
        mb::point_velocity(&model, &data, f, &p);
        mb::point_bias_acceleration(&model, &data, f, &p);
        mb::joint_jacobians(&model, &mut data, &q).unwrap();
        mb::crba(&model, &mut data, &q).unwrap();
        mb::rnea(&model, &mut data, &q, &v, &a, &g).unwrap();
        mb::nonlinear_effects(&model, &mut data, &q, &v, &g).unwrap();
        mb::aba(&model, &mut data, &q, &v, &a, &g).unwrap();
        mb::kinematics_and_dynamics(&model, &mut data, &q, &v, &g).unwrap();
        mb::kinetic_energy(&model, &mut data, &q, &v).unwrap();
        mb::potential_energy(&model, &mut data, &q, &g).unwrap();
        mb::gravity_potential(&model, &data, &g).unwrap();
        // A refused size allocates nothing either.
        assert!(mb::crba(&model, &mut data, &q[1..]).is_err());
        assert_eq!(allocations() - before, 0, "{name}");
    }
}

/// Sizes are checked in release builds: a wrong length is an error naming the argument.
#[test]
fn wrong_sizes_are_errors_not_panics() {
    let (_, model) = models().into_iter().find(|(_, m)| m.has_mimics()).unwrap();
    let nv = model.nv();
    let mut data = Data::new(&model);
    let (q, v) = (vec![0.0; nv], vec![0.0; nv]);
    let short = vec![0.0; nv - 1];
    let g = Vector3::zeros();
    let e = mb::rnea(&model, &mut data, &q, &v, &short, &g).unwrap_err();
    assert_eq!((e.argument, e.expected, e.found), ("a", nv, nv - 1));
    assert_eq!(e.to_string(), format!("a: length {}, the model needs {nv}", nv - 1));
    let e = mb::aba(&model, &mut data, &q, &short, &q, &g).unwrap_err();
    assert!(matches!(e, mb::ForwardError::Size(mb::SizeError { argument: "v", .. })), "{e}");
    assert_eq!(mb::forward_kinematics(&model, &mut data, &short).unwrap_err().argument, "q");
    let (mut jl, mut ja) = (Matrix3xX::zeros(nv), Matrix3xX::zeros(nv + 1));
    let e = mb::point_jacobian(&model, &data, FrameId(0), &Vector3::zeros(), &mut jl, &mut ja);
    assert_eq!(e.unwrap_err().argument, "jac_angular");
    // A Data of another model.
    let (_, other) = models().into_iter().find(|(_, m)| m.nbodies() != model.nbodies()).unwrap();
    let mut wrong = Data::new(&other);
    assert_eq!(mb::crba(&model, &mut wrong, &q).unwrap_err().argument, "data");
}
