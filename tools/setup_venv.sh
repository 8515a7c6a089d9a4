#!/bin/sh
# Dev-only: installs the Pinocchio comparison environment into .venv/ of the repository
# (ignored by git) and builds the C++ kernel timer there.
#
#   sh tools/setup_venv.sh          # ~3 minutes once per machine (pip + ~1.5 min of g++)
#
# Result: .venv/bin/python with pin, example-robot-data and numpy; .venv/pin_timings.
# Rerunning is cheap: pip skips what is installed, the timer is rebuilt only when its
# source is newer. Needs python3 (with venv) and g++.
set -eu
ROOT=$(cd "$(dirname "$0")/.." && pwd)
VENV=$ROOT/.venv
[ -x "$VENV/bin/python" ] || python3 -m venv "$VENV"
"$VENV/bin/pip" install --quiet --disable-pip-version-check \
  pin example-robot-data numpy cmeel-urdfdom-headers cmeel-eigen
# The wheels put Pinocchio's headers and libraries under site-packages/cmeel.prefix.
PREFIX=$("$VENV/bin/python" -c 'import cmeel, sys; print(cmeel.__path__[0])' 2>/dev/null || true)
[ -d "${PREFIX:-}/include/pinocchio" ] || \
  PREFIX=$("$VENV/bin/python" -c 'import sysconfig; print(sysconfig.get_paths()["purelib"])')/cmeel.prefix
[ -d "$PREFIX/include/pinocchio" ] || { echo "setup_venv: no Pinocchio headers under $PREFIX" >&2; exit 1; }
SRC=$ROOT/tools/pin_timings.cpp
OUT=$VENV/pin_timings
if [ ! -x "$OUT" ] || [ "$SRC" -nt "$OUT" ]; then
  echo "setup_venv: building $OUT (g++ -O3, ~1.5 min)" >&2
  # No -march: the shipped URDF parser's ABI needs the default flags (and so the softgrasp
  # build it is compared with uses none either).
  g++ -O3 -DNDEBUG -std=c++17 \
    -DBOOST_MPL_LIMIT_LIST_SIZE=30 -DBOOST_MPL_LIMIT_VECTOR_SIZE=30 \
    -DBOOST_MPL_CFG_NO_PREPROCESSED_HEADERS -DBOOST_FUSION_INVOKE_MAX_ARITY=12 \
    -DPINOCCHIO_WITH_URDFDOM -DPINOCCHIO_URDFDOM_HEADERS_MAJOR_VERSION=3 \
    -DPINOCCHIO_URDFDOM_HEADERS_MINOR_VERSION=0 -DPINOCCHIO_URDFDOM_HEADERS_PATCH_VERSION=0 \
    -I"$PREFIX/include" -I"$PREFIX/include/eigen3" -I"$PREFIX/include/urdfdom_headers" \
    -I"$PREFIX/include/urdfdom" \
    "$SRC" -o "$OUT" -L"$PREFIX/lib" -lpinocchio_default -lpinocchio_parsers \
    -lurdfdom_model -Wl,-rpath,"$PREFIX/lib"
fi
echo "setup_venv: ready: $VENV/bin/python, $OUT" >&2
