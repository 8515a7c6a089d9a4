#!/usr/bin/env python3
"""Cross-check `softgrasp dynamics` against Pinocchio on URDF files (dev-only).

Usage (see tools/README.md for the venv set-up):

    .venv/bin/python tools/pin_crosscheck.py robots/arm7.urdf [more.urdf | robots/] \
        [--samples 50] [--softgrasp target/release/softgrasp] [--tol 1e-9] [--seed 0]
    .venv/bin/python tools/pin_crosscheck.py --self-test robots/*.urdf

For each URDF it draws N seeded random (q, v, a, gravity) samples, runs
`softgrasp dynamics --urdf F --q=.. --v=.. --a=.. --gravity=.. --frame=LINK ...` once per sample
(every link of the URDF is requested as a frame), and compares every quantity in its JSON output
against Pinocchio built from the same URDF with `<mimic>` honoured (`mimic=True`: a mimic joint
is no coordinate; softgrasp's `mimic_joints` must list the same joints, masters, multipliers and
offsets). Sample 0 is q = v = a = 0 with gravity (0, 0, -9.81):
it is order-independent and is used to learn softgrasp's `joint_names` order.

Error measure: per sample and per quantity, err = max|softgrasp - pinocchio| / max(1, max|pinocchio|)
(i.e. absolute below unit scale, relative above). The maximum over samples (and over frames for
frame quantities) is printed next to the maximum absolute error. Exit status: 0 all within --tol,
1 some quantity over --tol (or a run/parse/shape failure), 2 missing prerequisite (softgrasp
binary or pinocchio).

--self-test needs no softgrasp binary: it validates this script's own half (name mapping,
continuous-joint (cos, sin) conversion, permutations) against Pinocchio's own integrate(),
finite differences and a mock CLI that answers with a shuffled joint order; it also checks that a
deliberately broken mock is caught.
"""

import argparse
import glob
import json
import math
import os
import shlex
import subprocess
import sys
import tempfile
import xml.etree.ElementTree as ET

try:
    import numpy as np
except ImportError as _e:
    sys.stderr.write("pin_crosscheck: cannot import numpy (%s); run with .venv/bin/python "
                     "(sh tools/setup_venv.sh), see tools/README.md\n" % _e)
    sys.exit(2)

HERE = os.path.dirname(os.path.abspath(__file__))
DEFAULT_BIN = os.path.normpath(os.path.join(HERE, "..", "target", "release", "softgrasp"))
STD_GRAVITY = (0.0, 0.0, -9.81)
MOVING = ("revolute", "continuous", "prismatic")
FRAME_KEYS = (
    "position",
    "rotation",
    "jacobian_linear",
    "jacobian_angular",
    "bias_acceleration_linear",
    "bias_acceleration_angular",
)


def die(msg, code):
    print(msg, file=sys.stderr)
    sys.exit(code)


def import_pinocchio():
    try:
        import pinocchio  # noqa: F401

        return pinocchio
    except ImportError as e:  # one line, exit 2: prerequisite missing
        die(
            "pin_crosscheck: cannot import pinocchio (%s); run with .venv/bin/python "
            "(sh tools/setup_venv.sh), see tools/README.md" % e,
            2,
        )


# ----------------------------------------------------------------------------------------------
# URDF (read independently of Pinocchio: joint types, limits, link names)
# ----------------------------------------------------------------------------------------------
def parse_urdf(path):
    root = ET.parse(path).getroot()
    links = [l.get("name") for l in root.findall("link")]
    joints = {}
    for j in root.findall("joint"):
        lim = j.find("limit")
        lo = hi = None
        if lim is not None:
            lo = float(lim.get("lower", "0"))
            hi = float(lim.get("upper", "0"))
        joints[j.get("name")] = {
            "type": j.get("type"),
            "lower": lo,
            "upper": hi,
            "mimic": j.find("mimic") is not None,
        }
    return links, joints


