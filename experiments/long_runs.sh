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
#                        at twice the budget (scaling_table.py --extend-sweep 2); the 280
#                        runs took 7.1 CPU h (2026-12-24), the 2 x round's 80 7.4
#   5. ode columns       Table 2 under the dynamics, ode 20 episodes per run (about 6 CPU h)
#   6. scaling at 4 x    the extension's cells still rising at twice the budget, at four
#                        times it (scaling_table.py --extend-sweep 4; single Q about 6 CPU
#                        min per run, double Q 20-30 on the 40 cm board)
#   7. physics transfer  the policies of b, d, f trained on under the surrogate, with their
#                        tests (about 10 CPU h
#                        when stage 3 left its tables in this checkout or the main one:
#                        f's 10,000,000 episodes take about 12 CPU min per run)
# Cheaper stages first, so that each finished stage completes the results that read it.
# STAGES="2 3" runs only those; the default runs every one.
set -euo pipefail
cd "$(dirname "$0")/.."
PY=${PYTHON:-$(cd ../main && pwd)/.venv/bin/python}
export PYTHONPATH=$PWD   # this checkout's code, whatever the venv has installed
mb() { "$PY" -c 'from minibots.cli import app; app()' "$@"; }
stage() { echo "== $(date -u +%Y-%m-%dT%H:%M:%SZ) stage $1: $2 ($(git rev-parse --short HEAD))"; }
wants() { [[ " ${STAGES:-1 2 3 4 5 6 7} " == *" $1 "* ]]; }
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
extend() {   # extend FACTOR NAME: the scaling cells still rising, at FACTOR x the budget
  # (scaling_table.py's ROUNDS: experiments/NAME.yaml swept to experiments/results/NAME)
  if "$PY" experiments/scaling_table.py --extend-sweep "$1"; then
    mb sweep --config "experiments/$2.yaml" --out "experiments/results/$2" \
      --profile paper --workers 2
  fi
}
transfer() {   # the Q tables stage 3 left (git-ignored), from the main checkout if
  # collect_long.sh brought them there: physics_transfer.py then need not train those
  # runs again
  local main_tables
  main_tables=$(cd .. && pwd)/main/experiments/results/paper/metric_readings
  if [ -d "$main_tables" ] && [ "$main_tables" != "$PWD/experiments/results/paper/metric_readings" ]; then
    (cd "$main_tables" && find . -name 'run-*.tables.npy') | while IFS= read -r f; do
      [ -e "experiments/results/paper/metric_readings/$f" ] ||
        cp "$main_tables/$f" "experiments/results/paper/metric_readings/$f"
    done
  fi
  "$PY" experiments/physics_transfer.py c a b d e f --ode-episodes 20 --workers 2 "$@"
}
if wants 4; then
  stage 4 "scaling (experiments/scaling.yaml), then its cells not at their plateau at 2 x"
  mb sweep --config experiments/scaling.yaml --out experiments/results/scaling \
    --profile paper --workers 2
  extend 2 scaling_extended
fi
if wants 5; then
  stage 5 "Table 2 under the dynamics, every grid policy's ode column (physics_transfer.py)"
  transfer --no-dynamics
fi
if wants 6; then
  stage 6 "the scaling cells still rising at 2 x, at 4 x"
  extend 4 scaling_extended_4x
fi
if wants 7; then
  stage 7 "the policies trained on under the surrogate, with their tests (physics_transfer.py)"
  transfer
fi
echo "== $(date -u +%Y-%m-%dT%H:%M:%SZ) done"
