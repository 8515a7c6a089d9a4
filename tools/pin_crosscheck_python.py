#!/usr/bin/env python3
"""Cross-check the Python package `softgrasp` against Pinocchio (dev-only): batched calls, and
frame Jacobians and `J̇ v` in all three reference frames.

Usage (the .venv of tools/README.md, with the package installed into it):

    sh tools/setup_venv.sh && .venv/bin/pip install ./crates/python
    .venv/bin/python tools/pin_crosscheck_python.py [URDF | DIR ...] [--samples 20] [--tol 1e-9]

Default: every URDF under robots/ and tests/robots/. For each, `--samples` seeded random
states (pin_crosscheck's sampling and joint mapping: Pinocchio built with `mimic=True`,
columns matched by joint name) go to softgrasp as one batch of K states per call, and to
Pinocchio one at a time:

- mass_matrix, rnea, nonlinear_effects, aba (batched) against pin.crba, pin.rnea,
  pin.nonLinearEffects and Pinocchio's H⁻¹(τ − h), with a random gravity;
- per link (by its int id), frame_placement against data.oMf, and for each of LOCAL, WORLD and
  LOCAL_WORLD_ALIGNED (passed as softgrasp.ReferenceFrame and as its name), frame_jacobian
  against pin.getFrameJacobian, and frame_bias_acceleration against
  pin.getFrameJacobianTimeVariation(...) @ v (where that agrees with the finite difference of
  Pinocchio's own Jacobian along v: not so in Pinocchio 4.1.0 for LOCAL on panda's mimic
  finger) and against pin.getFrameAcceleration (LOCAL, WORLD) or
  pin.getFrameClassicalAcceleration (LOCAL_WORLD_ALIGNED) at a = 0.

Error measure as pin_crosscheck's: max|softgrasp - pinocchio| / max(1, max|pinocchio|), the
worst over the samples and links. Exit status: 0 all within --tol, 1 otherwise, 2 a missing
prerequisite.
"""

import argparse
import os
import sys

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
sys.path.insert(0, HERE)
import pin_crosscheck as pc  # noqa: E402  (its PinRef, sampling and URDF reading)

try:
    import softgrasp
except ImportError as e:
    pc.die("pin_crosscheck_python: cannot import softgrasp (%s); .venv/bin/pip install ./crates/python" % e, 2)


def reference_frames(pin):
    """(softgrasp's, Pinocchio's) for each frame; their integer values agree."""
    pairs = [(getattr(softgrasp.ReferenceFrame, n), getattr(pin.ReferenceFrame, n))
             for n in ("LOCAL", "WORLD", "LOCAL_WORLD_ALIGNED")]
    for ours, theirs in pairs:
        assert int(ours) == int(theirs), (ours, theirs)
    return pairs


FD = 1e-6


def jacobians(pin, m, d, qp, frames, ref, rfs):
    """Pinocchio's Jacobian of each frame in each reference frame at qp (its column order)."""
    pin.computeJointJacobians(m, d, qp)
    pin.updateFramePlacements(m, d)
    return {(f, i): np.reshape(pin.getFrameJacobian(m, d, ref.frame_id[f], prf), (6, m.nv)).copy()
            for f in frames for i, (_, prf) in enumerate(rfs)}


