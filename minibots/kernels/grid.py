"""The grid MDP of method.md sections 1-4: state encoding, start draws, the joint step.

Kernels see only arrays and scalars, bundled in two namedtuples built by ``minibots.world``:
``World`` (board, zone, goals, starts as lookup arrays) and ``Rules`` (reward, learning
and reading switches as scalars).
"""

from typing import NamedTuple

import numpy as np
from numba import njit

from .options import INLINE_JIT, JIT
from .rng import below

from ..rules import (ACTION_DX, ACTION_DY, CAUSES, COLLISION, DOUBLE, DOUBLE_PAPER,  # noqa: F401
                     FAR, FREE, IN_ZONE, MEDIUM, N_ACTIONS, NEAR, OFF_BOARD, ON_OTHER_GOAL,
                     OTHER_GOAL, OWN_GOAL, SINGLE, SQRT2, STEP_LIMIT, ZONE)

_NON_NEGATIVE = np.int64(2**63 - 1)

# Largest number of start draws before a start rule is declared unsatisfiable.
MAX_START_DRAWS = 100_000


class World(NamedTuple):
    """Board, zone, goals and start rules of one scenario as kernel lookup arrays."""

    size: int                 # lattice points per side (board_cm + 1)
    cell: np.ndarray          # int8 (robots, size, size): FREE / ZONE / OTHER_GOAL / OWN_GOAL
    goal_x: np.ndarray        # int64 (robots,)
    goal_y: np.ndarray        # int64 (robots,)
    start_cells: np.ndarray   # int64 (robots, max candidates): flat x * size + y
    start_count: np.ndarray   # int64 (robots,): candidates per robot
    min_spacing2: int         # least squared distance between start points (cm^2)
    closeness: np.ndarray     # float64 (no_neighbour + 1,): 1 - sqrt(d2) / D; 0 at no_neighbour
    dist_class: np.ndarray    # int64 (no_neighbour + 1,): NEAR / MEDIUM / FAR of d2
    no_neighbour: int         # d2 sentinel when no other robot counts
    state_stride: int         # 9 with other robots (d, g in the state), 1 for a lone robot
    n_states: int


class Rules(NamedTuple):
    """Reward, learning and schedule scalars, including the reading switches of spec 7."""

    k: float
    c: float
    L: float
    gamma: float
    eta: float
    algorithm: int            # SINGLE / DOUBLE / DOUBLE_PAPER
    max_steps: int
    collision_d2: int         # squared body diameter (cm^2): d2 <= this is a collision
    step_cost_per_cm: bool    # reward.step_cost == per_cm
    gradient_new: bool        # reward.gradient == new
    sequential: bool          # env.move_order == sequential
    parked_obstacles: bool    # env.parked_obstacles
    truncation_fail: bool     # train.truncation == fail
    discount_per_cm: bool     # train.discount == per_cm
    eps_start: float
    eps_decay: float
    eps_every: int
    explore_end: int          # first episode with epsilon = 0


@njit(**INLINE_JIT)
def index(v):
    """A non-negative int64 v as LLVM can see it is: numba then drops its negative-index
    wraparound (a compare and add per array) where v indexes an array. Costs one AND."""
    return v & _NON_NEGATIVE


@njit(**INLINE_JIT)
def encode_state(world, x, y, d2, g):
    """Flat state index of (x, y, distance class, gradient sign g in {-1, 0, 1})."""
    s = x * world.size + y
    if world.state_stride == 1:
        return s
    return (s * 3 + world.dist_class[index(d2)]) * 3 + (g + 1)


