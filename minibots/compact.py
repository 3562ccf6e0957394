"""Compact run results: what one trained run leaves that is small enough to commit.

A sweep writes one per finished run into its cell's ``runs/`` folder, and the cell's
compact run directory is assembled from them when its last run is done:

    runs/run-<r>.json   the run's index and seeds (training, test), the config's sha256,
                        the minibots version, git revision and kernel key, its training
                        time and robot-steps, its final greedy test (both readings of
                        success and path, truncations and every failure cause) and its
                        learning-curve rows
    runs/run-<r>.npz    its recorded test episodes (minibots.trajectories.Recording of
                        the first RECORDED of them, and the neighbour bins of all)
    runs/run-<r>.tables.npz   its Q tables, kept on the machine (not committed), merged
                        into the cell's tables.npz when the cell is complete

A run's tables can always be made again from its seeds: ``minibots train --config
CELL/run/config.yaml --runs R --out DIR`` trains run R alone, bit for bit as in the sweep.
"""

from __future__ import annotations

import hashlib
import io
import json
from pathlib import Path

import numpy as np

from . import __version__, seeding
from .atomic import write_file
from .config import Config, dump_yaml
from .errors import MinibotsError
from .training import TrainResult

COMPACT_VERSION = 1   # format of a compact run result (runs/run-NNN.json)
RECORDED = 10   # test episodes per run whose full paths are kept
RECORDING_FIELDS = ("xs", "ys", "rewards", "steps", "flags", "robot_flags", "arrival",
                    "neighbour_sum", "neighbour_count", "stats")


def config_sha256(config: Config) -> str:
    """The identity of a cell's config: sha256 of its resolved YAML."""
    return hashlib.sha256(dump_yaml(config).encode()).hexdigest()


def stem(runs_dir: Path, run: int) -> Path:
    return Path(runs_dir) / f"run-{run:03d}"


def record_test(result: TrainResult):
    """The final greedy test episodes of every run of ``result`` replayed and recorded
    (trajectories.record_runs), checked to be the episodes its statistics counted."""
    from .trajectories import record_runs
    from .world import build_rules, build_world_for

    config = result.config
    master = seeding.final_test_seed(config)
    recording = record_runs(result.q, seeding.states(master, result.runs, seeding.TEST),
                            build_world_for(config), build_rules(config),
                            config.eval.episodes, RECORDED)
    successes = recording.stats[:, 1] / np.maximum(recording.stats[:, 0], 1)
    if not np.array_equal(successes, [row["success_rate"] for row in result.test]):
        raise MinibotsError("internal error: the recorded test episodes differ from the "
                            "tested ones (minibots.trajectories is out of step with the kernels)")
    return recording


def documents(result: TrainResult) -> list[dict]:
    """The compact JSON document of every run of a finished training."""
    from .kernels import SOURCE_KEY
    from .kernels.learning import ROBOT_STEPS
    from .rundir import git_revision

    config = result.config
    master = seeding.final_test_seed(config)
    digest = config_sha256(config)
    docs = []
    for k, run in enumerate(result.runs):
        docs.append({
            "format_version": COMPACT_VERSION,
            "run": run,
            "config_sha256": digest,
            "train_seed": seeding.run_seed(config.train.seed, run, seeding.TRAIN),
            "test_seed": master,
            "run_test_seed": seeding.run_seed(master, run, seeding.TEST),
            "episodes": result.episodes_done,
            "test_episodes": config.eval.episodes,
            "train_seconds": result.train_seconds / len(result.runs),
            "robot_steps": int(result.counters[k, ROBOT_STEPS]),
            "minibots": __version__,
            "git_revision": git_revision(),
            "kernels": SOURCE_KEY,
            "test": clean(result.test[k]),
            "curve": [clean(row) for row in result.curve if row["run"] == run],
        })
    return docs


def clean(row: dict) -> dict:
    """JSON-safe floats: NaN (a path without any success) becomes null."""
    return {k: (None if isinstance(v, float) and v != v else v) for k, v in row.items()}


def same_test(row: dict, committed: dict) -> bool:
    """Whether a test row (clean) equals a committed one in every key the committed one has
    (results written before the metric readings existed lack them)."""
    return set(committed) <= set(row) and all(row[k] == v for k, v in committed.items())


def rates(row: dict) -> dict:
    """A test row read back from JSON: null paths (no success) are NaN again."""
    return {k: (float("nan") if v is None else v) for k, v in row.items()}


def write(runs_dir: Path, doc: dict, recording, k: int, q: np.ndarray | None) -> None:
    """Write run ``doc['run']``'s files: row k of the recording (if any: grid runs), its
    tables q if given, and the JSON document last (its presence marks the run done)."""
    base = stem(runs_dir, doc["run"])
    if recording is not None:
        buffer = io.BytesIO()
        np.savez_compressed(buffer, **{f: getattr(recording, f)[k:k + 1]
                                       for f in RECORDING_FIELDS})
        write_file(base.with_suffix(".npz"), buffer.getvalue())
    if q is not None:
        buffer = io.BytesIO()
        np.save(buffer, q)
        write_file(base.with_suffix(".tables.npy"), buffer.getvalue())
    write_file(base.with_suffix(".json"), json.dumps(doc, indent=1) + "\n")


def read(runs_dir: Path, run: int, digest: str) -> dict | None:
    """Run ``run``'s document if it is done for the config of sha256 ``digest``, else None."""
    path = stem(runs_dir, run).with_suffix(".json")
    if not path.is_file():
        return None
    try:
        doc = json.loads(path.read_text())
    except (OSError, json.JSONDecodeError) as exc:
        raise MinibotsError(f"cannot read {path}: {exc}") from None
    if doc.get("format_version") != COMPACT_VERSION or doc.get("config_sha256") != digest:
        return None
    return doc


def read_recording(runs_dir: Path, runs: list[int]):
    """The recordings of ``runs``, stacked along the run axis (a trajectories.Recording)."""
    from .trajectories import Recording

    parts = []
    for run in runs:
        with np.load(stem(runs_dir, run).with_suffix(".npz")) as data:
            parts.append({f: data[f] for f in RECORDING_FIELDS})
    return Recording(**{f: np.concatenate([p[f] for p in parts]) for f in RECORDING_FIELDS})


def read_tables(runs_dir: Path, runs: list[int]) -> np.ndarray | None:
    """The runs' tables stacked (runs, robots, states, tables, 8), or None if any is gone."""
    paths = [stem(runs_dir, run).with_suffix(".tables.npy") for run in runs]
    if not all(p.is_file() for p in paths):
        return None
    return np.stack([np.load(p) for p in paths])


def drop_tables(runs_dir: Path, runs: list[int]) -> None:
    for run in runs:
        stem(runs_dir, run).with_suffix(".tables.npy").unlink(missing_ok=True)
