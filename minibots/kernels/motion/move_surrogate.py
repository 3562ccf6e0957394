"""Numba only: the surrogate of cell moves (``motion.move_surrogate``, physics.md 9).

Each moving robot draws one whole sample of its situation from the move calibration's
tables (``motion.move_calibration``). Its centre waits until the departure and moves
along the straight segment to the target at a constant pace until the duration. The
checks of ``cells.check_moves`` are solved in closed form instead of stepped: the first
time two counted centres come within a body diameter (piecewise-linear relative motion: a
quadratic per piece), the centre entering the zone (``zone_entry``, under either
motion.zone_check), leaving the board, and the timeout; each counts at the first check
instant at or after it, as ode sees it.
"""

import math

import numpy as np
from numba import njit

from ...move_situations import FIELDS, TURNS
from ...rules import STALLED
from ..grid import ACTION_DX, ACTION_DY, COLLISION, IN_ZONE, OFF_BOARD, ZONE, _counts
from ..options import INLINE_JIT, JIT
from ..rng import below

_DURATION, _DEPART, _PATH, _PROGRESS, _SIDE = range(len(FIELDS))
NO_EVENT = math.inf


@njit(**INLINE_JIT)
def _phase(t, dep, dur, progress):
    """Fraction of the segment a drawn move has covered at time t."""
    if t <= dep:
        return 0.0
    if t >= dur:
        return progress
    return progress * (t - dep) / (dur - dep)


@njit(**INLINE_JIT)
def _velocity(t, dep, dur, progress):
    """d(phase)/dt just after time t."""
    if t < dep or t >= dur or dur <= dep:
        return 0.0
    return progress / (dur - dep)


@njit(**INLINE_JIT)
def _first_contact(rx, ry, wx, wy, d2, span):
    """Smallest tau in [0, span] with |r + w tau|^2 <= d2, else inf."""
    c = rx * rx + ry * ry - d2
    if c <= 0.0:
        return 0.0
    a = wx * wx + wy * wy
    if a == 0.0:
        return NO_EVENT
    b = 2.0 * (rx * wx + ry * wy)
    disc = b * b - 4.0 * a * c
    if disc < 0.0 or b >= 0.0:
        return NO_EVENT
    tau = (-b - math.sqrt(disc)) / (2.0 * a)
    return tau if tau <= span else NO_EVENT


@njit(**INLINE_JIT)
def _span(s, u, prog, moves):
    """The interval a coordinate covers during a move (a point if the robot stays)."""
    e = s + u * prog if moves else s
    return min(s, e), max(s, e)


@njit(**INLINE_JIT)
def _apart(sx, sy, ux, uy, prog, moves, i, j, d2):
    """Whether robots i and j stay further apart than sqrt(d2) throughout: the boxes of
    their segments are (with a margin above rounding, so that every pair it does not rule
    out is solved as before)."""
    lo_i, hi_i = _span(sx[i], ux[i], prog[i], moves[i])
    lo_j, hi_j = _span(sx[j], ux[j], prog[j], moves[j])
    gx = max(0.0, lo_j - hi_i, lo_i - hi_j)
    lo_i, hi_i = _span(sy[i], uy[i], prog[i], moves[i])
    lo_j, hi_j = _span(sy[j], uy[j], prog[j], moves[j])
    gy = max(0.0, lo_j - hi_i, lo_i - hi_j)
    return gx * gx + gy * gy > d2 + 1e-6


@njit(**INLINE_JIT)
def _pair_contact(sx, sy, ux, uy, dep, dur, prog, moves, i, j, d2, t_end):
    """First time robots i and j (segments s + u phase(t)) are within sqrt(d2), or inf."""
    cuts = np.empty(6)
    cuts[0], cuts[1], cuts[2], cuts[3], cuts[4], cuts[5] = (0.0, dep[i], dur[i], dep[j],
                                                            dur[j], t_end)
    cuts.sort()
    for k in range(5):
        a, b = cuts[k], min(cuts[k + 1], t_end)
        if b < a or a > t_end:
            continue
        pi = _phase(a, dep[i], dur[i], prog[i]) if moves[i] else 0.0
        pj = _phase(a, dep[j], dur[j], prog[j]) if moves[j] else 0.0
        vi = _velocity(a, dep[i], dur[i], prog[i]) if moves[i] else 0.0
        vj = _velocity(a, dep[j], dur[j], prog[j]) if moves[j] else 0.0
        rx = sx[i] + ux[i] * pi - sx[j] - ux[j] * pj
        ry = sy[i] + uy[i] * pi - sy[j] - uy[j] * pj
        tau = _first_contact(rx, ry, ux[i] * vi - ux[j] * vj, uy[i] * vi - uy[j] * vj, d2,
                             b - a)
        if tau < NO_EVENT:
            return a + tau
    return NO_EVENT


