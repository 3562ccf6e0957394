"""Tabular single / double Q-learning over many independent runs (method.md section 5).

Three layers: ``run_episode`` is the unit of work (one episode of one run, learning or
greedy), ``train_run`` / ``evaluate_run`` loop over one run's episodes, and
``train_chunk`` / ``evaluate_runs`` ``prange`` over runs. Training also has its loop
compiled for one robot and for four (``train_chunk_for``): the same source, the robot count
a constant. Each run owns its tables ``q[r]`` (robots, states, tables, actions), its
generator ``rng[r]`` and its episode buffers, so results are identical for any thread count
and chunking.

Random draws, in order, per joint step: for each unparked robot in index order its action
(if epsilon > 0, one 64-bit draw: exploring when its top 53 bits as a uniform in [0, 1)
are below epsilon, the action then being its low 3 bits; when greedy, a tie index only if
several actions share the greedy value); the move order if sequential; then for each
unparked robot in index order its update (double: the table bit, then a tie index at s'
only if several actions tie there).
"""

from typing import NamedTuple

import numpy as np
from numba import njit, prange

from .grid import (DOUBLE, N_ACTIONS, SINGLE, SQRT2, STEP_CM, STEP_LIMIT, epsilon_at, index,
                   draw_start_points, land, move, nearest, shuffle_order, state_at,
                   step_reward)
from .options import INLINE_JIT, PARALLEL_JIT, SERIAL_JIT
from .intrinsics import lowest_bit, popcount, prefetch, stack_copy, stack_zeros, tied_actions
from .rng import below, bit, next_u64, store_words, u53

# Columns of the per-run test statistics written by evaluate_runs.
# The last three are the metric readings' sums (method.md section 8): the share of robots at
# their goal (every episode), the slowest robot's moves (successful episodes) and the mean
# moves over robots (every episode).
STAT_COLUMNS = ("episodes", "success", "no_failure", "truncated", "off_board", "zone",
                "other_goal", "collision", "step_limit", "path_cm_sum", "path_steps_sum",
                "start_failed", "robots_at_goal_sum", "joint_steps_sum", "all_path_steps_sum")
_SUCCESS, _NO_FAILURE, _TRUNCATED, _CAUSE0 = 1, 2, 3, 4
_PATH_CM, _PATH_STEPS, _START_FAILED = 9, 10, 11
_AT_GOAL, _JOINT_STEPS, _ALL_PATH_STEPS = 12, 13, 14
assert N_ACTIONS == 8   # an exploring action is the low 3 bits of a draw
_ACTION_BITS = np.uint64(N_ACTIONS - 1)


class Buffers(NamedTuple):
    """One run's episode arrays, views into its Scratch: per robot (one entry each), its
    point on World's padded board and step state; and the two discounts."""

    pos: np.ndarray
    d2: np.ndarray
    d2_new: np.ndarray
    g: np.ndarray
    g_new: np.ndarray
    state: np.ndarray
    state_new: np.ndarray
    action: np.ndarray
    order: np.ndarray
    fail: np.ndarray
    straight: np.ndarray
    diagonal: np.ndarray
    parked: np.ndarray
    arrived: np.ndarray
    discount: np.ndarray      # (2,): of a straight and of a diagonal step


@njit(**INLINE_JIT)
def _argmax(q, i, s, table, rng):
    """argmax_a of table ``table`` (or of A + B when table is -1), ties broken uniformly.

    Branch-light: the tied actions as a bit mask (vector instructions); a random draw
    picks the pick-th tied action (in index order) only when there are several.
    """
    tied = tied_actions(q, i, s, max(table, 0), table < 0)
    count = popcount(tied)
    if count > 1:
        for _ in range(below(rng, count)):
            tied &= tied - 1  # drop the lowest tied action
    return lowest_bit(tied)


@njit(**INLINE_JIT)
def greedy_action(q, i, s, rng):
    """argmax_a of Q (single) or A + B (double) at state s, ties broken uniformly."""
    return _argmax(q, i, s, -1 if q.shape[2] == 2 else 0, rng)


@njit(**INLINE_JIT)
def choose_action(q, i, s, eps, rng):
    """Epsilon-greedy action of robot i at state s: one draw decides exploration (its top
    53 bits as a uniform against eps) and the random action (its low 3 bits)."""
    if eps > 0.0:
        u = next_u64(rng)
        if u53(u) < eps:
            return np.int64(u & _ACTION_BITS)
    return greedy_action(q, i, s, rng)