# ----------------------------------------------------------------------------------------------
# Pinocchio reference, in softgrasp's representation (one coordinate per moving joint,
# vectors/columns in a caller-given joint-name order).
# ----------------------------------------------------------------------------------------------
class PinRef:
    def __init__(self, pin, urdf):
        self.pin = pin
        self.urdf = urdf
        self.model = pin.buildModelFromUrdf(urdf, mimic=True)
        self.data = self.model.createData()
        self.links, self.urdf_joints = parse_urdf(urdf)
        m = self.model
        self.joint = {}  # name -> dict(iq, iv, continuous)
        self.mimics = {}  # name -> (master name, multiplier, offset)
        self.unsupported = []
        mimicked = dict(zip(list(m.mimicking_joints), list(m.mimicked_joints)))
        for jid in range(1, m.njoints):
            jm = m.joints[jid]
            name = m.names[jid]
            ujt = self.urdf_joints.get(name, {}).get("type")
            if jm.shortname() == "JointModelMimic":
                e = jm.extract()
                self.mimics[name] = (m.names[mimicked[jid]], float(e.scaling), float(e.offset))
                continue
            elif jm.nv == 1 and jm.nq == 2 and ujt == "continuous":
                cont = True
            elif jm.nv == 1 and jm.nq == 1 and ujt in ("revolute", "prismatic"):
                cont = False
            else:
                self.unsupported.append("%s (%s, urdf type %s)" % (name, jm.shortname(), ujt))
                continue
            self.joint[name] = {"iq": jm.idx_q, "iv": jm.idx_v, "continuous": cont, "type": ujt}
        self.names_pin_order = sorted(self.joint, key=lambda n: self.joint[n]["iv"])
        FT = pin.FrameType
        self.body_frames = [f.name for f in m.frames if f.type == FT.BODY]
        self.frame_id = {n: m.getFrameId(n, FT.BODY) for n in self.body_frames}
        self.missing_links = [l for l in self.links if l not in self.frame_id]
        self.n = len(self.joint)

    # -- conversions ---------------------------------------------------------------------------
    def to_pin_q(self, names, q):
        qp = np.zeros(self.model.nq)
        for name, x in zip(names, q):
            j = self.joint[name]
            if j["continuous"]:
                qp[j["iq"]] = math.cos(x)
                qp[j["iq"] + 1] = math.sin(x)
            else:
                qp[j["iq"]] = x
        return qp

    def perm(self, names):
        """idx_v of each name: pinocchio_vector[perm] is in `names` order."""
        return np.array([self.joint[n]["iv"] for n in names], dtype=int)

    def to_pin_v(self, names, v):
        vp = np.zeros(self.model.nv)
        vp[self.perm(names)] = v
        return vp

    def set_gravity(self, g):
        self.model.gravity.linear = np.asarray(g, dtype=float)
        self.model.gravity.angular = np.zeros(3)

    # -- the reference quantities ----------------------------------------------------------------
    def compute(self, names, q, v, a, g, frames):
        pin, m, d = self.pin, self.model, self.data
        P = self.perm(names)
        qp, vp = self.to_pin_q(names, q), self.to_pin_v(names, v)
        ap = self.to_pin_v(names, a) if a is not None else None
        self.set_gravity(g)
        out = {"nq": self.n, "nv": self.n, "joint_names": list(names)}
        M = np.reshape(pin.crba(m, d, qp), (m.nv, m.nv)).copy()
        M = np.triu(M) + np.triu(M, 1).T
        out["mass_matrix"] = M[np.ix_(P, P)]
        out["bias"] = pin.nonLinearEffects(m, d, qp, vp).copy()[P]
        if ap is not None:
            out["inverse_dynamics"] = pin.rnea(m, d, qp, vp, ap).copy()[P]
        pin.forwardKinematics(m, d, qp)
        pin.updateFramePlacements(m, d)
        pin.computeJointJacobians(m, d, qp)
        LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
        fr = {}
        for fname in frames:
            fid = self.frame_id[fname]
            oMf = d.oMf[fid]
            # (getFrameJacobian crashes Pinocchio 4.1.0 on a model with nv = 0.)
            # (eigenpy returns a 6 x 1 matrix as a vector: reshape.)
            J = np.reshape(pin.getFrameJacobian(m, d, fid, LWA), (6, m.nv))[:, P] if m.nv \
                else np.zeros((6, 0))
            fr[fname] = {
                "position": oMf.translation.copy(),
                "rotation": oMf.rotation.copy(),
                "jacobian_linear": J[:3].copy(),
                "jacobian_angular": J[3:].copy(),
            }
        pin.forwardKinematics(m, d, qp, vp, np.zeros(m.nv))
        for fname in frames:
            acc = pin.getFrameClassicalAcceleration(m, d, self.frame_id[fname], LWA)
            fr[fname]["bias_acceleration_linear"] = acc.linear.copy()
            fr[fname]["bias_acceleration_angular"] = acc.angular.copy()
        out["frames"] = fr
        return out


