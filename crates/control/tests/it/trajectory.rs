//! `R_d(t)` of a moving desired attitude: through its waypoints, continuous, with `ω_d` the
//! derivative of `R_d` (central differences), and refused when ill-defined.

use nalgebra::{Matrix3, Vector3};
use softgrasp_control::{AttitudeTrajectory, ControlError, MAX_WAYPOINT_TURN};
use softgrasp_spatial::so3;

fn waypoints() -> (Matrix3<f64>, AttitudeTrajectory) {
    let r0 = so3::exp(&Vector3::new(0.1, -0.2, 0.3));
    let r1 = so3::exp(&Vector3::new(0.0, 0.0, 0.8)) * r0;
    let r2 = so3::exp(&Vector3::new(-0.5, 0.4, 0.0)) * r1;
    (r0, AttitudeTrajectory::Waypoints(vec![(1.5, r1), (4.0, r2)]))
}

/// `log(R_d(t+h) R_d(t-h)ᵀ) / 2h`: the world angular velocity of `R_d` by central differences.
fn omega_fd(traj: &AttitudeTrajectory, r0: &Matrix3<f64>, t: f64) -> Vector3<f64> {
    let h = 1e-6;
    so3::log(&(traj.at(r0, t + h).0 * traj.at(r0, t - h).0.transpose())) / (2.0 * h)
}

#[test]
fn waypoints_are_reached_on_time_along_geodesics() {
    let (r0, traj) = waypoints();
    traj.validate(&r0).unwrap();
    let AttitudeTrajectory::Waypoints(points) = &traj else { unreachable!() };
    assert!((traj.at(&r0, 0.0).0 - r0).amax() < 1e-15);
    for (t, r) in points {
        // On time, and continuous: just before the waypoint the segment ending there gives it.
        assert!((traj.at(&r0, *t).0 - r).amax() < 1e-12, "at {t}");
        assert!((traj.at(&r0, t - 1e-9).0 - r).amax() < 1e-8, "before {t}");
    }
    // Held after the last one, at rest.
    let (r, w) = traj.at(&r0, 10.0);
    assert!((r - points[1].1).amax() < 1e-15 && w == Vector3::zeros());
    // Inside a segment ω_d is R_d's derivative, and constant.
    for t in [-0.3, 0.2, 1.0, 2.0, 3.9, 6.0] {
        let (_, w) = traj.at(&r0, t);
        let fd = omega_fd(&traj, &r0, t);
        assert!((w - fd).norm() < 1e-8 * (1.0 + w.norm()), "t = {t}: {w} vs {fd}");
    }
    assert!((traj.at(&r0, 0.2).1 - traj.at(&r0, 1.4).1).norm() < 1e-14);
}

#[test]
fn a_constant_rate_turns_about_a_world_axis() {
    let r0 = so3::exp(&Vector3::new(0.3, 0.0, -0.1));
    let w = Vector3::new(0.0, 0.2, 0.1);
    let traj = AttitudeTrajectory::Rate(w);
    traj.validate(&r0).unwrap();
    for t in [-1.0, 0.0, 0.7, 5.0] {
        let (r, omega) = traj.at(&r0, t);
        assert_eq!(omega, w);
        assert!((r - so3::exp(&(w * t)) * r0).amax() < 1e-15);
        assert!((omega_fd(&traj, &r0, t) - w).norm() < 1e-8);
    }
    assert_eq!(AttitudeTrajectory::Constant.at(&r0, 3.0), (r0, Vector3::zeros()));
}

#[test]
fn ill_defined_trajectories_are_refused() {
    let r0 = Matrix3::identity();
    let turn = |a: f64| so3::exp(&Vector3::new(0.0, 0.0, a));
    let invalid = |traj: AttitudeTrajectory| traj.validate(&r0).unwrap_err();
    let index = |e: ControlError| match e {
        ControlError::InvalidGain { name, index, .. } => (name, index),
        e => panic!("{e}"),
    };
    // Times not after the previous one (0 first).
    assert_eq!(
        index(invalid(AttitudeTrajectory::Waypoints(vec![(0.0, turn(0.1))]))),
        ("waypoint_time", Some(0))
    );
    let back = AttitudeTrajectory::Waypoints(vec![(1.0, turn(0.1)), (0.5, turn(0.2))]);
    assert_eq!(index(invalid(back)), ("waypoint_time", Some(1)));
    // So close after the previous one that the turn rate is beyond any use (or infinite).
    let sudden = AttitudeTrajectory::Waypoints(vec![(1e-320, turn(0.1))]);
    assert_eq!(index(invalid(sudden)), ("waypoint_time", Some(0)));
    let nan = AttitudeTrajectory::Waypoints(vec![(f64::NAN, turn(0.1))]);
    assert_eq!(index(invalid(nan)), ("waypoint_time", Some(0)));
    // A half turn between waypoints has no unique geodesic; just below it is fine.
    let half = AttitudeTrajectory::Waypoints(vec![
        (1.0, turn(0.5)),
        (2.0, turn(0.5 + std::f64::consts::PI)),
    ]);
    assert_eq!(index(invalid(half)), ("waypoint_turn", Some(1)));
    AttitudeTrajectory::Waypoints(vec![(1.0, turn(MAX_WAYPOINT_TURN - 1e-6))])
        .validate(&r0)
        .unwrap();
    // Not a rotation; a non-finite rate.
    let scaled = AttitudeTrajectory::Waypoints(vec![(1.0, turn(0.1) * 1.1)]);
    assert_eq!(invalid(scaled), ControlError::NotARotation);
    assert_eq!(
        index(invalid(AttitudeTrajectory::Rate(Vector3::new(0.0, f64::INFINITY, 0.0)))),
        ("angular_velocity", None)
    );
}
