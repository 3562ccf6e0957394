#!/usr/bin/env bash
# Regenerate every quick-profile result in experiments/results/ (make reproduce).
# Sweeps go to runs/experiments/ (not committed) and resume if interrupted. PROFILE=paper
# runs the paper's budgets instead (many hours): its sweeps are the committed results,
# experiments/results/paper/<sweep>/ (compact results; the Q tables stay on the machine),
# and a rerun trains only the runs whose compact result is not there yet.
# SWEEPS_ONLY=1 trains and stops before the tables and figures; FIGURES_ONLY=1 trains
# nothing and makes the tables and figures of every sweep whose cells are all done.
set -euo pipefail
cd "$(dirname "$0")/.."
MB=${MINIBOTS:-.venv/bin/minibots}
PROFILE=${PROFILE:-quick}
if [ "$PROFILE" = paper ]; then
  RUNS=experiments/results/paper OUT=experiments/results/paper
  SWEEPS=(table2 fig5_single table2_unparked fig7_kc)
else
  RUNS=runs/experiments$([ "$PROFILE" = quick ] || echo "-$PROFILE")
  OUT=$([ "$PROFILE" = quick ] && echo experiments/results || echo "$RUNS/results")
  SWEEPS=(table2 fig7_kc fig5_single readings)
fi
mkdir -p "$OUT"
cell() { echo "$RUNS/$1/cells/$2/run"; }

# A sweep is complete when every cell has its aggregated run directory.
complete() {
  local cells=("$RUNS/$1"/cells/*/)
  [ -d "${cells[0]}" ] || return 1
  for c in "${cells[@]}"; do [ -f "$c/run/summary.json" ] || return 1; done
}

for sweep in "${SWEEPS[@]}"; do
  [ "${FIGURES_ONLY:-0}" = 1 ] && break
  echo "== $sweep ($PROFILE)"
  start=$SECONDS
  "$MB" sweep --config "experiments/$sweep.yaml" --out "$RUNS/$sweep" --profile "$PROFILE" \
    --quiet
  echo "   $sweep: $((SECONDS - start)) s"
done
[ "${SWEEPS_ONLY:-0}" = 1 ] && exit 0

if complete table2; then
# Table 2 (both readings of success and path) and the failure breakdown.
t2=()
for s in a b c d e f; do
  for a in double single; do t2+=(--run "$(cell table2 "algorithm=$a,scenario=$s")"); done
done
"$MB" evaluate "${t2[@]}" --out "$OUT/table2.csv" --markdown "$OUT/table2_strict.md" \
  --per-run "$OUT/table2_runs.csv" --record 10 --overwrite > /dev/null
"$MB" evaluate "${t2[@]}" --out "$OUT/table2.csv" --markdown "$OUT/table2_paper_metrics.md" \
  --metrics paper --record 0 --overwrite > /dev/null
# The README's picture: a successful recorded test episode (else the first) of scenario f.
"$MB" plot animate "$(cell table2 algorithm=double,scenario=f)" --episode first-success \
  --out "$OUT/scenario_f.gif"
# Figs 8/9 (learning curves), 6/10 (trajectories), 11 (nearest-neighbour distance).
for s in c f; do
  "$MB" plot curves "$(cell table2 "algorithm=double,scenario=$s")" \
    "$(cell table2 "algorithm=single,scenario=$s")" --out "$OUT/curves_$s.png"
  "$MB" plot trajectories "$(cell table2 "algorithm=double,scenario=$s")" --episodes 3 \
    --out "$OUT/trajectories_$s.png"
done
d=()
for s in a b c d e f; do d+=("$(cell table2 "algorithm=double,scenario=$s")" --label "$s"); done
"$MB" plot curves "${d[@]}" --out "$OUT/curves_double.png"
"$MB" plot neighbours "$(cell table2 algorithm=double,scenario=c)" \
  "$(cell table2 algorithm=double,scenario=f)" --out "$OUT/neighbours_c_f.png"
fi
if complete fig7_kc; then
# Fig 7 (k, c study).
[ "$RUNS" = "$OUT" ] || cp "$RUNS/fig7_kc/sweep.csv" "$OUT/fig7_kc.csv"
"$MB" plot sweep "$RUNS/fig7_kc/sweep.csv" --out "$OUT/fig7_kc.png"
fi
if complete fig5_single; then
# Fig 5 (single robot).
"$MB" evaluate --run "$(cell fig5_single algorithm=double)" --run "$(cell fig5_single algorithm=single)" \
  --out "$OUT/fig5_single.csv" --markdown "$OUT/fig5_single.md" --record 10 --overwrite > /dev/null
"$MB" plot curves "$(cell fig5_single algorithm=double)" "$(cell fig5_single algorithm=single)" \
  --out "$OUT/fig5_single.png"
"$MB" plot trajectories "$(cell fig5_single algorithm=double)" --episodes 5 \
  --out "$OUT/fig5_trajectories.png"
fi
if complete readings; then
# The readings study.
cp "$RUNS/readings/sweep.csv" "$OUT/readings.csv"
"${PYTHON:-.venv/bin/python}" experiments/readings_table.py "$OUT/readings.csv" > "$OUT/readings.md"
fi
# The README shows the quick Table 2 between its table2 markers.
if [ "$PROFILE" = quick ]; then
  "${PYTHON:-.venv/bin/python}" - "$OUT/table2_strict.md" README.md <<'PY'
import re, sys
table = open(sys.argv[1]).read().split("\n\n**Test episodes")[0].strip()
readme = open(sys.argv[2]).read()
block = f"<!-- table2 (written by make reproduce) -->\n{table}\n<!-- /table2 -->"
new = re.sub(r"<!-- table2 .*?<!-- /table2 -->", lambda m: block, readme, flags=re.S)
open(sys.argv[2], "w").write(new)
PY
fi
echo "wrote $OUT"
