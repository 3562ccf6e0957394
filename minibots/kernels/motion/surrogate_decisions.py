"""Numba only: a held decision of the surrogate in lockstep slots (``motion.surrogate``).

A decision (``surrogate_decision``) advances a slot's robots by as many check intervals
at once as no check could fire in (``_horizon``: no robot can reach a zone or goal cell
or the edge of the board, no pair can close to a body diameter, with margins for the
switch jumps), or by one interval where a check may fire, checking after that one only:
the checks fire at the intervals they would fire at if made after every interval (tested),
at a fraction of the cost. ``surrogate_play`` fuses whole waves of decisions.
The robots' arrays travel as a ``Fleet``, the model's constants as a ``Model``.
"""

import math
from typing import NamedTuple

import numpy as np
from numba import njit, prange

from ..grid import _counts
from ..learning import START_FAILED
from ..options import INLINE_JIT, JIT, PARALLEL_JIT, SERIAL_JIT
from .places import nearest_point
from .slots import begin_run, check_slot, end_run, settle_slot
from .surrogate_kinematics import (CCW, CW, MOVED, REST, ROTATE, SPEED_BOUND, TRANSLATE,
                                   advance_body, draw_rates, enter, heading_error,
                                   turn_yaw_jump, wrap)


class Fleet(NamedTuple):
    """The surrogate robots of every slot: flat arrays indexed by robot
    b = (run * slots + slot) * robots + i, and views shaped (runs, slots, robots[, ...])."""

    rng: np.ndarray        # uint64 (robots, 4): each robot's stream
    active3: np.ndarray    # bool (runs, slots, robots): moving in this decision
    rates: np.ndarray      # (robots, N_RATES): the decision's drawn rates
    rates3: np.ndarray     # the same, shaped (runs, slots, robots, N_RATES)
    chi: np.ndarray        # commanded world heading (rad)
    x: np.ndarray          # centre (m)
    y: np.ndarray
    x3: np.ndarray         # the same, shaped (runs, slots, robots)
    y3: np.ndarray
    psi: np.ndarray        # yaw (rad) with its cos and sin
    cpsi: np.ndarray
    spsi: np.ndarray
    mode: np.ndarray       # int64: TRANSLATE / ROTATE
    moved: np.ndarray      # int64: REST / MOVED


class Model(NamedTuple):
    """The surrogate's constants for one training or test."""

    p: np.ndarray          # packed calibration (motion.surrogate.pack)
    lo: float              # heading_lo, heading_hi (rad)
    hi: float
    reverse: bool          # reverse driving allowed
    jump: float            # bound on the centre's jump at a switch (m)
    reach: np.ndarray      # (robots, size, size): motion.surrogate.special_reach
    max_h: int             # check intervals one advance may span (1: dense, for tests)


@njit(**INLINE_JIT)
def _jumps(rate, chi, psi, mode, moved, lo, hi, reverse, t_left):
    """Whether the robot can switch mode (and jump) in the next t_left seconds: a turn
    towards chi that can end by then, a translation whose yaw drift could take the heading
    error past hi; always at rest or with reverse driving."""
    if moved == REST or reverse:
        return True
    e = wrap(chi - psi)
    if mode == ROTATE:
        yaw = rate[(CCW if e > 0 else CW) + 2]
        return yaw * e > 0.0 and abs(e) - lo <= abs(yaw) * t_left * 1.01 + 1e-9
    if rate[0] != rate[0]:
        return True
    return abs(e) >= hi - abs(rate[2]) * t_left * 1.01 - 1e-9


@njit(**INLINE_JIT)
def _safe_time(room, rate, chi, psi, mode, moved, lo, hi, reverse, t_left, jump):
    """Seconds the robot's centre surely stays within ``room`` (m) of where it is: a
    turning robot drifts slowly until its turn ends (then it may jump and translate); a
    translating one moves at its speed bound (plus a jump if it may switch)."""
    v = rate[SPEED_BOUND]
    if mode == ROTATE and moved == MOVED and not reverse:
        e = wrap(chi - psi)
        base = CCW if e > 0 else CW
        yaw = rate[base + 2]
        v_rot = abs(rate[base]) + abs(rate[base + 1]) + 1e-12
        if yaw * e > 0.0:
            t_switch = (abs(e) - lo) / abs(yaw)
            if room < v_rot * t_switch:
                return room / v_rot
            return t_switch + max(0.0, room - v_rot * t_switch - 2.0 * jump) / v
    if _jumps(rate, chi, psi, mode, moved, lo, hi, reverse, t_left):
        room -= 2.0 * jump
    return max(0.0, room) / v


