#!/bin/sh
# Build the C port of the grid training kernel (plain, and with the AVX argmax) and compare
# it with minibots' numba kernel on one thread: speed and bit-identical Q tables.
# usage (from the repository root, after make install): benchmarks/c_port/run.sh [EPISODES]
set -e
here=$(dirname "$0")
build=$(mktemp -d)
trap 'rm -rf "$build"' EXIT
flags="-O3 -march=native -ffp-contract=off -Wall"
gcc $flags -o "$build/c_scalar" "$here/grid.c" -lm
gcc $flags -DSIMD_ARGMAX -o "$build/c_avx_argmax" "$here/grid.c" -lm
.venv/bin/python "$here/compare.py" "$build/c_scalar" "$build/c_avx_argmax" --episodes "${1:-200000}"
