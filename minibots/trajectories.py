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

Layers as in the kernels: ``_record_run`` is one run (serial), ``_record_runs`` prange's
over runs, ``record_runs`` is the Python driver that allocates the outputs.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit, prange

from .kernels.game import Board, start_game, step_game
from .kernels.grid import STEP_LIMIT, SQRT2, Rules, World, encode_state
from .kernels.learning import STAT_COLUMNS, greedy_action, tally
from .kernels.options import JIT, PARALLEL_JIT

NEIGHBOUR_BINS = 10
_START_FAILED = STAT_COLUMNS.index("start_failed")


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
                  same episodes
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


@njit(**JIT)
def _bin_neighbours(px, py, moves, n, nn_sum, nn_count):
    """Add one successful episode's nearest-robot distances per path bin.

    Robot i's path is its positions at steps 0..T (T = moves[i], its last one on the
    goal); point t falls in bin min(B - 1, B * t // T).
    """
    bins = nn_sum.shape[1]
    for i in range(n):
        T = moves[i]
        for t in range(T + 1):
            best = np.inf
            for j in range(n):
                if j != i:
                    dx = px[t, i] - px[t, j]
                    dy = py[t, i] - py[t, j]
                    best = min(best, math.sqrt(dx * dx + dy * dy))
            b = min(bins - 1, (bins * t) // max(T, 1))
            nn_sum[i, b] += best
            nn_count[i, b] += 1


@njit(**JIT)
def _new_board(n):
    """A Board (kernels.game) of n robots, allocated by the run's own thread."""
    i = np.zeros((10, n), np.int64)
    f = np.zeros((2, n), np.float64)
    b = np.zeros((2, n), np.bool_)
    return Board(i[0], i[1], i[2], i[3], b[0], np.arange(n), i[4], i[5], i[6], i[7], i[8],
                 b[1], f[0], f[1])


@njit(**JIT)
def _record_run(q, rng, world, rules, episodes, xs, ys, rewards, steps, flags_out,
                robot_flags, arrival, nn_sum, nn_count, out):
    """One run's greedy test episodes, as evaluate_run plays them, recorded.

    The game itself is kernels.game's (start_game, step_game): the state a robot acts on
    is encoded from the board, which for every robot still moving is run_episode's cached
    state (both are encode_state of the post-step x, y, d2, g).
    """
    n = q.shape[0]
    board = _new_board(n)
    x, y, parked = board.x, board.y, board.parked
    action = np.zeros(n, np.int64)
    moving = np.zeros(n, np.bool_)
    px = np.zeros((rules.max_steps + 1, n), np.int64)
    py = np.zeros((rules.max_steps + 1, n), np.int64)
    moves = np.zeros(n, np.int64)
    diagonal = np.zeros(n, np.int64)
    robot_fail = np.zeros(n, np.int64)
    arrive_at = np.zeros(n, np.int64)
    step_reward = np.zeros((rules.max_steps, n))
    record = xs.shape[0]
    out[:] = 0.0
    for e in range(episodes):
        if not start_game(world, rules, rng, board, True):
            out[_START_FAILED] = 1.0
            return
        for i in range(n):
            moves[i] = 0
            diagonal[i] = 0
            robot_fail[i] = 0
            arrive_at[i] = -1
            px[0, i] = x[i]
            py[0, i] = y[i]
        flags = 0
        success = False
        n_parked = 0
        length = 0
        for t in range(rules.max_steps):
            for i in range(n):
                moving[i] = not parked[i]
                if moving[i]:
                    s = encode_state(world, x[i], y[i], board.d2[i], board.g[i])
                    action[i] = greedy_action(q, i, s, rng)
            any_fail = step_game(world, rules, rng, board, action)
            last = t == rules.max_steps - 1
            for i in range(n):
                px[t + 1, i] = x[i]
                py[t + 1, i] = y[i]
                flags |= board.fail[i]
                robot_fail[i] |= board.fail[i]
                step_reward[t, i] = 0.0
                if not moving[i]:
                    continue
                moves[i] += 1
                if board.step_len[i] > 1.0:
                    diagonal[i] += 1
                rew = board.reward[i]
                if last and not (any_fail or board.arrived[i]) and rules.truncation_fail:
                    rew = -rules.L
                step_reward[t, i] = rew
                if board.arrived[i]:
                    arrive_at[i] = t + 1
                    n_parked += 1
            length = t + 1
            if any_fail:
                break
            if n_parked == n:
                success = True
                break
            if last:
                flags |= STEP_LIMIT
        path_cm = 0.0
        path_steps = 0.0
        for i in range(n):
            path_cm += (moves[i] - diagonal[i]) + SQRT2 * diagonal[i]
            path_steps += moves[i]
        tally(out, flags, success, path_cm / n, path_steps / n)
        if success and n > 1:
            _bin_neighbours(px, py, moves, n, nn_sum, nn_count)
        if e < record:
            steps[e] = length
            flags_out[e] = flags
            for i in range(n):
                robot_flags[e, i] = robot_fail[i]
                arrival[e, i] = arrive_at[i]
                for t in range(rules.max_steps + 1):
                    k = min(t, length)
                    xs[e, t, i] = px[k, i]
                    ys[e, t, i] = py[k, i]
                for t in range(rules.max_steps):
                    rewards[e, t, i] = step_reward[t, i] if t < length else 0.0


@njit(**PARALLEL_JIT)
def _record_runs(q, rng, world, rules, episodes, xs, ys, rewards, steps, flags, robot_flags,
                 arrival, nn_sum, nn_count, stats):
    for r in prange(q.shape[0]):
        _record_run(q[r], rng[r], world, rules, episodes, xs[r], ys[r], rewards[r], steps[r],
                    flags[r], robot_flags[r], arrival[r], nn_sum[r], nn_count[r], stats[r])


def record_runs(q: np.ndarray, rng: np.ndarray, world: World, rules: Rules, episodes: int,
                record: int) -> Recording:
    """Play every run's ``episodes`` greedy test episodes from generator states ``rng``
    (advanced in place, as evaluate_runs would) and record them.

    q has the kernels' shape (runs, robots, states, tables, 8); the first ``record``
    episodes of each run keep their full paths.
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
    _record_runs(q, rng, world, rules, episodes, rec.xs, rec.ys, rec.rewards, rec.steps,
                 rec.flags, rec.robot_flags, rec.arrival, rec.neighbour_sum,
                 rec.neighbour_count, rec.stats)
    return rec
