"""Training driver: allocate every run's tables, call the parallel kernel in chunks,
take learning-curve points, run the final greedy test. No printing: progress goes to an
optional callback, results come back as a TrainResult for ``minibots.rundir`` to write.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from . import seeding
from .config import Config
from .errors import MinibotsError
from .kernels.grid import N_ACTIONS, SINGLE, Rules, World, epsilon_at
from .kernels.learning import STAT_COLUMNS, evaluate_runs, train_chunk
from .world import build_rules, build_world_for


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
    """Tables, learning curve and test statistics of every run of one training."""

    config: Config
    q: np.ndarray                      # (runs, robots, states, tables, actions)
    curve: list[dict] = field(default_factory=list)
    test: list[dict] = field(default_factory=list)
    episodes_done: int = 0
    robot_steps: int = 0
    train_seconds: float = 0.0
    interrupted: bool = False


def stats_to_rows(stats: np.ndarray) -> list[dict]:
    """Per-run rates (fractions) and path lengths from evaluate_runs' raw counts."""
    rows = []
    for r, s in enumerate(stats):
        col = dict(zip(STAT_COLUMNS, s))
        n, wins = col["episodes"], col["success"]
        row = {
            "run": r,
            "success_rate": wins / n,
            "no_failure_rate": col["no_failure"] / n,
            "truncation_rate": col["truncated"] / n,
            "path_length_cm": col["path_cm_sum"] / wins if wins else math.nan,
            "path_steps": col["path_steps_sum"] / wins if wins else math.nan,
        }
        for cause in ("off_board", "zone", "other_goal", "collision", "step_limit"):
            row[f"{cause}_rate"] = col[cause] / n
        rows.append(row)
    return rows


def evaluate_tables(q: np.ndarray, world: World, rules: Rules, episodes: int,
                    rng: np.ndarray) -> list[dict]:
    """Greedy test of every run's tables on ``episodes`` episodes drawn from ``rng``."""
    stats = np.zeros((q.shape[0], len(STAT_COLUMNS)))
    evaluate_runs(q, rng, world, rules, episodes, stats)
    if stats[:, STAT_COLUMNS.index("start_failed")].any():
        raise MinibotsError("could not draw start positions satisfying scenario.starts")
    return stats_to_rows(stats)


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


def train(config: Config, progress: Callable[[Progress], None] | None = None,
          chunk_seconds: float = 0.5) -> TrainResult:
    """Train ``config.train.runs`` independent runs; Ctrl-C stops after the current chunk.

    Chunks only set how often Python regains control: the tables are identical for any
    chunking because each run's generator state persists between calls.
    """
    world, rules = build_world_for(config), build_rules(config)
    t = config.train
    robots = world.cell.shape[0]
    tables = 1 if rules.algorithm == SINGLE else 2
    q = _allocate_tables((t.runs, robots, world.n_states, tables, N_ACTIONS))
    rng = seeding.states(t.seed, t.runs, seeding.TRAIN)
    curve_rng = seeding.states(t.seed, t.runs, seeding.CURVE)
    counters = np.zeros((t.runs, 3), np.int64)
    result = TrainResult(config=config, q=q)
    stops = curve_episodes(t.episodes, config.eval.curve_points)
    chunk = 256
    done = 0
    start = time.perf_counter()
    try:
        while done < t.episodes:
            upto = min(done + chunk, t.episodes, next((s for s in stops if s > done), t.episodes))
            tic = time.perf_counter()
            wins_before = counters[:, 1].sum()
            train_chunk(q, rng, world, rules, done, upto, counters)
            if counters[:, 2].any():
                raise MinibotsError("could not draw start positions satisfying scenario.starts")
            elapsed = time.perf_counter() - tic
            wins = counters[:, 1].sum() - wins_before
            episodes = upto - done
            done = upto
            # Aim for chunk_seconds per call, growing at most 4x at a time.
            chunk = int(min(chunk * 4, max(64, episodes * chunk_seconds / max(elapsed, 1e-6))))
            if done in stops:
                rows = evaluate_tables(q, world, rules, config.eval.curve_episodes, curve_rng)
                eps = epsilon_at(rules, done - 1)
                for row in rows:
                    result.curve.append({"run": row["run"], "episode": done, "epsilon": eps,
                                         "success_rate": row["success_rate"],
                                         "path_length_cm": row["path_length_cm"],
                                         "no_failure_rate": row["no_failure_rate"],
                                         "path_steps": row["path_steps"]})
            if progress:
                progress(Progress(done, t.episodes, time.perf_counter() - start,
                                  int(counters[:, 0].sum()), wins / (episodes * t.runs)))
    except KeyboardInterrupt:
        result.interrupted = True
    result.train_seconds = time.perf_counter() - start
    result.episodes_done = done
    result.robot_steps = int(counters[:, 0].sum())
    if not result.interrupted:
        test_seed = t.seed if config.eval.seed is None else config.eval.seed
        result.test = evaluate_tables(q, world, rules, config.eval.episodes,
                                      seeding.states(test_seed, t.runs, seeding.TEST))
    return result