# ----------------------------------------------------------------------------------------------
# Sampling
# ----------------------------------------------------------------------------------------------
def sample_q(ref, names, rng):
    q = np.empty(len(names))
    for k, n in enumerate(names):
        j = ref.joint[n]
        u = ref.urdf_joints.get(n, {})
        lo, hi = u.get("lower"), u.get("upper")
        finite = (
            j["type"] != "continuous"
            and lo is not None
            and hi is not None
            and abs(lo) <= 1e4  # softgrasp reads bounds beyond +-1e4 as none
            and abs(hi) <= 1e4
            and hi > lo
        )
        if finite:
            q[k] = rng.uniform(lo, hi)
        elif j["type"] == "prismatic":
            q[k] = rng.uniform(-1.0, 1.0)
        else:  # continuous (deliberately beyond +-pi) or revolute without usable limits
            q[k] = rng.uniform(-4.0, 4.0)
    return q


def sample_gravity(rng):
    d = rng.normal(size=3)
    d /= np.linalg.norm(d)
    return d * rng.uniform(0.0, 15.0)


def make_samples(ref, nsamples, seed):
    """Samples are drawn in Pinocchio's joint order; each is remapped to softgrasp's order later
    by joint *name*, so the values a joint gets never depend on softgrasp's ordering."""
    rng = np.random.default_rng(seed)
    names = ref.names_pin_order
    n = len(names)
    out = [(dict.fromkeys(names, 0.0), dict.fromkeys(names, 0.0), dict.fromkeys(names, 0.0),
            np.array(STD_GRAVITY))]
    for _ in range(max(0, nsamples - 1)):
        q = sample_q(ref, names, rng)
        v = rng.uniform(-2.0, 2.0, n)
        a = rng.uniform(-5.0, 5.0, n)
        g = sample_gravity(rng)
        out.append((dict(zip(names, q)), dict(zip(names, v)), dict(zip(names, a)), g))
    return out


# ----------------------------------------------------------------------------------------------
# Running softgrasp
# ----------------------------------------------------------------------------------------------
def csv(xs):
    return ",".join(format(float(x), ".17g") for x in xs)


class RunError(Exception):
    pass


def run_softgrasp(cmd, urdf, q, v, a, g, frames, timeout=120):
    # `--opt=value` so that values starting with '-' are never taken for flags.
    args = list(cmd) + ["dynamics", "--urdf", urdf, "--q=" + csv(q), "--v=" + csv(v)]
    if a is not None:
        args.append("--a=" + csv(a))
    args.append("--gravity=" + csv(g))
    args += ["--frame=" + f for f in frames]
    try:
        p = subprocess.run(args, capture_output=True, text=True, timeout=timeout)
    except subprocess.TimeoutExpired:
        raise RunError("timed out after %ss" % timeout)
    if p.returncode != 0:
        err = (p.stderr or p.stdout).strip().splitlines()
        raise RunError("exit %d: %s" % (p.returncode, " | ".join(err[-3:])))
    try:
        return json.loads(p.stdout)
    except json.JSONDecodeError as e:
        raise RunError("stdout is not one JSON object (%s): %r" % (e, p.stdout[:200]))


