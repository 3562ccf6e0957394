#!/usr/bin/env bash
# The long computations, one after another, each resuming from the result files already
# there (run it again after any stop). Start it in a worktree of a fixed commit, niced,
# with the main checkout's venv:
#   git worktree add ../long HEAD && cd ../long
#   nohup nice -n 19 bash experiments/long_runs.sh > ../long.log 2>&1 &
# and bring what finished into the main checkout with experiments/collect_long.sh ../long
# (experiments/README.md, "The paper computation, over several sittings"):
#   1. paper/readings   f reading by reading at the paper's budget   (about 3 CPU h left
#                        on 2026-12-24)
#   2. best reading      Table 2's a-e in the f reading nearest the paper, once every
#                        reading is complete (about 1 CPU h)
#   3. metric readings   Table 2's 240 runs trained again, one at a time (about 2 CPU h)
#   4. scaling           the ring family, 1-8 robots, then the cells not at their plateau
#                        at twice the budget (scaling_table.py --extend-sweep); the 280
#                        runs took 7.1 CPU h (2026-12-24), the extension's 80 about 7
#   5. physics transfer  Table 2 under the dynamics, ode 20 episodes per run (about 6 CPU
#                        h), then the policies of b, d, f trained on under the surrogate
#                        with their tests (about 16 CPU h in all
#                        when stage 3 left its tables in this checkout or the main one:
#                        f's 10,000,000 episodes take about 12 CPU min per run)
# Cheaper stages first, so that each finished stage completes the results that read it.
# STAGES="2 3" runs only those.
set -euo pipefail
cd "$(dirname "$0")/.."
PY=${PYTHON:-$(cd ../main && pwd)/.venv/bin/python}
export PYTHONPATH=$PWD   # this checkout's code, whatever the venv has installed
mb() { "$PY" -c 'from minibots.cli import app; app()' "$@"; }
stage() { echo "== $(date -u +%Y-%m-%dT%H:%M:%SZ) stage $1: $2 ($(git rev-parse --short HEAD))"; }
wants() { [[ " ${STAGES:-1 2 3 4 5} " == *" $1 "* ]]; }
READINGS_COMMIT=f51e577
wt=$(cd .. && pwd)/readings-$READINGS_COMMIT   # the readings' worktree

if wants 1; then
  # Every run of the readings comes from one kernel version, that of the commit the
  # computation started from (READINGS_COMMIT), in a worktree of its own beside this one;
  # the runs committed since are copied in first, so it resumes where it stopped.
  stage 1 "f readings (experiments/readings_paper.yaml, at $READINGS_COMMIT)"
  [ -d "$wt" ] || git worktree add --detach "$wt" "$READINGS_COMMIT"
  mkdir -p "$wt/experiments/results/paper/readings"
  cp -rn experiments/results/paper/readings/. "$wt/experiments/results/paper/readings/"
  (cd "$wt" && PYTHONPATH="$wt" "$PY" -c 'from minibots.cli import app; app()' sweep \
    --config experiments/readings_paper.yaml --out experiments/results/paper/readings \
    --profile paper --workers 2)
fi
if wants 2; then
  # the readings' runs into this checkout, where the best reading is chosen from them
  stage 2 "Table 2's a-e in the best f reading (experiments/readings_paper_table.py --best-sweep)"
  mkdir -p experiments/results/paper/readings/cells
  cp -rn "$wt/experiments/results/paper/readings/cells/." experiments/results/paper/readings/cells/
  if "$PY" experiments/readings_paper_table.py --best-sweep; then
    mb sweep --config experiments/table2_best_reading.yaml \
      --out experiments/results/paper/best_reading --profile paper --workers 2
  fi
fi
if wants 3; then
  stage 3 "metric readings of Table 2's runs (experiments/metric_readings.py)"
  "$PY" experiments/metric_readings.py --workers 2
fi
if wants 4; then
  stage 4 "scaling (experiments/scaling.yaml)"
  mb sweep --config experiments/scaling.yaml --out experiments/results/scaling \
    --profile paper --workers 2
  # the cells whose curve had not reached its plateau, at twice the budget
  if "$PY" experiments/scaling_table.py --extend-sweep; then
    mb sweep --config experiments/scaling_extended.yaml \
      --out experiments/results/scaling_extended --profile paper --workers 2
  fi
fi
if wants 5; then
  stage 5 "Table 2 under the dynamics (experiments/physics_transfer.py)"
  # the Q tables stage 3 left (git-ignored), from the main checkout if collect_long.sh
  # brought them there: physics_transfer.py then need not train those runs again
  main_tables=$(cd .. && pwd)/main/experiments/results/paper/metric_readings
  if [ -d "$main_tables" ] && [ "$main_tables" != "$PWD/experiments/results/paper/metric_readings" ]; then
    (cd "$main_tables" && find . -name 'run-*.tables.npy') | while IFS= read -r f; do
      [ -e "experiments/results/paper/metric_readings/$f" ] ||
        cp "$main_tables/$f" "experiments/results/paper/metric_readings/$f"
    done
  fi
  # every grid policy's ode column first (issue-sized: Table 2 under ode, 20 x 20), then
  # the policies trained on under the surrogate, with their tests
  "$PY" experiments/physics_transfer.py c a b d e f --ode-episodes 20 --workers 2 --no-dynamics
  "$PY" experiments/physics_transfer.py c a b d e f --ode-episodes 20 --workers 2
fi
echo "== $(date -u +%Y-%m-%dT%H:%M:%SZ) done"
