"""Numba only: the navigation rules on continuous poses (physics.md section 8).

Many episodes are stepped in lockstep: runs r (each with its own tables q[r] and generator
rng[r]) times slots p (episodes of one run played at once) times robots i, every per-robot
array shaped (runs, slots, robots). One decision is three calls:

1. ``begin_decisions``: idle slots start their run's next episode (lattice start draws of
   ``grid.draw_starts``, the initial headings), then every moving robot picks its action
   (``learning.choose_action``); ``moving`` is the motion model's activity mask. A slot
   with ``given_start`` / ``given_actions`` takes its start / actions from the caller
   instead (the environments of ``minibots.envs``, which play one slot).
2. After every check interval of the motion model, ``check_decisions``: failures and
   arrivals at the current poses. A robot whose nearest lattice point is its goal stops
   there; a failure stops the whole episode's robots (the decision is cut short). The
   checks keep each robot's squared distance to its nearest counted robot (``d2_new``).
3. ``end_decisions``: with the last check's distances, the gradient signs, rewards (kept
   in ``Slots.reward``) and states of the decision, the Q updates, and the bookkeeping of
   episodes that ended.

The rules are the grid's (method.md section 4, ``kernels.grid``) with centres in cm instead
of lattice points: the state uses the nearest lattice point, d_i, g_i and dist_ij the
continuous centre distances; collision is centres within the body diameter; the zone is
its closed rectangle (``in_zone``, motion.zone_check); goals go by the nearest lattice point;
off board is the centre leaving [0, board_cm] (by more than motion.board_margin_cm, the
wobble of a robot turning on the edge). Every
decision counts as one step (step length 1: ``reward.step_cost`` and ``train.discount``
per_cm act as per_step). Random draws, per run in slot order: the start draws and initial
headings of the slots that start, then each moving robot's action, then (learning) each
robot's update, so results do not depend on thread counts or on the motion model's
batching. All three kernels are serial: one decision of every episode costs microseconds
here against milliseconds of physics.
"""

import math
from typing import NamedTuple

import numpy as np
from numba import njit

from ...rules import MOVE_CAUSES
from ..grid import (ACTION_DX, ACTION_DY, COLLISION, STEP_LIMIT, _counts,
                    draw_starts, encode_state, epsilon_at, step_reward)
from ..learning import (ROBOT_STEPS, START_FAILED, STAT_COLUMNS, WINS, choose_action, tally,
                       tally_robots, update)
from ..options import INLINE_JIT, JIT, SERIAL_JIT
from .places import nearest_point, place
from ..rng import uniform

# Per-run statistics: learning.STAT_COLUMNS, these sums over successful episodes, then the
# episodes with each failure only cell moves have (rules.MOVE_CAUSES).
MOTION_STAT_COLUMNS = STAT_COLUMNS + ("time_s_sum", "decisions_sum") + tuple(
    name for name, _ in MOVE_CAUSES)
_TIME_S, _DECISIONS = len(STAT_COLUMNS), len(STAT_COLUMNS) + 1
_MOVE_CAUSE0 = len(STAT_COLUMNS) + 2
_MOVE_BITS = np.array([bit for _, bit in MOVE_CAUSES], np.int64)
HEADING_RAD = math.pi / 4.0   # action a commands the world heading a * 45 degrees


class Geometry(NamedTuple):
    """Scalars of the continuous rules, of the decision timing and of cell moves."""

    board_lo: float        # off board when a centre leaves [board_lo, board_hi] (cm)
    board_hi: float
    zone_region: bool      # motion.zone_check region: the zone is the rectangle below;
    zone_x_lo: float       # else a centre is in it when its nearest lattice point is
    zone_x_hi: float
    zone_y_lo: float
    zone_y_hi: float
    diagonal_cm: float     # D of the proximity term, board_cm * sqrt(2)
    decision_s: float      # one decision period (s)
    check_s: float         # interval of the checks inside a decision (s)
    random_heading: bool   # initial headings uniform, else heading_rad
    heading_rad: float
    cell_moves: bool       # motion.action cell: an action is a move to a lattice point
    arrive_cm: float       # cell moves: arrived when the centre is this close to the target
    steer_checks: int      # cell moves: check intervals between two aims at the target
    timeout_checks: int    # cell moves: check intervals before a joint step times out


