#!/usr/bin/env bash
# Bring what experiments/long_runs.sh finished in SOURCE (its worktree) into this checkout,
# then regenerate the tables that read it:
#   bash experiments/collect_long.sh ../long
# The sweeps' runs go through collect_paper.py (copied, re-hashed, cells assembled: the
# readings from long_runs.sh's worktree of their commit, beside SOURCE; Table 2's a-e in the
# best f reading once its sweep file is written from them, as long_runs.sh does); the
# run files physics_transfer.py and metric_readings.py wrote in SOURCE (those git sees as
# new or changed there) are copied over, and metric_readings.py's Q tables (git-ignored),
# which a later long_runs.sh takes from here. Review, then commit.
set -euo pipefail
src=$(cd "${1:?usage: collect_long.sh SOURCE}" && pwd)
cd "$(dirname "$0")/.."
PY=${PYTHON:-.venv/bin/python}
readings=$(sed -n 's/^READINGS_COMMIT=//p' experiments/long_runs.sh)
collect() {   # collect DIR SWEEP: the sweep's finished runs in DIR, if it has any
  if [ -d "$1/experiments/results/$2/cells" ]; then
    "$PY" experiments/collect_paper.py "$1" "$2"
  fi
}
collect "$(dirname "$src")/readings-$readings" paper/readings
# the sweep file of the best f reading, written here as long_runs.sh wrote it there
if [ -f "$src/experiments/table2_best_reading.yaml" ]; then
  "$PY" experiments/readings_paper_table.py --best-sweep
  collect "$src" paper/best_reading
fi
collect "$src" scaling
# the scaling cells trained longer, round by round, once each round's sweep file is
# written here as long_runs.sh wrote it there
for round in "2 scaling_extended" "4 scaling_extended_4x"; do
  set -- $round
  if [ -f "$src/experiments/$2.yaml" ]; then
    "$PY" experiments/scaling_table.py --extend-sweep "$1"
    collect "$src" "$2"
  fi
done
copied=0
while IFS= read -r f; do
  mkdir -p "$(dirname "$f")"
  cp "$src/$f" "$f"
  copied=$((copied + 1))
done < <(git -C "$src" ls-files --modified --others --exclude-standard -- \
           'experiments/results/physics_transfer/runs/*/run-*.json' \
           'experiments/results/paper/metric_readings/*/run-*.json' | sort -u)
echo "physics_transfer / metric_readings: $copied run files copied"
# metric_readings.py's Q tables (git-ignored), for a later long_runs.sh's stage 5
tables=0
while IFS= read -r f; do
  if [ ! -e "$f" ]; then cp "$src/$f" "$f"; tables=$((tables + 1)); fi
done < <(cd "$src" && find experiments/results/paper/metric_readings -name 'run-*.tables.npy' \
           2>/dev/null | sort)
echo "metric_readings: $tables Q tables copied (git-ignored)"
"$PY" experiments/readings_paper_table.py --readme
"$PY" experiments/transfer_table.py --readme > /dev/null
if [ -d experiments/results/scaling/cells ]; then
  "$PY" experiments/scaling_table.py --readme
fi
git status --short experiments README.md