@njit(**INLINE_JIT)
def _max(q, i, s, t):
    m = q[i, s, t, 0]
    for b in range(1, N_ACTIONS):
        m = max(m, q[i, s, t, b])
    return m


@njit(**INLINE_JIT)
def update(q, rules, i, s, a, r, s2, terminal, discount, rng):
    """One single / double / paper-literal double Q update of robot i's tables."""
    t = 0
    if rules.algorithm != SINGLE:
        t = 1 - bit(rng)   # which of A (0, on a 1 bit) and B (1) learns
    s, a, s2 = index(s), index(a), index(s2)
    old = q[i, s, t, a]   # read first: its address then needs no branch on t
    target = r
    if not terminal:
        if rules.algorithm == SINGLE:
            target += discount * _max(q, i, s2, 0)
        elif rules.algorithm == DOUBLE:
            target += discount * q[i, s2, 1 - t, _argmax(q, i, s2, t, rng)]
        else:
            target += discount * _max(q, i, s2, 1 - t)
    q[i, s, t, a] = old + rules.eta * (target - old)


@njit(**INLINE_JIT)
def _prefetch_rows(q, i, s):
    """Request robot i's table rows at state s (both tables of double Q)."""
    prefetch(q, i, s, 0)
    if q.shape[2] == 2:
        prefetch(q, i, s, 1)


@njit(**INLINE_JIT)
def run_episode(q, world, rules, rng, buf, eps, learn):
    """Play one episode of one run; learn from it if ``learn``.

    Returns (failure flags, success, robot-steps, path cm, path moves), the path being the
    mean over robots; flags is -1 if no start could be drawn. The generator state is held
    on the stack (in registers) during the episode and stored back at its end.
    """
    s = stack_copy(rng, 4)
    result = _play(q, world, rules, s, buf, eps, learn)
    store_words(rng, s[0], s[1], s[2], s[3])
    return result


@njit(**INLINE_JIT)
def _play(q, world, rules, rng, buf, eps, learn):
    """run_episode with the generator state rng."""
    pos, d2, d2n, g, gn = buf.pos, buf.d2, buf.d2_new, buf.g, buf.g_new
    state, state_new, action, order, fail = (buf.state, buf.state_new, buf.action,
                                             buf.order, buf.fail)
    straight, diagonal, parked, arrived = buf.straight, buf.diagonal, buf.parked, buf.arrived
    discount = buf.discount
    n = pos.shape[0]
    if not draw_start_points(world, rng, pos):
        return -1, False, 0, 0.0, 0.0
    for i in range(n):
        parked[i] = 0
        g[i] = 0
        straight[i] = 0
        diagonal[i] = 0
        order[i] = i
    nearest(world, rules, pos, parked, d2)
    for i in range(n):
        state[i] = state_at(world, pos[i], d2[i], 0)
        _prefetch_rows(q, i, state[i])
    discount[0] = rules.gamma
    discount[1] = rules.gamma ** SQRT2 if rules.discount_per_cm else rules.gamma
    flags = 0
    success = False
    robot_steps = 0
    n_parked = 0
    for t in range(rules.max_steps):
        for i in range(n):
            if parked[i] == 0:
                action[i] = choose_action(q, i, state[i], eps, rng)
        if rules.sequential:
            shuffle_order(rng, order)
        move(world, rules, pos, parked, action, order, fail)
        nearest(world, rules, pos, parked, d2n)
        any_fail = False
        for i in range(n):   # outcomes and next states, their rows prefetched
            arrived[i] = 0
            if parked[i] != 0:
                continue
            arrived[i], gn[i] = land(world, rules, i, pos[i], d2[i], d2n[i], fail)
            any_fail |= fail[i] != 0
            state_new[i] = state_at(world, pos[i], d2n[i], gn[i])
            _prefetch_rows(q, i, state_new[i])
        last = t == rules.max_steps - 1
        for i in range(n):   # learn
            if parked[i] == 0:
                robot_steps += 1
                a = index(action[i])
                diag = a & 1   # odd actions are the diagonal ones
                if not learn:   # path counts: tests only
                    diagonal[i] += diag
                    straight[i] += 1 - diag
                terminal = any_fail or arrived[i] != 0
                rew = step_reward(rules, fail[i] != 0, arrived[i] != 0, gn[i], g[i],
                                  world.closeness[index(d2n[i])], STEP_CM[a])
                if last and not terminal and rules.truncation_fail:
                    rew = -rules.L
                    terminal = True
                if learn:
                    disc = discount[diag]   # a load, not a branch on the heading
                    update(q, rules, i, state[i], a, rew, state_new[i], terminal, disc, rng)
                state[i] = state_new[i]
                g[i] = gn[i]
            d2[i] = d2n[i]
            flags |= fail[i]
            if arrived[i] != 0:
                parked[i] = 1
                n_parked += 1
        over, success, limit = episode_over(any_fail, n_parked, n, last)
        flags |= limit
        if over:
            break
    path_cm, path_steps = mean_path(straight, diagonal)
    return flags, success, robot_steps, path_cm, path_steps


