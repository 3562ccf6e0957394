"""RobotBatch: the preallocated buffers of N robots and the call that advances them.

This is the library entry point for anything that integrates robots (``minibots
simulate``, later the ``ode`` motion model of training)::

    batch = RobotBatch(robot, n=1000, seed=7)       # all at rest, psi = 0, theta = 0
    batch.set_pattern(np.array([1.0, -1.0]) * 1050)  # every robot: fwd at 1050 rad/s
    batch.set_heading(np.radians(45.0))              # or: steer to a world heading
    batch.advance(steps=200_000)                     # 2 s at dt = 1e-5, all cores

Buffers are struct-of-arrays (``minibots.layout``): ``batch.state[S_X]`` is every
robot's X (m). ``advance`` only writes into them; commands and activity can be changed
per robot between calls; ``reset(mask)`` puts robots back at rest.
"""

from __future__ import annotations

import numba
import numpy as np

from .. import seeding
from .. import layout as L
from .params import Robot, pack

# (s_D, s_E) of the motion primitives, section 4.2 (ENG15 Fig. 4): ref_i = s_i omega
PATTERNS = {"fwd": (1, -1), "back": (-1, 1), "cw": (1, 1), "ccw": (-1, -1),
            "D+": (1, 0), "D-": (-1, 0), "E+": (0, 1), "E-": (0, -1), "stop": (0, 0)}
# Calls of fewer substeps run on the calling thread: a parallel launch costs microseconds
# on an idle machine (milliseconds when another process holds the other cores), and 1,000
# substeps are about 0.3 ms of work. Results are the same either way (every robot is
# integrated on its own). Robots are handed to threads one at a time as threads come
# free: the few robots still moving at the end of an evaluation sit anywhere in the batch,
# often in one episode's adjacent columns.
PARALLEL_MIN_SUBSTEPS = 1_000
PARALLEL_CHUNK = 1
NOISE_PURPOSE = 3  # seeding purpose of the speed-noise streams (0-2 are training's)


def noise_states(seed: int, n: int) -> np.ndarray:
    """xoshiro256** states (n, 4) of robots 0..n-1: robot r's stream depends on (seed, r)."""
    return seeding.states(seed, n, NOISE_PURPOSE)


def static_loads(params: np.ndarray) -> np.ndarray:
    """Leg loads N_A, N_B, N_C (N) at rest with both eccentrics hanging down (section 2.4)."""
    g, mp, m = params[L.P_G], params[L.P_MP], params[L.P_M]
    b = np.array([(mp + 2.0 * m) * g, mp * g * params[L.P_CY], mp * g * params[L.P_CX]])
    return params[L.P_G00:L.P_G22 + 1].reshape(3, 3) @ b


def record_count(steps: int, rec_every: int, rec_first: int) -> int:
    """Samples taken in ``steps`` steps: after step rec_first, then every rec_every."""
    return 0 if steps < rec_first else 1 + (steps - rec_first) // rec_every


