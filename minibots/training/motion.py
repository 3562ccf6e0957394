"""The physical back-end: training and testing under the surrogate / ode motion models
(``motion.model``).

Each run plays ``train.parallel_episodes`` episodes at once (``lockstep.play``): one call of
the motion model advances every robot of every episode of every run, and the Q updates of
a decision are applied to each run's tables in slot order, then robot order (the kernels
are serial per decision; the physics is per robot), so results do not depend on the
thread count.

Episodes are played in waves of at most WAVE_SLOTS[model] x parallel_episodes per run; a
wave ends when all its episodes have ended, and waves also end at the learning-curve
points. Between waves nothing but the tables and generator states carries over (each
wave's motion model is seeded from (train.seed, first episode of the wave)), so a
checkpoint between waves resumes bit-identically; Ctrl-C / SIGTERM stop at the end of a
wave.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import numpy as np

from .. import seeding
from ..config import Config
from ..errors import MinibotsError
from ..models import ODE, PHYSICAL_MODELS, SURROGATE
from ..motion import lockstep
from ..kernels.learning import WINS
from ..kernels.motion.slots import MOTION_STAT_COLUMNS, make_slots
from ..trajectories import Recording
from ..world import build_rules, build_world_for
from .state import TrainResult

# A wave holds up to this many episodes per slot. The slots whose episodes have ended wait
# for the wave's longest one, so short waves idle (about 70 % of the surrogate's slot
# visits at 4); an ode wave is long already (and Ctrl-C waits for its end).
WAVE_SLOTS = {SURROGATE: 32, ODE: 4}
MOVER_PURPOSE = 5         # seeding purpose of the motion model's streams during training


class MotionBackend:
    """Training and testing under a physical motion model, in waves of episodes."""

    precompiled = False  # its kernels compile on first use, within the first wave

    def __init__(self, config: Config, model: str):
        if model not in PHYSICAL_MODELS:
            raise MinibotsError(f"motion.model = {model!r}: expected surrogate or ode")
        self.model, self.config = model, config
        self.world = build_world_for(config)
        self.rules = lockstep.motion_rules(build_rules(config), config)
        self.geo = lockstep.geometry(config)
        self.checks = lockstep.checks_per_decision(config)
        self.slots_per_run = max(1, min(config.train.parallel_episodes, config.train.episodes))
        self.stats: np.ndarray | None = None

    def ready(self, result: TrainResult) -> None:
        """Allocate the decision statistics (the motion kernels compile on first use)."""
        self.stats = np.zeros((result.q.shape[0], len(MOTION_STAT_COLUMNS)))

    def span(self, done: int) -> int:
        """Where the next wave ends at most."""
        return done + WAVE_SLOTS[self.model] * self.slots_per_run

    def advance(self, result: TrainResult, done: int, upto: int, tick) -> None:
        """Play the wave of episodes [done, upto) of every run, learning; ``tick(episodes,
        training success rate)`` as its episodes end."""
        q, counters = result.q, result.counters
        runs = q.shape[0]
        shape = (runs, self.slots_per_run, q.shape[1])
        slots = make_slots(*shape, first_episode=done)
        mover = lockstep.make_mover(self.config, self.model, shape,
                                    seeding.run_seed(self.config.train.seed, done,
                                                     MOVER_PURPOSE))
        wins_before = counters[:, WINS].sum()
        ended = [0]

        def note(n):
            ended[0] += n
            tick(done + ended[0] // runs,
                 (counters[:, WINS].sum() - wins_before) / max(ended[0], 1))
        lockstep.play(q, result.rng, self.world, self.rules, self.geo, mover, slots, upto,
                      True, counters, self.stats, self.checks, note)

    def check(self) -> None:
        """Refuse a missing or mismatched calibration of the surrogate (making a mover
        reads it)."""
        path = self.config.motion.calibration
        if path is not None and not Path(path).is_file():
            raise MinibotsError(f"motion.calibration = {path}: no such file")
        lockstep.make_mover(self.config, self.model, (1, 1, self.world.cell.shape[0]), 0)

    def test(self, q: np.ndarray, episodes: int, rng: np.ndarray, seed: int,
             runs: list[int], progress: Callable[..., None] | None = None,
             record: int = 0) -> tuple[list[dict], Recording | None]:
        """Greedy test rows of every run on ``episodes`` episodes from ``rng`` (advanced),
        the motion model seeded from ``seed``, rows numbered by ``runs``; with ``record``
        > 0 the first ``record`` episodes per run recorded as they are played."""
        recorder = (lockstep.Recorder(q.shape[0], q.shape[1], min(record, episodes))
                    if record else None)
        rows = lockstep.evaluate_motion(q, self.config, self.model, episodes, rng, seed,
                                        progress, recorder, self.world, self.rules)
        rows = [{**row, "run": index} for row, index in zip(rows, runs)]
        return rows, None if recorder is None else recorder.recording()
