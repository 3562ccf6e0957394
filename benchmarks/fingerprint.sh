#!/usr/bin/env bash
# Hashes of what a kernel change must leave bit for bit the same: tiny grid trainings in
# every reading (tables, curves, test CSVs, recorded episodes) and the motion models (a
# surrogate test, a surrogate training, an ode test); issue 21's check, extended to every
# reading on 2026-12-18 (4491e6e). Run it for two checkouts and diff:
#   bash benchmarks/fingerprint.sh CHECKOUT OUT > CHECKOUT.txt   (about 4 minutes)
set -euo pipefail
code=$(cd "$1" && pwd); out=$2; rm -rf "$out"; mkdir -p "$out"; out=$(cd "$out" && pwd)
py=$(cd "$(dirname "$0")/.." && pwd)/.venv/bin/python
cd "$code"   # python puts the working directory first on sys.path: another checkout's
             # minibots/ there would shadow PYTHONPATH
mb() { PYTHONPATH=$code $py -c 'from minibots.cli import app; app()' "$@" > /dev/null; }
common=(--set train.runs=2 --set train.episodes=6000 --set train.epsilon.every=30
        --set eval.episodes=100 -q)
k=0
while read -r cfg extra; do
  k=$((k+1))
  mb train --config "$code/configs/$cfg" "${common[@]}" $extra --out "$out/r$k"
  mb evaluate --run "$out/r$k" --out "$out/r$k.csv" --episodes 100 --per-run "$out/r${k}_runs.csv" -q
done <<'LIST'
scenario_f.yaml
scenario_c.yaml --set env.move_order=sequential
scenario_e.yaml --set env.parked_obstacles=false
scenario_b.yaml --set algorithm=single --set reward.gradient=old
scenario_d.yaml --set algorithm=double_paper --set train.truncation=bootstrap
scenario_a.yaml --set reward.step_cost=per_step --set train.discount=per_cm
scenario_f.yaml --set env.goal_obstacles=false --set env.move_order=sequential --set env.parked_obstacles=false
single.yaml
single.yaml --set algorithm=single
LIST
mb train --config "$code/configs/scenario_a.yaml" --set train.runs=2 --set train.episodes=20000 \
  --set train.epsilon.every=20 --out "$out/m" -q
mb evaluate --run "$out/m" --out "$out/m_surrogate.csv" --motion surrogate --episodes 50 -q
mb evaluate --run "$out/m" --out "$out/m_ode.csv" --motion ode --episodes 1 --set robot.solver.dt_s=5e-5 -q
mb train --config "$code/configs/scenario_a.yaml" --set train.runs=2 --set train.episodes=300 \
  --set train.epsilon.every=3 --set motion.model=surrogate --out "$out/s" -q
$py - "$out" <<'PY'
import hashlib, pathlib, sys
import numpy as np
out = pathlib.Path(sys.argv[1])
digest = lambda b: hashlib.sha256(b).hexdigest()[:12]   # noqa: E731
for run in sorted(p for p in out.iterdir() if p.is_dir()):
    tables = np.load(run / "tables.npz")
    parts = [digest(np.ascontiguousarray(tables[k]).tobytes()) for k in sorted(tables.files)]
    parts += [digest((run / f).read_bytes()) for f in ("curve.csv", "test_episodes.npz")
              if (run / f).exists()]
    print(run.name, *parts)
for csv in sorted(out.glob("*.csv")):   # the run folder's path is a column: left out
    print(csv.name, digest(csv.read_text().replace(str(out), "OUT").encode()))
PY