class Slots(NamedTuple):
    """Episode state of every (run, slot): per-slot arrays (runs, slots), per-robot arrays
    (runs, slots, robots); positions in cm, headings in rad."""

    live: np.ndarray       # bool: an episode is being played in this slot
    fresh: np.ndarray      # bool per robot: started this decision (the mover must reset it)
    episode: np.ndarray    # int64: the run's episode index played here (its epsilon)
    t: np.ndarray          # int64: decisions taken in this episode
    flags: np.ndarray      # int64: failure flags of the episode so far
    xi: np.ndarray         # int64 per robot: start lattice point (draw_starts scratch);
    yi: np.ndarray         # cell moves: the lattice point the robot stands on
    x: np.ndarray          # float64 per robot: centre (cm) at the last check
    y: np.ndarray
    psi0: np.ndarray       # float64 per robot: initial heading of a fresh robot (rad)
    chi: np.ndarray        # float64 per robot: commanded heading of this decision (rad)
    parked: np.ndarray     # bool per robot: on its goal since an earlier decision
    d2: np.ndarray         # float64 per robot: squared distance to the nearest counted robot
    d2_new: np.ndarray
    g: np.ndarray          # int64 per robot: gradient sign of the current state
    state: np.ndarray      # int64 per robot: tabular state index
    action: np.ndarray     # int64 per robot
    fail: np.ndarray       # int64 per robot: failure flags of this decision
    arrived: np.ndarray    # bool per robot: reached its goal in this decision
    path_cm: np.ndarray    # float64 per robot: distance travelled in this episode
    decisions: np.ndarray  # int64 per robot: decisions it moved in
    arrive_s: np.ndarray   # float64 per robot: time it reached its goal (s)
    reward: np.ndarray     # float64 per robot: reward of the last decision (0 if parked)
    tx: np.ndarray         # int64 per robot, cell moves: the target of the move
    ty: np.ndarray
    d2_grid: np.ndarray    # int64 per robot, cell moves: d2 between the lattice points
    clock_s: np.ndarray    # float64 (runs, slots), cell moves: episode time at the step start
    step_s: np.ndarray     # float64 (runs, slots), cell moves: how long this step has lasted
    given_start: np.ndarray    # bool: the slot's next start is xi, yi as set by the caller
    given_actions: np.ndarray  # bool: the decisions' actions are action as set by the caller
    started: np.ndarray    # int64 (runs,): episodes started so far (the next episode index)


def make_slots(runs: int, slots: int, robots: int, first_episode: int = 0) -> Slots:
    """Zeroed lockstep state; no episode live; the next episode of every run first_episode."""
    shape, per_robot = (runs, slots), (runs, slots, robots)

    def z(shp, dtype=np.float64):
        return np.zeros(shp, dtype)
    return Slots(
        live=z(shape, np.bool_), fresh=z(per_robot, np.bool_), episode=z(shape, np.int64),
        t=z(shape, np.int64), flags=z(shape, np.int64), xi=z(per_robot, np.int64),
        yi=z(per_robot, np.int64), x=z(per_robot), y=z(per_robot), psi0=z(per_robot),
        chi=z(per_robot), parked=z(per_robot, np.bool_), d2=z(per_robot), d2_new=z(per_robot),
        g=z(per_robot, np.int64), state=z(per_robot, np.int64),
        action=z(per_robot, np.int64), fail=z(per_robot, np.int64),
        arrived=z(per_robot, np.bool_), path_cm=z(per_robot), decisions=z(per_robot, np.int64),
        arrive_s=z(per_robot), reward=z(per_robot), tx=z(per_robot, np.int64),
        ty=z(per_robot, np.int64), d2_grid=z(per_robot, np.int64), clock_s=z(shape),
        step_s=z(shape), given_start=z(shape, np.bool_),
        given_actions=z(shape, np.bool_), started=np.full(runs, first_episode, np.int64))


@njit(**INLINE_JIT)
def nearest_d2(world, rules, x, y, parked, d2):
    """Squared centre distance (cm^2) from every robot to its nearest counted other robot
    (world.no_neighbour when none counts), into d2."""
    n = x.shape[0]
    for i in range(n):
        d2[i] = np.float64(world.no_neighbour)
    for i in range(n):
        for j in range(i + 1, n):
            if not _counts(parked, i, j, rules.parked_obstacles):
                continue
            dx = x[i] - x[j]
            dy = y[i] - y[j]
            e = dx * dx + dy * dy
            d2[i] = min(d2[i], e)
            d2[j] = min(d2[j], e)


