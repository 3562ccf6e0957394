"""Numba only: the surrogate's kinematic robot of held decisions (``motion.surrogate``).

Each robot is a kinematic body (x, y, psi) with the heading logic's mode. At every decision
its rates are drawn from the steady situations of the calibration, held for the decision
(``draw_rates``); a mode change adds the switch offset (``_offset``), and inside a check
interval the heading logic is solved in closed form, each segment of constant rates an
exact arc (``advance_body``). A robot draws from its own xoshiro256** stream only.
The packed parameter vector ``p`` is laid out by ``motion.surrogate.pack``.
"""

import math

import numpy as np
from numba import njit, prange

from ..options import INLINE_JIT, JIT, PARALLEL_JIT, SERIAL_JIT
from ..physics.angles import TWO_PI, cos_sinc, rotate
from ..rng import normal, normal_words, store_words

TRANSLATE, ROTATE = 0, 1   # heading-logic modes (as minibots.layout)
REST, MOVED = 0, 1         # whether a robot has moved since its reset
# A robot's rates of one decision (rates[robot]): translate 0-2, turn ccw 3-5, turn cw 6-8
# (forward, lateral m/s, yaw rad/s; NaN where the decision cannot use them), and 9: a
# bound on its centre's speed (m/s)
CCW, CW, SPEED_BOUND, N_RATES = 3, 6, 9, 10
INV_TWO_PI = 0.5 / math.pi


@njit(**INLINE_JIT)
def wrap(a):
    """a mapped to [-pi, pi) (up to rounding; np.floor stays in floating point)."""
    return a - TWO_PI * np.floor((a + math.pi) * INV_TWO_PI)


@njit(**INLINE_JIT)
def draw_set(p, s, rate, base):
    """Draw one situation's three rates into rate[base:base + 3] (the generator's state in
    registers meanwhile)."""
    s0, s1, s2, s3 = s[0], s[1], s[2], s[3]
    for k in range(base, base + 3):
        z, s0, s1, s2, s3 = normal_words(s, s0, s1, s2, s3)
        rate[k] = p[2 * k] + p[2 * k + 1] * z
    store_words(s, s0, s1, s2, s3)


@njit(**INLINE_JIT)
def turn_yaw_jump(p):
    """A bound (rad) on the heading's jump at a switch into a turn (|mean| + 6 std)."""
    return max(abs(p[28]) + 6.0 * p[29], abs(p[34]) + 6.0 * p[35], abs(p[46]) + 6.0 * p[47])


@njit(**INLINE_JIT)
def draw_rates(p, s, rate, e, mode, lo, hi, reverse, decision_s, yaw_jump):
    """Draw the decision's rates of the situations the robot can be in (the others NaN),
    e being its heading error to chi (wrapped; unused with reverse driving):
    the turn towards chi if it is turning or turns at once; translation unless that turn
    surely lasts the whole decision; the turn its translating yaw drift leads to (the
    sense opposite to the drift) if the drift could take the heading error past
    heading_hi; every set with reverse driving. Then rate[SPEED_BOUND]. yaw_jump:
    turn_yaw_jump(p)."""
    if reverse:
        for base in (0, CCW, CW):
            draw_set(p, s, rate, base)
    else:
        for k in range(SPEED_BOUND):
            rate[k] = np.nan
        translates = True
        if mode == ROTATE or abs(e) >= hi - 1e-9:
            base = CCW if e > 0 else CW
            draw_set(p, s, rate, base)
            translates = (abs(rate[base + 2]) * decision_s * 1.01 + 1e-9
                          >= abs(e) - lo - yaw_jump)
        if translates:
            draw_set(p, s, rate, 0)
            drift = rate[2]
            if (drift != 0.0 and abs(drift) * decision_s * 1.01 + 1e-9
                    >= hi - max(min(abs(e), hi), lo)):
                base = CW if drift > 0 else CCW
                if rate[base] != rate[base]:
                    draw_set(p, s, rate, base)
    v = 0.0
    for base in (0, CCW, CW):
        if rate[base] == rate[base]:
            v = max(v, abs(rate[base]) + abs(rate[base + 1]))
    rate[SPEED_BOUND] = v + 1e-12


@njit(**JIT)
def draw_decision(p, rng, moving, rates, chi, psi, mode, lo, hi, reverse, decision_s):
    """draw_rates of every moving robot."""
    yaw_jump = turn_yaw_jump(p)
    for r in range(moving.shape[0]):
        if moving[r]:
            draw_rates(p, rng[r], rates[r], wrap(chi[r] - psi[r]), mode[r], lo, hi, reverse,
                       decision_s, yaw_jump)


@njit(**SERIAL_JIT)
def _offset(p, base, sign, s, psi, c, sn, x, y):
    """Add a switch offset (forward, lateral in the body frame; yaw times sign) to the pose
    (x, y, psi with cos c, sin sn); returns the new pose, cos, sin and the jump's length.
    A call, not inlined (five call sites)."""
    f = p[base] + p[base + 1] * normal(s)
    lat = p[base + 2] + p[base + 3] * normal(s)
    yaw = sign * (p[base + 4] + p[base + 5] * normal(s))
    c_new, s_new = rotate(c, sn, yaw)
    return (x + c * f - sn * lat, y + sn * f + c * lat, psi + yaw, c_new, s_new,
            math.sqrt(f * f + lat * lat))


@njit(**INLINE_JIT)
def heading_error(chi, psi, reverse):
    """(heading error, drive sign): the error to chi, or with reverse driving to whichever
    of chi and chi + pi is nearer (then the robot drives backwards)."""
    e = wrap(chi - psi)
    if reverse:
        e_b = wrap(chi + math.pi - psi)
        if abs(e_b) < abs(e):
            return e_b, -1.0
    return e, 1.0