@njit(**INLINE_JIT)
def _crossing(s, t, lo, hi):
    """Fraction of the way from s to t where the coordinate leaves [lo, hi], else inf."""
    if t < lo:
        return (s - lo) / (s - t)
    if t > hi:
        return (hi - s) / (t - s)
    return NO_EVENT


@njit(**INLINE_JIT)
def _at_check(t, check_s):
    """The first check instant at or after t (> 0)."""
    return max(1.0, math.ceil(t / check_s - 1e-9)) * check_s


@njit(**INLINE_JIT)
def _narrow(lo, hi, s, u, a, b):
    """[lo, hi] narrowed to the fractions f with a <= s + u f <= b (empty: lo > hi)."""
    if u == 0.0:
        return (lo, hi) if a <= s <= b else (1.0, 0.0)
    f0, f1 = (a - s) / u, (b - s) / u
    return max(lo, min(f0, f1)), min(hi, max(f0, f1))


@njit(**INLINE_JIT)
def zone_entry(world, geo, i, xi, yi, a, side):
    """Fraction of the way at which robot i's move a from lattice point (xi, yi) puts its
    centre in the zone, else inf. Region rule: where the segment enters the zone's closed
    rectangle before the robot stops, arrive_cm short of its target (so a move onto the
    zone's edge fails in the grid's step, as under ode). nearest_point rule: halfway, on a
    move onto a zone point or a diagonal whose passed side point (``side``: +1 left, -1
    right, as calibrated) is one."""
    dx, dy = ACTION_DX[a], ACTION_DY[a]
    if geo.zone_region:
        length = math.hypot(dx, dy)
        lo, hi = _narrow(0.0, 1.0 - geo.arrive_cm / length, xi, dx, geo.zone_x_lo,
                         geo.zone_x_hi)
        lo, hi = _narrow(lo, hi, yi, dy, geo.zone_y_lo, geo.zone_y_hi)
        return lo if lo <= hi else NO_EVENT
    tx, ty = xi + dx, yi + dy
    if 0 <= tx < world.size and 0 <= ty < world.size and world.cell[i, tx, ty] == ZONE:
        return 0.5
    if side != 0.0 and a % 2 == 1:
        cx, cy = xi, yi
        if (dx * dy > 0) == (side > 0):
            cy += dy
        else:
            cx += dx
        if (0 <= cx < world.size and 0 <= cy < world.size   # (a move off the board)
                and world.cell[i, cx, cy] == ZONE):
            return 0.5
    return NO_EVENT


