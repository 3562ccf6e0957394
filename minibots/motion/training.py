"""Training under the surrogate / ode motion models (``motion.model``).

``train.train`` hands a config with a physical motion model to ``train_motion``. Each run
plays ``train.parallel_episodes`` episodes at once (``lockstep.play``): one call of the
motion model advances every robot of every episode of every run, and the Q updates of a
decision are applied to each run's tables in slot order, then robot order (the kernels are
serial per decision; the physics is per robot), so results do not depend on the thread
count.

Episodes are played in waves of at most WAVE_SLOTS[model] x parallel_episodes per run; a
wave ends when all its episodes have ended, and waves also end at the learning-curve
points. Between waves nothing but the tables and generator states carries over (each
wave's motion model is seeded from (train.seed, first episode of the wave)), so a
checkpoint between waves resumes bit-identically; Ctrl-C / SIGTERM stop at the end of a
wave.
"""

from __future__ import annotations

import time
from typing import Callable

import numpy as np

from .. import seeding
from ..config import Config
from ..errors import MinibotsError
from ..kernels.grid import epsilon_at
from ..world import build_rules, build_world_for
from . import lockstep
from .kernels import MOTION_STAT_COLUMNS, make_slots

# A wave holds up to this many episodes per slot. The slots whose episodes have ended wait
# for the wave's longest one, so short waves idle (about 70 % of the surrogate's slot
# visits at 4); an ode wave is long already (and Ctrl-C waits for its end).
WAVE_SLOTS = {"surrogate": 32, "ode": 4}
MOVER_PURPOSE = 5         # seeding purpose of the motion model's streams during training


def train_motion(config: Config, progress: Callable | None = None,
                 resume=None, checkpoint: Callable | None = None):
    """Train every run of ``config`` under its physical motion model (see train.train)."""
    from ..train import Progress, _stop_requests, add_curve_points, start_state

    model = config.motion.model
    if model not in lockstep.PHYSICAL_MODELS:
        raise MinibotsError(f"motion.model = {model!r}: train_motion needs surrogate or ode")
    world = build_world_for(config)
    rules = lockstep.motion_rules(build_rules(config), config)
    geo = lockstep.geometry(config)
    checks = lockstep.checks_per_decision(config)
    t = config.train
    result = resume if resume is not None else start_state(config)
    result.interrupted = False
    q, rng, counters = result.q, result.rng, result.counters
    runs, robots = q.shape[0], q.shape[1]
    slots_per_run = max(1, min(t.parallel_episodes, t.episodes))
    shape = (runs, slots_per_run, robots)
    from ..train import curve_episodes

    stops = curve_episodes(t.episodes, config.eval.curve_points)
    done = result.episodes_done
    start = time.perf_counter() - result.train_seconds
    saved = time.perf_counter()
    stats = np.zeros((runs, len(MOTION_STAT_COLUMNS)))
    with _stop_requests() as stop_requested:
        while done < t.episodes:
            upto = min(done + WAVE_SLOTS[model] * slots_per_run, t.episodes,
                       next((s for s in stops if s > done), t.episodes))
            slots = make_slots(*shape, first_episode=done)
            mover = lockstep.make_mover(config, model, shape,
                                        seeding.run_seed(t.seed, done, MOVER_PURPOSE))
            wins_before = counters[:, 1].sum()
            ended = [0]

            def note(n, first=done, last=upto):
                ended[0] += n
                if progress:
                    progress(Progress(first + ended[0] // runs, t.episodes,
                                      time.perf_counter() - start, result.robot_steps,
                                      (counters[:, 1].sum() - wins_before)
                                      / max(ended[0], 1)))
            lockstep.play(q, rng, world, rules, geo, mover, slots, upto, True, counters,
                          stats, checks, note)
            done = upto
            if done in stops:
                rows = lockstep.evaluate_motion(q, config, model, config.eval.curve_episodes,
                                                result.curve_rng,
                                                seeding.run_seed(t.seed, done, seeding.CURVE))
                add_curve_points(result, rows, done, epsilon_at(rules, done - 1))
            result.episodes_done = done
            result.train_seconds = time.perf_counter() - start
            result.interrupted = stop_requested() and done < t.episodes
            every = t.checkpoint_every_s
            if checkpoint and (result.interrupted or (
                    every > 0 and time.perf_counter() - saved >= every and done < t.episodes)):
                checkpoint(result)
                saved = time.perf_counter()
            if result.interrupted:
                return result
    test_seed = t.seed if config.eval.seed is None else config.eval.seed
    result.test = lockstep.evaluate_motion(q, config, model, config.eval.episodes,
                                           seeding.states(test_seed, result.runs,
                                                          seeding.TEST),
                                           test_seed)
    return result