@njit(**INLINE_JIT)
def _horizon(world, rules, geo, s, f, m, r, p, limit):
    """Check intervals slot (r, p) of fleet f can advance with no check able to fire: no moving
    robot can reach a lattice cell where ``place`` reports something (``reach``) or the
    board's edge, and no counted pair can close to a body diameter (2 jumps of margin for
    each robot that can switch mode, ``_jumps``); 0 if a check may fire within the first
    interval. Pairs too far apart to close in ``limit`` intervals at the slot's largest
    speed bound are skipped."""
    moving, rates, x_m, y_m = f.active3, f.rates3, f.x3, f.y3
    chi, psi, mode, moved = f.chi, f.psi, f.mode, f.moved
    lo, hi, reverse, jump, reach = m.lo, m.hi, m.reverse, m.jump, m.reach
    n = s.x.shape[2]
    per_interval = (1.0 - 1e-12) / geo.check_s
    t_left = limit * geo.check_s
    h = limit
    v_max = 0.0
    for i in range(n):
        if not moving[r, p, i]:
            continue
        b = (r * s.x.shape[1] + p) * n + i
        cx, cy = 100.0 * x_m[r, p, i], 100.0 * y_m[r, p, i]
        px, py = nearest_point(cx, world.size), nearest_point(cy, world.size)
        d = min(reach[i, px, py] - 0.5 - max(abs(cx - px), abs(cy - py)),
                cx - geo.board_lo, geo.board_hi - cx, cy - geo.board_lo, geo.board_hi - cy)
        v = rates[r, p, i, SPEED_BOUND]
        v_max = max(v_max, v)
        if d >= 100.0 * (v * t_left + 2.0 * jump):
            continue        # not even at full speed with a jump
        t = _safe_time(d / 100.0, rates[r, p, i], chi[b], psi[b], mode[b], moved[b], lo, hi,
                       reverse, t_left, jump)
        h = min(h, np.int64(min(t * per_interval, float(limit))))
    collision_d = math.sqrt(rules.collision_d2)
    far = 100.0 * (2.0 * v_max * limit * geo.check_s + 4.0 * jump) + collision_d
    for i in range(n):
        for j in range(i + 1, n):
            if not (moving[r, p, i] or moving[r, p, j]):
                continue
            if not _counts(s.parked[r, p], i, j, rules.parked_obstacles):
                continue
            dx = 100.0 * (x_m[r, p, i] - x_m[r, p, j])
            dy = 100.0 * (y_m[r, p, i] - y_m[r, p, j])
            d2 = dx * dx + dy * dy
            if d2 > far * far:
                continue
            room = (math.sqrt(d2) - collision_d) / 100.0
            v = rates[r, p, i, SPEED_BOUND] * moving[r, p, i] + (
                rates[r, p, j, SPEED_BOUND] * moving[r, p, j])
            if room >= v * t_left + 4.0 * jump:
                continue    # not even at full speed with a jump each
            v = 0.0
            for k in (i, j):
                if moving[r, p, k]:
                    b = (r * s.x.shape[1] + p) * n + k
                    v += rates[r, p, k, SPEED_BOUND]
                    if _jumps(rates[r, p, k], chi[b], psi[b], mode[b], moved[b], lo, hi,
                              reverse, t_left):
                        room -= 2.0 * jump
            if room <= 0.0:
                return 0
            h = min(h, np.int64(min(room / v * per_interval, float(limit))))
    return max(h, 0)


