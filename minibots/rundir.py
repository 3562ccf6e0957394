"""The run-directory contract: which files a training writes and what is in them.

    config.yaml    the fully resolved config
    tables.npz     q (single) or q_a and q_b (double), shape (runs, robots, states, 8)
    curve.csv      run, episode, epsilon, success_rate, path_length_cm, no_failure_rate,
                   path_steps (greedy test at regular points of training)
    summary.json   format ("minibots training run": what --overwrite trusts), status
                   (running | interrupted | complete), trained_runs, runs (final greedy
                   test per run, with the seed of its training stream, train_seed),
                   aggregates, timings, versions, git
    checkpoint.npz while not complete: the whole training state (training.TrainResult),
                   from which `minibots train --resume DIR` continues bit-identically
    writer.lock    while a minibots process writes DIR: its PID and command
                   (``minibots.dirlock``)

``minibots train`` creates DIR at once (config.yaml, summary.json with status running),
holds its lock, checkpoints into it, and writes the results last, summary.json after
everything else. ``write_run`` writes a finished training in one go (sweeps). Every file
is atomic (``minibots.atomic``): a killed process never leaves a truncated one.
"""

from __future__ import annotations

import csv
import functools
import hashlib
import json
import math
import platform
import shutil
import subprocess
import zipfile
import zlib
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from . import __version__, dirlock, seeding
from .atomic import (atomic_dir, atomic_file, check_not_working_dir, check_writable,
                     remove_partials, write_file)
from .config import Config, dump_yaml, load_config
from .errors import MinibotsError
from .sweep import is_sweep_dir

if TYPE_CHECKING:   # a type here; load_checkpoint imports it (with numba) when it must
    from .training import TrainResult

FORMAT_VERSION = 1
CURVE_COLUMNS = ("run", "episode", "epsilon", "success_rate", "path_length_cm",
                 "no_failure_rate", "path_steps")
RATE_KEYS = ("success_rate", "no_failure_rate", "truncation_rate", "path_length_cm",
             "path_steps")
CHECKPOINT = "checkpoint.npz"
CHECKPOINT_KEYS = ("runs", "q", "rng", "curve_rng", "counters", "episodes_done",
                   "train_seconds", "curve")

# The kinds of directory minibots writes, and the "format" of their summary.json.
TRAINING, SIMULATION, SWEEP = "training run", "simulation", "sweep"
FORMATS = {TRAINING: "minibots training run", SIMULATION: "minibots simulation"}


def directory_kind(path: Path) -> str | None:
    """Which kind of directory minibots wrote DIR as (TRAINING, SIMULATION or SWEEP), by
    content only it writes: summary.json's format, or sweep.yaml's header; None if none."""
    path = Path(path)
    if is_sweep_dir(path):
        return SWEEP
    try:
        doc = json.loads((path / "summary.json").read_text())
    except (OSError, ValueError):
        return None
    found = doc.get("format") if isinstance(doc, dict) else None
    return next((kind for kind, text in FORMATS.items() if text == found), None)


def check_destination(out: Path, overwrite: bool, kind: str = TRAINING) -> None:
    """Refuse an existing output directory unless overwrite and it is empty or minibots
    wrote it as the same ``kind``; refuse a file, the working directory and a place that
    cannot be written. Missing parent directories are fine (writing creates them)."""
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise MinibotsError(f"output path {out} exists and is not a directory")
    check_not_working_dir(out)
    if out.exists() and not overwrite:
        raise MinibotsError(f"output directory {out} exists; pass --overwrite to replace it")
    found = directory_kind(out) if out.exists() and any(out.iterdir()) else kind
    if found is None:
        raise MinibotsError(f"--overwrite {out}: not a directory minibots wrote (no "
                            f"summary.json or sweep.yaml with minibots' marker); refusing "
                            f"to delete it")
    if found != kind:
        raise MinibotsError(f"--overwrite {out}: a {found} directory, not a {kind}; refusing "
                            f"to replace it")
    check_writable(out)


