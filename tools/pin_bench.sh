#!/usr/bin/env bash
# Pinocchio's C++ kernels vs `softgrasp bench`, on the same URDF, in the same minute.
#
#   tools/pin_bench.sh URDF [URDF...]
#
# Runs .venv/pin_timings URDF (built by tools/setup_venv.sh) and `softgrasp bench --urdf URDF --json` alternately, RUNS times
# each (default 3), and prints per kernel the median over the runs of each tool's median ns per
# call, and the ratio softgrasp / pinocchio (< 1: softgrasp faster).
# Environment: PIN_TIMINGS (default <repo>/.venv/pin_timings), SOFTGRASP (default
# <repo>/target/release/softgrasp), RUNS (default 3). See tools/README.md for what each kernel
# computes on both sides. Exit 2 if a tool is missing (the other side's numbers still print).
set -u
HERE=$(cd "$(dirname "$0")" && pwd)
PIN_TIMINGS=${PIN_TIMINGS:-$HERE/../.venv/pin_timings}
SOFTGRASP=${SOFTGRASP:-$HERE/../target/release/softgrasp}
RUNS=${RUNS:-3}
PY=$(command -v python3) || { echo "pin_bench: python3 is needed to parse the outputs" >&2; exit 2; }

if [ $# -lt 1 ]; then
  echo "usage: $0 URDF [URDF...]" >&2
  exit 2
fi
status=0
have_pin=1; have_sg=1
[ -x "$PIN_TIMINGS" ] || { echo "pin_bench: $PIN_TIMINGS missing (build it: sh tools/setup_venv.sh)" >&2; have_pin=0; status=2; }
[ -x "$SOFTGRASP" ] || { echo "pin_bench: softgrasp binary missing at $SOFTGRASP (cargo build --release -p softgrasp-cli)" >&2; have_sg=0; status=2; }
[ $have_pin = 1 ] || [ $have_sg = 1 ] || exit 2

tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

for urdf in "$@"; do
  [ -f "$urdf" ] || { echo "pin_bench: no such URDF: $urdf" >&2; status=2; continue; }
  : >"$tmp/pin"; : >"$tmp/sg"
  for i in $(seq 1 "$RUNS"); do
    if [ $have_pin = 1 ]; then
      "$PIN_TIMINGS" "$urdf" >>"$tmp/pin" 2>>"$tmp/pin.err" || { echo "pin_bench: pin_timings failed on $urdf: $(tail -1 "$tmp/pin.err")" >&2; status=1; }
    fi
    if [ $have_sg = 1 ]; then
      { "$SOFTGRASP" bench --urdf "$urdf" --json; echo; } >>"$tmp/sg" 2>>"$tmp/sg.err" || { echo "pin_bench: softgrasp bench failed on $urdf: $(tail -1 "$tmp/sg.err")" >&2; status=1; }
    fi
  done
  "$PY" - "$urdf" "$tmp/pin" "$tmp/sg" "$RUNS" <<'EOF'
import json, re, statistics, sys
urdf, pin_path, sg_path, runs = sys.argv[1], sys.argv[2], sys.argv[3], sys.argv[4]
kernels = ["fk", "jacobians", "crba", "rnea", "aba"]
pin = {k: [] for k in kernels}
head = ""
for line in open(pin_path):
    m = re.match(r"^(\w+)_ns\s+([0-9.eE+-]+)\s*$", line)
    if m and m.group(1) in pin:
        pin[m.group(1)].append(float(m.group(2)))
    elif line.startswith("model "):
        head = line.split(" ", 2)[-1].strip()
sg = {k: [] for k in kernels}
sg_head = ""
for line in open(sg_path):
    line = line.strip()
    if not line:
        continue
    try:
        o = json.loads(line)
    except json.JSONDecodeError:
        continue
    sg_head = "nq=%s nv=%s" % (o.get("nq"), o.get("nv"))
    for k in kernels:
        v = o.get(k + "_ns")
        if isinstance(v, (int, float)):
            sg[k].append(float(v))
med = lambda xs: statistics.median(xs) if xs else None
print("%s  (pinocchio %s; softgrasp %s; median of %s runs each, alternated)" % (urdf, head or "-", sg_head or "-", runs))
print("%-10s %14s %14s %8s %10s   %s" % ("kernel", "pinocchio ns", "softgrasp ns", "ratio",
                                        "min-ratio", "runs: pinocchio | softgrasp"))
noisy = False
for k in kernels:
    p, s = med(pin[k]), med(sg[k])
    ratio = "%.2f" % (s / p) if p and s else "-"
    mratio = "%.2f" % (min(sg[k]) / min(pin[k])) if pin[k] and sg[k] else "-"
    fmt = lambda x: "%.1f" % x if x is not None else "-"
    runs_txt = " ".join("%.0f" % x for x in pin[k]) + " | " + " ".join("%.0f" % x for x in sg[k])
    for xs in (pin[k], sg[k]):
        if len(xs) > 1 and max(xs) > 1.25 * min(xs):
            noisy = True
            runs_txt += "  (spread > 25%)"
            break
    print("%-10s %14s %14s %8s %10s   %s" % (k, fmt(p), fmt(s), ratio, mratio, runs_txt))
print("ratio = softgrasp / pinocchio of the medians over runs; min-ratio = of the fastest runs.")
if noisy:
    print("warning: runs disagree by more than 25%: the machine was busy; rerun, or trust min-ratio.")
print()
EOF
done
exit $status
