#!/usr/bin/env python3
"""Every URDF of the `example-robot-data` package through softgrasp and Pinocchio (dev-only).

    .venv/bin/python tools/erd_corpus.py [--samples 10] [--seed 0] [--tol 1e-9] [--softgrasp BIN]
                                          [--only SUBSTRING]

For each URDF (sorted by path) it builds Pinocchio's model (`buildModelFromUrdf(f, mimic=True)`,
fixed base). Files Pinocchio refuses are counted and listed, nothing more. On every file Pinocchio
loads it runs `softgrasp dynamics`:

* loaded: the full comparison of `tools/pin_crosscheck.py` (mass matrix, bias and inverse dynamics
  with gravity, every link frame's placement, Jacobians and classical bias acceleration, mimic
  joints) at `--samples` seeded random states; the worst scaled error is kept;
* refused: the reason (softgrasp's one-line error) must be a documented one that Pinocchio's model
  confirms: an unsupported joint type (floating, planar, spherical), or a joint that moves no mass,
  where Pinocchio's own mass matrix has a zero diagonal entry for that joint too (its `H` is
  singular: no forward dynamics exists). Any other refusal is a failure.

Prints one line per file, then the counts, the refusals with reasons and the worst error.
Exit status 0 when every loaded file agrees within `--tol` and every refusal is justified.
"""

import argparse
import glob
import io
import os
import re
import subprocess
import sys
import sysconfig
from contextlib import redirect_stdout

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
import pin_crosscheck as pc  # noqa: E402

np = pc.np


def corpus_dir():
    base = os.path.join(sysconfig.get_paths()["purelib"], "cmeel.prefix", "share",
                        "example-robot-data", "robots")
    if not os.path.isdir(base):
        pc.die("erd_corpus: no example-robot-data under %s (pip install example-robot-data, "
               "see tools/README.md)" % base, 2)
    return base


def pin_zero_diagonal(pin, model, joint):
    """Whether Pinocchio's own mass matrix at the neutral configuration has a zero diagonal
    entry for `joint`."""
    data = model.createData()
    M = pin.crba(model, data, pin.neutral(model))
    jid = model.getJointId(joint)
    if jid >= model.njoints or model.joints[jid].nv != 1:
        return False
    iv = model.joints[jid].idx_v
    return M[iv, iv] <= 1e-12 * max(np.max(np.diag(M)), 1e-300)


def justify(pin, model, message):
    """A documented reason confirmed by Pinocchio's model, or None."""
    m = re.search(r"type '(floating|planar|spherical)' is not supported", message)
    if m:
        return "unsupported joint type '%s' (documented)" % m.group(1)
    m = re.search(r"joint '([^']+)': moves no mass", message)
    if m and pin_zero_diagonal(pin, model, m.group(1)):
        return ("joint '%s' moves no mass: Pinocchio's own mass matrix has a zero diagonal "
                "entry there (singular H)" % m.group(1))
    return None


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--samples", type=int, default=10)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--tol", type=float, default=1e-9)
    ap.add_argument("--softgrasp", default=os.environ.get("SOFTGRASP", pc.DEFAULT_BIN))
    ap.add_argument("--only", default="", help="only paths containing this text")
    ap.add_argument("--verbose", action="store_true", help="print each file's full table")
    o = ap.parse_args()
    pin = pc.import_pinocchio()
    if not os.access(o.softgrasp, os.X_OK):
        pc.die("erd_corpus: softgrasp binary not found at %s (cargo build --release -p "
               "softgrasp-cli)" % o.softgrasp, 2)
    base = corpus_dir()
    files = sorted(f for f in glob.glob(os.path.join(base, "**", "*.urdf"), recursive=True)
                   if o.only in f)
    pin_refused, loaded, refused, failed = [], [], [], []
    worst = (0.0, 0.0, "-", "-")  # scaled, abs, file, quantity
    for f in files:
        rel = os.path.relpath(f, base)
        try:
            with open(os.devnull, "w") as null, redirect_stdout(null):
                model = pin.buildModelFromUrdf(f, mimic=True)
        except Exception as e:  # Pinocchio's refusal: counted only
            pin_refused.append((rel, str(e).strip().splitlines()[0]))
            print("%-58s pinocchio refuses: %s" % (rel, pin_refused[-1][1]))
            continue
        p = subprocess.run([o.softgrasp, "dynamics", "--urdf", f], capture_output=True, text=True)
        warnings = [l for l in p.stderr.splitlines() if l.startswith("softgrasp: warning:")]
        if p.returncode != 0:
            message = p.stderr.strip().splitlines()[-1] if p.stderr.strip() else "exit %d" % p.returncode
            reason = justify(pin, model, message)
            (refused if reason else failed).append((rel, reason or "UNJUSTIFIED: " + message))
            print("%-58s softgrasp refuses: %s" % (rel, reason or "UNJUSTIFIED: " + message))
            continue
        out = io.StringIO()
        with redirect_stdout(out):
            ok = pc.check_urdf(pin, f, [o.softgrasp], o.samples, o.seed, o.tol)
        if o.verbose:
            print(out.getvalue(), end="")
        stats = pc.LAST.get("stats")
        if stats is None or not stats.rel:
            ok = False
            scaled, absolute, key = float("inf"), float("inf"), "-"
        else:
            key = max(stats.rel, key=stats.rel.get)
            scaled, absolute = stats.rel[key], max(stats.abs.values())
        pc.LAST.clear()
        nmimic = len(model.mimicking_joints)
        line = "%-58s nv=%-3d mimics=%-2d warnings=%-2d worst scaled %.2e (%s), abs %.2e" % (
            rel, model.nv, nmimic, len(warnings), scaled, key, absolute)
        if ok:
            loaded.append(rel)
            if scaled > worst[0]:
                worst = (scaled, absolute, rel, key)
            print(line)
        else:
            failed.append((rel, "comparison failed: " + line))
            print(line + "   <-- FAIL")
            print(out.getvalue(), end="")
    total_pin = len(files) - len(pin_refused)
    print()
    print("URDF files: %d; Pinocchio (mimic=True) loads %d, refuses %d"
          % (len(files), total_pin, len(pin_refused)))
    print("of the %d Pinocchio loads: softgrasp loads and agrees on %d, refuses %d (justified), "
          "fails %d" % (total_pin, len(loaded), len(refused), len(failed)))
    for rel, reason in refused:
        print("  refused: %s: %s" % (rel, reason))
    for rel, reason in failed:
        print("  FAILED: %s: %s" % (rel, reason))
    print("worst scaled error over the loaded files: %.3e (%s, %s; max abs there %.3e), %d samples "
          "each, seed %d" % (worst[0], worst[2], worst[3], worst[1], o.samples, o.seed))
    sys.exit(0 if not failed else 1)


if __name__ == "__main__":
    main()
