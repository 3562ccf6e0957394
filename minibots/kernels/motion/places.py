"""Numba only: where a robot's centre is on the board under the motion models (physics.md
8-9): its nearest lattice point, off the board (beyond the margin), in the zone (under
motion.zone_check) and the failures and arrival those give."""

import math

import numpy as np
from numba import njit

from ..grid import IN_ZONE, OFF_BOARD, ZONE, cell_outcome
from ..options import INLINE_JIT


@njit(**INLINE_JIT)
def nearest_point(v, size):
    """Nearest lattice coordinate of v (cm), clamped to the board."""
    k = np.int64(math.floor(v + 0.5))
    return min(max(k, 0), size - 1)


@njit(**INLINE_JIT)
def off_board(geo, xc, yc):
    """Whether a centre (cm) is off the board: outside it by more than the margin."""
    return not (geo.board_lo <= xc <= geo.board_hi and geo.board_lo <= yc <= geo.board_hi)


@njit(**INLINE_JIT)
def in_zone(world, geo, i, xc, yc):
    """Whether robot i's centre (cm) is in the zone under motion.zone_check: inside the
    zone's closed rectangle (region), or on the cell of a zone point (nearest_point)."""
    if geo.zone_region:
        return geo.zone_x_lo <= xc <= geo.zone_x_hi and geo.zone_y_lo <= yc <= geo.zone_y_hi
    return world.cell[i, nearest_point(xc, world.size), nearest_point(yc, world.size)] == ZONE


@njit(**INLINE_JIT)
def place(world, geo, i, xc, yc):
    """Failure flags and arrival of robot i with its centre at (xc, yc) cm: off the board,
    in the zone (in_zone), else the outcome of its nearest lattice point (goals)."""
    if off_board(geo, xc, yc):
        return OFF_BOARD, False
    flags, arrived = cell_outcome(world, i, nearest_point(xc, world.size),
                                  nearest_point(yc, world.size))
    flags &= ~IN_ZONE
    if in_zone(world, geo, i, xc, yc):
        return flags | IN_ZONE, False
    return flags, arrived