def check_urdf(pin, urdf, nsamples, seed, worst):
    ref = pc.PinRef(pin, urdf)
    if ref.unsupported or ref.n == 0:
        print("== %s: skipped (%s)" % (urdf, ", ".join(ref.unsupported) or "no joints"))
        return
    model = softgrasp.Model.from_urdf(urdf)
    names = model.joint_names
    P = ref.perm(names)
    rng = np.random.default_rng(seed)
    k = nsamples
    q = np.array([pc.sample_q(ref, names, rng) for _ in range(k)])
    v, a = rng.uniform(-2, 2, (k, ref.n)), rng.uniform(-5, 5, (k, ref.n))
    g = pc.sample_gravity(rng)
    frames = [f for f in ref.links if f in ref.frame_id]
    rfs = reference_frames(pin)
    stats, inconsistent = {}, set()

    def add(key, ours, theirs):
        e = float(np.max(np.abs(ours - theirs), initial=0.0)) / max(1.0, float(np.max(np.abs(theirs), initial=0.0)))
        stats[key] = max(stats.get(key, 0.0), e)

    # softgrasp: one batch per call.
    mass, nle = model.mass_matrix(q), model.nonlinear_effects(q, v, g)
    tau = model.rnea(q, v, a, gravity=g)
    ddq = model.aba(q, v, a, g)
    ids = {f: model.frame_id(f) for f in frames}
    place = {f: model.frame_placement(ids[f], q) for f in frames}
    jac = {(f, i): model.frame_jacobian(ids[f], q, rf if i % 2 else repr(rf).split(".")[-1])
           for f in frames for i, (rf, _) in enumerate(rfs)}
    bias = {(f, i): model.frame_bias_acceleration(ids[f], q, v, rf) for f in frames for i, (rf, _) in enumerate(rfs)}
    m, d = ref.model, ref.data
    ref.set_gravity(g)
    for s in range(k):
        qp, vp, ap = ref.to_pin_q(names, q[s]), ref.to_pin_v(names, v[s]), ref.to_pin_v(names, a[s])
        M = np.reshape(pin.crba(m, d, qp), (m.nv, m.nv)).copy()
        M = np.triu(M) + np.triu(M, 1).T
        h = pin.nonLinearEffects(m, d, qp, vp).copy()
        add("mass_matrix", mass[s], M[np.ix_(P, P)])
        add("nonlinear_effects", nle[s], h[P])
        add("rnea", tau[s], pin.rnea(m, d, qp, vp, ap)[P])
        add("aba (H⁻¹(τ − h))", ddq[s], np.linalg.solve(M, ref.to_pin_v(names, a[s]) - h)[P])
        moved = [jacobians(pin, m, d, pin.integrate(m, qp, h * vp), frames, ref, rfs) for h in (FD, -FD)]
        pin.computeJointJacobians(m, d, qp)
        pin.computeJointJacobiansTimeVariation(m, d, qp, vp)
        pin.forwardKinematics(m, d, qp, vp, np.zeros(m.nv))
        pin.updateFramePlacements(m, d)
        for f in frames:
            fid = ref.frame_id[f]
            add("frame_placement", place[f][s], d.oMf[fid].homogeneous)
            for i, (_, prf) in enumerate(rfs):
                name = str(prf).split(".")[-1]
                J = np.reshape(pin.getFrameJacobian(m, d, fid, prf), (6, m.nv))
                add("frame_jacobian %s" % name, jac[f, i][s], J[:, P])
                dJv = np.reshape(pin.getFrameJacobianTimeVariation(m, d, fid, prf), (6, m.nv)) @ vp
                # Pinocchio's dJ against the derivative of its own Jacobian along v: where they
                # disagree, Pinocchio's dJ is no reference (noted, not compared).
                fd = (moved[0][f, i] - moved[1][f, i]) @ vp / (2 * FD)
                if np.abs(dJv - fd).max() > 1e-5 * max(1.0, np.abs(fd).max()):
                    inconsistent.add("%s %s" % (f, name))
                else:
                    add("frame_bias_acceleration %s vs dJ v" % name, bias[f, i][s], dJv)
                acc = (pin.getFrameClassicalAcceleration if name == "LOCAL_WORLD_ALIGNED"
                       else pin.getFrameAcceleration)(m, d, fid, prf)
                add("frame_bias_acceleration %s vs acceleration" % name, bias[f, i][s], acc.vector)
    print("== %s (nv %d, %d links, a batch of %d states)" % (urdf, ref.n, len(frames), k))
    if inconsistent:
        print("  Pinocchio's dJ v is not the derivative of its own Jacobian (not compared): "
              + ", ".join(sorted(inconsistent)))
    for key in sorted(stats):
        print("  %-52s %10.3e" % (key, stats[key]))
        if stats[key] >= worst.get(key, (-1.0, ""))[0]:
            worst[key] = (stats[key], urdf)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("urdf", nargs="*", help="URDF files or directories (default: robots/, tests/robots/*/)")
    ap.add_argument("--samples", type=int, default=20)
    ap.add_argument("--tol", type=float, default=1e-9)
    ap.add_argument("--seed", type=int, default=0)
    o = ap.parse_args()
    paths = o.urdf or [os.path.join(ROOT, "robots")] + sorted(
        os.path.join(ROOT, "tests", "robots", r) for r in os.listdir(os.path.join(ROOT, "tests", "robots")))
    urdfs = [u for u in pc.expand(paths) if u.endswith(".urdf")]
    pin = pc.import_pinocchio()
    worst = {}
    for u in urdfs:
        check_urdf(pin, os.path.relpath(u), max(1, o.samples), o.seed, worst)
    overall = max((e for e, _ in worst.values()), default=float("inf"))
    print("== worst over %d URDFs (pinocchio %s)" % (len(urdfs), pin.__version__))
    for key in sorted(worst):
        print("  %-52s %10.3e  %s" % (key, worst[key][0], worst[key][1]))
    ok = overall <= o.tol
    print("%s: worst scaled error %.3e (tol %g)" % ("ALL OK" if ok else "SOME CHECKS FAILED", overall, o.tol))
    sys.exit(0 if ok else 1)


if __name__ == "__main__":
    main()