@njit(**INLINE_JIT)
def enter(p, s, e, x, y, psi, c, sn, mode, moved, hi):
    """The switch due now for a translating robot with heading error e: past heading_hi it
    starts turning (from rest or after translating); else, at rest, it starts
    translating. Returns (x, y, psi, c, sn, mode, moved) with the switch offset added and
    the offset's length (0 if no switch)."""
    jump = 0.0
    if mode == TRANSLATE and abs(e) > hi:
        if moved == REST:
            x, y, psi, c, sn, jump = _offset(p, 42, 1.0 if e > 0 else -1.0, s, psi, c, sn,
                                             x, y)
        else:
            x, y, psi, c, sn, jump = _offset(p, 24 if e > 0 else 30, 1.0, s, psi, c, sn, x, y)
        mode = ROTATE
        moved = MOVED
    elif mode == TRANSLATE and moved == REST:
        x, y, psi, c, sn, jump = _offset(p, 36, 1.0, s, psi, c, sn, x, y)
        moved = MOVED
    return x, y, psi, c, sn, mode, moved, jump


@njit(**INLINE_JIT)
def advance_body(p, s, rate, chi, x, y, psi, c, sn, mode, moved, dt, lo, hi, reverse):
    """dt seconds of one robot (c, sn: cos and sin of psi, turned along with it); returns
    the new (x, y, psi, c, sn, mode, moved) and the distance its centre travelled (m). The
    heading logic is solved in closed form: a turn stops where |error| falls to
    heading_lo, translation turns when its yaw drift takes |error| past heading_hi, and
    each segment (constant rates) is integrated exactly, so one call over several check
    intervals moves the robot as the calls of each interval would (up to rounding). A set
    that draw_rates left undrawn is drawn here (only a many-sigma switch offset could ask
    for one)."""
    t_left = dt
    dist = 0.0
    for _ in range(6):
        if t_left <= 0.0:
            break
        e, drive = heading_error(chi, psi, reverse)
        was = mode
        x, y, psi, c, sn, mode, moved, jump = enter(p, s, e, x, y, psi, c, sn, mode, moved,
                                                     hi)
        dist += jump
        if mode != was:
            continue        # turning now: the error after the switch's offset
        if mode == TRANSLATE:
            if rate[0] != rate[0]:
                draw_set(p, s, rate, 0)
            f, lat, yaw = drive * rate[0], drive * rate[1], rate[2]
            tau = t_left
            if yaw * e < 0.0:   # drifting away from chi: turn once |error| passes hi
                t_hit = (hi - abs(e)) / abs(yaw)
                if t_hit < t_left:
                    tau = max(t_hit, 0.0) * (1.0 + 1e-12) + 1e-12
        else:
            base = CCW if e > 0 else CW
            if rate[base] != rate[base]:
                draw_set(p, s, rate, base)
            f, lat, yaw = rate[base], rate[base + 1], rate[base + 2]
            tau = t_left
            if yaw * e > 0.0:   # turning towards chi: stop inside the hysteresis band
                t_need = (abs(e) - lo) / abs(yaw)
                if t_need < t_left:
                    tau = max(t_need, 0.0)
        # constant body-frame rates: the centre moves on an arc, i.e. along the chord at
        # the mid-heading, sin(half) / half of the arc's length
        half = 0.5 * yaw * tau
        cos_h, sinc_h = cos_sinc(half)
        sin_h = half * sinc_h
        chord = tau * sinc_h
        c_mid, s_mid = c * cos_h - sn * sin_h, sn * cos_h + c * sin_h
        x += (c_mid * f - s_mid * lat) * chord
        y += (s_mid * f + c_mid * lat) * chord
        psi += yaw * tau
        c, sn = c_mid * cos_h - s_mid * sin_h, s_mid * cos_h + c_mid * sin_h
        dist += math.sqrt(f * f + lat * lat) * tau
        t_left -= tau
        if mode == ROTATE and t_left > 0.0:
            mode = TRANSLATE
            x, y, psi, c, sn, jump = _offset(p, 18, 1.0, s, psi, c, sn, x, y)
            dist += jump
    return x, y, psi, c, sn, mode, moved, dist


@njit(**PARALLEL_JIT)
def surrogate_advance(p, rng, moving, rates, chi, x, y, psi, cpsi, spsi, mode, moved, dt, lo,
                      hi, reverse):
    """Advance every moving robot by one check interval of dt seconds."""
    for r in prange(moving.shape[0]):
        if moving[r]:
            (x[r], y[r], psi[r], cpsi[r], spsi[r], mode[r], moved[r], _) = advance_body(
                p, rng[r], rates[r], chi[r], x[r], y[r], psi[r], cpsi[r], spsi[r], mode[r],
                moved[r], dt, lo, hi, reverse)


@njit(**JIT)
def surrogate_advance_serial(p, rng, moving, rates, chi, x, y, psi, cpsi, spsi, mode, moved,
                             dt, lo, hi, reverse):
    """surrogate_advance on the calling thread (the same results)."""
    for r in range(moving.shape[0]):
        if moving[r]:
            (x[r], y[r], psi[r], cpsi[r], spsi[r], mode[r], moved[r], _) = advance_body(
                p, rng[r], rates[r], chi[r], x[r], y[r], psi[r], cpsi[r], spsi[r], mode[r],
                moved[r], dt, lo, hi, reverse)