@njit(**SERIAL_JIT)
def decide_run(world, rules, geo, s, checks, f, m, r):
    """surrogate_decision for run r alone (it touches only run r's robots); an advance
    spans at most m.max_h check intervals. Compiled on its own, not inlined:
    surrogate_decision and play_run share it (inlined, each compiled it again)."""
    srng, active3, rates, chi, x, y = f.rng, f.active3, f.rates, f.chi, f.x, f.y
    psi, cpsi, spsi, mode, moved = f.psi, f.cpsi, f.spsi, f.mode, f.moved
    p, lo, hi, reverse, max_h = m.p, m.lo, m.hi, m.reverse, m.max_h
    slots, n = s.x.shape[1], s.x.shape[2]
    yaw_jump = turn_yaw_jump(p)
    for k in range(slots):
        first = (r * slots + k) * n
        any_moving = False
        for i in range(n):
            if active3[r, k, i]:
                any_moving = True
                b = first + i
                e, _ = heading_error(chi[b], psi[b], reverse)
                draw_rates(p, srng[b], rates[b], e, mode[b], lo, hi, reverse, geo.decision_s,
                           yaw_jump)
                # the switches due at the decision's start, before the horizon (which then
                # needs no jump margin for them)
                (x[b], y[b], psi[b], cpsi[b], spsi[b], mode[b], moved[b],
                 jump_now) = enter(p, srng[b], e, x[b], y[b], psi[b], cpsi[b], spsi[b],
                                    mode[b], moved[b], hi)
                s.path_cm[r, k, i] += 100.0 * jump_now
        t = 0
        while any_moving and t < checks:
            h = _horizon(world, rules, geo, s, f, m, r, k, min(checks - t, max_h))
            # h intervals where no check can fire need none; the dense reference
            # (max_h 1) checks after every interval all the same
            proven = h > 0 and max_h > 1
            h = max(h, 1)
            for i in range(n):
                if not active3[r, k, i]:
                    continue
                b = first + i
                (x[b], y[b], psi[b], cpsi[b], spsi[b], mode[b], moved[b],
                 dist) = advance_body(p, srng[b], rates[b], chi[b], x[b], y[b], psi[b],
                                        cpsi[b], spsi[b], mode[b], moved[b], h * geo.check_s,
                                        lo, hi, reverse)
                s.path_cm[r, k, i] += 100.0 * dist
            t += h
            if proven:
                if t == checks:
                    settle_slot(world, rules, s, active3, f.x3, f.y3, r, k)
            elif check_slot(world, rules, geo, s, active3, f.x3, f.y3, r, k, t * geo.check_s,
                            False) == 0:
                break


@njit(**JIT)
def surrogate_decision(world, rules, geo, s, checks, f, m):
    """One decision of every slot: draw the rates, then advance each slot's robots by as
    many check intervals at once as no check could fire in (``_horizon``), or by one
    interval when a check may fire in it, then checking (only the centres and distances
    at the decision's end after a proven advance), so every check fires at the interval it
    would fire at if made after every interval. The travelled distance is the model's own
    (segments and jumps)."""
    for r in range(s.x.shape[0]):
        decide_run(world, rules, geo, s, checks, f, m, r)


@njit(**SERIAL_JIT)
def play_run(q, world, rules, geo, rng, s, r, last_episode, learn, counters, stats,
             checks, f, m, max_decisions):
    """surrogate_play for run r alone (q, rng, counters, stats: that run's); returns
    (its episodes ended, whether it has played them all or could not draw a start). f.chi
    is s.chi, flat."""
    x, y, psi, cpsi, spsi, mode, moved = f.x, f.y, f.psi, f.cpsi, f.spsi, f.mode, f.moved
    slots, n = s.x.shape[1], s.x.shape[2]
    ended = 0
    for _ in range(max_decisions):
        live = begin_run(q, world, rules, geo, rng, s, r, last_episode, learn, f.active3,
                         counters)
        if counters[START_FAILED] != 0 or live == 0:
            return ended, True
        for k in range(slots):
            for i in range(n):
                b = (r * slots + k) * n + i
                if s.fresh[r, k, i]:
                    x[b] = s.x[r, k, i] / 100.0
                    y[b] = s.y[r, k, i] / 100.0
                    psi[b] = s.psi0[r, k, i]
                    cpsi[b] = math.cos(psi[b])
                    spsi[b] = math.sin(psi[b])
                    mode[b] = TRANSLATE
                    moved[b] = REST
        decide_run(world, rules, geo, s, checks, f, m, r)
        ended += end_run(q, world, rules, geo, rng, s, r, learn, counters, stats)
    return ended, False


@njit(**PARALLEL_JIT)
def surrogate_play(q, world, rules, geo, rng, s, last_episode, learn, counters, stats,
                   checks, f, m, max_decisions):
    """lockstep.play with the surrogate, fused: up to max_decisions decisions of every
    slot in one call, the runs in parallel (each run's draws and results are those of the
    mover's start / command / advance driven from Python). Returns (episodes ended,
    whether every run is done)."""
    runs = s.x.shape[0]
    ended = np.zeros(runs, np.int64)
    done = np.zeros(runs, np.bool_)
    for r in prange(runs):
        ended[r], done[r] = play_run(
            q[r], world, rules, geo, rng[r], s, r, last_episode, learn, counters[r],
            stats[r], checks, f, m, max_decisions)
    return ended.sum(), done.all()