# ----------------------------------------------------------------------------------------------
# Comparison
# ----------------------------------------------------------------------------------------------
class Stats:
    def __init__(self):
        self.abs = {}
        self.rel = {}
        self.where = {}
        self.problems = []

    def add(self, key, got, ref, where):
        ref = np.asarray(ref, dtype=float)
        try:
            got = np.asarray(got, dtype=float)
        except (TypeError, ValueError):
            self.problems.append("%s: not numeric (%s)" % (key, where))
            return
        if ref.size == 0 and got.size == 0:
            got = ref  # an empty matrix is `[]` in JSON (nv = 0)
        if got.shape != ref.shape:
            self.problems.append(
                "%s: shape %s, expected %s (%s)" % (key, got.shape, ref.shape, where))
            return
        e = float(np.max(np.abs(got - ref))) if ref.size else 0.0
        if not np.all(np.isfinite(got)):
            e = float("inf")
        scale = max(1.0, float(np.max(np.abs(ref))) if ref.size else 1.0)
        r = e / scale
        if r >= self.rel.get(key, -1.0):
            self.rel[key] = r
            self.where[key] = where
        self.abs[key] = max(self.abs.get(key, 0.0), e)


def compare_sample(stats, ref, got, sample_idx, frames, want_id):
    tag = "sample %d" % sample_idx
    for k in ("nq", "nv"):
        if got.get(k) != ref[k]:
            stats.problems.append("%s: %r, expected %r (%s)" % (k, got.get(k), ref[k], tag))
    for k in ("mass_matrix", "bias") + (("inverse_dynamics",) if want_id else ()):
        if k not in got:
            stats.problems.append("%s missing (%s)" % (k, tag))
            continue
        stats.add(k, got[k], ref[k], tag)
    gfr = got.get("frames")
    if not isinstance(gfr, dict):
        stats.problems.append("frames missing (%s)" % tag)
        return
    for f in frames:
        if f not in gfr:
            stats.problems.append("frame %s missing (%s)" % (f, tag))
            continue
        for k in FRAME_KEYS:
            if k not in gfr[f]:
                stats.problems.append("frames.%s.%s missing (%s)" % (f, k, tag))
                continue
            stats.add("frames." + k, gfr[f][k], ref["frames"][f][k], "%s, %s" % (tag, f))


def check_urdf(pin, urdf, cmd, nsamples, seed, tol):
    """Returns True when everything is within tol."""
    print("== %s" % urdf)
    ref = PinRef(pin, urdf)
    ok = True
    if ref.unsupported:
        print("  UNSUPPORTED joints (not compared): " + ", ".join(ref.unsupported))
        return False
    if ref.mimics:
        print("  mimic joints (Pinocchio mimic=True): %d" % len(ref.mimics))
    if ref.missing_links:
        print("  note: links that Pinocchio has no BODY frame for: " + ", ".join(ref.missing_links))
    frames = [l for l in ref.links if l in ref.frame_id]
    print("  pinocchio: nq=%d nv=%d, %d moving joints, %d link frames"
          % (ref.model.nq, ref.model.nv, ref.n, len(frames)))
    samples = make_samples(ref, nsamples, seed)
    stats = Stats()
    names = None
    for s, (qd, vd, ad, g) in enumerate(samples):
        if names is None:
            # sample 0 (all zeros) is valid in any joint order: use it to learn softgrasp's order
            probe = [0.0] * ref.n
            try:
                got = run_softgrasp(cmd, urdf, probe, probe, probe, g, frames)
            except RunError as e:
                print("  FAIL: softgrasp dynamics: %s" % e)
                return False
            names = got.get("joint_names")
            if (not isinstance(names, list) or sorted(names) != sorted(ref.joint)
                    or len(set(names)) != len(names)):
                print("  FAIL: softgrasp joint_names %r != Pinocchio's moving joints %r"
                      % (names, ref.names_pin_order))
                return False
            got_mimics = {m.get("name"): (m.get("master"), m.get("multiplier"), m.get("offset"))
                          for m in got.get("mimic_joints", [])}
            if got_mimics != ref.mimics:
                print("  FAIL: softgrasp mimic_joints %r != Pinocchio's %r" % (got_mimics, ref.mimics))
                return False
        else:
            q = [qd[n] for n in names]
            v = [vd[n] for n in names]
            a = [ad[n] for n in names]
            try:
                got = run_softgrasp(cmd, urdf, q, v, a, g, frames)
            except RunError as e:
                stats.problems.append("sample %d: %s" % (s, e))
                continue
            if got.get("joint_names") != names:
                stats.problems.append("sample %d: joint_names changed" % s)
                continue
        q = [qd[n] for n in names]
        v = [vd[n] for n in names]
        a = [ad[n] for n in names]
        r = ref.compute(names, q, v, a, g, frames)
        compare_sample(stats, r, got, s, frames, want_id=True)
    print("  softgrasp joint order: " + ",".join(names))
    print("  %-34s %12s %12s  %s" % ("quantity", "max abs", "max scaled", "worst at"))
    keys = ["mass_matrix", "bias", "inverse_dynamics"] + ["frames." + k for k in FRAME_KEYS]
    for k in keys:
        if k not in stats.rel:
            print("  %-34s %12s %12s" % (k, "-", "-"))
            ok = False
            continue
        flag = "" if stats.rel[k] <= tol else "   <-- over tol %g" % tol
        ok = ok and stats.rel[k] <= tol
        print("  %-34s %12.3e %12.3e  %s%s" % (k, stats.abs[k], stats.rel[k], stats.where[k], flag))
    for p in stats.problems[:20]:
        print("  PROBLEM: " + p)
    if len(stats.problems) > 20:
        print("  ... %d more problems" % (len(stats.problems) - 20))
    ok = ok and not stats.problems
    print("  %s (%d samples, tol %g)" % ("OK" if ok else "FAIL", len(samples), tol))
    LAST["stats"] = stats
    return ok


