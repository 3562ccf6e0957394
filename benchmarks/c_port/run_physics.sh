#!/bin/sh
# Build the C port of the serial physics kernel (advance_robot) and compare it with
# minibots' numba kernel on one thread: speed and bit-identical final states.
# usage (from the repository root, after make install): benchmarks/c_port/run_physics.sh [STEPS]
# (default 100000 steps: 1 s of robot time at dt 1e-5)
set -e
here=$(dirname "$0")
build=$(mktemp -d)
trap 'rm -rf "$build"' EXIT
flags="-O3 -march=native -ffp-contract=off -Wall"
gcc $flags -o "$build/physics" "$here/physics.c" -lm
.venv/bin/python "$here/compare_physics.py" "$build/physics" --steps "${1:-100000}"
