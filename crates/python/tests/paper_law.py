"""The paper's law (eqs. 16-18) written in Python, for the tests and the benchmark.

u = A_s sum_j J_0j^T (x_d - x_0j) - C qd + K_o sum_j J_Oj^T sum_k (r_k x r_kd), with
A_s = f_d / sum_j r_j and x_d the fingertips' centroid: the built-in controller's law.
"""

import sys

import numpy as np

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib


class PaperLaw:
    def __init__(self, scenario_file, R_d):
        with open(scenario_file, "rb") as f:
            spec = tomllib.load(f)
        control = spec["control"]
        radii = [finger["radius"] for finger in spec["fingers"]]
        self.grasp_gain = control["desired_force"] / sum(radii)
        self.attitude_gain = control["attitude_gain"]
        self.damping = np.asarray(control["joint_damping"], dtype=float)
        self.R_d = np.asarray(R_d, dtype=float)
        self.calls = 0

    def torques(self, t, q, qd, fingertips, R_measured):
        self.calls += 1
        x = [f.p_W for f in fingertips]
        centroid = sum(x) / len(x)
        R, Rd = R_measured, self.R_d
        error = np.cross(R[:, 0], Rd[:, 0]) + np.cross(R[:, 1], Rd[:, 1]) + np.cross(R[:, 2], Rd[:, 2])
        grasp = np.zeros(len(q))
        attitude = np.zeros(len(q))
        for f, xi in zip(fingertips, x):
            grasp += self.grasp_gain * (f.jacobian_linear.T @ (centroid - xi))
            attitude += self.attitude_gain * (f.jacobian_angular.T @ error)
        return grasp - self.damping * qd + attitude

    def desired_attitude(self, t):
        return self.R_d


def desired_attitude_of(result):
    """R_d from a run's Rd_ columns (its first row)."""
    return np.array([[result.columns[f"Rd_{i}{j}"][0] for j in range(3)] for i in range(3)])
