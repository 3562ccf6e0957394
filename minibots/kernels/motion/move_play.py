"""Numba only: lockstep.play with the surrogate of cell moves, fused.

One call plays up to ``max_steps`` joint steps of every slot, the runs in parallel:
per joint step ``slots.begin_run`` (starts, actions), the mover's start for fresh robots,
``move_surrogate.move_slot`` for every slot with moving robots, then
``cells.end_move_run`` (rewards, Q updates, ended episodes). A run's draws come from its
own generator and its robots' surrogate streams, so its results are those of the Python
loop over begin_decisions, surrogate_moves and end_moves, which advances all runs one
joint step at a time; the fused loop saves the three kernel dispatches per joint step.
"""

import numpy as np
from numba import njit, prange

from ..options import JIT, PARALLEL_JIT
from .cells import end_move_run
from .move_surrogate import move_slot
from .slots import begin_run


@njit(**JIT)
def move_play_run(q, world, rules, geo, rng, s, r, last_episode, learn, counters, stats,
                  moving, table, srng, last, psi, max_steps):
    """move_play for run r alone (q, rng, counters, stats: that run's); returns (its
    episodes ended, whether it has played them all or could not draw a start)."""
    slots, n = s.x.shape[1], s.x.shape[2]
    sx, sy, ux, uy = np.empty(n), np.empty(n), np.empty(n), np.empty(n)
    dep, dur, prog, path, event = np.empty(n), np.empty(n), np.empty(n), np.empty(n), np.empty(n)
    cause = np.empty(n, np.int64)
    moves = np.empty(n, np.bool_)
    grid_fail, d2_new, g_new = np.zeros(n, np.int64), np.zeros(n, np.int64), np.zeros(n, np.int64)
    arrived = np.zeros(n, np.bool_)
    step_len, reward = np.zeros(n), np.zeros(n)
    order = np.arange(n)
    ended = 0
    for _ in range(max_steps):
        live = begin_run(q, world, rules, geo, rng, s, r, last_episode, learn, moving,
                         counters)
        if counters[2] != 0 or live == 0:
            return ended, True
        for p in range(slots):
            any_moving = False
            for i in range(n):
                b = (r * slots + p) * n + i
                if s.fresh[r, p, i]:     # the mover's start
                    last[b] = -1
                    psi[b] = s.psi0[r, p, i]
                any_moving |= moving[r, p, i]
            if any_moving:
                move_slot(world, rules, geo, s, moving, table, srng, last, psi, r, p, sx, sy,
                          ux, uy, dep, dur, prog, path, event, cause, moves)
        ended += end_move_run(q, world, rules, rng, s, r, learn, counters, stats, grid_fail,
                              arrived, d2_new, g_new, step_len, reward, order)
    return ended, False


@njit(**PARALLEL_JIT)
def move_play(q, world, rules, geo, rng, s, last_episode, learn, counters, stats, moving,
              table, srng, last, psi, max_steps):
    """Up to max_steps joint steps of every run's slots (move_play_run), the runs in
    parallel. Returns (episodes ended, whether every run is done)."""
    runs = s.x.shape[0]
    ended = np.zeros(runs, np.int64)
    done = np.zeros(runs, np.bool_)
    for r in prange(runs):
        ended[r], done[r] = move_play_run(q[r], world, rules, geo, rng[r], s, r,
                                          last_episode, learn, counters[r], stats[r], moving,
                                          table, srng, last, psi, max_steps)
    return ended.sum(), done.all()
