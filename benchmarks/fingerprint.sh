#!/usr/bin/env bash
# Fingerprints of a checkout's results, to show a refactoring changes none (issue 21):
# small grid and surrogate trainings and grid / surrogate / ode tests of the code in
# CODE_DIR; prints a hash of every Q table, learning curve and test CSV. Compare two
# checkouts (e.g. a worktree of the commit before and this one):
#   bash benchmarks/fingerprint.sh ../before /tmp/fp_before > before.txt
#   bash benchmarks/fingerprint.sh . /tmp/fp_after > after.txt
#   diff <(tail -12 before.txt) <(tail -12 after.txt)
# The CSVs name their run directory: they are hashed with OUT_DIR written as OUT.
set -euo pipefail
code=$(cd "$1" && pwd); out=$2; rm -rf "$out"; mkdir -p "$out"
py=${PYTHON:-$(pwd)/.venv/bin/python}
mb() { PYTHONPATH=$code "$py" -c 'from minibots.cli import app; app()' "$@"; }
cfg=$code/configs/defaults.yaml
mb train --config "$cfg" --set scenario=c --set train.runs=2 --set train.episodes=20000 \
  --set train.epsilon.every=200 --out "$out/grid" -q
mb train --config "$cfg" --set scenario=a --set train.runs=2 --set train.episodes=3000 \
  --set train.epsilon.every=30 --set motion.model=surrogate --out "$out/sur" -q
mb evaluate --run "$out/grid" --out "$out/grid.csv" --episodes 200 --per-run "$out/grid_runs.csv"
mb evaluate --run "$out/grid" --out "$out/grid_sur.csv" --motion surrogate --episodes 50 \
  --per-run "$out/grid_sur_runs.csv" -q
mb evaluate --run "$out/sur" --out "$out/sur.csv" --motion surrogate --episodes 20 -q
mb evaluate --run "$out/grid" --out "$out/grid_ode.csv" --motion ode --episodes 1 \
  --set robot.solver.dt_s=5e-5 -q
"$py" - "$out" <<'PY'
import hashlib, pathlib, sys
import numpy as np
out = pathlib.Path(sys.argv[1])
for d in ("grid", "sur"):
    with np.load(out / d / "tables.npz") as z:
        for k in sorted(z.files):
            print(d, k, hashlib.sha256(np.ascontiguousarray(z[k]).tobytes()).hexdigest()[:16])
for f in sorted(out.glob("*.csv")) + sorted(out.glob("*/curve*.csv")):
    text = f.read_bytes().replace(str(out).encode(), b"OUT")
    print(f.relative_to(out), hashlib.sha256(text).hexdigest()[:16])
PY
