"""The ``surrogate`` motion model: the ode model's per-decision motion, drawn from a
calibration (``minibots calibrate``), with the rotate-then-translate heading logic of
physics.md 4.3 kept exactly.

Each robot is a kinematic body (x, y, psi) with the heading logic's mode. At every decision
its rates are drawn from the steady situations of the calibration, held for the decision:
forward and lateral speed and yaw drift while translating, yaw rate and centre drift while
turning (CCW or CW), each N(mean, std) of the per-decision statistic divided by the decision
period. A mode change (from rest, turn -> translate, translate -> turn) adds the difference
between the switch situation's and the steady situation's per-decision motion at that
instant (its mean, and the extra spread as a normal jitter): the transient of the motor
that reverses. Inside a check interval the heading logic is solved in closed form: a turn
stops when |error| falls below heading_lo (then the robot translates for the rest of the
interval); translation switches to a turn when |error| exceeds heading_hi at the start of
an interval; each segment of constant rates is an exact arc. A robot draws only the rates
of the situations it can reach in the decision (``draw_rates``), from its own xoshiro256**
stream, so results do not depend on threads or batching.

A decision (``surrogate_decision``) advances a slot's robots by as many check intervals
at once as no check could fire in (``_horizon``: no robot can reach a zone or goal cell
or the edge of the board, no pair can close to a body diameter, with
margins for the switch jumps), or by one interval where a check may fire, checking after
that one only: the checks fire at the intervals they would fire at if made after every
interval (tested), at a fraction of the cost.
"""

from __future__ import annotations

import functools
import math
from importlib import resources
from pathlib import Path

import numpy as np
from numba import njit, prange

from .. import seeding
from ..config import Config, decision_seconds
from ..errors import MinibotsError
from ..kernels.options import INLINE_JIT, JIT, PARALLEL_JIT, SERIAL_JIT
from ..kernels.rng import normal, normal_words, store_words
from ..physics.dynamics import TWO_PI, cos_sinc, rotate
from . import calibrate as cal
from .kernels import begin_run, check_slot, end_run, nearest_point, settle_slot
from ..kernels.grid import FREE, _counts

SURROGATE_PURPOSE = 4      # seeding purpose of the surrogate's streams
TRANSLATE, ROTATE = 0, 1   # heading-logic modes (as physics.layout)
REST, MOVED = 0, 1         # whether a robot has moved since its reset
# packed calibration: (mean, std) pairs, rates per second / offsets per switch
#   0-5   translate: forward, lateral (m/s), yaw (rad/s)
#   6-11  turn ccw: forward, lateral (m/s), yaw (rad/s);  12-17 turn cw
#   18-23 offset into translate after a turn: forward, lateral (m), yaw (rad)
#   24-29 offset into ccw after translating;  30-35 into cw
#   36-41 offset into translate from rest;    42-47 into ccw from rest (cw: mirrored)
N_PACK = 48
_RATES = (("translate", 0), ("turn_ccw", 6), ("turn_cw", 12))
_OFFSETS = (("switch_translate", "translate", 18), ("switch_ccw", "turn_ccw", 24),
            ("switch_cw", "turn_cw", 30), ("rest_translate", "translate", 36),
            ("rest_turn", "turn_ccw", 42))
_SCALE = (1e-3, 1e-3, math.pi / 180.0)   # mm, mm, deg -> m, m, rad
DEFAULT_FILE = "calibration_default.yaml"
# A robot's rates of one decision (rates[robot]): translate 0-2, turn ccw 3-5, turn cw 6-8
# (forward, lateral m/s, yaw rad/s; NaN where the decision cannot use them), and 9: a
# bound on its centre's speed (m/s)
CCW, CW, SPEED_BOUND, N_RATES = 3, 6, 9, 10
INV_TWO_PI = 0.5 / math.pi


def default_calibration() -> Path:
    """The calibration shipped for the default robot (configs/physics.yaml)."""
    return Path(str(resources.files("minibots.motion").joinpath(DEFAULT_FILE)))


def pack(doc: dict, decision_s: float) -> np.ndarray:
    """The surrogate's parameter vector from a calibration document."""
    if abs(float(doc["decision_s"]) - decision_s) > 1e-9 * decision_s:
        raise MinibotsError(f"the calibration is for decisions of {doc['decision_s']} s, the "
                            f"config's decision period is {decision_s} s: calibrate again "
                            f"(minibots calibrate) or set motion.decision_s")
    s = doc["situations"]
    p = np.zeros(N_PACK)
    for name, base in _RATES:
        for k, m in enumerate(cal.MEASURES):
            p[base + 2 * k] = s[name][m]["mean"] * _SCALE[k] / decision_s
            p[base + 2 * k + 1] = s[name][m]["std"] * _SCALE[k] / decision_s
    for name, steady, base in _OFFSETS:
        for k, m in enumerate(cal.MEASURES):
            a, b = s[name][m], s[steady][m]
            p[base + 2 * k] = (a["mean"] - b["mean"]) * _SCALE[k]
            p[base + 2 * k + 1] = math.sqrt(max(0.0, a["std"] ** 2 - b["std"] ** 2)) * _SCALE[k]
    return p


