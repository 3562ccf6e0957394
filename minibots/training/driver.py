"""The one training loop: calls of a back-end (grid or a physical motion model), learning-
curve points, progress, stop requests, checkpoints, the final greedy test. No printing:
progress goes to an optional callback, checkpoints to another."""

from __future__ import annotations

import contextlib
import signal
import threading
import time
from typing import Protocol
from collections.abc import Callable, Iterator

import numpy as np

from .. import seeding
from ..config import Config
from ..kernels.grid import epsilon_at
from ..kernels.learning import WINS
from ..models import GRID, check_model
from .state import (Progress, TrainResult, add_curve_points, curve_episodes, run_indices,
                    start_state)


class Backend(Protocol):
    """What the loop, and the greedy tests after it, need of a motion model's training and
    testing."""

    world: object   # kernels.grid.World
    rules: object   # kernels.grid.Rules: the schedule of epsilon among them
    precompiled: bool   # its kernels are doctor.ENTRY_POINTS (doctor --warm compiles them)

    def check(self) -> None: ...
    def ready(self, result: TrainResult) -> None: ...
    def span(self, done: int) -> int: ...
    def advance(self, result: TrainResult, done: int, upto: int,
                tick: Callable[[int, float], None]) -> None: ...
    def test(self, q: np.ndarray, episodes: int, rng: np.ndarray, seed: int,
             runs: list[int], progress: Callable[..., None] | None = None,
             record: int = 0) -> tuple[list[dict], object]: ...


def backend_for(config: Config, chunk_seconds: float = 0.5, model: str | None = None) -> Backend:
    """The back-end of motion model ``model`` (default config.motion.model; another one
    tests a policy trained under the config's): the one place that chooses."""
    model = config.motion.model if model is None else model
    check_model(model)
    if model == GRID:
        from .grid import GridBackend

        return GridBackend(config, chunk_seconds)
    from .motion import MotionBackend

    return MotionBackend(config, model)


class StopDuringTest(Exception):
    """A stop request during the final test, which is then abandoned (the training is kept:
    a resumed training runs the whole test again, from its own streams)."""


class StopRequests:
    """Whether Ctrl-C / SIGTERM asked to stop; while ``abortable`` the request raises
    StopDuringTest at once instead (when a kernel call returns)."""

    def __init__(self):
        self.signals: list[int] = []
        self.abort = False

    def __call__(self) -> bool:
        return bool(self.signals)

    def ask(self, signum, frame) -> None:
        if self.signals and signum == signal.SIGINT:
            raise KeyboardInterrupt
        self.signals.append(signum)
        if self.abort:
            raise StopDuringTest

    @contextlib.contextmanager
    def abortable(self) -> Iterator[None]:
        """Within: a stop request (or one made before) raises StopDuringTest."""
        if self.signals:
            raise StopDuringTest
        self.abort = True
        try:
            yield
        finally:
            self.abort = False


def check_backend(config: Config) -> Backend:
    """The back-end of config, having refused, before anything is written, what would stop
    a training at its first call (under a physical motion model, a missing or mismatched
    calibration of the surrogate)."""
    backend = backend_for(config)
    backend.check()
    return backend


@contextlib.contextmanager
def stop_requests() -> Iterator[StopRequests]:
    """While training, Ctrl-C and SIGTERM only ask the loop to stop after its chunk (so the
    state stays consistent); a second Ctrl-C interrupts at once. Main thread only."""
    requests = StopRequests()
    if threading.current_thread() is not threading.main_thread():
        yield requests
        return
    previous = {sig: signal.signal(sig, requests.ask) for sig in (signal.SIGINT, signal.SIGTERM)}
    try:
        yield requests
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)


def train(config: Config, progress: Callable[[Progress], None] | None = None,
          chunk_seconds: float = 0.5, resume: TrainResult | None = None,
          checkpoint: Callable[[TrainResult], None] | None = None,
          runs: list[int] | None = None, backend: Backend | None = None) -> TrainResult:
    """Train ``config.train.runs`` independent runs, or only those of index ``runs`` (each
    with the results it has among all), or continue ``resume``.

    Ctrl-C / SIGTERM stop after the current call with ``interrupted`` set. ``checkpoint``
    is called with the state every ``train.checkpoint_every_s`` seconds, on such a stop
    and when the training ends, before the final test; a stop during that test abandons it
    (``interrupted`` set, ``episodes_done`` = train.episodes, no test rows): resumed, only
    the test runs. Calls only set how often Python regains control: the tables are
    identical for any chunking, and after a resume, because each run's generator state
    persists. ``backend``: the config's back-end, if made already (check_backend).
    """
    if runs is not None:
        run_indices(config, runs)   # a subset under a physical motion model is refused
    backend = backend_for(config, chunk_seconds) if backend is None else backend
    t = config.train
    result = resume if resume is not None else start_state(config, runs)
    result.interrupted = False
    stops = curve_episodes(t.episodes, config.eval.curve_points)
    done = first = result.episodes_done
    start = saved = time.perf_counter()

    def tick(episodes: int, success_rate: float) -> None:
        if progress:
            progress(Progress(episodes, t.episodes, time.perf_counter() - start,
                              result.robot_steps, success_rate))

    with stop_requests() as stop_requested:   # a Ctrl-C while compiling is a stop request too
        backend.ready(result)
        start = time.perf_counter() - result.train_seconds
        saved = time.perf_counter()
        while done < t.episodes:
            upto = min(backend.span(done), t.episodes,
                       next((s for s in stops if s > done), t.episodes))
            wins_before = result.counters[:, WINS].sum()
            backend.advance(result, done, upto, tick)
            wins = result.counters[:, WINS].sum() - wins_before
            episodes, done = upto - done, upto
            if done in stops:
                rows, _ = backend.test(result.q, config.eval.curve_episodes, result.curve_rng,
                                       seeding.run_seed(t.seed, done, seeding.CURVE),
                                       result.runs)
                add_curve_points(result, rows, done, epsilon_at(backend.rules, done - 1))
            result.episodes_done = done
            result.train_seconds = time.perf_counter() - start
            tick(done, wins / (episodes * len(result.runs)))
            result.interrupted = stop_requested() and done < t.episodes
            every = t.checkpoint_every_s
            if checkpoint and (result.interrupted or (
                    every > 0 and time.perf_counter() - saved >= every and done < t.episodes)):
                checkpoint(result)
                saved = time.perf_counter()
            if result.interrupted:
                return result
        if checkpoint and done > first:   # the training is kept whatever befalls the test
            checkpoint(result)
        test_seed = seeding.final_test_seed(config)
        try:
            with stop_requested.abortable():
                result.test, _ = backend.test(
                    result.q, config.eval.episodes,
                    seeding.states(test_seed, result.runs, seeding.TEST), test_seed, result.runs)
        except StopDuringTest:
            result.interrupted = True
    return result
