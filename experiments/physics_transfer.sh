#!/usr/bin/env bash
# Table 2 under the robot's dynamics (physics.md 9, cell moves): the paper-budget double-Q
# policies of experiments/results/paper/table2, tested greedily on grid, surrogate and ode.
#   bash experiments/physics_transfer.sh [SCENARIO ...]          (default: a b c d e f)
# The compact paper results keep no Q tables, so each scenario's 20 runs are retrained
# first from the cell's committed config (bit for bit: transfer_table.py checks every
# run's final test against the committed one) into RUNS/<scenario> (runs/transfer).
# A test whose CSV is in OUT is not run again (delete the CSV to redo it): the table grows
# over sessions, and a new surrogate calibration needs only the surrogate tests redone.
# Environment: RUNS, OUT (experiments/results/physics_transfer), SURROGATE_EPISODES (1000
# per run), ODE_EPISODES (5 per run; an ode episode of four robots costs about half a
# minute of 2 cores), ODE_DT (the ode test's robot.solver.dt_s, 2.5e-5: speeds within
# 0.5 % of dt = 1e-5; the shipped move calibration was measured at it), MINIBOTS and PYTHON
# (.venv's minibots and python; one executable each, e.g. a wrapper script that puts a
# worktree of a fixed commit on PYTHONPATH, so edits elsewhere cannot change a long test).
set -euo pipefail
cd "$(dirname "$0")/.."
MB=${MINIBOTS:-.venv/bin/minibots}
RUNS=${RUNS:-runs/transfer}
OUT=${OUT:-experiments/results/physics_transfer}
PAPER=experiments/results/paper/table2/cells
if [ $# -gt 0 ]; then SCENARIOS=("$@"); else SCENARIOS=(a b c d e f); fi
mkdir -p "$OUT" "$RUNS"
missing() { [ ! -f "$OUT/$1_$s.csv" ]; }   # model $1's test of scenario $s is not done
for s in "${SCENARIOS[@]}"; do
  cfg="$PAPER/algorithm=double,scenario=$s/config.yaml"
  run="$RUNS/$s"
  if ! missing grid && ! missing surrogate && ! missing ode; then
    echo "== $s: done"
  elif [ -f "$run/checkpoint.npz" ]; then
    echo "== $s: train (resumed) $(date +%T)"
    "$MB" train --resume "$run" --quiet
  elif [ ! -f "$run/tables.npz" ]; then
    echo "== $s: train $(date +%T)"
    "$MB" train --config "$cfg" --out "$run" --quiet
  fi
  if missing grid; then
    echo "== $s: grid test $(date +%T)"
    "$MB" evaluate --run "$run" --out "$OUT/grid_$s.csv" --record 4 --overwrite > /dev/null
  fi
  if missing surrogate; then
    echo "== $s: surrogate test $(date +%T)"
    "$MB" evaluate --run "$run" --motion surrogate --episodes "${SURROGATE_EPISODES:-1000}" \
      --record 4 --overwrite --out "$OUT/surrogate_$s.csv" > /dev/null
  fi
  if missing ode; then
    echo "== $s: ode test $(date +%T)"
    "$MB" evaluate --run "$run" --motion ode --episodes "${ODE_EPISODES:-5}" \
      --set "robot.solver.dt_s=${ODE_DT:-2.5e-5}" --record 2 --overwrite \
      --out "$OUT/ode_$s.csv" > /dev/null
  fi
  [ -d "$run" ] || continue   # tested elsewhere: the CSVs only
  for m in grid surrogate ode; do
    n=2; [ "$m" = ode ] && [ "${ODE_EPISODES:-5}" -lt 2 ] && n=1
    "$MB" plot trajectories "$run" --motion "$m" --episodes "$n" \
      --out "$OUT/trajectories_${s}_$m.png" > /dev/null
  done
  [ "$s" = f ] && "$MB" plot animate "$run" --motion ode --episode first-success \
    --out "$OUT/scenario_f_ode.gif" > /dev/null || true
done
"${PYTHON:-.venv/bin/python}" experiments/transfer_table.py "$OUT" --readme