def versions() -> dict:
    """The versions that produced a result; read from the installed metadata, so that
    writing a summary does not import pandas (half a second of every training's start)."""
    from importlib.metadata import version

    return {"minibots": __version__, "python": platform.python_version(),
            **{name: version(dist) for name, dist in _VERSIONED}}


_VERSIONED = (("numpy", "numpy"), ("numba", "numba"), ("pandas", "pandas"), ("pyyaml", "PyYAML"))


@functools.cache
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


def summary(result: TrainResult, status: str = "complete") -> dict:
    """The summary.json document of a training: running, interrupted or complete."""
    c = result.config
    seconds = max(result.train_seconds, 1e-9)
    runs = []
    for row in result.test:
        runs.append({"run": row["run"],
                     "train_seed": seeding.run_seed(c.train.seed, row["run"], seeding.TRAIN),
                     **{k: _clean(float(v)) for k, v in row.items() if k != "run"}})
    aggregate = {}
    for key in RATE_KEYS:
        mean, std = _mean_std([row[key] for row in result.test])
        aggregate[f"{key}_mean"], aggregate[f"{key}_std"] = mean, std
    return {
        "format": FORMATS[TRAINING],
        "format_version": FORMAT_VERSION,
        "status": status,
        "trained_runs": list(result.runs),
        "scenario": c.scenario.name,
        "algorithm": c.algorithm,
        "episodes_done": result.episodes_done,
        "test_episodes": c.eval.episodes,
        "runs": runs,
        "aggregate": aggregate,
        "train_seconds": result.train_seconds,
        "episodes_per_second": result.episodes_done * len(result.runs) / seconds,
        "robot_steps_per_second": result.robot_steps / seconds,
        "robot_steps": result.robot_steps,
        "numba_threads": _numba_threads(),
        "versions": versions(),
        "git_revision": git_revision(),
    }


def _numba_threads() -> int:
    import numba

    return numba.get_num_threads()


def _write_results(where: Path, result: TrainResult, compact_results: str | None = None) -> dict:
    """tables.npz (unless result.q is None: a sweep cell assembled from compact results
    whose tables are gone), curve.csv, then summary.json of a finished training (naming
    the folder of the compact results it was assembled from, if any); returns the
    summary."""
    q = result.q
    if q is not None:
        arrays = {"q": q[..., 0, :]} if q.shape[3] == 1 else {"q_a": q[..., 0, :],
                                                              "q_b": q[..., 1, :]}
        # Uncompressed: trained Q values deflate by only ~30 %, at ~0.1 s per MB.
        with atomic_file(where / "tables.npz") as tmp, open(tmp, "wb") as fh:
            np.savez(fh, **arrays)
    with atomic_file(where / "curve.csv") as tmp, open(tmp, "w", newline="") as fh:
        writer = csv.DictWriter(fh, fieldnames=CURVE_COLUMNS)
        writer.writeheader()
        writer.writerows(result.curve)
    doc = summary(result)
    if compact_results is not None:
        doc["compact_results"] = compact_results
    write_file(where / "summary.json", json.dumps(doc, indent=2) + "\n")
    return doc


def write_run(out: Path, result: TrainResult, overwrite: bool = False,
              compact_results: str | None = None) -> dict:
    """Write a finished training's run directory in one atomic step; returns the summary.
    ``compact_results``: the folder (relative to it) of the compact results it is made of,
    which then stand in for tables.npz where it is missing (a committed sweep cell)."""
    out = Path(out)
    check_destination(out, overwrite)
    with atomic_dir(out) as tmp:
        (tmp / "config.yaml").write_text(dump_yaml(result.config))
        return _write_results(tmp, result, compact_results)


