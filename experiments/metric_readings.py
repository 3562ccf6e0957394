"""The metric readings of Table 2's paper-budget runs, run by run (method.md section 8).

    python experiments/metric_readings.py [CELL_FILTER ...] [--workers 2] [--out DIR]

The compact results of experiments/results/paper/table2 were written before the greedy
test counted robots at their goal, joint steps and every robot's moves, and keep no Q
tables. So each run r of a cell is trained again alone from the cell's committed config
(one numba thread; the task fails unless its final test equals the committed one in every
committed key) and its final test row, metric readings included, written to
OUT/<cell>/run-<r>.json. A run that experiments/physics_transfer.py has retrained since
the metric readings exist (its grid row carries them, equal to the committed test) is
taken from there instead of trained again. Runs whose file exists are skipped, so the
computation resumes from the committed files. CELL_FILTER (e.g. ``algorithm=single``)
keeps the cells whose name contains every filter. A retrained double-Q run also leaves its
Q tables beside its file (run-<r>.tables.npy, never committed), from which
physics_transfer.py in the same checkout tests the run instead of training it again.
"""

from __future__ import annotations

import json
import sys
import time
from concurrent.futures import ProcessPoolExecutor, as_completed
from multiprocessing import get_context
from pathlib import Path

import script_args

ROOT = Path(__file__).resolve().parent
TABLE2 = ROOT / "results" / "paper" / "table2" / "cells"
TRANSFER = ROOT / "results" / "physics_transfer" / "runs"
OUT = ROOT / "results" / "paper" / "metric_readings"
METRIC_KEYS = ("robot_success_rate", "joint_steps", "all_path_steps")


def result_path(out: Path, cell: str, run: int) -> Path:
    return out / cell / f"run-{run:03d}.json"


def tables_path(out: Path, cell: str, run: int) -> Path:
    """Where a retrained double-Q run's Q tables stay on this machine (git ignores them)."""
    return out / cell / f"run-{run:03d}.tables.npy"


def committed(cell: str, run: int) -> dict:
    return json.loads((TABLE2 / cell / "runs" / f"run-{run:03d}.json").read_text())


def from_transfer(cell: str, run: int) -> dict | None:
    """physics_transfer's grid row of the run, if it has the metric readings."""
    from minibots.compact import same_test

    if "algorithm=double" not in cell:
        return None
    path = TRANSFER / cell.split("scenario=")[1] / f"run-{run:03d}.json"
    if not path.is_file():
        return None
    doc = json.loads(path.read_text())
    grid = doc.get("grid", {})
    if not all(k in grid for k in METRIC_KEYS) or not same_test(grid, committed(cell, run)["test"]):
        return None
    return {"cell": cell, "run": run, "source": "physics_transfer",
            "git_revision": doc["git_revision"], "kernels": doc["kernels"], "test": grid}


def retrain(cell: str, run: int, out: Path = OUT) -> dict:
    """Train run ``run`` of the cell again; its document (fails unless bit for bit). A
    double-Q run's tables are kept in tables_path."""
    import io

    import numba
    import numpy as np

    from minibots import compact
    from minibots.atomic import write_file
    from minibots.config import load_config
    from minibots.kernels import SOURCE_KEY
    from minibots.rundir import git_revision
    from minibots.training import train

    numba.set_num_threads(1)
    config = load_config(TABLE2 / cell / "config.yaml")
    want = committed(cell, run)["test"]
    t0 = time.perf_counter()
    result = train(config, runs=[run])
    seconds = time.perf_counter() - t0
    test = compact.documents(result)[0]["test"]
    if not compact.same_test(test, want):
        raise RuntimeError(f"{cell} run {run}: the retrained final test differs from the "
                           f"committed one ({test} != {want})")
    if "algorithm=double" in cell:
        buffer = io.BytesIO()
        np.save(buffer, result.q)
        write_file(tables_path(out, cell, run), buffer.getvalue())
    return {"cell": cell, "run": run, "source": "retrained", "git_revision": git_revision(),
            "kernels": SOURCE_KEY, "train_seconds": seconds, "test": test}


def main(argv: list[str] | None = None) -> None:
    parser = script_args.parser(__doc__)
    parser.add_argument("filters", nargs="*",
                        help="only the cells whose name holds every one (e.g. double scenario=f)")
    parser.add_argument("--workers", type=int, default=2,
                        help="processes, one numba thread each (default 2)")
    parser.add_argument("--out", type=Path, default=OUT,
                        help="directory of the retrained runs "
                             "(default results/paper/metric_readings)")
    args = parser.parse_args(argv)
    cells = sorted(p.name for p in TABLE2.iterdir() if all(f in p.name for f in args.filters))
    todo = [(c, r) for c in cells for r in range(20)
            if not result_path(args.out, c, r).is_file()]
    write = []
    for cell, run in list(todo):
        doc = from_transfer(cell, run)
        if doc is not None:
            write.append(doc)
            todo.remove((cell, run))
    for doc in write:
        save(args.out, doc)
    print(f"{len(write)} runs taken from physics_transfer; {len(todo)} to train on "
          f"{args.workers} workers", flush=True)
    start = time.perf_counter()
    with ProcessPoolExecutor(args.workers, mp_context=get_context("spawn")) as pool:
        futures = {pool.submit(retrain, c, r, args.out): (c, r) for c, r in todo}
        for k, future in enumerate(as_completed(futures), 1):
            cell, run = futures[future]
            try:
                doc = future.result()
            except Exception as exc:   # noqa: BLE001 - report the run and go on
                print(f"[{k}/{len(todo)}] {cell} run {run} FAILED: {exc}", flush=True)
                continue
            save(args.out, doc)
            t = doc["test"]
            print(f"[{k}/{len(todo)}] {cell} run {run}: robots at goal "
                  f"{t['robot_success_rate']:.4f}, joint steps {t['joint_steps']}; "
                  f"{doc['train_seconds']:.0f} s; "
                  f"{(time.perf_counter() - start) / 60:.1f} min in all", flush=True)


def save(out: Path, doc: dict) -> None:
    from minibots.atomic import write_file

    write_file(result_path(out, doc["cell"], doc["run"]), json.dumps(doc, indent=1) + "\n")


if __name__ == "__main__":
    sys.exit(main())
