"""Bring the finished runs of a paper computation into this checkout, between sessions.

    .venv/bin/python experiments/collect_paper.py SOURCE [RESULTS_DIR ...]

SOURCE is the checkout the long ``minibots sweep --profile paper`` runs in (a git worktree
of a fixed commit, e.g. ../long; experiments/README.md says how it is started). For each
sweep (RESULTS_DIR as in SWEEPS, e.g. paper/readings; default: every one SOURCE has):

1. copy every finished run's compact result (runs/run-NNN.json and .npz, not the Q tables
   kept on that machine) that is not here yet;
2. write each cell's config.yaml (and its assembled run's) as this checkout resolves the
   sweep file, and re-hash the run documents to it. A config key added since the
   computation started keeps its default there, so the results stand; a cell whose
   stored config means anything else is refused;
3. assemble every cell whose runs are all here and that is not assembled yet, and
   rewrite sweep.csv if anything was copied or assembled.

Then commit experiments/results/paper and refresh the README's table
(experiments/paper_table.py).
"""

from __future__ import annotations

import json
import shutil
from pathlib import Path

from minibots import compact, sweep_runs
from minibots.config import dump_yaml, load_config
from minibots.sweep import load_sweep
from scaling_table import ROUNDS
import script_args

REPO = Path(__file__).resolve().parent.parent
RESULTS = Path("experiments") / "results"
# Results directory (under experiments/results) -> the sweep file that writes it.
SWEEPS = {"paper/table2": "table2", "paper/fig5_single": "fig5_single",
          "paper/table2_unparked": "table2_unparked", "paper/fig7_kc": "fig7_kc",
          "paper/readings": "readings_paper", "paper/best_reading": "table2_best_reading",
          "scaling": "scaling",
          **{f"scaling{suffix}": f"scaling{suffix}" for suffix in ROUNDS.values()}}


def copy_runs(source: Path, target: Path) -> int:
    """Copy the compact results of SOURCE's cells that target lacks; returns how many."""
    copied = 0
    for json_file in sorted(source.glob("cells/*/runs/run-*.json")):
        here = target / json_file.relative_to(source)
        if here.exists():
            continue
        here.parent.mkdir(parents=True, exist_ok=True)
        recording = json_file.with_suffix(".npz")
        if recording.exists():
            shutil.copyfile(recording, here.with_suffix(".npz"))
        shutil.copyfile(json_file, here)   # last: it marks the run done
        copied += 1
    return copied


def rehash(target: Path, sweep) -> None:
    """Every cell's config.yaml, its assembled run's and its runs' config_sha256 as this
    checkout writes them (the same config: nothing else an assembled cell holds changes)."""
    for cell in sweep.cells:
        where = sweep_runs.cell_dir(target, cell)
        stored = where / "config.yaml"
        if not stored.exists():
            continue
        if load_config(stored) != cell.config:
            raise SystemExit(f"{stored}: not the config this checkout resolves for "
                             f"{cell.id}; nothing changed for it")
        text = dump_yaml(cell.config)
        for path in (stored, where / "run" / "config.yaml"):
            if path.exists() and path.read_text() != text:
                path.write_text(text)
        digest = compact.config_sha256(cell.config)
        for path in sorted((where / "runs").glob("run-*.json")):
            doc = json.loads(path.read_text())
            if doc.get("config_sha256") != digest:
                doc["config_sha256"] = digest
                path.write_text(json.dumps(doc, indent=1) + "\n")


def collect(source_root: Path, name: str) -> None:
    source, target = source_root / RESULTS / name, REPO / RESULTS / name
    sweep = load_sweep(REPO / "experiments" / f"{SWEEPS[name]}.yaml", profile="paper")
    copied = copy_runs(source, target)
    for cell in sweep.cells:
        config = sweep_runs.cell_dir(source, cell) / "config.yaml"
        here = sweep_runs.cell_dir(target, cell) / "config.yaml"
        if config.exists() and not here.exists():
            here.parent.mkdir(parents=True, exist_ok=True)
            shutil.copyfile(config, here)
    if (source / "sweep.yaml").exists() and not (target / "sweep.yaml").exists():
        shutil.copyfile(source / "sweep.yaml", target / "sweep.yaml")
    rehash(target, sweep)
    assembled = 0
    for cell in sweep.cells:
        docs = sweep_runs.finished_runs(target, cell)
        if len(docs) == cell.config.train.runs and not sweep_runs.is_complete(target, cell):
            sweep_runs.assemble_cell(target, cell, docs)
            assembled += 1
    if (copied or assembled) and (target / "sweep.yaml").exists():
        sweep_runs.write_table(target, sweep)
    done = sum(len(sweep_runs.finished_runs(target, c)) for c in sweep.cells)
    total = sum(c.config.train.runs for c in sweep.cells)
    print(f"{name}: {copied} runs copied, {done} of {total} runs here, "
          f"{assembled} cells assembled")


def main() -> None:
    parser = script_args.parser(__doc__)
    parser.add_argument("source", type=Path, help="the checkout the computation runs in")
    parser.add_argument("results_dirs", nargs="*", metavar="RESULTS_DIR",
                        help=f"sweeps to collect (default: every one SOURCE has of "
                             f"{', '.join(SWEEPS)})")
    args = parser.parse_args()
    source_root = args.source.resolve()
    names = args.results_dirs or [n for n in SWEEPS
                                  if (source_root / RESULTS / n / "cells").is_dir()]
    unknown = [n for n in names if n not in SWEEPS]
    if unknown:
        raise SystemExit(f"{', '.join(unknown)}: expected one of {', '.join(SWEEPS)}")
    for name in names:
        collect(source_root, name)


if __name__ == "__main__":
    main()
