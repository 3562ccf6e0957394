#!/usr/bin/env bash
# Bring what experiments/long_runs.sh finished in SOURCE (its worktree) into this checkout,
# then regenerate the tables that read it:
#   bash experiments/collect_long.sh ../long
# The sweeps' runs go through collect_paper.py (copied, re-hashed, cells assembled: the
# readings from long_runs.sh's worktree of their commit, beside SOURCE); the
# run files physics_transfer.py and metric_readings.py wrote in SOURCE since it was made
# (newer than its checkout of this script) are copied over. Review, then commit.
set -euo pipefail
src=$(cd "${1:?usage: collect_long.sh SOURCE}" && pwd)
cd "$(dirname "$0")/.."
PY=${PYTHON:-.venv/bin/python}
readings=$(sed -n 's/^READINGS_COMMIT=//p' experiments/long_runs.sh)
for where in "$(dirname "$src")/readings-$readings:paper/readings" "$src:scaling"; do
  dir=${where%%:*} sweep=${where##*:}
  if [ -d "$dir/experiments/results/$sweep/cells" ]; then
    "$PY" experiments/collect_paper.py "$dir" "$sweep"
  fi
done
copied=0
while IFS= read -r f; do
  mkdir -p "$(dirname "$f")"
  cp "$src/$f" "$f"
  copied=$((copied + 1))
done < <(cd "$src" && find experiments/results/physics_transfer/runs \
           experiments/results/paper/metric_readings -name 'run-*.json' \
           -newer experiments/long_runs.sh 2>/dev/null | sort)
echo "physics_transfer / metric_readings: $copied run files copied"
"$PY" experiments/readings_paper_table.py --readme
"$PY" experiments/transfer_table.py --readme > /dev/null
if [ -d experiments/results/scaling/cells ]; then
  "$PY" experiments/scaling_table.py --readme
fi
git status --short experiments README.md