@njit(**INLINE_JIT)
def d2_index(world, d2):
    """The integer d2 whose distance class equals that of the continuous d2: the classes'
    bounds are whole cm^2 (36, 100), so ceil keeps d2 <= bound exact."""
    return min(np.int64(math.ceil(d2)), np.int64(world.no_neighbour))


@njit(**INLINE_JIT)
def continuous_state(world, x, y, d2, g):
    """Tabular state of a robot centred at (x, y) cm (nearest lattice point)."""
    return encode_state(world, nearest_point(x, world.size), nearest_point(y, world.size),
                        d2_index(world, d2), g)


@njit(**INLINE_JIT)
def _start_slot(world, rules, geo, rng, s, r, p):
    """Draw a start for slot p of run r (or take xi, yi if given_start); False if no start
    could be drawn."""
    if not (s.given_start[r, p] or draw_starts(world, rng, s.xi[r, p], s.yi[r, p])):
        return False
    n = s.xi.shape[2]
    for i in range(n):
        s.x[r, p, i] = np.float64(s.xi[r, p, i])
        s.y[r, p, i] = np.float64(s.yi[r, p, i])
        s.psi0[r, p, i] = (2.0 * math.pi * uniform(rng) if geo.random_heading
                           else geo.heading_rad)
        s.parked[r, p, i] = False
        s.g[r, p, i] = 0
        s.path_cm[r, p, i] = 0.0
        s.decisions[r, p, i] = 0
        s.arrive_s[r, p, i] = 0.0
        s.fresh[r, p, i] = True
    nearest_d2(world, rules, s.x[r, p], s.y[r, p], s.parked[r, p], s.d2[r, p])
    for i in range(n):
        s.state[r, p, i] = continuous_state(world, s.x[r, p, i], s.y[r, p, i],
                                            s.d2[r, p, i], 0)
        s.d2_grid[r, p, i] = np.int64(s.d2[r, p, i])   # lattice starts: whole cm^2
    s.clock_s[r, p] = 0.0
    s.live[r, p] = True
    s.episode[r, p] = s.started[r]
    s.started[r] += 1
    s.t[r, p] = 0
    s.flags[r, p] = 0
    return True


@njit(**SERIAL_JIT)
def begin_run(q, world, rules, geo, rng, s, r, last_episode, learn, moving, counters):
    """begin_decisions for run r alone (q, rng, counters: that run's); the live slots.
    Compiled on its own, not inlined: begin_decisions and surrogate_play share it."""
    slots, n = s.x.shape[1], s.x.shape[2]
    live = 0
    for p in range(slots):
        for i in range(n):
            s.fresh[r, p, i] = False
        if not s.live[r, p] and s.started[r] < last_episode:
            if not _start_slot(world, rules, geo, rng, s, r, p):
                counters[START_FAILED] = 1
    for p in range(slots):
        eps = epsilon_at(rules, s.episode[r, p]) if learn and s.live[r, p] else 0.0
        for i in range(n):
            s.fail[r, p, i] = 0
            s.arrived[r, p, i] = False
            moving[r, p, i] = s.live[r, p] and not s.parked[r, p, i]
            if moving[r, p, i]:
                a = (s.action[r, p, i] if s.given_actions[r, p]
                     else choose_action(q, i, s.state[r, p, i], eps, rng))
                s.action[r, p, i] = a
                if geo.cell_moves:
                    s.tx[r, p, i] = s.xi[r, p, i] + ACTION_DX[a]
                    s.ty[r, p, i] = s.yi[r, p, i] + ACTION_DY[a]
                    s.chi[r, p, i] = math.atan2(s.ty[r, p, i] - s.y[r, p, i],
                                                s.tx[r, p, i] - s.x[r, p, i])
                else:
                    s.chi[r, p, i] = a * HEADING_RAD
        s.step_s[r, p] = 0.0
        live += s.live[r, p]
    return live


@njit(**JIT)
def begin_decisions(q, world, rules, geo, rng, s, last_episode, learn, moving, counters):
    """Start episodes in idle slots while a run's episodes below last_episode remain, then
    choose the actions of every moving robot; moving (runs, slots, robots) is set to the
    robots that move in this decision; counters[r, START_FAILED] = 1: no start was drawn.
    Returns the number of live slots."""
    live = 0
    for r in range(s.x.shape[0]):
        live += begin_run(q[r], world, rules, geo, rng[r], s, r, last_episode, learn,
                          moving, counters[r])
    return live