def check_robot(doc: dict, config: Config, where) -> None:
    """The calibration must be of the config's robot (the solver section aside)."""
    from ..config import to_dict

    def flat(d, prefix="robot."):
        for k, v in d.items():
            if isinstance(v, dict):
                yield from flat(v, f"{prefix}{k}.")
            elif not prefix.startswith("robot.solver."):
                yield prefix + k, v
    have, want = dict(flat(doc.get("robot") or {})), dict(flat(to_dict(config.robot)))
    for key, value in want.items():
        if key not in have or have[key] != value:
            raise MinibotsError(f"{where} was calibrated for {key} = {have.get(key)!r}, the "
                                f"config has {value!r}: write a calibration for this robot "
                                f"(minibots calibrate) and set motion.calibration")


def _load(path) -> dict:
    """cal.load, read once per file version (training makes a mover per wave)."""
    stat = Path(path).stat()
    return _load_version(str(path), stat.st_mtime_ns, stat.st_size)


@functools.lru_cache(maxsize=8)
def _load_version(path: str, mtime_ns: int, size: int) -> dict:
    return cal.load(path)


@njit(**INLINE_JIT)
def _wrap(a):
    """a mapped to [-pi, pi) (up to rounding; np.floor stays in floating point)."""
    return a - TWO_PI * np.floor((a + math.pi) * INV_TWO_PI)


@njit(**INLINE_JIT)
def _draw_set(p, s, rate, base):
    """Draw one situation's three rates into rate[base:base + 3] (the generator's state in
    registers meanwhile)."""
    s0, s1, s2, s3 = s[0], s[1], s[2], s[3]
    for k in range(base, base + 3):
        z, s0, s1, s2, s3 = normal_words(s, s0, s1, s2, s3)
        rate[k] = p[2 * k] + p[2 * k + 1] * z
    store_words(s, s0, s1, s2, s3)