class RobotBatch:
    """N robots of one parameter set, their commands and their counters."""

    def __init__(self, robot: Robot, n: int, seed: int = 0, rng: np.ndarray | None = None):
        self.robot = robot
        self.params = pack(robot)
        self.n = int(n)
        self.state = np.zeros((L.S_COUNT, self.n))
        self.istate = np.zeros((L.I_COUNT, self.n), np.int64)
        self.command = np.zeros((L.C_COUNT, self.n))
        self.command[L.C_CHI] = np.nan
        self.active = np.ones(self.n, np.bool_)
        self.diag = np.zeros((L.D_COUNT, self.n), np.int64)
        self.rng = noise_states(seed, self.n) if rng is None else np.ascontiguousarray(
            rng, dtype=np.uint64)
        if self.rng.shape != (self.n, 4):
            raise ValueError(f"rng must have shape ({self.n}, 4), got {self.rng.shape}")
        self._no_rec = np.zeros((0, L.R_COUNT, 1))
        self._no_cols = np.full(self.n, -1, np.int64)
        self.reset()

    @property
    def dt(self) -> float:
        return self.robot.solver.dt_s

    def reset(self, mask: np.ndarray | None = None) -> None:
        """Robots (all, or where mask) at rest at the origin, psi = theta = 0, counters 0.
        Their noise streams continue (they are not reseeded)."""
        sel = np.arange(self.n) if mask is None else np.flatnonzero(np.asarray(mask, bool))
        self.state[:, sel] = 0.0
        for row in (L.S_COS_D, L.S_COS_E, L.S_COS_PSI):
            self.state[row, sel] = 1.0
        for row, load in zip((L.S_NA, L.S_NB, L.S_NC), static_loads(self.params)):
            self.state[row, sel] = load
        self.istate[:, sel] = 0
        self.istate[L.I_MODE, sel] = L.TRANSLATE
        self.diag[:, sel] = 0

    def set_pattern(self, refs, robots=slice(None)) -> None:
        """Signed speed references (ref_D, ref_E) in rad/s: shape (2,) or (2, n)."""
        refs = np.asarray(refs, float)
        self.command[L.C_REF_D, robots] = refs[0]
        self.command[L.C_REF_E, robots] = refs[1]
        self.command[L.C_CHI, robots] = np.nan

    def set_heading(self, chi_rad, robots=slice(None), omega_translate: float | None = None,
                    omega_rotate: float | None = None) -> None:
        """Steer to world heading chi (rad) with the rotate-then-translate logic (4.3)."""
        c = self.robot.control
        self.command[L.C_CHI, robots] = chi_rad
        self.command[L.C_W_TRANSLATE, robots] = (c.omega_nom_rad_s if omega_translate is None
                                                 else omega_translate)
        self.command[L.C_W_ROTATE, robots] = (c.omega_rotate_rad_s if omega_rotate is None
                                              else omega_rotate)

    def advance(self, steps: int, rec: np.ndarray | None = None,
                rec_cols: np.ndarray | None = None, rec_every: int = 1,
                rec_first: int | None = None) -> None:
        """Advance every active robot by ``steps`` integration steps (all cores).

        To sample trajectories, pass ``rec`` float64 (samples, R_COUNT, M) with
        ``samples = record_count(steps, rec_every, rec_first)`` and ``rec_cols`` int64
        (n,): robot r goes to column rec_cols[r] (-1: not recorded). Samples are taken after
        step rec_first (default rec_every) and then every rec_every steps.
        """
        from ..kernels.physics.dynamics import advance, advance_serial

        steps = int(steps)
        if steps < 0:
            raise ValueError("steps must be >= 0")
        rec_first = rec_every if rec_first is None else int(rec_first)
        if rec is None:
            rec, rec_cols, rec_first, rec_every = self._no_rec, self._no_cols, 1, 1
        else:
            if rec_every < 1 or rec_first < 1:
                raise ValueError("rec_every and rec_first must be >= 1")
            if rec.shape[0] != record_count(steps, rec_every, rec_first):
                raise ValueError(f"rec must hold {record_count(steps, rec_every, rec_first)} "
                                 f"samples, not {rec.shape[0]}")
            if (rec.dtype != np.float64 or not rec.flags.c_contiguous
                    or rec.shape[1] != L.R_COUNT):
                raise ValueError("rec must be a C-contiguous float64 (samples, R_COUNT, M)")
            rec_cols = np.ascontiguousarray(rec_cols, np.int64)
            if rec_cols.shape != (self.n,) or rec_cols.max(initial=-1) >= rec.shape[2]:
                raise ValueError("rec_cols must map each robot to a column of rec or -1")
        active = int(np.count_nonzero(self.active))
        args = (self.params, self.state, self.istate, self.rng, self.command, self.active,
                steps, self.diag, rec, rec_cols, int(rec_first), int(rec_every))
        if active > 1 and active * steps >= PARALLEL_MIN_SUBSTEPS:
            with numba.parallel_chunksize(PARALLEL_CHUNK):
                advance(*args)
        else:
            advance_serial(*args)

    def field(self, row: int) -> np.ndarray:
        """A copy of one state row (e.g. layout.S_X) for every robot."""
        return self.state[row].copy()
