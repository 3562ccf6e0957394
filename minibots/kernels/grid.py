"""The grid MDP of method.md sections 1-4: state encoding, start draws, the joint step.

Kernels see only arrays and scalars, bundled in two namedtuples built by ``minibots.world``:
``World`` (board, zone, goals, starts as lookup arrays) and ``Rules`` (reward, learning
and reading switches as scalars).

A joint step is ``move`` (every unparked robot, simultaneously or in order), ``nearest``
(the distances after it) and ``land`` per robot (failures, arrival, gradient sign), on
points of the padded board. Training (``learning``) calls them in its own loop;
``joint_step`` is the same three on lattice coordinates, for the environments and the
recordings.
"""

from typing import NamedTuple

import numpy as np
from numba import njit

from .options import INLINE_JIT, JIT, SERIAL_JIT
from .rng import below

from ..rules import (ACTION_DX, ACTION_DY, CAUSES, COLLISION, DOUBLE, DOUBLE_PAPER,  # noqa: F401
                     FAR, FREE, IN_ZONE, MEDIUM, N_ACTIONS, NEAR, OFF_BOARD, ON_OTHER_GOAL,
                     OTHER_GOAL, OWN_GOAL, SINGLE, SQRT2, STEP_LIMIT, ZONE)

_NON_NEGATIVE = np.int64(2**63 - 1)
ARRIVED = 128   # World.outcome: the robot's own goal (above the failure flags)
STEP_CM = np.where(np.arange(N_ACTIONS) % 2 == 1, SQRT2, 1.0)   # the length of each action

# Largest number of start draws before a start rule is declared unsatisfiable.
MAX_START_DRAWS = 100_000


class World(NamedTuple):
    """Board, zone, goals and start rules of one scenario as kernel lookup arrays."""

    size: int                 # lattice points per side (board_cm + 1)
    cell: np.ndarray          # int8 (robots, size, size): FREE / ZONE / OTHER_GOAL / OWN_GOAL
    goal_x: np.ndarray        # int64 (robots,)
    goal_y: np.ndarray        # int64 (robots,)
    start_count: np.ndarray   # int64 (robots,): candidates per robot
    min_spacing2: int         # least squared distance between start points (cm^2)
    closeness: np.ndarray     # float64 (no_neighbour + 1,): 1 - sqrt(d2) / D; 0 at no_neighbour
    dist_class: np.ndarray    # int64 (no_neighbour + 1,): NEAR / MEDIUM / FAR of d2
    no_neighbour: int         # d2 sentinel when no other robot counts
    state_stride: int         # 9 with other robots (d, g in the state), 1 for a lone robot
    n_states: int
    # The board padded by one lattice point on each side, points numbered p = (x + 1) *
    # pad + (y + 1): a robot's position is one index, moved by one add (delta), and what
    # standing on a point means is one lookup (outcome), also one step off the board.
    pad: int                  # size + 2
    outcome: np.ndarray       # uint8 (robots, pad * pad): failure flags | ARRIVED
    cell_x: np.ndarray        # int32 (pad * pad): x of a point (-1 .. size)
    cell_y: np.ndarray        # int32 (pad * pad)
    state_base: np.ndarray    # int32 (pad * pad): (x * size + y) * state_stride, 0 off the board
    delta: np.ndarray         # int32 (N_ACTIONS,): the index step of each action
    start_points: np.ndarray  # int32 (robots, max candidates): each robot's start points
    # scenario.start_draw = spaced: the board's edge points in order around it, and the
    # least number of steps along it between two starts; empty and 0 for rejection.
    start_ring: np.ndarray    # int32 (edge points,)
    start_gap: int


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
def point(world, x, y):
    """The padded point of lattice point (x, y) (World.pad)."""
    return (x + 1) * world.pad + (y + 1)


@njit(**INLINE_JIT)
def state_at(world, p, d2, g):
    """Flat state index of padded point p, the nearest squared distance d2 (its distance
    class) and gradient sign g in {-1, 0, 1}; a lone robot's state is its point alone."""
    s = np.int64(world.state_base[index(p)])
    if world.state_stride == 1:
        return s
    return s + world.dist_class[index(d2)] * 3 + (g + 1)