# The Stats of the last check_urdf call (for tools/erd_corpus.py).
LAST = {}


# ----------------------------------------------------------------------------------------------
# Mock CLI (used by --self-test): answers like `softgrasp dynamics`, from Pinocchio, but with a
# shuffled joint order and through different Pinocchio entry points than PinRef.compute.
# ----------------------------------------------------------------------------------------------
def mock_cli(argv):
    pin = import_pinocchio()
    ap = argparse.ArgumentParser(prog="mock-softgrasp")
    ap.add_argument("cmd", choices=["dynamics"])
    ap.add_argument("--urdf", required=True)
    ap.add_argument("--q", required=True)
    ap.add_argument("--v", required=True)
    ap.add_argument("--a")
    ap.add_argument("--gravity")
    ap.add_argument("--frame", action="append", default=[])
    o = ap.parse_args(argv)
    bug = os.environ.get("PIN_CROSSCHECK_MOCK_BUG", "")
    model = pin.buildModelFromUrdf(o.urdf, mimic=True)
    data = model.createData()
    ids = [j for j in range(1, model.njoints) if model.joints[j].shortname() != "JointModelMimic"]
    rng = np.random.default_rng(12345)
    order = [int(j) for j in rng.permutation(ids)]  # the mock's own joint order (not Pinocchio's)
    names = [model.names[j] for j in order]
    vec = lambda s: np.array([float(x) for x in s.split(",")]) if s else np.zeros(0)
    q, v = vec(o.q), vec(o.v)
    a = vec(o.a) if o.a is not None else None
    g = vec(o.gravity) if o.gravity else np.zeros(3)
    if len(q) != len(names) or len(v) != len(names):
        print("bad vector length", file=sys.stderr)
        return 3
    # q: through pinocchio.integrate from the neutral configuration (not cos/sin by hand)
    dq = np.zeros(model.nv)
    vp = np.zeros(model.nv)
    app = np.zeros(model.nv)
    for k, j in enumerate(order):
        iv = model.joints[j].idx_v
        dq[iv] = q[k]
        vp[iv] = v[k]
        if a is not None:
            app[iv] = a[k]
    if bug == "sin_sign":
        dq = -dq  # wrong sign of every coordinate
    qp = pin.integrate(model, pin.neutral(model), dq)
    model.gravity = pin.Motion(np.asarray(g), np.zeros(3))
    P = [model.joints[j].idx_v for j in order]
    if bug == "swap_columns" and len(P) >= 2:
        P[0], P[1] = P[1], P[0]
    Mu = np.reshape(pin.crba(model, data, qp, pin.Convention.WORLD), (model.nv, model.nv))
    M = np.triu(Mu) + np.triu(Mu, 1).T
    mimicked = dict(zip(list(model.mimicking_joints), list(model.mimicked_joints)))
    mimic_joints = [{"name": model.names[j], "master": model.names[mimicked[j]],
                     "multiplier": float(model.joints[j].extract().scaling),
                     "offset": float(model.joints[j].extract().offset)}
                    for j in range(1, model.njoints)
                    if model.joints[j].shortname() == "JointModelMimic"]
    out = {"nq": len(names), "nv": len(names), "joint_names": names,
           "mimic_joints": mimic_joints, "warnings": [],
           "mass_matrix": M[np.ix_(P, P)].tolist(),
           "bias": pin.rnea(model, data, qp, vp, np.zeros(model.nv))[P].tolist()}
    if a is not None:
        out["inverse_dynamics"] = pin.rnea(model, data, qp, vp, app)[P].tolist()
    frames = {}
    LWA, WORLD = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED, pin.ReferenceFrame.WORLD
    for fname in o.frame:
        fid = model.getFrameId(fname, pin.FrameType.BODY)
        if fid >= model.nframes:
            print("unknown frame " + fname, file=sys.stderr)
            return 3
        pin.framesForwardKinematics(model, data, qp)
        oMf = data.oMf[fid]
        Jw = np.reshape(pin.computeFrameJacobian(model, data, qp, fid, WORLD), (6, model.nv))[:, P]
        # WORLD -> LOCAL_WORLD_ALIGNED by hand: v_point = v_origin + w x p
        Jlin = Jw[:3] + np.cross(Jw[3:].T, oMf.translation).T
        pin.forwardKinematics(model, data, qp, vp, np.zeros(model.nv))
        acc_l = pin.getFrameAcceleration(model, data, fid, LWA)
        vel = pin.getFrameVelocity(model, data, fid, LWA)
        frames[fname] = {
            "position": oMf.translation.tolist(),
            "rotation": oMf.rotation.tolist(),
            "jacobian_linear": Jlin.tolist(),
            "jacobian_angular": Jw[3:].tolist(),
            # classical = spatial + w x v (by hand, not getFrameClassicalAcceleration)
            "bias_acceleration_linear": (acc_l.linear + np.cross(vel.angular, vel.linear)).tolist(),
            "bias_acceleration_angular": acc_l.angular.tolist(),
        }
    out["frames"] = frames
    json.dump(out, sys.stdout)
    print()
    return 0


