#!/usr/bin/env bash
# The transfer table's figures (experiments/results/physics_transfer): for each scenario,
# run 0 of its paper-budget double-Q cell trained again alone (bit for bit) into
# RUNS/<scenario>, then Fig 10-style trajectories of two greedy test episodes under the
# cell-move surrogate and under ode (cell moves at the default motion.cell_solver: fast),
# and for f the README's ode animation.
#   bash experiments/transfer_plots.sh [SCENARIO ...]     (default: a b c d e f)
# Environment: RUNS (runs/transfer), MINIBOTS (.venv/bin/minibots).
set -euo pipefail
cd "$(dirname "$0")/.."
MB=${MINIBOTS:-.venv/bin/minibots}
RUNS=${RUNS:-runs/transfer}
OUT=experiments/results/physics_transfer
PAPER=experiments/results/paper/table2/cells
if [ $# -gt 0 ]; then SCENARIOS=("$@"); else SCENARIOS=(a b c d e f); fi
for s in "${SCENARIOS[@]}"; do
  run="$RUNS/$s"
  [ -f "$run/tables.npz" ] || "$MB" train --config "$PAPER/algorithm=double,scenario=$s/config.yaml" \
    --runs 0 --out "$run" --overwrite --quiet > /dev/null
  "$MB" evaluate --run "$run" --motion surrogate --episodes 100 --record 4 \
    --out "$run/surrogate.csv" --overwrite > /dev/null
  "$MB" plot trajectories "$run" --motion surrogate --episodes 2 \
    --out "$OUT/trajectories_${s}_surrogate.png" > /dev/null
  "$MB" evaluate --run "$run" --motion ode --episodes 2 --record 2 \
    --out "$run/ode.csv" --overwrite > /dev/null
  "$MB" plot trajectories "$run" --motion ode --episodes 2 \
    --out "$OUT/trajectories_${s}_ode.png" > /dev/null
  if [ "$s" = f ]; then
    "$MB" plot animate "$run" --motion ode --episode first-success \
      --out "$OUT/scenario_f_ode.gif" > /dev/null
  fi
  echo "== $s: $(date +%T)"
done
