"""Greedy tests of trained run directories: the results behind Table 2 (``minibots.table2``).

``load_run`` checks a run directory and rebuilds what the kernels need; ``evaluate_run``
tests every run's tables greedily (epsilon 0, no learning) on fresh episodes and, if
asked, records some of them (``minibots.trajectories``; written by ``minibots.recording``);
``check_request`` refuses bad options and directories before any test, ``run_tests`` and
``evaluate`` test a list of run directories. No printing here: the CLI prints.

Test episodes come from the TEST streams of ``minibots.seeding`` (purpose key 1, one
stream per run, apart from the TRAIN and CURVE streams). The master seed is ``--seed``
if given, else the run's ``eval.seed``, else its ``train.seed``: by default an
evaluation on ``eval.episodes`` episodes replays the training's own final test, so it
reproduces summary.json.
"""

from __future__ import annotations

import os
import zipfile
import zlib
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from . import seeding
from .config import MAX_TEST_EPISODES, Config, load_config
from .errors import MinibotsError
from .models import GRID, check_model
from .recording import recording_file
from .rundir import existing_run_dir, load_summary

REQUIRED_FILES = ("config.yaml", "tables.npz", "summary.json")


@dataclass
class LoadedRun:
    """A checked run directory and what the kernels need to test its tables."""

    path: Path
    config: Config
    q: np.ndarray | None  # (runs, robots, states, tables, 8), tables: A then B
    summary: dict
    runs: list[int] | None = None   # the run indices trained (None: 0 .. train.runs - 1)

    @property
    def run_indices(self) -> list[int]:
        return list(range(self.config.train.runs)) if self.runs is None else self.runs


@dataclass
class Evaluation:
    """Greedy test results of one run directory."""

    run: LoadedRun
    seed: int
    episodes: int
    rows: list[dict]             # per run, rates as fractions (train.stats_to_rows)
    recording: object = None     # trajectories.Recording, if recorded
    motion: str = GRID           # the motion model the tables were tested under
    world: object = None         # the kernels.grid.World tested on (None: build it again)


# ---------------------------------------------------------------- loading

def _load_config(path: Path) -> Config:
    try:
        return load_config(path)
    except MinibotsError as exc:
        message = str(exc)
        raise MinibotsError(message if str(path) in message else f"{path}: {message}") from None


def trained_runs(summary: dict, config: Config) -> list[int]:
    """The run indices a run directory holds: summary.json's trained_runs (a `train --runs`
    subset), else all of its config's."""
    runs = summary.get("trained_runs")
    if runs is None:
        return list(range(config.train.runs))
    if not (isinstance(runs, list) and runs and all(isinstance(r, int) for r in runs)
            and sorted(set(runs)) == runs and 0 <= runs[0] and runs[-1] < config.train.runs):
        raise MinibotsError(f"summary.json: trained_runs = {runs!r}, expected increasing run "
                            f"indices of 0 to {config.train.runs - 1} (train.runs)")
    return runs


def _load_tables(path: Path, config: Config, runs: int) -> np.ndarray:
    from .world import table_shape

    keys = ("q",) if config.algorithm == "single" else ("q_a", "q_b")
    whole = table_shape(config, runs)
    shape = whole[:3] + whole[4:]   # each table of tables.npz
    try:
        with np.load(path, allow_pickle=False) as data:
            if not isinstance(data, np.lib.npyio.NpzFile):
                raise ValueError("not an .npz archive")
            found = sorted(data.files)
            if found != sorted(keys):
                raise MinibotsError(
                    f"{path}: arrays {', '.join(found) or 'none'}, expected "
                    f"{', '.join(keys)} for algorithm {config.algorithm}")
            tables = [data[k] for k in keys]
    except MinibotsError:
        raise
    except (OSError, ValueError, EOFError, KeyError, zipfile.BadZipFile, zlib.error) as exc:
        raise MinibotsError(f"{path} is corrupt: {exc}") from None
    for key, table in zip(keys, tables):
        if table.shape != shape:
            raise MinibotsError(f"{path}: {key} has shape {table.shape}, expected {shape} "
                                f"(runs, robots, states, actions) for its config.yaml")
        if table.dtype.kind != "f":
            raise MinibotsError(f"{path}: {key} has dtype {table.dtype}, expected floats")
        if not np.isfinite(table).all():
            raise MinibotsError(f"{path}: {key} has non-finite values")
    dtype = tables[0].dtype if tables[0].dtype in (np.float32, np.float64) else np.float64
    return np.ascontiguousarray(np.stack(tables, axis=3), dtype=dtype)


