"""Recorded greedy test episodes: the robots' paths behind the figures (Figs 6, 10, 11).

``record_runs`` replays exactly the greedy test episodes of
``minibots.kernels.learning.evaluate_runs`` (same rules, same order of random draws, so
the same generator states give the same episodes) and keeps what the statistics throw
away: every position of the first ``record`` episodes of each run, and for every
successful episode each robot's distance to its nearest robot along its path, binned
into NEIGHBOUR_BINS equal parts of the path. The game is ``minibots.kernels.game``'s
(``start_game``, ``step_game``: training's rules, one call per joint step) driven by the
kernels' ``greedy_action``; only the bookkeeping is new. The agreement with
``evaluate_runs`` is tested, and ``minibots.evaluate`` checks it on every evaluation.

The kernels are in ``minibots.kernels.recorder``; ``record_runs`` is the Python driver
that allocates the outputs.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .kernels.grid import Rules, World
from .kernels.learning import STAT_COLUMNS
from .kernels.recorder import record_episodes

NEIGHBOUR_BINS = 10
# Robot-steps (at most) of one call of evaluate_runs or of its replay: about a second of
# work, after which Python sees Ctrl-C and shows progress.
TEST_CALL_STEPS = 200_000_000


def test_call_episodes(q: np.ndarray, rules: Rules) -> int:
    """Test episodes per run of one kernel call of a greedy test (training.grid) or its
    replay: a function of the shapes only, so that the results do not depend on the
    machine (a test of up to 12,500 episodes of 20 runs of four robots is one call)."""
    return max(1, TEST_CALL_STEPS // (q.shape[0] * q.shape[1] * int(rules.max_steps)))


@dataclass
class Recording:
    """Recorded test episodes of every run (arrays indexed run, episode, step, robot).

    xs, ys        int16 (runs, record, max_steps + 1, robots): lattice positions, cm;
                  step 0 is the start, entries after an episode's end repeat its last
                  position (which may be just off the board)
    rewards       float32 (runs, record, max_steps, robots): reward of each joint step
                  (0 for a parked robot)
    steps         int32 (runs, record): joint steps of each recorded episode
    flags         int32 (runs, record): the episode's failure causes (grid.CAUSES bits)
    robot_flags   int32 (runs, record, robots): each robot's own failure causes
    arrival       int32 (runs, record, robots): step at which a robot parked, -1 if never
    neighbour_sum float64 (runs, robots, NEIGHBOUR_BINS): summed distance (cm) from a
                  robot to its nearest other robot over the path points falling in each
                  bin, over every successful test episode
    neighbour_count int64 (runs, robots, NEIGHBOUR_BINS): points summed
    stats         float64 (runs, len(STAT_COLUMNS)): evaluate_runs' statistics of the
                  same episodes (a physical motion model's recording: the episodes and
                  successes of its recorded episodes only, no neighbour distances)

    A physical motion model's recording (``lockstep.Recorder``) has the same arrays: xs, ys
    float64 centres (cm) once per decision, NaN after an episode's end.
    """

    xs: np.ndarray
    ys: np.ndarray
    rewards: np.ndarray
    steps: np.ndarray
    flags: np.ndarray
    robot_flags: np.ndarray
    arrival: np.ndarray
    neighbour_sum: np.ndarray
    neighbour_count: np.ndarray
    stats: np.ndarray

    @property
    def successes(self) -> np.ndarray:
        """Successful episodes of every run among those the stats count (int64)."""
        return self.stats[:, STAT_COLUMNS.index("success")].astype(np.int64)


def record_runs(q: np.ndarray, rng: np.ndarray, world: World, rules: Rules, episodes: int,
                record: int, progress=None) -> Recording:
    """Play every run's ``episodes`` greedy test episodes from generator states ``rng``
    (advanced in place, as evaluate_runs would) and record them.

    q has the kernels' shape (runs, robots, states, tables, 8); the first ``record``
    episodes of each run keep their full paths. Long replays take several kernel calls
    (the first holds every recorded episode), so Ctrl-C is seen between them, with
    ``progress(episodes done, episodes)`` of all runs after each.
    """
    runs, robots = q.shape[0], q.shape[1]
    record = min(record, episodes)
    steps_max = rules.max_steps
    rec = Recording(
        xs=np.zeros((runs, record, steps_max + 1, robots), np.int16),
        ys=np.zeros((runs, record, steps_max + 1, robots), np.int16),
        rewards=np.zeros((runs, record, steps_max, robots), np.float32),
        steps=np.zeros((runs, record), np.int32),
        flags=np.zeros((runs, record), np.int32),
        robot_flags=np.zeros((runs, record, robots), np.int32),
        arrival=np.full((runs, record, robots), -1, np.int32),
        neighbour_sum=np.zeros((runs, robots, NEIGHBOUR_BINS)),
        neighbour_count=np.zeros((runs, robots, NEIGHBOUR_BINS), np.int64),
        stats=np.zeros((runs, len(STAT_COLUMNS))))
    recorded = (rec.xs, rec.ys, rec.rewards, rec.steps, rec.flags, rec.robot_flags,
                rec.arrival)
    part = np.zeros_like(rec.stats)
    done = 0
    while done < episodes:
        n = min(max(test_call_episodes(q, rules), record) if done == 0
                else test_call_episodes(q, rules), episodes - done)
        record_episodes(q, rng, world, rules, n, *recorded, rec.neighbour_sum,
                        rec.neighbour_count, part)
        rec.stats += part
        if part[:, STAT_COLUMNS.index("start_failed")].any():
            break
        recorded = tuple(a[:, :0] for a in recorded)   # only the first call records
        done += n
        if progress is not None:
            progress(done * q.shape[0], episodes * q.shape[0])
    return rec
