#!/usr/bin/env bash
# Policies on the real dynamics: train Table 2's scenarios on the grid
# (experiments/physics_transfer.yaml), then test every policy greedily on grid, surrogate
# and ode, side by side, with trajectory plots of the physical robots.
#   bash experiments/physics_transfer.sh [RUNS_DIR]          (default runs/transfer)
# Environment: PROFILE (quick), TRANSFER_ODE_EPISODES (10 per run; the ode test dominates
# the cost: about 0.06 s of CPU per robot and decision at dt = 1e-5 with speed noise, and a
# truncated episode lasts TRANSFER_MAX_DECISIONS (600) decisions), TRANSFER_ODE_DT (the ode
# test's robot.solver.dt_s, 2e-5: half the cost, speeds within 0.3 % of dt = 1e-5, see
# tests/test_physics.py::test_coarse_dt_changes_speeds_by_less_than_one_percent),
# OUT (RUNS_DIR/results).
set -euo pipefail
cd "$(dirname "$0")/.."
MB=${MINIBOTS:-.venv/bin/minibots}
RUNS=${1:-runs/transfer}
OUT=${OUT:-$RUNS/results}
ODE_EPISODES=${TRANSFER_ODE_EPISODES:-10}
LIMIT=(--set "motion.max_decisions=${TRANSFER_MAX_DECISIONS:-600}")
ODE_DT=(--set "robot.solver.dt_s=${TRANSFER_ODE_DT:-2e-5}")
mkdir -p "$OUT"
"$MB" sweep --config experiments/physics_transfer.yaml --out "$RUNS" \
  --profile "${PROFILE:-quick}" --quiet
dirs=()
for s in a b c d e f; do dirs+=(--run "$RUNS/cells/algorithm=double,scenario=$s/run"); done
"$MB" evaluate "${dirs[@]}" --out "$OUT/transfer_grid.csv" --record 4 --overwrite \
  > /dev/null
"$MB" evaluate "${dirs[@]}" --motion surrogate "${LIMIT[@]}" --record 4 --overwrite \
  --out "$OUT/transfer_surrogate.csv" > /dev/null
"$MB" evaluate "${dirs[@]}" --motion ode --episodes "$ODE_EPISODES" "${LIMIT[@]}" "${ODE_DT[@]}" --record 4 --overwrite \
  --out "$OUT/transfer_ode.csv" > /dev/null
for s in a c f; do
  for m in grid surrogate ode; do
    n=2; [ "$m" = ode ] && [ "$ODE_EPISODES" -lt 2 ] && n=$ODE_EPISODES
    "$MB" plot trajectories "$RUNS/cells/algorithm=double,scenario=$s/run" --motion "$m" \
      --episodes "$n" --out "$OUT/transfer_${s}_$m.png" > /dev/null
  done
done
"${PYTHON:-.venv/bin/python}" - "$OUT" <<'PY'
import csv, sys
from pathlib import Path
out = Path(sys.argv[1])
rows = {m: {r["scenario"]: r for r in csv.DictReader(open(out / f"transfer_{m}.csv"))}
        for m in ("grid", "surrogate", "ode")}
def pm(r, key, digits=1):
    m, s = r.get(f"{key}_mean", ""), r.get(f"{key}_std", "")
    return "-" if m == "" else f"{float(m):.{digits}f} ± {float(s):.{digits}f}"
lines = ["| scenario | success (%) grid | surrogate | ode | path (cm) grid | surrogate | ode "
         "| time to goal (s) surrogate | ode | test episodes per run grid / surrogate / ode |",
         "|---|---|---|---|---|---|---|---|---|---|"]
for s in rows["grid"]:
    g, u, o = (rows[m].get(s, {}) for m in ("grid", "surrogate", "ode"))
    lines.append(f"| {s} | {pm(g, 'success_rate')} | {pm(u, 'success_rate')} | "
                 f"{pm(o, 'success_rate')} | {pm(g, 'path_length', 2)} | "
                 f"{pm(u, 'path_length', 2)} | {pm(o, 'path_length', 2)} | "
                 f"{pm(u, 'time_to_goal_s')} | {pm(o, 'time_to_goal_s')} | "
                 f"{g.get('test_episodes')} / {u.get('test_episodes')} / "
                 f"{o.get('test_episodes')} |")
(out / "transfer.md").write_text("\n".join(lines) + "\n")
print("\n".join(lines))
PY
echo "wrote $OUT"