@njit(**JIT)
def epsilon_at(rules, episode):
    """Exploration rate of a 0-based episode: start * decay^(episode // every), 0 after."""
    if episode >= rules.explore_end:
        return 0.0
    return rules.eps_start * rules.eps_decay ** (episode // rules.eps_every)


@njit(**INLINE_JIT)
def _counts(parked, i, j, parked_obstacles):
    """Whether the pair (i, j) enters distances and collisions."""
    if parked[i] and parked[j]:
        return False
    return parked_obstacles or not (parked[i] or parked[j])


@njit(**INLINE_JIT)
def pair_distances(world, rules, x, y, parked, d2, fail, mark_collisions):
    """Squared distance from every robot to its nearest counted other robot, into d2.

    With mark_collisions, every counted pair at d2 <= collision_d2 gets COLLISION in fail.
    """
    n = x.shape[0]
    for i in range(n):
        d2[i] = world.no_neighbour
    for i in range(n):
        for j in range(i + 1, n):
            j = index(j)
            if not _counts(parked, i, j, rules.parked_obstacles):
                continue
            dx = x[i] - x[j]
            dy = y[i] - y[j]
            e = dx * dx + dy * dy
            d2[i] = min(d2[i], e)   # branch-free: which pair is nearest is data, not a pattern
            d2[j] = min(d2[j], e)
            if mark_collisions and e <= rules.collision_d2:
                fail[i] |= COLLISION
                fail[j] |= COLLISION


@njit(**INLINE_JIT)
def draw_starts(world, rng, x, y):
    """Draw start points by joint rejection until every pair is far enough apart.

    Returns False if MAX_START_DRAWS joint draws all failed (an unsatisfiable rule).
    """
    n = x.shape[0]
    size = world.size
    for _ in range(MAX_START_DRAWS):
        for i in range(n):
            p = world.start_cells[i, below(rng, world.start_count[i])]
            x[i] = p // size
            y[i] = p % size
        ok = True
        for i in range(n):
            for j in range(i + 1, n):
                dx = x[i] - x[j]
                dy = y[i] - y[j]
                e = dx * dx + dy * dy
                if e < world.min_spacing2:
                    ok = False
                    break
            if not ok:
                break
        if ok:
            return True
    return False


@njit(**INLINE_JIT)
def shuffle_order(rng, order):
    """Fisher-Yates shuffle of the move order (env.move_order = sequential)."""
    for i in range(order.shape[0] - 1, 0, -1):
        j = below(rng, i + 1)
        order[i], order[j] = order[j], order[i]


@njit(**INLINE_JIT)
def cell_outcome(world, i, px, py):
    """Failure flags and arrival of robot i on lattice point (px, py) of the board: the
    zone, another robot's goal, or its own goal."""
    code = world.cell[i, px, py]
    if code == ZONE:
        return IN_ZONE, False
    if code == OTHER_GOAL:
        return ON_OTHER_GOAL, False
    return 0, code == OWN_GOAL


@njit(**INLINE_JIT)
def _place(world, i, px, py):
    """Failure flags and arrival of robot i standing at (px, py)."""
    size = world.size
    if px < 0 or py < 0 or px >= size or py >= size:
        return OFF_BOARD, False
    return cell_outcome(world, i, px, py)


@njit(**INLINE_JIT)
def _stay(x, y, i, new_x, new_y, fail, arrived, step_len):
    """Robot i where it stands, before its move (if any): no failure, no arrival."""
    new_x[i] = x[i]
    new_y[i] = y[i]
    fail[i] = 0
    arrived[i] = False
    step_len[i] = 0.0


@njit(**INLINE_JIT)
def _move(world, x, y, i, action, new_x, new_y, fail, arrived, step_len):
    """Robot i's step by its action: the new point, step length, failures and arrival."""
    a = index(action)
    new_x[i] = x[i] + ACTION_DX[a]
    new_y[i] = y[i] + ACTION_DY[a]
    step_len[i] = SQRT2 if a % 2 == 1 else 1.0
    f, arr = _place(world, i, new_x[i], new_y[i])
    fail[i] |= f  # keeps a collision flagged by a robot that moved earlier
    arrived[i] = arr


@njit(**INLINE_JIT)
def joint_step(world, rules, x, y, parked, d2_old, g_old, actions, order,
               new_x, new_y, fail, arrived, d2_new, g_new, step_len, reward):
    """One joint step of all unparked robots; returns whether any robot failed.

    Inputs: positions x, y, the parked flags, the nearest squared distance d2_old and
    gradient sign g_old of the current states, one action per robot (ignored when parked)
    and, for sequential moves, the move order. Outputs (written in place): post-step
    positions, failure flags, arrivals, d2_new, g_new, step length (0 when parked) and
    reward per robot (meaningful for unparked robots only).
    """
    n = x.shape[0]
    cd2 = rules.collision_d2
    if not rules.sequential:   # each robot stays or moves, in one pass
        for i in range(n):
            _stay(x, y, i, new_x, new_y, fail, arrived, step_len)
            if not parked[i]:
                _move(world, x, y, i, actions[i], new_x, new_y, fail, arrived, step_len)
    else:   # all stay, then move one at a time in order, checked against the others
        for i in range(n):
            _stay(x, y, i, new_x, new_y, fail, arrived, step_len)
        for m in range(n):
            i = index(order[m])
            if parked[i]:
                continue
            _move(world, x, y, i, actions[i], new_x, new_y, fail, arrived, step_len)
            # Checked against the others' current positions (moved or not yet).
            for j in range(n):
                if j == i or not _counts(parked, i, j, rules.parked_obstacles):
                    continue
                dx = new_x[i] - new_x[j]
                dy = new_y[i] - new_y[j]
                if dx * dx + dy * dy <= cd2:
                    fail[i] |= COLLISION
                    fail[j] |= COLLISION
    pair_distances(world, rules, new_x, new_y, parked, d2_new, fail, not rules.sequential)
    any_fail = False
    for i in range(n):
        if parked[i]:
            continue
        g = np.int64(np.sign(d2_new[i] - d2_old[i]))
        g_new[i] = g
        any_fail |= fail[i] != 0
        reward[i] = step_reward(rules, fail[i] != 0, arrived[i], g, g_old[i],
                                world.closeness[index(d2_new[i])], step_len[i])
    return any_fail


@njit(**INLINE_JIT)
def step_reward(rules, failed, arrived, g, g_old, closeness, step_len):
    """The reward of one robot's step (method.md 4.3): -L on failure, +L on arrival, else
    minus the proximity term (weighted 1.5 when the gradient sign of the reading is
    negative) and the step cost, times the step length under the per_cm step cost.
    closeness is 1 - d / D of the nearest counted robot (0 with none)."""
    if failed:
        return -rules.L
    if arrived:
        return rules.L
    gs = g if rules.gradient_new else g_old
    b = 1.5 if gs < 0 else 1.0
    r = -(b * rules.k * closeness + rules.c)
    if rules.step_cost_per_cm:
        r *= step_len
    return r
