"""Wall time of a run with a controller written in Python beside the built-in Rust paper
controller: the same law (tests/paper_law.py), the same scenario and duration, interleaved
(a benchmark, not a test).

    .venv/bin/python crates/python/bench/controller.py [SCENARIO] [--duration 0.5] [--rounds 5]

(any venv with the softgrasp wheel). The default, scenarios/paper.toml for 0.5 s, has no
settling phase and ends before its fault at 0.563 s: the wall time is attitude control only.
"""

import argparse
import json
import statistics
import sys
import time
from pathlib import Path

import numpy as np

import softgrasp

ROOT = Path(__file__).resolve().parents[3]
sys.path.insert(0, str(ROOT / "crates" / "python" / "tests"))
from paper_law import PaperLaw, desired_attitude_of  # noqa: E402


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("scenario", nargs="?", default=str(ROOT / "scenarios" / "paper.toml"))
    ap.add_argument("--duration", type=float, default=0.5)
    ap.add_argument("--rounds", type=int, default=5)
    args = ap.parse_args()
    scenario = softgrasp.Scenario.load(args.scenario)
    R_d = desired_attitude_of(scenario.run(duration=scenario.record_interval))

    rust, python, ratios, calls = [], [], [], 0
    for _ in range(args.rounds):
        t0 = time.perf_counter()
        a = scenario.run(duration=args.duration)
        t1 = time.perf_counter()
        law = PaperLaw(args.scenario, R_d)
        b = scenario.run(duration=args.duration, controller=law)
        t2 = time.perf_counter()
        rust.append(t1 - t0)
        python.append(t2 - t1)
        ratios.append((t2 - t1) / (t1 - t0))
        calls = law.calls
        diff = max(float(np.abs(a.columns[c] - b.columns[c]).max()) for c in ("attitude_error", "f_1", "f_2", "f_3"))
    # The binding's own cost per call: a controller that returns a fixed array (zeros: it
    # holds the grasp for the first 25 ms only, so 20 ms runs), against the Rust controller on
    # the same 20 ms, interleaved.
    class Null:
        def __init__(self):
            self.calls, self.u = 0, np.zeros(len(scenario.joint_names))

        def torques(self, t, q, qd, fingertips, R_measured):
            self.calls += 1
            return self.u

    null_wall = rust_short = 0.0
    null_calls = 0
    for _ in range(10 * args.rounds):
        c = Null()
        t0 = time.perf_counter()
        scenario.run(duration=0.02, controller=c)
        t1 = time.perf_counter()
        scenario.run(duration=0.02)
        t2 = time.perf_counter()
        null_wall, rust_short, null_calls = null_wall + t1 - t0, rust_short + t2 - t1, null_calls + c.calls
    binding_us = (null_wall - rust_short) / null_calls * 1e6
    extra_us = (statistics.median(python) - statistics.median(rust)) / calls * 1e6
    print(json.dumps({
        "scenario": str(Path(args.scenario).relative_to(ROOT)) if Path(args.scenario).is_relative_to(ROOT) else args.scenario,
        "duration_s": args.duration,
        "rounds": args.rounds,
        "rust_paper_controller_wall_s": statistics.median(rust),
        "python_controller_wall_s": statistics.median(python),
        "ratio_python_over_rust_median": statistics.median(ratios),
        "ratio_min_max": [min(ratios), max(ratios)],
        "python_controller_calls": calls,
        "extra_us_per_python_call": extra_us,
        "binding_us_per_call_null_controller": binding_us,
        "law_us_per_call_rest": extra_us - binding_us,
        "max_difference_attitude_error_forces": diff,
    }, indent=2))


if __name__ == "__main__":
    main()