@njit(**INLINE_JIT)
def check_slot(world, rules, geo, s, moving, x_m, y_m, r, p, elapsed_s, chords):
    """The checks of one slot (see check_decisions); with ``chords`` the travelled
    distance grows by the chord since the last check (else the motion model adds it).
    Returns the number of its robots still moving."""
    n = s.x.shape[2]
    if not take_centres(s, moving, x_m, y_m, r, p, chords):
        return 0
    failed = False
    for i in range(n):
        if not moving[r, p, i]:
            continue
        f, arr = place(world, geo, i, s.x[r, p, i], s.y[r, p, i])
        s.fail[r, p, i] |= f
        failed |= f != 0
        if arr:
            s.arrived[r, p, i] = True
            moving[r, p, i] = False
            s.arrive_s[r, p, i] = s.t[r, p] * geo.decision_s + elapsed_s
    failed |= mark_collisions(world, rules, s, r, p)
    still = 0
    for i in range(n):
        if failed:
            moving[r, p, i] = False
        still += moving[r, p, i]
    return still


@njit(**INLINE_JIT)
def take_centres(s, moving, x_m, y_m, r, p, chords):
    """Whether slot (r, p) has a moving robot; the moving robots' centres (cm) from the
    motion model's (m), with ``chords`` their travelled distance grown by the chord since
    the last check (else the motion model adds it)."""
    any_moving = False
    for i in range(s.x.shape[2]):
        if not moving[r, p, i]:
            continue
        any_moving = True
        nx = 100.0 * x_m[r, p, i]
        ny = 100.0 * y_m[r, p, i]
        if chords:
            s.path_cm[r, p, i] += math.hypot(nx - s.x[r, p, i], ny - s.y[r, p, i])
        s.x[r, p, i] = nx
        s.y[r, p, i] = ny
    return any_moving


@njit(**INLINE_JIT)
def mark_collisions(world, rules, s, r, p):
    """Slot (r, p)'s nearest counted distances into d2_new, and COLLISION on every robot
    whose nearest counted robot is within the body diameter; whether any robot collided."""
    nearest_d2(world, rules, s.x[r, p], s.y[r, p], s.parked[r, p], s.d2_new[r, p])
    hit = False
    for i in range(s.x.shape[2]):
        if s.d2_new[r, p, i] <= rules.collision_d2:
            s.fail[r, p, i] |= COLLISION
            hit = True
    return hit


@njit(**INLINE_JIT)
def settle_slot(world, rules, s, moving, x_m, y_m, r, p):
    """check_slot where no check can fire (as the surrogate's horizon proves): the moving
    robots' centres and the nearest-robot distances (chords=False)."""
    take_centres(s, moving, x_m, y_m, r, p, False)
    nearest_d2(world, rules, s.x[r, p], s.y[r, p], s.parked[r, p], s.d2_new[r, p])


@njit(**JIT)
def check_decisions(world, rules, geo, s, moving, x_m, y_m, elapsed_s):
    """Checks after a check interval: x_m, y_m (runs, slots, robots) are the motion
    model's centres in m, elapsed_s the time into the decision. Adds the travelled
    distance (chords between checks), stops robots on their goal and every robot of an
    episode with a failure; d2_new gets the nearest-robot distances (``nearest_d2``) of
    every slot with a robot still moving. Returns the number of robots still moving."""
    runs, slots, n = s.x.shape
    still = 0
    for r in range(runs):
        for p in range(slots):
            still += check_slot(world, rules, geo, s, moving, x_m, y_m, r, p, elapsed_s,
                                True)
    return still


