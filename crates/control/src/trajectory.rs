//! A desired attitude that moves: `R_d(t)` and its angular velocity `ω_d(t)` (world frame), for
//! tracking instead of the paper's constant `R_d`.

use nalgebra::{Matrix3, Vector3};
use softgrasp_spatial::so3::{self, is_rotation};

use crate::ControlError;

/// The largest turn between consecutive waypoints, rad: the geodesic between attitudes a half
/// turn apart is not unique.
pub const MAX_WAYPOINT_TURN: f64 = std::f64::consts::PI - 1e-6;

/// The fastest turn between waypoints, rad/s.
pub const MAX_WAYPOINT_RATE: f64 = 1e4;

/// How `R_d` moves from its value at `t = 0` (the gains' `R_d`).
#[derive(Debug, Clone, PartialEq, Default)]
pub enum AttitudeTrajectory {
    /// `R_d(t) = R_d`: the paper's regulation.
    #[default]
    Constant,
    /// Through waypoints `(t_k, R_k)`, `0 < t_1 < t_2 < …`, along geodesics at constant rate:
    /// on `[t_{k-1}, t_k]`, `R_d(t) = exp((t - t_{k-1}) ω_k) R_{k-1}` with
    /// `ω_k = log(R_k R_{k-1}ᵀ) / (t_k - t_{k-1})` (`t_0 = 0`, `R_0 = R_d`); held after the last.
    Waypoints(Vec<(f64, Matrix3<f64>)>),
    /// A constant angular velocity `ω_d` (world frame, rad/s): `R_d(t) = exp(t ω_d) R_d`.
    Rate(Vector3<f64>),
}

impl AttitudeTrajectory {
    /// Checks the waypoints (times finite, positive and increasing, rotations, each turn below
    /// [`MAX_WAYPOINT_TURN`] from the one before, starting at `R_d`) or the rate (finite).
    /// An error is named `angular_velocity`, or `waypoint_time` or `waypoint_turn` with the
    /// waypoint's index (from 0).
    pub fn validate(&self, R_d: &Matrix3<f64>) -> Result<(), ControlError> {
        let bad = |name, index, value, expected| {
            Err(ControlError::InvalidGain { name, index, value, expected })
        };
        match self {
            Self::Constant => Ok(()),
            Self::Rate(w) => match w.iter().find(|x| !x.is_finite()) {
                Some(&x) => bad("angular_velocity", None, x, "finite"),
                None => Ok(()),
            },
            Self::Waypoints(points) => {
                let (mut t_prev, mut r_prev) = (0.0, *R_d);
                for (k, (t, r)) in points.iter().enumerate() {
                    if !(t.is_finite() && *t > t_prev) {
                        let expected = "a finite time after the previous waypoint's (0 first)";
                        return bad("waypoint_time", Some(k), *t, expected);
                    }
                    if !is_rotation(r, 1e-9) {
                        return Err(ControlError::NotARotation);
                    }
                    let turn = so3::log(&(r * r_prev.transpose())).norm();
                    let rate = turn / (t - t_prev);
                    if !rate.is_finite() || rate > MAX_WAYPOINT_RATE {
                        let expected =
                            "late enough after the previous waypoint for a turn rate <= 1e4 rad/s";
                        return bad("waypoint_time", Some(k), *t, expected);
                    }
                    if turn > MAX_WAYPOINT_TURN {
                        let expected = "a turn from the previous waypoint below pi";
                        return bad("waypoint_turn", Some(k), turn, expected);
                    }
                    (t_prev, r_prev) = (*t, *r);
                }
                Ok(())
            }
        }
    }

    /// `(R_d(t), ω_d(t))` from `R_d = R_d(0)`. At a waypoint's time the segment that starts
    /// there applies; before `t = 0` the first segment (or the rate) extends backwards, so that
    /// `R_d` is smooth across `t = 0`.
    pub fn at(&self, R_d: &Matrix3<f64>, t: f64) -> (Matrix3<f64>, Vector3<f64>) {
        match self {
            Self::Constant => (*R_d, Vector3::zeros()),
            Self::Rate(w) => (so3::exp(&(w * t)) * R_d, *w),
            Self::Waypoints(points) => {
                let (mut t_prev, mut r_prev) = (0.0, *R_d);
                for (t_k, r_k) in points {
                    if t < *t_k {
                        let omega = so3::log(&(r_k * r_prev.transpose())) / (t_k - t_prev);
                        return (so3::exp(&(omega * (t - t_prev))) * r_prev, omega);
                    }
                    (t_prev, r_prev) = (*t_k, *r_k);
                }
                (r_prev, Vector3::zeros())
            }
        }
    }
}
