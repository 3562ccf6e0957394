"""The ``surrogate`` motion model: the ode model's per-decision motion, drawn from a
calibration (``minibots calibrate``), with the rotate-then-translate heading logic of
physics.md 4.3 kept exactly. This module reads and packs the calibration and drives the
kernels (``kernels.motion.surrogate_kinematics``: the kinematic robot;
``kernels.motion.surrogate_decisions``: a decision of every lockstep slot).

At every decision a robot's rates are drawn from the steady situations of the calibration,
held for the decision: forward and lateral speed and yaw drift while translating, yaw rate
and centre drift while turning (CCW or CW), each N(mean, std) of the per-decision statistic
divided by the decision period. A mode change (from rest, turn -> translate, translate ->
turn) adds the difference between the switch situation's and the steady situation's
per-decision motion at that instant (its mean, and the extra spread as a normal jitter):
the transient of the motor that reverses. Each robot draws from its own xoshiro256**
stream, so results do not depend on threads or batching.
"""

from __future__ import annotations

import functools
import math
from importlib import resources
from pathlib import Path

import numpy as np

from .. import seeding
from ..config import Config, decision_seconds
from ..errors import MinibotsError
from ..kernels.motion.surrogate_decisions import Fleet, Model, surrogate_decision, surrogate_play
from ..kernels.motion.surrogate_kinematics import (N_RATES, REST, TRANSLATE, draw_decision,
                                                   surrogate_advance, surrogate_advance_serial)
from ..rules import FREE
from . import calibrate as cal

SURROGATE_PURPOSE = 4      # seeding purpose of the surrogate's streams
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

    def _fleet(self, chi: np.ndarray) -> Fleet:
        """The robots' arrays for the kernels, with commanded headings chi (flat)."""
        return Fleet(self.rng, self.moving, self.rates, self.rates3, chi, self.x, self.y,
                     self.x_m, self.y_m, self.psi, self.cpsi, self.spsi, self.mode,
                     self.moved)

    def _model(self, world) -> Model:
        return Model(self.params, self.lo, self.hi, self.reverse, self.jump,
                     special_reach(world), self.max_horizon)

    def play(self, q, world, rules, geo, rng, slots, last_episode, learn, counters, stats,
             checks, max_decisions):
        """surrogate_play on this mover's buffers (see lockstep.play)."""
        return surrogate_play(q, world, rules, geo, rng, slots, last_episode, learn,
                              counters, stats, checks, self._fleet(slots.chi.reshape(-1)),
                              self._model(world), max_decisions)

    def decide(self, world, rules, geo, slots, checks) -> None:
        """One decision of every slot with its checks (surrogate_decision), after
        start / command; what lockstep.play's Python loop calls instead of advance."""
        surrogate_decision(world, rules, geo, slots, checks, self._fleet(self.chi),
                           self._model(world))