@njit(**INLINE_JIT)
def move_slot(world, rules, geo, s, moving, table, rng, last, psi, r, p, sx, sy, ux, uy,
              dep, dur, prog, path, event, cause, moves):
    """One joint step of slot (r, p) (see the module docstring); scratch arrays one entry
    per robot."""
    n = s.x.shape[2]
    slots = s.x.shape[1]
    samples = table.shape[2]
    timeout = geo.timeout_checks * geo.check_s
    t_end = 0.0
    for i in range(n):
        b = (r * slots + p) * n + i
        moves[i] = moving[r, p, i]
        sx[i], sy[i] = s.x[r, p, i], s.y[r, p, i]
        ux[i] = uy[i] = 0.0
        dep[i] = dur[i] = path[i] = 0.0
        prog[i] = 0.0
        event[i] = NO_EVENT
        if not moves[i]:
            continue
        a = s.action[r, p, i]
        if last[b] < 0:
            turn = np.int64(math.floor((a * math.pi / 4.0 - psi[b]) / (math.pi / 4.0) + 0.5))
            row = mc_index(True, turn, a % 2 == 1)
        else:
            row = mc_index(False, a - last[b], a % 2 == 1)
        k = below(rng[b], samples)
        dur[i] = min(table[_DURATION, row, k], timeout)
        dep[i] = min(table[_DEPART, row, k], dur[i])
        path[i] = table[_PATH, row, k]
        prog[i] = table[_PROGRESS, row, k]
        ux[i] = s.tx[r, p, i] - sx[i]
        uy[i] = s.ty[r, p, i] - sy[i]
        t_end = max(t_end, dur[i])
        # where along the way: the centre in the zone (zone_entry), or off the board
        tx, ty = s.tx[r, p, i], s.ty[r, p, i]
        f_zone = zone_entry(world, geo, i, s.xi[r, p, i], s.yi[r, p, i], a,
                            table[_SIDE, row, k])
        f_off = min(_crossing(sx[i], tx, geo.board_lo, geo.board_hi),
                    _crossing(sy[i], ty, geo.board_lo, geo.board_hi))
        f = min(f_zone, f_off)
        cause[i] = OFF_BOARD if f_off <= f_zone else IN_ZONE
        if f <= prog[i]:
            event[i] = dep[i] + (dur[i] - dep[i]) * f / prog[i]
    t_end = min(t_end, timeout)
    # the earliest failure, at its check instant
    t_fail = NO_EVENT
    for i in range(n):
        if event[i] < NO_EVENT:
            event[i] = _at_check(event[i], geo.check_s)
            t_fail = min(t_fail, event[i])
    contact = NO_EVENT
    for i in range(n):
        for j in range(i + 1, n):
            if not (moves[i] or moves[j]) or not _counts(s.parked[r, p], i, j,
                                                          rules.parked_obstacles):
                continue
            if _apart(sx, sy, ux, uy, prog, moves, i, j, float(rules.collision_d2)):
                continue
            t = _pair_contact(sx, sy, ux, uy, dep, dur, prog, moves, i, j,
                              float(rules.collision_d2), t_end)
            if t < NO_EVENT:
                contact = min(contact, _at_check(t, geo.check_s))
    t_fail = min(t_fail, contact)
    stalled = False
    for i in range(n):
        stalled |= moves[i] and prog[i] < 1.0
    failed = t_fail <= t_end
    t_stop = t_fail if failed else t_end
    if not failed and stalled:
        t_stop = timeout
    for i in range(n):
        if not moves[i]:
            continue
        b = (r * slots + p) * n + i
        ph = _phase(t_stop, dep[i], dur[i], prog[i])
        s.x[r, p, i] = sx[i] + ux[i] * ph
        s.y[r, p, i] = sy[i] + uy[i] * ph
        s.path_cm[r, p, i] += path[i] * (ph / prog[i] if prog[i] > 0.0 else 0.0)
        if failed and event[i] == t_fail:
            s.fail[r, p, i] |= cause[i]
        elif not failed and prog[i] < 1.0:
            s.fail[r, p, i] |= STALLED
        elif not failed:
            s.arrive_s[r, p, i] = s.clock_s[r, p] + dur[i]
            last[b] = s.action[r, p, i]
            psi[b] = s.action[r, p, i] * math.pi / 4.0
        moving[r, p, i] = False
    if failed and contact == t_fail:
        for i in range(n):
            for j in range(i + 1, n):
                if not (moves[i] or moves[j]) or not _counts(s.parked[r, p], i, j,
                                                              rules.parked_obstacles):
                    continue
                dx = s.x[r, p, i] - s.x[r, p, j]
                dy = s.y[r, p, i] - s.y[r, p, j]
                if dx * dx + dy * dy <= rules.collision_d2 + 1e-9:
                    s.fail[r, p, i] |= COLLISION
                    s.fail[r, p, j] |= COLLISION
    s.step_s[r, p] = t_stop


@njit(**INLINE_JIT)
def mc_index(first, turn, diagonal):
    """move_situations.situation_index in numba."""
    return ((0 if first else 1) * TURNS + turn % TURNS) * 2 + (1 if diagonal else 0)


@njit(**JIT)
def surrogate_moves(world, rules, geo, s, moving, table, rng, last, psi):
    """One joint step of every slot with moving robots (move_slot)."""
    runs, slots, n = s.x.shape
    sx, sy, ux, uy = np.empty(n), np.empty(n), np.empty(n), np.empty(n)
    dep, dur, prog, path, event = np.empty(n), np.empty(n), np.empty(n), np.empty(n), np.empty(n)
    cause = np.empty(n, np.int64)
    moves = np.empty(n, np.bool_)
    for r in range(runs):
        for p in range(slots):
            any_moving = False
            for i in range(n):
                any_moving |= moving[r, p, i]
            if any_moving:
                move_slot(world, rules, geo, s, moving, table, rng, last, psi, r, p, sx, sy,
                          ux, uy, dep, dur, prog, path, event, cause, moves)
