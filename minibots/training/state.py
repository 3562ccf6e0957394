"""The training state and its test rows: what every back-end trains and the driver returns.

A TrainResult is the complete state of a training (tables, generator states, counters,
curve rows), from which ``train(..., resume=...)`` continues with bit-identical results,
and, once finished, its final test rows for ``minibots.rundir`` to write.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .. import seeding
from ..config import Config
from ..errors import MinibotsError
from ..models import family
from ..rules import CAUSES
from ..kernels.learning import COUNTER_COLUMNS, ROBOT_STEPS, STAT_COLUMNS
from ..world import table_shape


@dataclass
class Progress:
    """What a progress callback is told after every chunk."""

    episodes_done: int
    episodes_total: int
    seconds: float
    robot_steps: int
    train_success_rate: float


@dataclass
class TrainResult:
    """Tables, generator states, learning curve and test statistics of every run."""

    config: Config
    runs: list[int]                    # the run indices trained (of 0 .. train.runs - 1)
    q: np.ndarray | None               # (runs, robots, states, tables, actions); None: gone
                                       # (a sweep cell assembled from compact results)
    rng: np.ndarray                    # (runs, 4) uint64: training streams, as advanced
    curve_rng: np.ndarray              # (runs, 4) uint64: learning-curve test streams
    counters: np.ndarray               # (runs, 3) int64: learning.COUNTER_COLUMNS
    curve: list[dict] = field(default_factory=list)
    test: list[dict] = field(default_factory=list)
    episodes_done: int = 0
    train_seconds: float = 0.0
    interrupted: bool = False

    @property
    def robot_steps(self) -> int:
        return int(self.counters[:, ROBOT_STEPS].sum())


def stats_to_rows(stats: np.ndarray, runs: list[int] | None = None) -> list[dict]:
    """Per-run rates (fractions) and path lengths from evaluate_runs' raw counts, the
    metric readings last (robot_success_rate, joint_steps, all_path_steps: method.md
    section 8); rows are numbered by ``runs`` (the stats' run indices; default 0, 1, ...)."""
    rows = []
    for k, s in enumerate(stats):
        col = dict(zip(STAT_COLUMNS, s))
        n, wins = col["episodes"], col["success"]
        row = {
            "run": k if runs is None else runs[k],
            "success_rate": wins / n,
            "no_failure_rate": col["no_failure"] / n,
            "truncation_rate": col["truncated"] / n,
            "path_length_cm": col["path_cm_sum"] / wins if wins else math.nan,
            "path_steps": col["path_steps_sum"] / wins if wins else math.nan,
        }
        for cause, _ in CAUSES:
            row[f"{cause}_rate"] = col[cause] / n
        row["robot_success_rate"] = col["robots_at_goal_sum"] / n
        row["joint_steps"] = col["joint_steps_sum"] / wins if wins else math.nan
        row["all_path_steps"] = col["all_path_steps_sum"] / n
        rows.append(row)
    return rows


def add_curve_points(result: TrainResult, rows: list[dict], episode: int,
                     epsilon: float) -> None:
    """Append one learning-curve point per run (the greedy test rows after ``episode``)."""
    for row in rows:
        result.curve.append({"run": row["run"], "episode": episode, "epsilon": epsilon,
                             "success_rate": row["success_rate"],
                             "path_length_cm": row["path_length_cm"],
                             "no_failure_rate": row["no_failure_rate"],
                             "path_steps": row["path_steps"]})


def curve_episodes(total: int, points: int) -> list[int]:
    """Episode counts after which the learning curve is sampled (evenly spaced, last = total)."""
    return sorted({max(1, round(k * total / points)) for k in range(1, points + 1)})


def _allocate_tables(shape: tuple[int, ...]) -> np.ndarray:
    """Zeroed Q tables, or a clear error when they cannot fit in memory."""
    need = int(np.prod(shape)) * 8
    try:
        return np.zeros(shape)
    except MemoryError:
        raise MinibotsError(f"the Q tables need {need / 2**30:,.1f} GiB, more than this machine "
                            f"can allocate: lower train.runs or scenario.board_cm") from None


def run_indices(config: Config, runs: list[int] | None = None) -> list[int]:
    """The run indices to train: all of the config's by default, else ``runs`` checked to
    be distinct indices below train.runs (in increasing order)."""
    if runs is None:
        return list(range(config.train.runs))
    chosen = sorted(set(int(r) for r in runs))
    if not chosen or chosen[0] < 0 or chosen[-1] >= config.train.runs:
        raise MinibotsError(f"--runs {','.join(map(str, runs))}: expected run indices from 0 "
                            f"to {config.train.runs - 1} (train.runs = {config.train.runs})")
    independent = family(config.motion.model).independent_runs
    if chosen != list(range(config.train.runs)) and not independent:
        raise MinibotsError(f"--runs: a subset of runs needs motion.model grid (under "
                            f"{config.motion.model} the runs of a training share the motion "
                            f"model's streams)")
    return chosen


def start_state(config: Config, runs: list[int] | None = None) -> TrainResult:
    """Zeroed tables and fresh generator states: episode 0 of every run, or of the runs
    listed (each with the streams it has among all of the config's runs)."""
    t = config.train
    count = t.runs if runs is None else len(run_indices(config, runs))
    q = _allocate_tables(table_shape(config, count))
    indices = run_indices(config, runs)   # after the size check: train.runs may be absurd
    return TrainResult(config=config, runs=indices, q=q,
                       rng=seeding.states(t.seed, indices, seeding.TRAIN),
                       curve_rng=seeding.states(t.seed, indices, seeding.CURVE),
                       counters=np.zeros((len(indices), len(COUNTER_COLUMNS)), np.int64))
