"""The grid back-end: training calls of the parallel kernel in chunks of about half a
second each (chunking never changes the tables), greedy tests with evaluate_runs."""

from __future__ import annotations

import time
from collections.abc import Callable

import numpy as np

from ..config import Config
from ..errors import MinibotsError, StartDrawError
from ..kernels.grid import Rules, World
from ..kernels.learning import START_FAILED, STAT_COLUMNS, evaluate_runs, train_chunk_for
from ..trajectories import Recording, record_runs, test_call_episodes
from ..world import build_rules, build_world_for
from .state import TrainResult, stats_to_rows


def evaluate_tables(q: np.ndarray, world: World, rules: Rules, episodes: int,
                    rng: np.ndarray, runs: list[int] | None = None,
                    progress: Callable[[int, int], None] | None = None) -> list[dict]:
    """Greedy test of every run's tables on ``episodes`` episodes drawn from ``rng``; rows
    numbered by ``runs`` as in stats_to_rows. Long tests take several kernel calls (see
    test_call_episodes), with ``progress(episodes done, episodes)`` of all runs after each."""
    stats = np.zeros((q.shape[0], len(STAT_COLUMNS)))
    part = np.zeros_like(stats)
    step = test_call_episodes(q, rules)
    for done in range(0, episodes, step):
        n = min(step, episodes - done)
        evaluate_runs(q, rng, world, rules, n, part)
        if part[:, STAT_COLUMNS.index("start_failed")].any():
            raise StartDrawError
        stats += part
        if progress is not None:
            progress((done + n) * q.shape[0], episodes * q.shape[0])
    return stats_to_rows(stats, runs)


class GridBackend:
    """Training and testing on the lattice (motion.model grid)."""

    precompiled = True   # its kernels are doctor.ENTRY_POINTS: the cache says if they compile

    def __init__(self, config: Config, chunk_seconds: float = 0.5):
        self.world, self.rules = build_world_for(config), build_rules(config)
        self.chunk_seconds = chunk_seconds
        self.chunk = 256
        self.train_chunk = train_chunk_for(self.world.cell.shape[0])

    def ready(self, result: TrainResult) -> None:
        """Compile (or load from the cache) the kernels with calls that do no work, so the
        training clock, and the throughput it reports, leave them out."""
        self.train_chunk(result.q, result.rng, self.world, self.rules, 0, 0, result.counters)
        evaluate_runs(result.q[:0], result.rng[:0], self.world, self.rules, 0,
                      np.zeros((0, len(STAT_COLUMNS))))

    def span(self, done: int) -> int:
        """Where the next call should stop: about chunk_seconds of work."""
        return done + self.chunk

    def advance(self, result: TrainResult, done: int, upto: int, tick) -> None:
        """Train every run on episodes [done, upto); the chunk adapts to the time it took
        (growing at most 4x at a time). ``tick`` is not called: a chunk is short."""
        tic = time.perf_counter()
        self.train_chunk(result.q, result.rng, self.world, self.rules, done, upto,
                         result.counters)
        if result.counters[:, START_FAILED].any():
            raise StartDrawError
        elapsed = time.perf_counter() - tic
        self.chunk = int(min(self.chunk * 4, max(64, (upto - done) * self.chunk_seconds
                                                 / max(elapsed, 1e-6))))

    def check(self) -> None:
        """Nothing stops a grid training at its first call that the config has not refused."""

    def test(self, q: np.ndarray, episodes: int, rng: np.ndarray, seed: int,
             runs: list[int], progress: Callable[..., None] | None = None,
             record: int = 0) -> tuple[list[dict], Recording | None]:
        """Greedy test rows of every run on ``episodes`` episodes from ``rng`` (advanced), in
        calls short enough for a stop request to be honoured soon; with ``record`` > 0 the
        same episodes replayed (trajectories.record_runs) and the first ``record`` per run
        kept, checked to be the ones the rows count."""
        start = rng.copy()
        rows = evaluate_tables(q, self.world, self.rules, episodes, rng, runs, progress)
        if not record:
            return rows, None
        replay = None if progress is None else (
            lambda done, total: progress(done, total, "replaying the episodes to record"))
        recording = record_runs(q, start, self.world, self.rules, episodes, record, replay)
        n = recording.stats[:, STAT_COLUMNS.index("episodes")]
        got = [recording.stats[:, STAT_COLUMNS.index(k)] / n for k in ("success", "no_failure")]
        expected = [[r[f"{k}_rate"] for r in rows] for k in ("success", "no_failure")]
        if not np.array_equal(np.array(expected), np.array(got)):
            raise MinibotsError("internal error: the recorded test episodes differ from the "
                                "evaluated ones (minibots.trajectories is out of step with "
                                "the kernels); pass --record 0 to skip recording")
        return rows, recording