@njit(**INLINE_JIT)
def episode_over(any_fail, n_parked, robots, last):
    """After a joint step: (the episode is over, it succeeded, the flags it adds). A failure
    ends it, every robot parked is a success, else its last step is the step limit."""
    if any_fail:
        return True, False, 0
    if n_parked == robots:
        return True, True, 0
    return last, False, STEP_LIMIT if last else 0


@njit(**INLINE_JIT)
def mean_path(straight, diagonal):
    """Mean over the robots of the path (cm: a diagonal move is sqrt 2) and of the moves,
    from each robot's counts of straight and diagonal moves."""
    n = straight.shape[0]
    path_cm = 0.0
    path_steps = 0.0
    for i in range(n):
        path_cm += straight[i] + SQRT2 * diagonal[i]
        path_steps += straight[i] + diagonal[i]
    return path_cm / n, path_steps / n


class Scratch(NamedTuple):
    """One run's episode scratch: one row per robot (its fields side by side, so a robot's
    values share one base address) of 14 integer columns, and two discounts."""

    ints: np.ndarray
    floats: np.ndarray


@njit(**INLINE_JIT)
def stack_scratch(n):
    """A zeroed Scratch of n robots on the caller's stack (intrinsics.stack_zeros): private
    to its thread, and memory the tables' stores cannot touch."""
    return Scratch(stack_zeros(n, 14, np.int64), stack_zeros(1, 2, np.float64))


@njit(**INLINE_JIT)
def _columns(scratch):
    """The Buffers of a Scratch: its columns."""
    i = scratch.ints
    return Buffers(i[:, 0], i[:, 1], i[:, 2], i[:, 3], i[:, 4], i[:, 5], i[:, 6], i[:, 7],
                   i[:, 8], i[:, 9], i[:, 10], i[:, 11], i[:, 12], i[:, 13], scratch.floats[0])


# A training's counters, (runs, len(COUNTER_COLUMNS)) int64: robot-steps (robot-decisions
# under a physical motion model), training successes, and 1 once a start draw failed.
COUNTER_COLUMNS = ("robot_steps", "wins", "start_failed")
ROBOT_STEPS, WINS, START_FAILED = range(len(COUNTER_COLUMNS))


@njit(**INLINE_JIT)
def _train_episodes(q, rng, world, rules, first_episode, last_episode, counters, robots):
    """train_run's loop for ``robots`` robots (q.shape[0]). Where it is a literal, LLVM
    unrolls every loop over the robots."""
    buf = _columns(stack_scratch(robots))
    for e in range(first_episode, last_episode):
        flags, success, steps, _, _ = run_episode(
            q, world, rules, rng, buf, epsilon_at(rules, e), True)
        if flags < 0:
            counters[START_FAILED] = 1
            return
        counters[ROBOT_STEPS] += steps
        counters[WINS] += success


@njit(**SERIAL_JIT)
def train_run(q, rng, world, rules, first_episode, last_episode, counters):
    """Serial training of one run on episodes [first_episode, last_episode), any robot
    count (train_run_for picks the kernel of a count)."""
    _train_episodes(q, rng, world, rules, first_episode, last_episode, counters, q.shape[0])


@njit(**SERIAL_JIT)
def train_run_one(q, rng, world, rules, first_episode, last_episode, counters):
    """train_run compiled for the lone robot."""
    _train_episodes(q, rng, world, rules, first_episode, last_episode, counters, 1)


@njit(**SERIAL_JIT)
def train_run_four(q, rng, world, rules, first_episode, last_episode, counters):
    """train_run compiled for four robots (every scenario of the paper)."""
    _train_episodes(q, rng, world, rules, first_episode, last_episode, counters, 4)


