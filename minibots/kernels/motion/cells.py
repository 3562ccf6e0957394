"""Numba only: cell moves (physics.md section 9), the lockstep rules of motion.action cell.

An action moves a robot from the lattice point it stands on (``Slots.xi, yi``) to the
neighbouring one (``Slots.tx, ty``, set by ``kernels.begin_decisions``). While the motion
model drives the robots there, ``aim`` points every moving robot's commanded heading at its
target every motion.steer_s, and ``check_moves`` runs after every check interval:
arrival within motion.arrive_mm (the robot stops and waits), the centre in the zone
(``places.in_zone``, motion.zone_check) or off the board, centres within a body diameter
(any counted pair), and the timeout
(``stalled``). A failure stops every robot of its episode. ``end_moves`` then scores the
step with the grid's own joint step on the lattice points (``grid.joint_step``: state,
d_i, g_i, reward with its step length, arrival, termination), adding the failures the grid
step does not have as the in-move causes (``rules.MOVE_CAUSES``); Q updates and episode
bookkeeping are those of the grid (train.max_steps, truncation, per-cm discount).
"""

import math

import numpy as np
from numba import njit, prange

from ..grid import COLLISION, IN_ZONE, OFF_BOARD, SQRT2, encode_state, joint_step
from ..options import INLINE_JIT, JIT, PARALLEL_JIT
from ..physics.dynamics import advance_robot
from ...layout import C_CHI
from ...rules import COLLISION_IN_MOVE, OFF_BOARD_IN_MOVE, STALLED, ZONE_IN_MOVE
from .places import in_zone, off_board
from .slots import close_step, learn_step, mark_collisions, take_centres


@njit(**JIT)
def aim(s, moving, x_m, y_m):
    """Point every moving robot's commanded heading (s.chi) at its target."""
    runs, slots, n = s.x.shape
    for r in range(runs):
        for p in range(slots):
            for i in range(n):
                if moving[r, p, i]:
                    s.chi[r, p, i] = math.atan2(s.ty[r, p, i] - 100.0 * y_m[r, p, i],
                                                s.tx[r, p, i] - 100.0 * x_m[r, p, i])


@njit(**INLINE_JIT)
def check_move_slot(world, rules, geo, s, moving, x_m, y_m, r, p, elapsed_s, timed_out):
    """The checks of one slot after a check interval (see check_moves); returns the
    number of its robots still moving."""
    n = s.x.shape[2]
    if not take_centres(s, moving, x_m, y_m, r, p, True):
        return 0
    s.step_s[r, p] = elapsed_s
    failed = False
    for i in range(n):
        if not moving[r, p, i]:
            continue
        nx, ny = s.x[r, p, i], s.y[r, p, i]
        if math.hypot(s.tx[r, p, i] - nx, s.ty[r, p, i] - ny) <= geo.arrive_cm:
            moving[r, p, i] = False
            s.arrive_s[r, p, i] = s.clock_s[r, p] + elapsed_s
            continue
        if off_board(geo, nx, ny):
            s.fail[r, p, i] |= OFF_BOARD
            failed = True
        elif in_zone(world, geo, i, nx, ny):
            s.fail[r, p, i] |= IN_ZONE
            failed = True
    failed |= mark_collisions(world, rules, s, r, p)
    still = 0
    for i in range(n):
        if moving[r, p, i] and timed_out and not failed:
            s.fail[r, p, i] |= STALLED
        if failed or timed_out:
            moving[r, p, i] = False
        still += moving[r, p, i]
    return still


@njit(**JIT)
def check_moves(world, rules, geo, s, moving, x_m, y_m, elapsed_s, timed_out):
    """Checks after a check interval of a joint step: x_m, y_m (runs, slots, robots) are
    the motion model's centres in m, elapsed_s the time into the step, timed_out whether
    it is motion.move_timeout_s. Adds the travelled distance (chords between checks); a
    robot within arrive_cm of its target stops; a centre off the board or in the zone
    (in_zone), or two counted centres within a body diameter, fail the robot and stop its
    episode;
    at the timeout the robots still moving fail with STALLED. Returns the number of robots
    still moving."""
    runs, slots, n = s.x.shape
    still = 0
    for r in range(runs):
        for p in range(slots):
            still += check_move_slot(world, rules, geo, s, moving, x_m, y_m, r, p,
                                     elapsed_s, timed_out)
    return still


@njit(**JIT)
def ode_move_slot(world, rules, geo, s, moving, x_m, y_m, params, state, istate, rng,
                  command, diag, check_steps, no_rec, r, p):
    """ode_moves for slot (r, p) alone (a call: parfors leave its loops alone)."""
    n = s.x.shape[2]
    first = (r * s.x.shape[1] + p) * n
    for c in range(geo.timeout_checks):
        any_moving = False
        for i in range(n):
            if not moving[r, p, i]:
                continue
            any_moving = True
            if c and c % geo.steer_checks == 0:
                s.chi[r, p, i] = math.atan2(s.ty[r, p, i] - 100.0 * y_m[r, p, i],
                                            s.tx[r, p, i] - 100.0 * x_m[r, p, i])
                command[C_CHI, first + i] = s.chi[r, p, i]
            advance_robot(params, state, istate, rng, command, first + i, check_steps, diag,
                          no_rec, -1, 1, 1)
        if not any_moving:
            return
        if check_move_slot(world, rules, geo, s, moving, x_m, y_m, r, p,
                           (c + 1) * geo.check_s, c + 1 == geo.timeout_checks) == 0:
            return


