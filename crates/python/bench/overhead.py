"""Per-call cost of `Model.mass_matrix` from Python beside Pinocchio's `pin.crba`, same URDF,
same process, interleaved (a benchmark, not a test).

    sh tools/setup_venv.sh                      # .venv/ with Pinocchio (pin) and NumPy
    .venv/bin/pip install ./crates/python       # the softgrasp wheel into the same venv
    .venv/bin/python crates/python/bench/overhead.py [URDF] [--rounds 15]

Each round times a batch of calls of each (timeit, a fixed random state) and takes the
ratio; the median over the rounds is printed, with each side's median per call. With the
softgrasp CLI built (target/release/softgrasp, or $SOFTGRASP_CLI) it also prints the Rust
kernel's own time (`softgrasp bench`), so that the binding's overhead is the difference.
"""

import argparse
import json
import os
import statistics
import subprocess
import timeit
from pathlib import Path

import numpy as np

import softgrasp

ROOT = Path(__file__).resolve().parents[3]


def per_call(fn, number):
    return min(timeit.repeat(fn, number=number, repeat=3)) / number


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("urdf", nargs="?", default=str(ROOT / "robots" / "paper_hand_arm.urdf"))
    ap.add_argument("--rounds", type=int, default=15)
    ap.add_argument("--number", type=int, default=20000)
    args = ap.parse_args()

    model = softgrasp.Model.from_urdf(args.urdf)
    rng = np.random.default_rng(1)
    q = rng.uniform(-1.0, 1.0, model.nq)
    sg = lambda: model.mass_matrix(q)  # noqa: E731
    floor = lambda: model.nq  # noqa: E731  (a bound method call's floor: an attribute)

    try:
        import pinocchio as pin
    except ImportError:
        pin = None
        print("pinocchio not importable here: softgrasp only (see tools/setup_venv.sh)")
    if pin is not None:
        pmodel = pin.buildModelFromUrdf(args.urdf)
        pdata = pmodel.createData()
        pq = pin.randomConfiguration(pmodel, -np.ones(pmodel.nq), np.ones(pmodel.nq))
        pc = lambda: pin.crba(pmodel, pdata, pq)  # noqa: E731
        assert pmodel.nv == model.nv, (pmodel.nv, model.nv)

    ours, theirs, ratios = [], [], []
    for _ in range(args.rounds):
        a = per_call(sg, args.number)
        ours.append(a)
        if pin is not None:
            b = per_call(pc, args.number)
            theirs.append(b)
            ratios.append(a / b)
    out = {
        "urdf": os.path.relpath(args.urdf, ROOT),
        "nv": model.nv,
        "rounds": args.rounds,
        "softgrasp_mass_matrix_us": statistics.median(ours) * 1e6,
        "python_attribute_floor_us": per_call(floor, args.number) * 1e6,
    }
    if pin is not None:
        out["pinocchio_version"] = pin.__version__
        out["pin_crba_us"] = statistics.median(theirs) * 1e6
        out["ratio_softgrasp_over_pin_median"] = statistics.median(ratios)
        out["ratio_min_max"] = [min(ratios), max(ratios)]
    cli = Path(os.environ.get("SOFTGRASP_CLI", ROOT / "target" / "release" / "softgrasp"))
    if cli.is_file():
        bench = json.loads(
            subprocess.run(
                [str(cli), "bench", "--urdf", args.urdf, "--json"], capture_output=True, text=True, check=True
            ).stdout
        )
        out["rust_crba_kernel_us"] = bench["crba_ns"] / 1e3
        out["binding_overhead_us"] = out["softgrasp_mass_matrix_us"] - out["rust_crba_kernel_us"]
    print(json.dumps(out, indent=2))


if __name__ == "__main__":
    main()
