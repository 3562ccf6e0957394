"""The grid back-end: training calls of the parallel kernel in chunks of about half a
second each (chunking never changes the tables), greedy tests with evaluate_runs."""

from __future__ import annotations

import time
from collections.abc import Callable

import numpy as np

from ..config import Config
from ..errors import StartDrawError
from ..kernels.grid import Rules, World
from ..kernels.learning import START_FAILED, STAT_COLUMNS, evaluate_runs, train_chunk_for
from ..world import build_rules, build_world_for
from .state import TrainResult, stats_to_rows


# Robot-steps (at most) of one call of evaluate_runs: about a second of work, after which
# Python sees Ctrl-C and shows progress.
TEST_CALL_STEPS = 200_000_000


def test_call_episodes(q: np.ndarray, rules: Rules) -> int:
    """Test episodes per run of one kernel call: a function of the shapes only, so that the
    results do not depend on the machine (a test of up to 12,500 episodes of 20 runs of
    four robots is one call)."""
    return max(1, TEST_CALL_STEPS // (q.shape[0] * q.shape[1] * int(rules.max_steps)))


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

    def test(self, result: TrainResult, episodes: int, rng: np.ndarray, seed: int) -> list[dict]:
        """Greedy test rows of every run on ``episodes`` episodes from ``rng`` (advanced), in
        calls short enough for a stop request to be honoured soon."""
        return evaluate_tables(result.q, self.world, self.rules, episodes, rng, result.runs)