def check_space(out: Path, table_bytes: int) -> None:
    """Refuse to start when the disk cannot hold a checkpoint and the final tables."""
    ancestor = Path(out).resolve()
    while not ancestor.exists():
        ancestor = ancestor.parent
    free = shutil.disk_usage(ancestor).free
    need = 2 * table_bytes + (1 << 20)
    if free < need:
        raise MinibotsError(f"{ancestor} has {free / 2**20:,.0f} MB free; this training needs "
                            f"about {need / 2**20:,.0f} MB (a checkpoint and the tables)")


def start_run(out: Path, result: TrainResult, overwrite: bool = False) -> dirlock.DirLock:
    """Create DIR for a training about to start (config.yaml and a 'running' summary) and
    return its lock, for the caller to hold while it writes DIR. A DIR replaced by
    ``overwrite`` is locked while it is replaced: one that another process writes is
    refused."""
    out = Path(out)
    check_destination(out, overwrite)
    replacing = out.is_dir()   # else a DIR another process makes meanwhile is refused
    check_space(out, result.q.nbytes)
    old = dirlock.acquire(out) if replacing else None
    lock = None
    try:
        with atomic_dir(out, replace=replacing) as tmp:
            lock = dirlock.acquire(tmp)
            (tmp / "config.yaml").write_text(dump_yaml(result.config))
            (tmp / "summary.json").write_text(json.dumps(summary(result, "running"), indent=2)
                                              + "\n")
    except BaseException:
        if lock is not None:
            lock.release()
        raise
    finally:
        if old is not None:
            old.release()
    lock.directory = out
    return lock


def _resumed(out: Path) -> Path:
    """The directory of ``--resume DIR``, refused if there is none."""
    out = Path(out)
    if not out.is_dir():
        raise MinibotsError(f"--resume {out}: not a run directory")
    return out


def lock_run(out: Path) -> dirlock.DirLock:
    """Lock the training run directory DIR for ``--resume``: refused if it is not one or
    another process writes it."""
    out = _resumed(out)
    if directory_kind(out) not in (TRAINING, None):
        raise MinibotsError(f"--resume {out}: a {directory_kind(out)} directory, not a "
                            f"{TRAINING}")
    return dirlock.acquire(out)


def config_sha256(config: Config) -> str:
    """The identity of a training's config, kept in its checkpoint: sha256 of the resolved
    YAML (as minibots.compact identifies a sweep cell's)."""
    return hashlib.sha256(dump_yaml(config).encode()).hexdigest()


def write_checkpoint(out: Path, result: TrainResult) -> None:
    """Save the whole training state into DIR/checkpoint.npz, then the summary's status."""
    from .kernels import SOURCE_KEY

    out = Path(out)
    with atomic_file(out / CHECKPOINT) as tmp, open(tmp, "wb") as fh:
        np.savez(fh, runs=np.array(result.runs), q=result.q, rng=result.rng,
                 curve_rng=result.curve_rng,
                 counters=result.counters, episodes_done=result.episodes_done,
                 train_seconds=result.train_seconds, curve=json.dumps(result.curve),
                 kernels=SOURCE_KEY, minibots=__version__, format_version=FORMAT_VERSION,
                 config_sha256=config_sha256(result.config))
    status = "interrupted" if result.interrupted else "running"
    write_file(out / "summary.json", json.dumps(summary(result, status), indent=2) + "\n")


def set_status(out: Path, status: str) -> None:
    """Set the status in DIR/summary.json (the rest as the last checkpoint wrote it)."""
    path = Path(out) / "summary.json"
    doc = json.loads(path.read_text())
    write_file(path, json.dumps({**doc, "status": status}, indent=2) + "\n")


def finish_run(out: Path, result: TrainResult) -> dict:
    """Write a finished training's results into its DIR and drop the checkpoint."""
    doc = _write_results(Path(out), result)
    (Path(out) / CHECKPOINT).unlink(missing_ok=True)
    return doc