# ----------------------------------------------------------------------------------------------
# Self-test
# ----------------------------------------------------------------------------------------------
def log3(pin, R):
    return pin.log3(R)


def self_test_urdf(pin, urdf, nsamples, seed):
    print("== self-test %s" % urdf)
    ref = PinRef(pin, urdf)
    if ref.unsupported:
        print("  UNSUPPORTED joints: " + ", ".join(ref.unsupported))
        return False
    m = ref.model
    worst = {}

    def note(key, val):
        worst[key] = max(worst.get(key, 0.0), float(val))

    # link <-> BODY frame coverage
    ok = not ref.missing_links
    if ref.missing_links:
        print("  FAIL: links without BODY frame: %s" % ref.missing_links)
    frames = [l for l in ref.links if l in ref.frame_id]
    rng = np.random.default_rng(seed)
    # check in a shuffled order, to exercise the permutation
    names = [str(x) for x in rng.permutation(ref.names_pin_order)]
    n = len(names)
    for s in range(nsamples):
        q = sample_q(ref, names, rng)
        v = rng.uniform(-2, 2, n)
        a = rng.uniform(-5, 5, n)
        g = sample_gravity(rng)
        # limits respected
        for k, nm in enumerate(names):
            u = ref.urdf_joints[nm]
            if ref.joint[nm]["type"] != "continuous" and u["upper"] is not None and u["upper"] > u["lower"]:
                if not (u["lower"] <= q[k] <= u["upper"]):
                    print("  FAIL: q out of limits for %s" % nm)
                    ok = False
        # (1) conversion == pinocchio.integrate(neutral, angles placed at idx_v)
        dq = np.zeros(m.nv)
        dq[ref.perm(names)] = q
        note("q conversion vs integrate", np.max(np.abs(ref.to_pin_q(names, q)
                                                        - pin.integrate(m, pin.neutral(m), dq))))
        r = ref.compute(names, q, v, a, g, frames)
        M = r["mass_matrix"]
        note("M symmetric", np.max(np.abs(M - M.T)))
        note("M positive definite (min eig<0 -> 1)", 1.0 if np.min(np.linalg.eigvalsh(M)) <= 0 else 0.0)
        # (2) ID = M a + bias, columns of M from ID differences (all in mapped order)
        note("ID - (M a + bias)", np.max(np.abs(r["inverse_dynamics"] - M @ a - r["bias"]))
             / max(1, np.max(np.abs(r["inverse_dynamics"]))))
        z = np.zeros(n)
        r0 = ref.compute(names, q, z, z, g, [])
        for j in range(n):
            e = np.zeros(n)
            e[j] = 1.0
            rj = ref.compute(names, q, z, e, g, [])
            note("M col j vs ID(q,0,e_j)-ID(q,0,0)",
                 np.max(np.abs(rj["inverse_dynamics"] - r0["inverse_dynamics"] - M[:, j])))
        h = 1e-6
        # (3) gravity torque = dU/dq (FD through the mapping and the (cos, sin) conversion)
        ref.set_gravity(g)
        def U(qq):
            # -g . sum m_i c_i over the joints' bodies (computePotentialEnergy refuses mimic
            # joints in Pinocchio 4.1.0; forwardKinematics handles them)
            pin.forwardKinematics(m, ref.data, ref.to_pin_q(names, qq))
            return -sum(Y.mass * np.dot(m.gravity.linear, ref.data.oMi[i].act(Y.lever))
                        for i, Y in enumerate(m.inertias))
        dU = np.array([(U(q + h * np.eye(n)[j]) - U(q - h * np.eye(n)[j])) / (2 * h) for j in range(n)])
        note("gravity torque vs FD dU/dq (rel)", np.max(np.abs(dU - r0["bias"]))
             / max(1, np.max(np.abs(dU))))
        # (4) power balance: v.bias(q,v,g=0) = 1/2 v' dM/dt v, dM/dt by FD along v
        rz = ref.compute(names, q, v, None, (0, 0, 0), [])
        Mp = ref.compute(names, q + h * v, z, None, (0, 0, 0), [])["mass_matrix"]
        Mm = ref.compute(names, q - h * v, z, None, (0, 0, 0), [])["mass_matrix"]
        lhs = v @ rz["bias"]
        rhs = 0.5 * v @ ((Mp - Mm) / (2 * h)) @ v
        note("power balance v.C(q,v)v vs v'dM v/2 (rel)", abs(lhs - rhs) / max(1, abs(lhs)))
        # (5) Jacobians and bias accelerations against finite differences of FK
        for f in frames:
            fr = r["frames"][f]
            for j in range(n):
                e = np.eye(n)[j] * h
                fp = ref.compute(names, q + e, z, None, g, [f])["frames"][f]
                fm = ref.compute(names, q - e, z, None, g, [f])["frames"][f]
                dp = (fp["position"] - fm["position"]) / (2 * h)
                w = log3(pin, fp["rotation"] @ fm["rotation"].T) / (2 * h)
                note("J_linear vs FD", np.max(np.abs(dp - fr["jacobian_linear"][:, j])))
                note("J_angular vs FD", np.max(np.abs(w - fr["jacobian_angular"][:, j])))
            # d/dt (J(q + t v) v) at t=0 equals the acceleration with qdd = 0
            fp = ref.compute(names, q + h * v, z, None, g, [f])["frames"][f]
            fm = ref.compute(names, q - h * v, z, None, g, [f])["frames"][f]
            al = (fp["jacobian_linear"] - fm["jacobian_linear"]) @ v / (2 * h)
            aw = (fp["jacobian_angular"] - fm["jacobian_angular"]) @ v / (2 * h)
            sc = max(1, np.max(np.abs(al)))
            note("bias_acc_linear vs FD d/dt(J v) (rel)", np.max(np.abs(al - fr["bias_acceleration_linear"])) / sc)
            note("bias_acc_angular vs FD d/dt(J v) (rel)", np.max(np.abs(aw - fr["bias_acceleration_angular"])) / sc)
            # rotation orthonormal
            note("R orthonormal", np.max(np.abs(fr["rotation"] @ fr["rotation"].T - np.eye(3))))
    limits = {"q conversion vs integrate": 1e-14, "M symmetric": 0.0,
              "M positive definite (min eig<0 -> 1)": 0.0,
              "ID - (M a + bias)": 1e-12, "M col j vs ID(q,0,e_j)-ID(q,0,0)": 1e-11,
              "R orthonormal": 1e-13}
    for k in sorted(worst):
        lim = limits.get(k, 1e-6)  # finite differences with h = 1e-6
        flag = "" if worst[k] <= lim else "   <-- FAIL (limit %g)" % lim
        ok = ok and worst[k] <= lim
        print("  %-48s %10.3e%s" % (k, worst[k], flag))
    return ok