def load_run(path: str | Path) -> LoadedRun:
    """Check a run directory (files present, complete, this format, readable, shapes
    matching its config) and load it; MinibotsError names the offending file."""
    path = existing_run_dir(path)
    summary = load_summary(path, complete=True) if (path / "summary.json").is_file() else {}
    # A sweep cell assembled from compact results whose tables are not on this machine.
    compact = "compact_results" in summary and not (path / "tables.npz").is_file()
    for name in REQUIRED_FILES:
        if compact and name == "tables.npz":
            continue
        if not (path / name).is_file():
            raise MinibotsError(f"{path / name} is missing: {path} is not a complete run "
                                f"directory (expected {', '.join(REQUIRED_FILES)})")
    config = _load_config(path / "config.yaml")   # its world checked (load_config)
    try:
        runs = trained_runs(summary, config)
    except MinibotsError as exc:
        raise MinibotsError(f"{path}/{exc}") from None
    q = None if compact else _load_tables(path / "tables.npz", config, len(runs))
    return LoadedRun(path=path, config=config, q=q, summary=summary, runs=runs)


# ---------------------------------------------------------------- testing

def master_test_seed(config: Config, seed: int | None = None) -> int:
    """Master seed of a run directory's test episodes (see the module docstring)."""
    return seeding.final_test_seed(config) if seed is None else seed


def motion_config(config: Config, overrides: list[str] | None) -> Config:
    """A run's config with ``--set`` overrides of its robot: and motion: sections (and
    train.parallel_episodes): how a trained policy is tested, not what it learned."""
    from .config import apply_overrides, from_dict, to_dict

    if not overrides:
        return config
    for text in overrides:
        key = text.partition("=")[0].strip()
        if not (key.startswith(("robot.", "motion.")) or key == "train.parallel_episodes"):
            raise MinibotsError(f"--set {key}: evaluate may change only robot.*, motion.* "
                                f"and train.parallel_episodes (the rest is the trained run's)")
    return from_dict(apply_overrides(to_dict(config), overrides))


def evaluate_run(run: LoadedRun, episodes: int, seed: int | None = None,
                 record: int = 0, motion: str = GRID, progress=None) -> Evaluation:
    """Greedy test of every run of a loaded run directory on ``episodes`` episodes under
    motion model ``motion`` (run.config's robot: and motion: sections), through its
    back-end's test; with ``record`` > 0 the first ``record`` episodes per run are
    recorded too. ``progress(done, total[, note])`` as the test goes."""
    from .training.driver import backend_for

    check_episodes(episodes)
    check_record(record)
    config = run.config
    master = master_test_seed(config, seed)
    if run.q is None:
        return _stored_test(run, episodes, master, motion)
    backend = backend_for(config, model=motion)
    rng = seeding.states(master, run.run_indices, seeding.TEST)
    rows, recording = backend.test(run.q, episodes, rng, master, run.run_indices, progress,
                                   record)
    return Evaluation(run=run, seed=master, episodes=episodes, rows=rows, motion=motion,
                      recording=recording, world=backend.world)