@njit(**INLINE_JIT)
def encode_state(world, x, y, d2, g):
    """Flat state index of (x, y, distance class of d2, gradient sign g)."""
    return state_at(world, point(world, x, y), d2, g)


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
def nearest(world, rules, pos, parked, d2):
    """Squared distance from every robot (at padded points pos) to its nearest counted
    other robot (no_neighbour if none), into d2."""
    n = pos.shape[0]
    for i in range(n):
        d2[i] = world.no_neighbour
    for i in range(n):
        xi, yi = world.cell_x[index(pos[i])], world.cell_y[index(pos[i])]
        for j in range(i + 1, n):
            j = index(j)
            if not _counts(parked, i, j, rules.parked_obstacles):
                continue
            dx = xi - world.cell_x[index(pos[j])]
            dy = yi - world.cell_y[index(pos[j])]
            e = dx * dx + dy * dy
            d2[i] = min(d2[i], e)   # branch-free: which pair is nearest is data, not a pattern
            d2[j] = min(d2[j], e)


@njit(**INLINE_JIT)
def draw_start_points(world, rng, pos):
    """Draw start points (padded), every pair far enough apart, by the scenario's start_draw.

    Returns False if MAX_START_DRAWS draws all failed (an unsatisfiable rule).
    """
    if world.start_gap > 0:
        return _draw_spaced(world, rng, pos)
    return _draw_rejection(world, rng, pos)


@njit(**INLINE_JIT)
def _far_apart(world, pos):
    """Whether every pair of points in pos is at least sqrt(min_spacing2) apart."""
    n = pos.shape[0]
    for i in range(n):
        xi, yi = world.cell_x[index(pos[i])], world.cell_y[index(pos[i])]
        for j in range(i + 1, n):
            dx = xi - world.cell_x[index(pos[j])]
            dy = yi - world.cell_y[index(pos[j])]
            if dx * dx + dy * dy < world.min_spacing2:
                return False
    return True


@njit(**INLINE_JIT)
def _draw_rejection(world, rng, pos):
    """Joint rejection: every robot a uniform candidate, all redrawn until far enough apart."""
    n = pos.shape[0]
    for _ in range(MAX_START_DRAWS):
        for i in range(n):
            pos[i] = world.start_points[i, below(rng, world.start_count[i])]
        if _far_apart(world, pos):
            return True
    return False


@njit(**SERIAL_JIT)
def _draw_spaced(world, rng, pos):
    """The same distribution as _draw_rejection for robots that share the edge ring, in
    about 2n draws however crowded it is: a uniform placement of the robots around the
    ring with at least start_gap steps between neighbours (robot 0 on a uniform point,
    the gaps' slack a uniform composition, the others in a uniform order), redrawn until
    every pair is also far enough apart in the plane. A pair that is, is at least
    start_gap steps apart along the ring (a step is 1 cm), so the redraws keep exactly the
    valid placements, each as likely (docs/method.md section 2)."""
    n = pos.shape[0]
    ring = world.start_ring
    points, gap, bars = ring.shape[0], world.start_gap, n - 1
    places = points - n * gap + bars       # slack units and bars, in a row
    if places < bars:
        return False
    for _ in range(MAX_START_DRAWS):
        first = below(rng, points)
        # Floyd's draw of `bars` distinct places in [0, places), kept sorted in pos[1:].
        for k in range(bars):
            top = places - bars + k
            t = below(rng, top + 1)
            for q in range(1, k + 1):
                if pos[q] == t:
                    t = top
                    break
            q = k + 1
            while q > 1 and pos[q - 1] > t:
                pos[q] = pos[q - 1]
                q -= 1
            pos[q] = t
        # The k-th robot round the ring is k gaps and the slack before its bar past the first.
        pos[0] = ring[first]
        for k in range(1, n):
            pos[k] = ring[(first + k * gap + pos[k] - (k - 1)) % points]
        for i in range(bars, 1, -1):   # which robot stands where: Fisher-Yates on pos[1:]
            j = 1 + below(rng, i)
            pos[i], pos[j] = pos[j], pos[i]
        if _far_apart(world, pos):
            return True
    return False


@njit(**INLINE_JIT)
def shuffle_order(rng, order):
    """Fisher-Yates shuffle of the move order (env.move_order = sequential)."""
    for i in range(order.shape[0] - 1, 0, -1):
        j = below(rng, i + 1)
        order[i], order[j] = order[j], order[i]