def self_test(pin, urdfs, nsamples, seed, tol):
    ok = True
    for u in urdfs:
        ok = self_test_urdf(pin, u, nsamples, seed) and ok
    # mock CLI round-trip: the full comparison path against a fake softgrasp with shuffled order
    with tempfile.TemporaryDirectory(prefix="pin_crosscheck_") as td:
        mock = os.path.join(td, "softgrasp-mock")
        with open(mock, "w") as fh:
            fh.write("#!/bin/sh\nexec %s %s --mock-cli \"$@\"\n"
                     % (shlex.quote(sys.executable), shlex.quote(os.path.abspath(__file__))))
        os.chmod(mock, 0o755)
        print("== mock CLI round trip (expect OK)")
        for u in urdfs:
            ok = check_urdf(pin, u, [mock], min(nsamples, 4), seed, tol) and ok
        # prefer a URDF with continuous joints, so that the (cos, sin) bug is really exercised
        bug_urdf = next((u for u in urdfs if any(j["type"] == "continuous"
                                                 for j in parse_urdf(u)[1].values())), urdfs[0])
        for bug in ("swap_columns", "sin_sign"):
            print("== mock CLI with injected bug %s (expect FAIL)" % bug)
            os.environ["PIN_CROSSCHECK_MOCK_BUG"] = bug
            try:
                caught = not check_urdf(pin, bug_urdf, [mock], 3, seed, tol)
            finally:
                del os.environ["PIN_CROSSCHECK_MOCK_BUG"]
            print("  bug %s %s" % (bug, "caught" if caught else "NOT CAUGHT"))
            ok = ok and caught
    print("SELF-TEST %s" % ("PASSED" if ok else "FAILED"))
    return ok