def _stored_test(run: LoadedRun, episodes: int, master: int, motion: str) -> Evaluation:
    """The final test a directory without tables (compact results) recorded, when it is
    the test asked for; else why it cannot be run, and how to get the tables back."""
    stored = run.summary["test_episodes"], master_test_seed(run.config)
    trained = run.config.motion.model
    if motion != trained or (episodes, master) != stored:
        raise MinibotsError(
            f"{run.path} holds compact results without Q tables: it can report only its "
            f"own final test (--episodes {stored[0]}, --seed {stored[1]}, {trained} motion); "
            f"train a run's tables again with minibots train --config "
            f"{run.path / 'config.yaml'} --runs R --out DIR")
    from .compact import rates

    rows = [rates({k: v for k, v in row.items() if k != "train_seed"})
            for row in run.summary["runs"]]
    return Evaluation(run=run, seed=master, episodes=episodes, rows=rows, motion=motion)


# ---------------------------------------------------------------- requests

def check_episodes(episodes: int) -> None:
    """--episodes: from 1 to the limit of eval.episodes."""
    if not 1 <= episodes <= MAX_TEST_EPISODES:
        raise MinibotsError(f"--episodes = {episodes}: expected an integer from 1 to "
                            f"{MAX_TEST_EPISODES:,}")


def check_record(record: int) -> None:
    """--record: an integer >= 0."""
    if record < 0:
        raise MinibotsError(f"--record = {record}: expected an integer >= 0")


def check_request(run_dirs: list[Path], episodes: int = 1000, seed: int | None = None,
                  record: int = 0, motion: str = GRID, overrides: list[str] | None = None,
                  overwrite: bool = True) -> None:
    """Refuse bad options and run directories before any test: every directory complete
    and readable, the overrides allowed, and with ``record`` its recording writable and,
    unless ``overwrite``, not there yet."""
    check_model(motion)
    if not run_dirs:
        raise MinibotsError("no run directory given: pass --run DIR (repeatable)")
    seen = set()
    for d in run_dirs:
        key = Path(d).resolve()
        if key in seen:
            raise MinibotsError(f"--run {d} is given twice")
        seen.add(key)
    check_episodes(episodes)
    check_record(record)
    if seed is not None:
        seeding.check_seed(seed)
    for d in run_dirs:  # check them all; keep one directory's tables in memory at a time
        run = load_run(d)
        motion_config(run.config, overrides)
        recording = run.path / recording_file(motion)
        if run.q is None:    # compact results: tested and recorded already, nothing written
            continue
        if record and not os.access(run.path, os.W_OK):
            raise MinibotsError(f"cannot write {recording}: {run.path} is not writable "
                                f"(pass --record 0 to skip recording)")
        if record and recording.exists() and not overwrite:
            raise MinibotsError(f"{recording} exists; pass --overwrite to replace it (or "
                                f"--record 0 to keep it)")
        del run


def run_tests(run_dirs: list[Path], episodes: int = 1000, seed: int | None = None,
              record: int = 0, motion: str = GRID, overrides: list[str] | None = None,
              progress=None) -> list[Evaluation]:
    """Load and test each run directory (checked by check_request) in turn; the results
    keep no tables. progress(done, total) counts the test episodes of all directories."""
    results = []
    for k, d in enumerate(run_dirs):
        run = load_run(d)
        run.config = motion_config(run.config, overrides)
        note = None if progress is None else (
            lambda done, total, *note, k=k: progress(k * total + done, len(run_dirs) * total,
                                                     *note))
        result = evaluate_run(run, episodes, seed, record, motion, note)
        result.run.q = None  # the tables are no longer needed
        results.append(result)
    return results


def evaluate(run_dirs: list[Path], episodes: int = 1000, seed: int | None = None,
             record: int = 0, motion: str = GRID, overrides: list[str] | None = None,
             progress=None) -> list[Evaluation]:
    """Check every run directory first (so a bad one fails before any test), then test
    them: ``motion`` and ``overrides`` (of robot.* / motion.* keys) as in evaluate_run /
    motion_config, ``progress`` as in run_tests."""
    check_request(run_dirs, episodes, seed, record, motion, overrides)
    return run_tests(run_dirs, episodes, seed, record, motion, overrides, progress)
