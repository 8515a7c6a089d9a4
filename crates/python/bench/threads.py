"""Two threads with their own `softgrasp.Data` on one `Model` against one thread doing the same
work, in one process, interleaved rounds (a benchmark, not a test).

    target/python-venv/bin/python crates/python/bench/threads.py [URDF] [--rounds 15] [--states 8000]

Each round computes the mass matrix and the bias (`nonlinear_effects`) at the same `--states`
random states, once on one thread and once split over `--threads` threads (one `Data` each),
as single calls and as batched calls of `--batch` states; the speed-up of a round is the
one-thread wall time over the threaded one, and the median over the rounds is printed with its
range. The machine's load average is printed too: the speed-up cannot exceed the idle cores.
"""

import argparse
import json
import os
import statistics
import threading
import time
from pathlib import Path

import numpy as np

import softgrasp

ROOT = Path(__file__).resolve().parents[3]


def work(model, data, q, v, batch):
    """H and h at every state of (q, v): one call per state, or per `batch` states."""
    if batch:
        for k in range(0, len(q), batch):
            model.mass_matrix(q[k : k + batch], data=data)
            model.nonlinear_effects(q[k : k + batch], v[k : k + batch], data=data)
    else:
        for qk, vk in zip(q, v):
            model.mass_matrix(qk, data=data)
            model.nonlinear_effects(qk, vk, data=data)


def wall_time(model, q, v, threads, batch):
    """Seconds for `threads` threads, each with its own Data, to share the states."""
    datas = [model.create_data() for _ in range(threads)]
    parts = np.array_split(np.arange(len(q)), threads)
    start = threading.Barrier(threads + 1)

    def run(data, idx):
        start.wait()
        work(model, data, q[idx], v[idx], batch)

    pool = [threading.Thread(target=run, args=(d, i)) for d, i in zip(datas, parts)]
    for t in pool:
        t.start()
    start.wait()
    began = time.perf_counter()
    for t in pool:
        t.join()
    return time.perf_counter() - began


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("urdf", nargs="?", default=str(ROOT / "robots" / "paper_hand_arm.urdf"))
    ap.add_argument("--rounds", type=int, default=15)
    ap.add_argument("--states", type=int, default=8000)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--batch", type=int, default=100)
    args = ap.parse_args()

    model = softgrasp.Model.from_urdf(args.urdf)
    rng = np.random.default_rng(1)
    q = rng.uniform(-1.0, 1.0, (args.states, model.nq))
    v = rng.uniform(-1.0, 1.0, (args.states, model.nv))
    out = {
        "urdf": os.path.relpath(args.urdf, ROOT),
        "nv": model.nv,
        "states": args.states,
        "threads": args.threads,
        "rounds": args.rounds,
        "load_average_before": os.getloadavg()[0],
    }
    for label, batch in (("single_calls", 0), (f"batches_of_{args.batch}", args.batch)):
        one, many, speedup = [], [], []
        for _ in range(args.rounds):
            a = wall_time(model, q, v, 1, batch)
            b = wall_time(model, q, v, args.threads, batch)
            one.append(a)
            many.append(b)
            speedup.append(a / b)
        out[label] = {
            "one_thread_s": statistics.median(one),
            "threaded_s": statistics.median(many),
            "speedup_median": statistics.median(speedup),
            "speedup_min_max": [min(speedup), max(speedup)],
            "per_state_one_thread_us": statistics.median(one) / args.states * 1e6,
        }
    out["load_average_after"] = os.getloadavg()[0]
    print(json.dumps(out, indent=2))


if __name__ == "__main__":
    main()