def load_checkpoint(out: Path) -> TrainResult:
    """The training state saved in DIR, checked to be resumable by this minibots."""
    from .kernels import SOURCE_KEY

    out = _resumed(out)
    doc = load_summary(out)
    if doc.get("status") == "complete":
        raise MinibotsError(f"--resume {out}: the training is already complete")
    path = out / CHECKPOINT
    if not path.is_file():
        raise MinibotsError(f"{path} is missing: the training stopped before its first "
                            f"checkpoint; start it again with --overwrite")
    config: Config = load_config(out / "config.yaml")
    remove_partials(out)   # what a killed checkpoint write left behind
    try:
        with np.load(path, allow_pickle=False) as data:
            saved = {key: data[key] for key in data.files}
    except (OSError, ValueError, EOFError, KeyError, zipfile.BadZipFile, zlib.error) as exc:
        raise MinibotsError(f"{path} is damaged ({exc}): it cannot be resumed; start the "
                            f"training again with --overwrite") from None
    missing = [key for key in CHECKPOINT_KEYS if key not in saved]
    if missing:
        raise MinibotsError(f"{path} is damaged (no {', '.join(missing)}): it cannot be "
                            f"resumed; start the training again with --overwrite")
    if str(saved.get("kernels")) != SOURCE_KEY:
        raise MinibotsError(f"{path} was written by minibots {saved.get('minibots')} with other "
                            f"kernels: resuming would not reproduce the uninterrupted run")
    if str(saved.get("config_sha256")) != config_sha256(config):
        raise MinibotsError(f"{out / 'config.yaml'} is not the config {path} was trained "
                            f"with (it was edited, or the checkpoint is older): restore it, "
                            f"or start the training again with --overwrite")
    from .world import table_shape

    runs = [int(r) for r in saved["runs"]]
    shape = table_shape(config, len(runs))
    if saved["q"].shape != shape or saved["rng"].shape != (len(runs), 4):
        raise MinibotsError(f"{path}: tables of shape {saved['q'].shape}, expected {shape} "
                            f"for {out / 'config.yaml'}")
    from .training import TrainResult

    return TrainResult(config=config, runs=runs, q=saved["q"], rng=saved["rng"],
                       curve_rng=saved["curve_rng"], counters=saved["counters"],
                       curve=json.loads(str(saved["curve"])),
                       episodes_done=int(saved["episodes_done"]),
                       train_seconds=float(saved["train_seconds"]))


def existing_run_dir(path: Path) -> Path:
    """``path`` as a Path, or a MinibotsError if it does not exist or is not a directory."""
    path = Path(path)
    if not path.exists():
        raise MinibotsError(f"run directory {path} does not exist")
    if not path.is_dir():
        raise MinibotsError(f"run directory {path} is not a directory")
    return path


def load_summary(run_dir: Path, complete: bool = False) -> dict:
    """DIR/summary.json, checked to be this format (and, if ``complete``, a finished
    training); MinibotsError names the file and what is wrong with it."""
    path = Path(run_dir) / "summary.json"
    try:
        doc = json.loads(path.read_text())
    except FileNotFoundError:
        raise MinibotsError(f"{path} is missing: not a run directory") from None
    except OSError as exc:
        raise MinibotsError(f"cannot read {path}: {exc.strerror or exc}") from None
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise MinibotsError(f"{path} is corrupt: not valid JSON ({exc})") from None
    if not isinstance(doc, dict):
        raise MinibotsError(f"{path} is corrupt: expected a JSON object")
    version = doc.get("format_version")
    if version != FORMAT_VERSION:
        raise MinibotsError(f"{path}: format_version {version!r}, expected {FORMAT_VERSION} "
                            f"(written by another minibots version; retrain with this one)")
    if complete and doc.get("status") != "complete":
        raise MinibotsError(f"{path}: status {doc.get('status')!r}, expected 'complete' (the "
                            f"training did not finish: finish it with minibots train "
                            f"--resume {Path(run_dir)})")
    return doc
