"""The run-directory contract: which files a training writes and what is in them.

    config.yaml    the fully resolved config
    tables.npz     q (single) or q_a and q_b (double), shape (runs, robots, states, 8)
    curve.csv      run, episode, epsilon, success_rate, path_length_cm, no_failure_rate,
                   path_steps (greedy test at regular points of training)
    summary.json   runs (final greedy test per run), aggregates, timings, versions, git

The directory is assembled under a temporary name beside its destination and renamed
into place at the end, so a failed or interrupted write never leaves a partial DIR.
"""

from __future__ import annotations

import csv
import json
import math
import os
import platform
import subprocess
from pathlib import Path

import numpy as np

from . import __version__, seeding
from .atomic import atomic_dir
from .config import dump_yaml
from .errors import MinibotsError
from .train import TrainResult

FORMAT_VERSION = 1
CURVE_COLUMNS = ("run", "episode", "epsilon", "success_rate", "path_length_cm",
                 "no_failure_rate", "path_steps")
RATE_KEYS = ("success_rate", "no_failure_rate", "truncation_rate", "path_length_cm",
             "path_steps")


def check_destination(out: Path, overwrite: bool) -> None:
    """Refuse an existing output directory unless overwrite, or a place that cannot be
    written; missing parent directories are fine (write_run creates them)."""
    if out.exists() and not overwrite:
        raise MinibotsError(f"output directory {out} exists; pass --overwrite to replace it")
    if out.exists() and not out.is_dir():
        raise MinibotsError(f"output path {out} exists and is not a directory")
    ancestor = out.resolve().parent
    while not ancestor.exists():
        ancestor = ancestor.parent
    if not ancestor.is_dir():
        raise MinibotsError(f"cannot create {out}: {ancestor} is not a directory")
    if not os.access(ancestor, os.W_OK):
        raise MinibotsError(f"cannot write to {ancestor}")


def versions() -> dict:
    import numba
    import pandas
    import yaml

    return {"minibots": __version__, "python": platform.python_version(),
            "numpy": np.__version__, "numba": numba.__version__,
            "pandas": pandas.__version__, "pyyaml": yaml.__version__}


def git_revision() -> str | None:
    """The source checkout's commit (with '-dirty' if it has local changes), if any."""
    here = Path(__file__).resolve().parent
    try:
        rev = subprocess.run(["git", "rev-parse", "HEAD"], cwd=here, capture_output=True,
                             text=True, timeout=5)
        if rev.returncode != 0:
            return None
        dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no"],
                               cwd=here, capture_output=True, text=True, timeout=5)
        return rev.stdout.strip() + ("-dirty" if dirty.stdout.strip() else "")
    except (OSError, subprocess.SubprocessError):
        return None


def _mean_std(values: list[float]) -> tuple[float | None, float | None]:
    finite = [v for v in values if not math.isnan(v)]
    if not finite:
        return None, None
    return float(np.mean(finite)), float(np.std(finite))


def _clean(value):
    """JSON-safe: NaN becomes null."""
    if isinstance(value, float) and math.isnan(value):
        return None
    return value


def summary(result: TrainResult) -> dict:
    """The summary.json document of a training."""
    c = result.config
    seconds = max(result.train_seconds, 1e-9)
    runs = []
    for row in result.test:
        runs.append({"run": row["run"],
                     "seed": seeding.run_seed(c.train.seed, row["run"], seeding.TRAIN),
                     **{k: _clean(float(v)) for k, v in row.items() if k != "run"}})
    aggregate = {}
    for key in RATE_KEYS:
        mean, std = _mean_std([row[key] for row in result.test])
        aggregate[f"{key}_mean"], aggregate[f"{key}_std"] = mean, std
    return {
        "format_version": FORMAT_VERSION,
        "status": "interrupted" if result.interrupted else "complete",
        "scenario": c.scenario.name,
        "algorithm": c.algorithm,
        "episodes_done": result.episodes_done,
        "test_episodes": c.eval.episodes,
        "runs": runs,
        "aggregate": aggregate,
        "train_seconds": result.train_seconds,
        "episodes_per_second": result.episodes_done * c.train.runs / seconds,
        "robot_steps_per_second": result.robot_steps / seconds,
        "robot_steps": result.robot_steps,
        "numba_threads": _numba_threads(),
        "versions": versions(),
        "git_revision": git_revision(),
    }


def _numba_threads() -> int:
    import numba

    return numba.get_num_threads()


def write_run(out: Path, result: TrainResult, overwrite: bool = False) -> dict:
    """Write a run directory atomically; returns the summary written."""
    out = Path(out)
    check_destination(out, overwrite)
    doc = summary(result)
    with atomic_dir(out) as tmp:
        (tmp / "config.yaml").write_text(dump_yaml(result.config))
        q = result.q
        arrays = {"q": q[..., 0, :]} if q.shape[3] == 1 else {"q_a": q[..., 0, :],
                                                              "q_b": q[..., 1, :]}
        np.savez_compressed(tmp / "tables.npz", **arrays)
        with open(tmp / "curve.csv", "w", newline="") as fh:
            writer = csv.DictWriter(fh, fieldnames=CURVE_COLUMNS)
            writer.writeheader()
            writer.writerows(result.curve)
        (tmp / "summary.json").write_text(json.dumps(doc, indent=2) + "\n")
    return doc


def load_summary(run_dir: Path) -> dict:
    path = Path(run_dir) / "summary.json"
    try:
        return json.loads(path.read_text())
    except (OSError, json.JSONDecodeError) as exc:
        raise MinibotsError(f"cannot read {path}: {exc}") from None