@njit(**INLINE_JIT)
def _turn_yaw_jump(p):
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
    _turn_yaw_jump(p)."""
    if reverse:
        for base in (0, CCW, CW):
            _draw_set(p, s, rate, base)
    else:
        for k in range(SPEED_BOUND):
            rate[k] = np.nan
        translates = True
        if mode == ROTATE or abs(e) >= hi - 1e-9:
            base = CCW if e > 0 else CW
            _draw_set(p, s, rate, base)
            translates = (abs(rate[base + 2]) * decision_s * 1.01 + 1e-9
                          >= abs(e) - lo - yaw_jump)
        if translates:
            _draw_set(p, s, rate, 0)
            drift = rate[2]
            if (drift != 0.0 and abs(drift) * decision_s * 1.01 + 1e-9
                    >= hi - max(min(abs(e), hi), lo)):
                base = CW if drift > 0 else CCW
                if rate[base] != rate[base]:
                    _draw_set(p, s, rate, base)
    v = 0.0
    for base in (0, CCW, CW):
        if rate[base] == rate[base]:
            v = max(v, abs(rate[base]) + abs(rate[base + 1]))
    rate[SPEED_BOUND] = v + 1e-12


@njit(**JIT)
def draw_decision(p, rng, moving, rates, chi, psi, mode, lo, hi, reverse, decision_s):
    """draw_rates of every moving robot."""
    yaw_jump = _turn_yaw_jump(p)
    for r in range(moving.shape[0]):
        if moving[r]:
            draw_rates(p, rng[r], rates[r], _wrap(chi[r] - psi[r]), mode[r], lo, hi, reverse,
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
def _error(chi, psi, reverse):
    """(heading error, drive sign): the error to chi, or with reverse driving to whichever
    of chi and chi + pi is nearer (then the robot drives backwards)."""
    e = _wrap(chi - psi)
    if reverse:
        e_b = _wrap(chi + math.pi - psi)
        if abs(e_b) < abs(e):
            return e_b, -1.0
    return e, 1.0


@njit(**INLINE_JIT)
def _enter(p, s, e, x, y, psi, c, sn, mode, moved, hi):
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
def _advance_robot(p, s, rate, chi, x, y, psi, c, sn, mode, moved, dt, lo, hi, reverse):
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
        e, drive = _error(chi, psi, reverse)
        was = mode
        x, y, psi, c, sn, mode, moved, jump = _enter(p, s, e, x, y, psi, c, sn, mode, moved,
                                                     hi)
        dist += jump
        if mode != was:
            continue        # turning now: the error after the switch's offset
        if mode == TRANSLATE:
            if rate[0] != rate[0]:
                _draw_set(p, s, rate, 0)
            f, lat, yaw = drive * rate[0], drive * rate[1], rate[2]
            tau = t_left
            if yaw * e < 0.0:   # drifting away from chi: turn once |error| passes hi
                t_hit = (hi - abs(e)) / abs(yaw)
                if t_hit < t_left:
                    tau = max(t_hit, 0.0) * (1.0 + 1e-12) + 1e-12
        else:
            base = CCW if e > 0 else CW
            if rate[base] != rate[base]:
                _draw_set(p, s, rate, base)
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
            (x[r], y[r], psi[r], cpsi[r], spsi[r], mode[r], moved[r], _) = _advance_robot(
                p, rng[r], rates[r], chi[r], x[r], y[r], psi[r], cpsi[r], spsi[r], mode[r],
                moved[r], dt, lo, hi, reverse)


@njit(**JIT)
def surrogate_advance_serial(p, rng, moving, rates, chi, x, y, psi, cpsi, spsi, mode, moved,
                             dt, lo, hi, reverse):
    """surrogate_advance on the calling thread (the same results)."""
    for r in range(moving.shape[0]):
        if moving[r]:
            (x[r], y[r], psi[r], cpsi[r], spsi[r], mode[r], moved[r], _) = _advance_robot(
                p, rng[r], rates[r], chi[r], x[r], y[r], psi[r], cpsi[r], spsi[r], mode[r],
                moved[r], dt, lo, hi, reverse)


def jump_bound(p: np.ndarray) -> float:
    """An upper bound (m) on the centre's jump at a mode switch: the largest offset's
    |mean| + 6 std, forward plus lateral."""
    bases = (18, 24, 30, 36, 42)
    return float(max(abs(p[b]) + 6 * p[b + 1] + abs(p[b + 2]) + 6 * p[b + 3] for b in bases))


def special_reach(world) -> np.ndarray:
    """(robots, size, size) float: Chebyshev distance, in cells, from every lattice point
    to the nearest one whose code (zone, a goal) ``place`` reports; a centre within
    reach - 0.5 - (its offset from its lattice point) cm of its point cannot get there."""
    return _reach_of(world.cell.tobytes(), world.cell.shape)


@functools.lru_cache(maxsize=8)
def _reach_of(cell_bytes: bytes, shape: tuple) -> np.ndarray:
    cell = np.frombuffer(cell_bytes, np.int8).reshape(shape)
    n, size = cell.shape[0], cell.shape[1]
    grid = np.arange(size)
    reach = np.full((n, size, size), 2.0 * size)
    for i in range(n):
        qx, qy = np.nonzero(cell[i] != FREE)
        if qx.size:
            reach[i] = np.maximum(np.abs(grid[:, None, None] - qx),
                                  np.abs(grid[None, :, None] - qy)).min(axis=2)
    return reach


@njit(**INLINE_JIT)
def _jumps(rate, chi, psi, mode, moved, lo, hi, reverse, t_left):
    """Whether the robot can switch mode (and jump) in the next t_left seconds: a turn
    towards chi that can end by then, a translation whose yaw drift could take the heading
    error past hi; always at rest or with reverse driving."""
    if moved == REST or reverse:
        return True
    e = _wrap(chi - psi)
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
        e = _wrap(chi - psi)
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
def _horizon(world, rules, geo, s, moving, rates, x_m, y_m, chi, psi, mode, moved, r, p,
             jump, reach, lo, hi, reverse, limit):
    """Check intervals slot (r, p) can advance with no check able to fire: no moving
    robot can reach a lattice cell where ``place`` reports something (``reach``) or the
    board's edge, and no counted pair can close to a body diameter (2 jumps of margin for
    each robot that can switch mode, ``_jumps``); 0 if a check may fire within the first
    interval. Pairs too far apart to close in ``limit`` intervals at the slot's largest
    speed bound are skipped."""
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


@njit(**INLINE_JIT)
def decide_run(world, rules, geo, s, checks, p, srng, active3, rates, rates3, chi, x, y,
               x3, y3, psi, cpsi, spsi, mode, moved, lo, hi, reverse, jump, reach, max_h, r):
    """surrogate_decision for run r alone (it touches only run r's robots); an advance
    spans at most max_h check intervals."""
    slots, n = s.x.shape[1], s.x.shape[2]
    yaw_jump = _turn_yaw_jump(p)
    for k in range(slots):
        first = (r * slots + k) * n
        any_moving = False
        for i in range(n):
            if active3[r, k, i]:
                any_moving = True
                b = first + i
                e, _ = _error(chi[b], psi[b], reverse)
                draw_rates(p, srng[b], rates[b], e, mode[b], lo, hi, reverse, geo.decision_s,
                           yaw_jump)
                # the switches due at the decision's start, before the horizon (which then
                # needs no jump margin for them)
                (x[b], y[b], psi[b], cpsi[b], spsi[b], mode[b], moved[b],
                 jump_now) = _enter(p, srng[b], e, x[b], y[b], psi[b], cpsi[b], spsi[b],
                                    mode[b], moved[b], hi)
                s.path_cm[r, k, i] += 100.0 * jump_now
        t = 0
        while any_moving and t < checks:
            h = _horizon(world, rules, geo, s, active3, rates3, x3, y3, chi, psi, mode,
                         moved, r, k, jump, reach, lo, hi, reverse, min(checks - t, max_h))
            # h intervals where no check can fire need none; the dense reference
            # (max_h 1) checks after every interval all the same
            proven = h > 0 and max_h > 1
            h = max(h, 1)
            for i in range(n):
                if not active3[r, k, i]:
                    continue
                b = first + i
                (x[b], y[b], psi[b], cpsi[b], spsi[b], mode[b], moved[b],
                 dist) = _advance_robot(p, srng[b], rates[b], chi[b], x[b], y[b], psi[b],
                                        cpsi[b], spsi[b], mode[b], moved[b], h * geo.check_s,
                                        lo, hi, reverse)
                s.path_cm[r, k, i] += 100.0 * dist
            t += h
            if proven:
                if t == checks:
                    settle_slot(world, rules, s, active3, x3, y3, r, k)
            elif check_slot(world, rules, geo, s, active3, x3, y3, r, k, t * geo.check_s,
                            False) == 0:
                break


@njit(**JIT)
def surrogate_decision(world, rules, geo, s, checks, p, srng, active3, rates, rates3, chi, x,
                       y, x3, y3, psi, cpsi, spsi, mode, moved, lo, hi, reverse, jump, reach,
                       max_h):
    """One decision of every slot: draw the rates, then advance each slot's robots by as
    many check intervals at once as no check could fire in (``_horizon``), or by one
    interval when a check may fire in it, then checking (only the centres and distances
    at the decision's end after a proven advance), so every check fires at the interval it
    would fire at if made after every interval. The travelled distance is the model's own
    (segments and jumps)."""
    for r in range(s.x.shape[0]):
        decide_run(world, rules, geo, s, checks, p, srng, active3, rates, rates3, chi, x, y,
                   x3, y3, psi, cpsi, spsi, mode, moved, lo, hi, reverse, jump, reach, max_h,
                   r)


@njit(**SERIAL_JIT)
def play_run(q, world, rules, geo, rng, s, r, last_episode, learn, counters, stats,
             checks, p, srng, active3, rates, rates3, chi, x, y, x3, y3, psi, cpsi, spsi,
             mode, moved, lo, hi, reverse, jump, reach, max_h, max_decisions):
    """surrogate_play for run r alone (q, rng, counters, stats: that run's); returns
    (its episodes ended, whether it has played them all or could not draw a start). chi is
    s.chi, flat."""
    slots, n = s.x.shape[1], s.x.shape[2]
    ended = 0
    for _ in range(max_decisions):
        live = begin_run(q, world, rules, geo, rng, s, r, last_episode, learn, active3,
                         counters)
        if counters[2] != 0 or live == 0:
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
        decide_run(world, rules, geo, s, checks, p, srng, active3, rates, rates3, chi, x, y,
                   x3, y3, psi, cpsi, spsi, mode, moved, lo, hi, reverse, jump, reach, max_h,
                   r)
        ended += end_run(q, world, rules, geo, rng, s, r, learn, counters, stats)
    return ended, False


@njit(**PARALLEL_JIT)
def surrogate_play(q, world, rules, geo, rng, s, last_episode, learn, counters, stats,
                   checks, p, srng, active3, rates, rates3, chi, x, y, x3, y3, psi, cpsi,
                   spsi, mode, moved, lo, hi, reverse, jump, reach, max_h, max_decisions):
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
            stats[r], checks, p, srng, active3, rates, rates3, chi, x, y, x3, y3, psi, cpsi,
            spsi, mode, moved, lo, hi, reverse, jump, reach, max_h, max_decisions)
    return ended.sum(), done.all()


PARALLEL_MIN_ROBOTS = 4096


class SurrogateMover:
    """The surrogate model as a lockstep mover (see minibots.motion.lockstep)."""

    def __init__(self, config: Config, shape: tuple[int, ...], seed: int,
                 calibration: dict | None = None):
        path = config.motion.calibration or default_calibration()
        doc = calibration if calibration is not None else _load(path)
        check_robot(doc, config, path if calibration is None else "the calibration")
        self.params = pack(doc, decision_seconds(config))
        n = int(np.prod(shape))
        c = config.robot.control
        self.dt = float(config.motion.check_s)
        self.lo, self.hi = math.radians(c.heading_lo_deg), math.radians(c.heading_hi_deg)
        self.reverse = bool(c.reverse_allowed)
        self.rng = seeding.block_states(seed, n, SURROGATE_PURPOSE)
        self.active = np.zeros(n, np.bool_)
        self.rates = np.zeros((n, N_RATES))
        self.chi = np.zeros(n)
        self.x, self.y, self.psi = np.zeros(n), np.zeros(n), np.zeros(n)
        self.cpsi, self.spsi = np.ones(n), np.zeros(n)   # cos and sin of psi
        self.mode = np.zeros(n, np.int64)
        self.moved = np.zeros(n, np.int64)
        self.moving = self.active.reshape(shape)
        self.rates3 = self.rates.reshape(tuple(shape) + (N_RATES,))
        self.jump = jump_bound(self.params)
        # check intervals one advance may span (1: check after every interval, for tests)
        self.max_horizon = round(decision_seconds(config) / self.dt)
        self.decision_s = float(decision_seconds(config))
        self.x_m, self.y_m = self.x.reshape(shape), self.y.reshape(shape)

    def start(self, fresh, x_cm, y_cm, psi_rad) -> None:
        mask = fresh.ravel()
        self.x[mask] = x_cm.ravel()[mask] / 100.0
        self.y[mask] = y_cm.ravel()[mask] / 100.0
        self.psi[mask] = psi_rad.ravel()[mask]
        self.cpsi[mask] = np.cos(self.psi[mask])
        self.spsi[mask] = np.sin(self.psi[mask])
        self.mode[mask] = TRANSLATE
        self.moved[mask] = REST

    def command(self, chi_rad) -> None:
        """The decision's headings; its rates are drawn by decide(), or by the first
        advance() after this call."""
        self.chi[:] = chi_rad.ravel()
        self._drawn = False

    def advance(self) -> None:
        """One check interval of every moving robot, without checks (for statistics)."""
        if not self._drawn:
            draw_decision(self.params, self.rng, self.active, self.rates, self.chi, self.psi,
                          self.mode, self.lo, self.hi, self.reverse, self.decision_s)
            self._drawn = True
        kernel = (surrogate_advance if np.count_nonzero(self.active) >= PARALLEL_MIN_ROBOTS
                  else surrogate_advance_serial)
        kernel(self.params, self.rng, self.active, self.rates, self.chi, self.x, self.y,
               self.psi, self.cpsi, self.spsi, self.mode, self.moved, self.dt, self.lo,
               self.hi, self.reverse)

    def play(self, q, world, rules, geo, rng, slots, last_episode, learn, counters, stats,
             checks, max_decisions):
        """surrogate_play on this mover's buffers (see lockstep.play)."""
        return surrogate_play(q, world, rules, geo, rng, slots, last_episode, learn,
                              counters, stats, checks, self.params, self.rng, self.moving,
                              self.rates, self.rates3, slots.chi.reshape(-1), self.x, self.y,
                              self.x_m, self.y_m, self.psi, self.cpsi, self.spsi, self.mode,
                              self.moved, self.lo, self.hi, self.reverse, self.jump,
                              special_reach(world),
                              self.max_horizon, max_decisions)

    def decide(self, world, rules, geo, slots, checks) -> None:
        """One decision of every slot with its checks (surrogate_decision), after
        start / command; what lockstep.play's Python loop calls instead of advance."""
        surrogate_decision(world, rules, geo, slots, checks, self.params, self.rng,
                           self.moving, self.rates, self.rates3, self.chi, self.x, self.y,
                           self.x_m, self.y_m, self.psi, self.cpsi, self.spsi, self.mode,
                           self.moved, self.lo, self.hi, self.reverse, self.jump,
                           special_reach(world), self.max_horizon)
