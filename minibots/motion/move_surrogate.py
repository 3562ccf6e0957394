"""The ``surrogate`` model of cell moves: every move drawn from ode samples (physics.md 9).

Each moving robot draws one whole sample of its situation from the move calibration
(``move_calibration``: the heading it starts with relative to the move, the move's
length): a duration D, a departure time, a path length, how far it gets (1 unless it
stalls) and which side cell of a diagonal move its centre passes over. Its centre then
waits until the departure and moves along the straight segment to the target at a constant
pace until D. The checks of ``cells.check_moves`` are solved in closed form
(``kernels.motion.move_surrogate``). A robot's draws come from its own xoshiro256**
stream, so results do not depend on batching. This module loads the calibration and
drives the kernel.
"""

from __future__ import annotations

import functools
from importlib import resources
from pathlib import Path

import numpy as np

from .. import seeding
from ..config import Config
from ..errors import MinibotsError
from ..kernels.motion.move_play import move_play
from ..kernels.motion.move_surrogate import surrogate_moves
from . import move_calibration as mc

MOVE_SURROGATE_PURPOSE = 6   # seeding purpose of the move surrogate's streams
DEFAULT_FILE = "calibration_moves_default.yaml"


def default_calibration() -> Path:
    """The move calibration shipped for the default robot (configs/physics.yaml)."""
    return Path(str(resources.files("minibots.motion").joinpath(DEFAULT_FILE)))


@functools.lru_cache(maxsize=8)
def _load_version(path: str, mtime_ns: int, size: int) -> dict:
    return mc.load(path)


def _load(path) -> dict:
    """move_calibration.load, read once per file version."""
    stat = Path(path).stat()
    return _load_version(str(path), stat.st_mtime_ns, stat.st_size)


def check_settings(doc: dict, config: Config, where) -> None:
    """The calibration must be of the config's robot (solver aside) and move settings."""
    from .surrogate import check_robot

    check_robot(doc, config, where)
    m = config.motion
    for key, value in doc.get("motion", {}).items():
        if getattr(m, key) != value:
            raise MinibotsError(f"{where} was calibrated with motion.{key} = {value!r}, the "
                                f"config has {getattr(m, key)!r}: calibrate again (minibots "
                                f"calibrate) and set motion.calibration")


class MoveSurrogateMover:
    """The surrogate of cell moves as a lockstep mover (``move`` replaces the checks)."""

    def __init__(self, config: Config, shape: tuple[int, ...], seed: int,
                 calibration: dict | None = None):
        path = config.motion.calibration or default_calibration()
        doc = calibration if calibration is not None else _load(path)
        check_settings(doc, config, path if calibration is None else "the calibration")
        self.table = mc.tables(doc)
        n = int(np.prod(shape))
        self.rng = seeding.block_states(seed, n, MOVE_SURROGATE_PURPOSE)
        self.moving = np.zeros(shape, np.bool_)
        self.last = np.full(n, -1, np.int64)     # the robot's last finished move (-1: none)
        self.psi = np.zeros(n)                   # its heading (rad)
        self.x_m, self.y_m = np.zeros(shape), np.zeros(shape)

    def start(self, fresh, x_cm, y_cm, psi_rad) -> None:
        mask = fresh.ravel()
        self.last[mask] = -1
        self.psi[mask] = psi_rad.ravel()[mask]

    def command(self, chi_rad) -> None:
        """Unused: a drawn move needs no heading commands."""

    def move(self, world, rules, geo, slots) -> None:
        """One joint step of every slot (surrogate_moves), after begin_decisions."""
        surrogate_moves(world, rules, geo, slots, self.moving, self.table, self.rng,
                        self.last, self.psi)
        self.x_m[:] = slots.x / 100.0
        self.y_m[:] = slots.y / 100.0

    def play(self, q, world, rules, geo, rng, slots, last_episode, learn, counters, stats,
             checks, max_steps):
        """lockstep.play's loop of begin_decisions, start, move and end_moves, fused
        (move_play); the same results. (x_m, y_m are not kept up to date.)"""
        return move_play(q, world, rules, geo, rng, slots, last_episode, learn, counters,
                         stats, self.moving, self.table, self.rng, self.last, self.psi,
                         max_steps)

