#!/usr/bin/env bash
# Training time of two or more checkouts on the same work, their runs alternating (how the
# per-count kernels were measured: benchmarks/README.md, "Kernel A/B"):
#   bash benchmarks/ab_train.sh CONFIG EPISODES EVERY REPS CHECKOUT... [-- --set KEY=VALUE ...]
# e.g. bash benchmarks/ab_train.sh configs/single.yaml 5000000 500 3 . ../old -- --set algorithm=single
# THREADS (default 1) is NUMBA_NUM_THREADS, RUNS (default 1) train.runs. Each checkout
# trains once untimed first (its kernels compiled or loaded). Prints each run's
# train_seconds (kernels ready, final test excluded) and robot-steps: equal robot-steps,
# the same work. Pause other work on the machine (kill -STOP) while it runs.
set -euo pipefail
config=$(cd "$(dirname "$1")" && pwd)/$(basename "$1"); episodes=$2 every=$3 reps=$4
shift 4
checkouts=()
while [ $# -gt 0 ] && [ "$1" != -- ]; do checkouts+=("$(cd "$1" && pwd)"); shift; done
[ $# -gt 0 ] && shift
extra=("$@")
py=$(cd "$(dirname "$0")/.." && pwd)/.venv/bin/python
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
cd "$tmp"   # the working directory comes first on sys.path: no checkout may sit there
train() {   # CHECKOUT OUT EPISODES
  PYTHONPATH=$1 NUMBA_NUM_THREADS=${THREADS:-1} "$py" -c 'from minibots.cli import app; app()' \
    train --config "$config" --out "$2" --set train.runs="${RUNS:-1}" --set train.episodes="$3" \
    --set train.epsilon.every="$every" --set eval.episodes=10 --set eval.curve_points=0 \
    ${extra[@]+"${extra[@]}"} -q > /dev/null
}
for co in "${checkouts[@]}"; do train "$co" warm 1000; rm -rf warm; done
for _ in $(seq "$reps"); do
  for co in "${checkouts[@]}"; do
    train "$co" run "$episodes"
    "$py" -c 'import json, sys
d = json.load(open("run/summary.json"))
print("%s: train %.3f s, %s robot-steps" % (sys.argv[1], d["train_seconds"],
                                            format(d["robot_steps"], ",")))' "$co"
    rm -rf run
  done
done