@njit(**SERIAL_JIT)
def end_run(q, world, rules, geo, rng, s, r, learn, counters, stats):
    """end_decisions for run r alone (q, rng, counters, stats: that run's); the number of
    its episodes that ended. Compiled on its own, shared like begin_run."""
    slots, n = s.x.shape[1], s.x.shape[2]
    ended = 0
    for p in range(slots):
        if not s.live[r, p]:
            continue
        x, y, parked = s.x[r, p], s.y[r, p], s.parked[r, p]
        d2n = s.d2_new[r, p]    # as of the decision's last check, at these centres
        any_fail = False
        for i in range(n):
            any_fail |= s.fail[r, p, i] != 0
        last = s.t[r, p] == rules.max_steps - 1
        for i in range(n):
            if parked[i]:
                s.reward[r, p, i] = 0.0
                continue
            g = np.int64(np.sign(d2n[i] - s.d2[r, p, i]))
            close = 0.0
            if d2n[i] < world.no_neighbour:
                close = 1.0 - math.sqrt(d2n[i]) / geo.diagonal_cm
            # a decision is one step of length 1 (per_cm acts as per_step)
            rew = step_reward(rules, s.fail[r, p, i] != 0, s.arrived[r, p, i], g,
                              s.g[r, p, i], close, 1.0)
            s2 = 0
            if not (any_fail or s.arrived[r, p, i]):
                s2 = continuous_state(world, x[i], y[i], d2n[i], g)
            learn_step(q, rules, rng, s, r, p, i, rew, any_fail or s.arrived[r, p, i], last,
                       s2, g, rules.gamma, learn, counters)
        n_parked = 0
        for i in range(n):
            s.d2[r, p, i] = d2n[i]
            s.flags[r, p] |= s.fail[r, p, i]
            if s.arrived[r, p, i]:
                parked[i] = True
            n_parked += parked[i]
        ended += close_step(s, r, p, any_fail, n_parked == n, last, counters, stats)
    return ended


@njit(**INLINE_JIT)
def learn_step(q, rules, rng, s, r, p, i, rew, terminal, last, s2, g, discount, learn,
               counters):
    """A moving robot's scored step: counted (counters[ROBOT_STEPS], its decisions), at the
    step limit under train.truncation fail -L and terminal, then its reward, the Q update
    (if learn), its new state and gradient sign."""
    counters[ROBOT_STEPS] += 1
    s.decisions[r, p, i] += 1
    if last and not terminal and rules.truncation_fail:
        rew = -rules.L
        terminal = True
    s.reward[r, p, i] = rew
    if learn:
        update(q, rules, i, s.state[r, p, i], s.action[r, p, i], rew, s2, terminal,
               discount, rng)
    s.state[r, p, i] = s2
    s.g[r, p, i] = g


@njit(**INLINE_JIT)
def close_step(s, r, p, any_fail, success, last, counters, stats):
    """Count the step just scored and close slot (r, p)'s episode if it failed, succeeded
    or reached the step limit (then flagged STEP_LIMIT); 1 if it ended, else 0."""
    s.t[r, p] += 1
    if not (any_fail or success or last):
        return 0
    if last and not (any_fail or success):
        s.flags[r, p] |= STEP_LIMIT
    finish(s, r, p, success, counters, stats)
    return 1


@njit(**JIT)
def end_decisions(q, world, rules, geo, rng, s, learn, counters, stats):
    """Rewards, states and (if learn) Q updates of the decision just played; episodes that
    ended add to stats[r] (MOTION_STAT_COLUMNS) and free their slot. counters[r] gets
    (robot-decisions, successes). Returns the number of episodes that ended."""
    ended = 0
    for r in range(s.x.shape[0]):
        ended += end_run(q[r], world, rules, geo, rng[r], s, r, learn, counters[r], stats[r])
    return ended


@njit(**INLINE_JIT)
def finish(s, r, p, success, counters, out):
    """Add an ended episode to its run's statistics (out, counters: that run's) and free
    the slot."""
    n = s.x.shape[2]
    flags = s.flags[r, p]
    path = 0.0
    steps = 0.0
    time_s = 0.0
    at_goal = 0
    slowest = 0
    for i in range(n):
        path += s.path_cm[r, p, i]
        steps += s.decisions[r, p, i]
        time_s += s.arrive_s[r, p, i]
        at_goal += s.parked[r, p, i]
        slowest = max(slowest, s.decisions[r, p, i])
    tally(out, flags, success, path / n, steps / n)
    tally_robots(out, success, at_goal, n, slowest, steps / n)
    for c in range(_MOVE_BITS.shape[0]):
        if flags & _MOVE_BITS[c]:
            out[_MOVE_CAUSE0 + c] += 1.0
    if success:
        counters[WINS] += 1
        out[_TIME_S] += time_s / n
        out[_DECISIONS] += s.t[r, p]
    s.live[r, p] = False
