"""Numba only: greedy test episodes replayed and recorded (``minibots.trajectories``).

The game is ``kernels.game``'s (``start_game``, ``step_game``: training's rules, one call
per joint step) driven by ``learning.greedy_action``, in the order of random draws of
``learning.evaluate_runs``, so the same generator states give the same episodes; only the
bookkeeping is new. ``_record_run`` is one run (serial), ``record_episodes`` prange's over
runs.
"""

import math

import numpy as np
from numba import njit, prange

from .game import Board, start_game, step_game
from .grid import encode_state
from .learning import (STAT_COLUMNS, episode_over, greedy_action, mean_path, tally,
                       tally_grid_robots)
from .options import JIT, PARALLEL_JIT

_START_FAILED = STAT_COLUMNS.index("start_failed")


@njit(**JIT)
def _bin_neighbours(px, py, straight, diagonal, n, nn_sum, nn_count):
    """Add one successful episode's nearest-robot distances per path bin.

    Robot i's path is its positions at steps 0..T (T = its moves, straight and diagonal;
    the last on the goal); point t falls in bin min(B - 1, B * t // T).
    """
    bins = nn_sum.shape[1]
    for i in range(n):
        T = straight[i] + diagonal[i]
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
    straight = np.zeros(n, np.int64)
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
            straight[i] = 0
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
                if board.step_len[i] > 1.0:
                    diagonal[i] += 1
                else:
                    straight[i] += 1
                rew = board.reward[i]
                if last and not (any_fail or board.arrived[i]) and rules.truncation_fail:
                    rew = -rules.L
                step_reward[t, i] = rew
                if board.arrived[i]:
                    arrive_at[i] = t + 1
                    n_parked += 1
            length = t + 1
            over, success, limit = episode_over(any_fail, n_parked, n, last)
            flags |= limit
            if over:
                break
        path_cm, path_steps = mean_path(straight, diagonal)
        tally(out, flags, success, path_cm, path_steps)
        tally_grid_robots(out, success, parked, straight, diagonal)
        if success and n > 1:
            _bin_neighbours(px, py, straight, diagonal, n, nn_sum, nn_count)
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
def record_episodes(q, rng, world, rules, episodes, xs, ys, rewards, steps, flags,
                    robot_flags, arrival, nn_sum, nn_count, stats):
    """_record_run of every run, in parallel (the arrays: trajectories.Recording's)."""
    for r in prange(q.shape[0]):
        _record_run(q[r], rng[r], world, rules, episodes, xs[r], ys[r], rewards[r], steps[r],
                    flags[r], robot_flags[r], arrival[r], nn_sum[r], nn_count[r], stats[r])
