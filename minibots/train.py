"""Training driver: allocate every run's tables, call the parallel kernel in chunks,
take learning-curve points, run the final greedy test. No printing: progress goes to an
optional callback, checkpoints to another, results come back as a TrainResult for
``minibots.rundir`` to write. A TrainResult is also the complete training state: tables,
generator states and counters, from which ``train(..., resume=...)`` continues with
bit-identical results.
"""

from __future__ import annotations

import contextlib
import math
import signal
import threading
import time
from dataclasses import dataclass, field
from typing import Callable, Iterator

import numpy as np

from . import seeding
from .config import Config
from .errors import MinibotsError
from .kernels.grid import N_ACTIONS, Rules, World, epsilon_at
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
    """Tables, generator states, learning curve and test statistics of every run."""

    config: Config
    runs: list[int]                    # the run indices trained (of 0 .. train.runs - 1)
    q: np.ndarray                      # (runs, robots, states, tables, actions)
    rng: np.ndarray                    # (runs, 4) uint64: training streams, as advanced
    curve_rng: np.ndarray              # (runs, 4) uint64: learning-curve test streams
    counters: np.ndarray               # (runs, 3) int64: robot-steps, wins, start failure
    curve: list[dict] = field(default_factory=list)
    test: list[dict] = field(default_factory=list)
    episodes_done: int = 0
    train_seconds: float = 0.0
    interrupted: bool = False

    @property
    def robot_steps(self) -> int:
        return int(self.counters[:, 0].sum())


def stats_to_rows(stats: np.ndarray, runs: list[int] | None = None) -> list[dict]:
    """Per-run rates (fractions) and path lengths from evaluate_runs' raw counts; rows are
    numbered by ``runs`` (the run indices of the stats' rows; default 0, 1, ...)."""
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
        for cause in ("off_board", "zone", "other_goal", "collision", "step_limit"):
            row[f"{cause}_rate"] = col[cause] / n
        rows.append(row)
    return rows


def evaluate_tables(q: np.ndarray, world: World, rules: Rules, episodes: int,
                    rng: np.ndarray, runs: list[int] | None = None) -> list[dict]:
    """Greedy test of every run's tables on ``episodes`` episodes drawn from ``rng``; rows
    numbered by ``runs`` as in stats_to_rows."""
    stats = np.zeros((q.shape[0], len(STAT_COLUMNS)))
    evaluate_runs(q, rng, world, rules, episodes, stats)
    if stats[:, STAT_COLUMNS.index("start_failed")].any():
        raise MinibotsError("could not draw start positions satisfying scenario.starts")
    return stats_to_rows(stats, runs)


def add_curve_points(result: "TrainResult", rows: list[dict], episode: int,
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
    if chosen != list(range(config.train.runs)) and config.motion.model != "grid":
        raise MinibotsError(f"--runs: a subset of runs needs motion.model grid (under "
                            f"{config.motion.model} the runs of a training share the motion "
                            f"model's streams)")
    return chosen


def start_state(config: Config, runs: list[int] | None = None) -> TrainResult:
    """Zeroed tables and fresh generator states: episode 0 of every run, or of the runs
    listed (each with the streams it has among all of the config's runs)."""
    world = build_world_for(config)
    t = config.train
    indices = run_indices(config, runs)
    tables = 1 if config.algorithm == "single" else 2
    q = _allocate_tables((len(indices), world.cell.shape[0], world.n_states, tables,
                          N_ACTIONS))
    return TrainResult(config=config, runs=indices, q=q,
                       rng=seeding.states(t.seed, indices, seeding.TRAIN),
                       curve_rng=seeding.states(t.seed, indices, seeding.CURVE),
                       counters=np.zeros((len(indices), 3), np.int64))


def _ready_kernels(q: np.ndarray, rng: np.ndarray, world: World, rules: Rules,
                   counters: np.ndarray) -> None:
    """Compile (or load from the cache) the training and test kernels with calls that do
    no work, so that the training clock, and the throughput it reports, leave them out."""
    train_chunk(q, rng, world, rules, 0, 0, counters)
    evaluate_runs(q[:0], rng[:0], world, rules, 0, np.zeros((0, len(STAT_COLUMNS))))


@contextlib.contextmanager
def _stop_requests() -> Iterator[Callable[[], bool]]:
    """While training, Ctrl-C and SIGTERM only ask the loop to stop after its chunk (so the
    state stays consistent); a second Ctrl-C interrupts at once. Main thread only."""
    requested = []
    if threading.current_thread() is not threading.main_thread():
        yield lambda: False
        return

    def ask(signum, frame):
        if requested and signum == signal.SIGINT:
            raise KeyboardInterrupt
        requested.append(signum)

    previous = {sig: signal.signal(sig, ask) for sig in (signal.SIGINT, signal.SIGTERM)}
    try:
        yield lambda: bool(requested)
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)


def train(config: Config, progress: Callable[[Progress], None] | None = None,
          chunk_seconds: float = 0.5, resume: TrainResult | None = None,
          checkpoint: Callable[[TrainResult], None] | None = None,
          runs: list[int] | None = None) -> TrainResult:
    """Train ``config.train.runs`` independent runs, or only those of index ``runs`` (each
    with the results it has among all), or continue ``resume``.

    Ctrl-C / SIGTERM stop after the current chunk with ``interrupted`` set. ``checkpoint``
    is called with the state every ``train.checkpoint_every_s`` seconds and on such a
    stop. Chunks only set how often Python regains control: the tables are identical for
    any chunking, and after a resume, because each run's generator state persists.
    motion.model surrogate / ode trains in ``minibots.motion.training`` instead.
    """
    if config.motion.model != "grid":
        from .motion.training import train_motion

        run_indices(config, runs)   # a subset of runs is refused
        return train_motion(config, progress, resume, checkpoint)
    world, rules = build_world_for(config), build_rules(config)
    t = config.train
    result = resume if resume is not None else start_state(config, runs)
    result.interrupted = False
    q, rng, counters = result.q, result.rng, result.counters
    stops = curve_episodes(t.episodes, config.eval.curve_points)
    chunk = 256
    done = result.episodes_done
    _ready_kernels(q, rng, world, rules, counters)
    start = time.perf_counter() - result.train_seconds
    saved = time.perf_counter()
    with _stop_requests() as stop_requested:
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
                add_curve_points(result, evaluate_tables(q, world, rules,
                                                         config.eval.curve_episodes,
                                                         result.curve_rng, result.runs),
                                 done, epsilon_at(rules, done - 1))
            result.episodes_done = done
            result.train_seconds = time.perf_counter() - start
            if progress:
                progress(Progress(done, t.episodes, result.train_seconds, result.robot_steps,
                                  wins / (episodes * len(result.runs))))
            result.interrupted = stop_requested() and done < t.episodes
            every = t.checkpoint_every_s
            if checkpoint and (result.interrupted or (
                    every > 0 and time.perf_counter() - saved >= every and done < t.episodes)):
                checkpoint(result)
                saved = time.perf_counter()
            if result.interrupted:
                return result
    test_seed = t.seed if config.eval.seed is None else config.eval.seed
    result.test = evaluate_tables(q, world, rules, config.eval.episodes,
                                  seeding.states(test_seed, result.runs, seeding.TEST),
                                  result.runs)
    return result