@njit(**INLINE_JIT)
def move(world, rules, pos, parked, actions, order, fail):
    """Every unparked robot's move by its action, in place; fail is cleared, then gets the
    collisions of sequential moves (each robot, in order, checked against the others'
    points, moved or not). A simultaneous step's collisions are land's."""
    n = pos.shape[0]
    for i in range(n):
        fail[i] = 0
    if not rules.sequential:
        for i in range(n):
            if not parked[i]:
                pos[i] += world.delta[index(actions[i])]
        return
    for m in range(n):
        i = index(order[m])
        if parked[i]:
            continue
        pos[i] += world.delta[index(actions[i])]
        xi, yi = world.cell_x[index(pos[i])], world.cell_y[index(pos[i])]
        for j in range(n):
            if j == i or not _counts(parked, i, j, rules.parked_obstacles):
                continue
            dx = xi - world.cell_x[index(pos[j])]
            dy = yi - world.cell_y[index(pos[j])]
            if dx * dx + dy * dy <= rules.collision_d2:
                fail[i] |= COLLISION
                fail[j] |= COLLISION


@njit(**INLINE_JIT)
def land(world, rules, i, p, d2_old, d2_new, fail):
    """Robot i after its move, at padded point p with nearest squared distances d2_old
    before and d2_new after the step: its failure flags (added to fail[i]: off the board,
    zone, another's goal, a simultaneous step's collision), arrival and gradient sign."""
    o = world.outcome[i, index(p)]
    hit = not rules.sequential and d2_new <= rules.collision_d2
    fail[i] |= (o & ~ARRIVED) | (COLLISION if hit else 0)
    return o >= ARRIVED, (d2_new > d2_old) - (d2_new < d2_old)


@njit(**INLINE_JIT)
def cell_outcome(world, i, px, py):
    """Failure flags and arrival of robot i on lattice point (px, py) of the board: the
    zone, another robot's goal, or its own goal."""
    o = world.outcome[i, index(point(world, px, py))]
    return o & ~ARRIVED, o >= ARRIVED


@njit(**JIT)
def _points(world, x, y):
    """The padded points of lattice coordinates x, y."""
    pos = np.empty(x.shape[0], np.int64)
    for i in range(x.shape[0]):
        pos[i] = point(world, x[i], y[i])
    return pos


@njit(**JIT)
def pair_distances(world, rules, x, y, parked, d2, fail, mark_collisions):
    """nearest for lattice coordinates x, y. With mark_collisions, every robot whose
    nearest counted robot is within a body diameter gets COLLISION in fail."""
    nearest(world, rules, _points(world, x, y), parked, d2)
    if mark_collisions:
        for i in range(x.shape[0]):
            if d2[i] <= rules.collision_d2:
                fail[i] |= COLLISION


@njit(**INLINE_JIT)
def draw_starts(world, rng, x, y):
    """draw_start_points as lattice coordinates x, y (x holds the points meanwhile)."""
    if not draw_start_points(world, rng, x):
        return False
    for i in range(x.shape[0]):
        y[i] = world.cell_y[index(x[i])]
        x[i] = world.cell_x[index(x[i])]
    return True


@njit(**JIT)
def joint_step(world, rules, x, y, parked, d2_old, g_old, actions, order,
               new_x, new_y, fail, arrived, d2_new, g_new, step_len, reward):
    """One joint step of all unparked robots on lattice coordinates (the environments' and
    recordings' form of move, nearest and land); returns whether any robot failed.

    Inputs: positions x, y, the parked flags, the nearest squared distance d2_old and
    gradient sign g_old of the current states, one action per robot (ignored when parked)
    and, for sequential moves, the move order. Outputs (written in place): post-step
    positions, failure flags, arrivals, d2_new, g_new, step length (0 when parked) and
    reward per robot (meaningful for unparked robots only).
    """
    n = x.shape[0]
    pos = _points(world, x, y)
    move(world, rules, pos, parked, actions, order, fail)
    nearest(world, rules, pos, parked, d2_new)
    any_fail = False
    for i in range(n):
        new_x[i] = world.cell_x[index(pos[i])]
        new_y[i] = world.cell_y[index(pos[i])]
        arrived[i] = False
        step_len[i] = 0.0
        if parked[i]:   # still a collision partner
            if not rules.sequential and d2_new[i] <= rules.collision_d2:
                fail[i] |= COLLISION
            continue
        arrived[i], g_new[i] = land(world, rules, i, pos[i], d2_old[i], d2_new[i], fail)
        step_len[i] = STEP_CM[index(actions[i])]
    for i in range(n):
        if parked[i]:
            continue
        any_fail |= fail[i] != 0
        reward[i] = step_reward(rules, fail[i] != 0, arrived[i], g_new[i], g_old[i],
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