@njit(**PARALLEL_JIT)
def train_chunk(q, rng, world, rules, first_episode, last_episode, counters):
    """Train every run on episodes [first_episode, last_episode) of its schedule.

    counters[r] accumulates (robot-steps, training successes, start-draw failure).
    """
    for r in prange(q.shape[0]):
        train_run(q[r], rng[r], world, rules, first_episode, last_episode, counters[r])


@njit(**PARALLEL_JIT)
def train_chunk_one(q, rng, world, rules, first_episode, last_episode, counters):
    """train_chunk of the lone robot."""
    for r in prange(q.shape[0]):
        train_run_one(q[r], rng[r], world, rules, first_episode, last_episode, counters[r])


@njit(**PARALLEL_JIT)
def train_chunk_four(q, rng, world, rules, first_episode, last_episode, counters):
    """train_chunk of four robots."""
    for r in prange(q.shape[0]):
        train_run_four(q[r], rng[r], world, rules, first_episode, last_episode, counters[r])


# The robot counts with kernels of their own: (serial, parallel) training kernel.
_COMPILED_FOR = {1: (train_run_one, train_chunk_one), 4: (train_run_four, train_chunk_four)}


def train_run_for(robots: int):
    """The serial training kernel for ``robots`` robots: one compiled for that count (5-25 %
    faster), else train_run. Each compiles (or loads) on first use."""
    return _COMPILED_FOR.get(robots, (train_run, train_chunk))[0]


def train_chunk_for(robots: int):
    """The parallel training kernel for ``robots`` robots, as train_run_for."""
    return _COMPILED_FOR.get(robots, (train_run, train_chunk))[1]


@njit(**INLINE_JIT)
def tally(out, flags, success, path_cm, path_steps):
    """Add one test episode (its failure flags, success and mean path) to the counts and
    sums of ``out`` (STAT_COLUMNS)."""
    out[0] += 1.0
    if success:
        out[_SUCCESS] += 1.0
        out[_PATH_CM] += path_cm
        out[_PATH_STEPS] += path_steps
    if (flags & ~STEP_LIMIT) == 0:
        out[_NO_FAILURE] += 1.0
        if not success:
            out[_TRUNCATED] += 1.0
    for c in range(5):
        if flags & (1 << c):
            out[_CAUSE0 + c] += 1.0


@njit(**INLINE_JIT)
def tally_robots(out, success, at_goal, robots, slowest_moves, mean_moves):
    """Add one test episode's metric readings to ``out``: the share of its robots at their
    goal, its slowest robot's moves (if it succeeded: its length in joint steps) and the
    mean moves over its robots (every episode, failed or not)."""
    out[_AT_GOAL] += at_goal / robots
    out[_ALL_PATH_STEPS] += mean_moves
    if success:
        out[_JOINT_STEPS] += slowest_moves


@njit(**INLINE_JIT)
def tally_grid_robots(out, success, parked, straight, diagonal):
    """tally_robots from a lattice episode's per-robot parked flags and move counts."""
    n = parked.shape[0]
    at_goal = 0
    slowest = 0
    total = 0
    for i in range(n):
        at_goal += parked[i] != 0
        moves = straight[i] + diagonal[i]
        slowest = max(slowest, moves)
        total += moves
    tally_robots(out, success, at_goal, n, slowest, total / n)


@njit(**SERIAL_JIT)
def evaluate_run(q, rng, world, rules, episodes, out):
    """Greedy test of one run; out gets the counts and sums named by STAT_COLUMNS."""
    buf = _columns(stack_scratch(q.shape[0]))
    out[:] = 0.0
    for _ in range(episodes):
        flags, success, _, path_cm, path_steps = run_episode(
            q, world, rules, rng, buf, 0.0, False)
        if flags < 0:
            out[_START_FAILED] = 1.0
            return
        tally(out, flags, success, path_cm, path_steps)
        tally_grid_robots(out, success, buf.parked, buf.straight, buf.diagonal)


@njit(**PARALLEL_JIT)
def evaluate_runs(q, rng, world, rules, episodes, stats):
    """Greedy test (epsilon 0, no learning) of every run on ``episodes`` fresh episodes."""
    for r in prange(q.shape[0]):
        evaluate_run(q[r], rng[r], world, rules, episodes, stats[r])
