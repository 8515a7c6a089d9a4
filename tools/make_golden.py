#!/usr/bin/env python3
"""Pinocchio's outputs on the vendored robots, as golden files for a Rust test (dev-only).

    .venv/bin/python tools/make_golden.py        # rewrites tests/golden/*.json

For each robot of tests/robots/ (fixed base, `mimic=True`): 4 seeded states (`numpy` default_rng,
seed 7; state 0 is q = v = a = 0), each with q within the limits, v in [-2, 2], a in [-5, 5] and
a random gravity of up to 15 m/s², sampled as `tools/pin_crosscheck.py` samples. Stored per
state: the inputs, the mass matrix (`crba`), the bias `nonLinearEffects` and `rnea` with that
gravity, and for a few links the placement (`oMf`), the LOCAL_WORLD_ALIGNED Jacobian and the
classical bias acceleration at q̈ = 0 (the same calls as pin_crosscheck's PinRef.compute). Vectors
and matrices are in Pinocchio's joint order, named by `joint_names` (continuous joints as angles);
`crates/multibody/tests/it/golden.rs` maps them by name. Floats are written with repr (exact).
"""

import json
import os
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
import pin_crosscheck as pc  # noqa: E402

ROOT = os.path.normpath(os.path.join(HERE, ".."))
ROBOTS = {
    "allegro_right_hand": ("allegro_right_hand.urdf",
                           ["link_3.0_tip", "link_7.0_tip", "link_11.0", "link_15.0_tip"]),
    "panda": ("panda.urdf", ["panda_link4", "panda_hand_tcp", "panda_leftfinger",
                             "panda_rightfinger"]),
    "ur5": ("ur5_robot.urdf", ["forearm_link", "wrist_3_link", "ee_link"]),
    "talos_left_arm": ("talos_left_arm.urdf", ["arm_left_4_link", "wrist_left_ft_tool_link",
                                               "gripper_left_fingertip_1_link",
                                               "gripper_left_fingertip_3_link"]),
}
STATES = 4
SEED = 7


def tolist(x):
    return pc.np.asarray(x, dtype=float).tolist()


def main():
    pin = pc.import_pinocchio()
    out_dir = os.path.join(ROOT, "tests", "golden")
    os.makedirs(out_dir, exist_ok=True)
    for name, (urdf, links) in ROBOTS.items():
        rel = os.path.join("tests", "robots", name, urdf)
        ref = pc.PinRef(pin, os.path.join(ROOT, rel))
        assert not ref.unsupported, ref.unsupported
        names = ref.names_pin_order
        states = []
        for q, v, a, g in pc.make_samples(ref, STATES, SEED):
            qv = [q[n] for n in names]
            vv = [v[n] for n in names]
            av = [a[n] for n in names]
            r = ref.compute(names, qv, vv, av, g, links)
            states.append({
                "q": qv, "v": vv, "a": av, "gravity": tolist(g),
                "mass_matrix": tolist(r["mass_matrix"]),
                "bias": tolist(r["bias"]),
                "inverse_dynamics": tolist(r["inverse_dynamics"]),
                "frames": {f: {k: tolist(val) for k, val in fr.items()}
                           for f, fr in r["frames"].items()},
            })
        doc = {
            "source": "Pinocchio %s, buildModelFromUrdf(mimic=True), fixed base; "
                      "tools/make_golden.py" % pin.__version__,
            "urdf": rel,
            "joint_names": names,
            "mimic_joints": [{"name": k, "master": m, "multiplier": s, "offset": o}
                             for k, (m, s, o) in sorted(ref.mimics.items())],
            "states": states,
        }
        path = os.path.join(out_dir, name + ".json")
        with open(path, "w") as fh:
            json.dump(doc, fh, indent=1)
            fh.write("\n")
        print("wrote %s (%d states, nv %d, %d frames)" % (os.path.relpath(path, ROOT),
                                                          len(states), len(names), len(links)))


if __name__ == "__main__":
    main()