@njit(**PARALLEL_JIT)
def ode_moves(world, rules, geo, s, moving, x_m, y_m, params, state, istate, rng, command,
              diag, check_steps, no_rec):
    """A joint step under ode fused into one call: every slot (in parallel) integrates its
    moving robots check interval by check interval (``dynamics.advance_robot``, each robot
    on its own noise stream), aims them every steer_checks and runs check_move_slot after
    each interval; the same results as lockstep.play_moves' loop of advance +
    check_moves calls. The robots are ``RobotBatch`` columns in (run, slot, robot) order;
    ``moving`` is its activity mask, x_m, y_m its centre rows (all shaped like s.x)."""
    runs, slots = s.x.shape[0], s.x.shape[1]
    for k in prange(runs * slots):
        ode_move_slot(world, rules, geo, s, moving, x_m, y_m, params, state, istate, rng,
                      command, diag, check_steps, no_rec, k // slots, k % slots)


@njit(**INLINE_JIT)
def _in_move(seen, grid):
    """The in-move causes of a robot's failures seen during the move (``seen``) that the
    grid step (``grid``) does not have."""
    extra = seen & STALLED
    if (seen & COLLISION) and not (grid & COLLISION):
        extra |= COLLISION_IN_MOVE
    if (seen & IN_ZONE) and not (grid & IN_ZONE):
        extra |= ZONE_IN_MOVE
    if (seen & OFF_BOARD) and not (grid & OFF_BOARD):
        extra |= OFF_BOARD_IN_MOVE
    return extra


@njit(**INLINE_JIT)
def end_move_run(q, world, rules, rng, s, r, learn, counters, stats, grid_fail, arrived,
                 d2_new, g_new, step_len, reward, order):
    """end_moves for run r alone (q, rng, counters, stats: that run's; the rest: one
    robot's scratch each); the number of its episodes that ended."""
    slots, n = s.x.shape[1], s.x.shape[2]
    gamma_diagonal = rules.gamma ** SQRT2 if rules.discount_per_cm else rules.gamma
    ended = 0
    for p in range(slots):
        if not s.live[r, p]:
            continue
        xi, yi, tx, ty = s.xi[r, p], s.yi[r, p], s.tx[r, p], s.ty[r, p]
        parked, fail = s.parked[r, p], s.fail[r, p]
        any_fail = joint_step(world, rules, xi, yi, parked, s.d2_grid[r, p], s.g[r, p],
                              s.action[r, p], order, tx, ty, grid_fail, arrived, d2_new,
                              g_new, step_len, reward)
        for i in range(n):
            if parked[i]:
                fail[i] = 0
                continue
            extra = _in_move(fail[i], grid_fail[i])
            fail[i] = grid_fail[i] | extra
            if extra:
                reward[i] = -rules.L
                any_fail = True
        last = s.t[r, p] == rules.max_steps - 1
        for i in range(n):
            if parked[i]:
                s.reward[r, p, i] = 0.0
                continue
            s2 = 0
            if not (any_fail or arrived[i]):
                s2 = encode_state(world, tx[i], ty[i], d2_new[i], g_new[i])
            learn_step(q, rules, rng, s, r, p, i, reward[i], any_fail or arrived[i], last, s2,
                       g_new[i], gamma_diagonal if step_len[i] > 1.0 else rules.gamma, learn,
                       counters)
        n_parked = 0
        for i in range(n):
            xi[i] = tx[i]
            yi[i] = ty[i]
            s.d2_grid[r, p, i] = d2_new[i]
            s.arrived[r, p, i] = arrived[i] and not parked[i]
            s.flags[r, p] |= fail[i]
            if arrived[i]:
                parked[i] = True
            n_parked += parked[i]
        s.clock_s[r, p] += s.step_s[r, p]
        ended += close_step(s, r, p, any_fail, n_parked == n and not any_fail, last,
                            counters, stats)
    return ended


@njit(**JIT)
def end_moves(q, world, rules, rng, s, learn, counters, stats):
    """Score the joint step just moved by the grid's rules on the lattice points (see the
    module docstring), update the tables if ``learn``, and close the episodes that ended
    (stats[r]: MOTION_STAT_COLUMNS; counters[r]: robot-steps, successes). Returns the
    number of episodes that ended."""
    n = s.x.shape[2]
    grid_fail = np.zeros(n, np.int64)
    arrived = np.zeros(n, np.bool_)
    d2_new = np.zeros(n, np.int64)
    g_new = np.zeros(n, np.int64)
    step_len = np.zeros(n)
    reward = np.zeros(n)
    order = np.arange(n)
    ended = 0
    for r in range(s.x.shape[0]):
        ended += end_move_run(q[r], world, rules, rng[r], s, r, learn, counters[r], stats[r],
                              grid_fail, arrived, d2_new, g_new, step_len, reward, order)
    return ended