# ----------------------------------------------------------------------------------------------
def expand(paths):
    out = []
    for p in paths:
        if os.path.isdir(p):
            out += sorted(glob.glob(os.path.join(p, "*.urdf")))
        else:
            out.append(p)
    return out


def main():
    if len(sys.argv) > 1 and sys.argv[1] == "--mock-cli":
        sys.exit(mock_cli(sys.argv[2:]))
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("urdf", nargs="+", help="URDF files or directories (*.urdf inside)")
    ap.add_argument("--samples", type=int, default=20)
    ap.add_argument("--softgrasp", default=os.environ.get("SOFTGRASP", DEFAULT_BIN))
    ap.add_argument("--tol", type=float, default=1e-9)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--self-test", action="store_true",
                    help="validate this script against Pinocchio itself (no softgrasp needed)")
    o = ap.parse_args()
    urdfs = expand(o.urdf)
    if not urdfs:
        die("pin_crosscheck: no URDF files in %s" % o.urdf, 2)
    for u in urdfs:
        if not os.path.isfile(u):
            die("pin_crosscheck: no such URDF: %s" % u, 2)
    pin = import_pinocchio()
    if o.self_test:
        sys.exit(0 if self_test(pin, urdfs, max(1, min(o.samples, 5)), o.seed, o.tol) else 1)
    if not (os.path.isfile(o.softgrasp) and os.access(o.softgrasp, os.X_OK)):
        die("pin_crosscheck: softgrasp binary not found at %s (build: cargo build --release "
            "-p softgrasp-cli, or pass --softgrasp PATH)" % o.softgrasp, 2)
    ok = True
    for u in urdfs:
        ok = check_urdf(pin, u, [o.softgrasp], o.samples, o.seed, o.tol) and ok
    print("ALL OK" if ok else "SOME CHECKS FAILED")
    sys.exit(0 if ok else 1)


if __name__ == "__main__":
    main()
