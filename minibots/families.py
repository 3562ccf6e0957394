"""Scenario families: scenarios made by a rule from a robot count and a board.

``scenario: {family: ring, robots: n}`` (and optionally ``board_cm``, default 30) is the
paper's task for n robots: the paper's zone, 7 x 7 lattice points, centred on the board;
n goals evenly spaced around it on the first square ring of points outside the zone on
which every two goals are more than a body diameter (5 cm) apart, counted
counter-clockwise from the point below the zone's centre (n = 4 gives the paper's four
goals, n = 1 the lone robot's); starts as scenario f's, uniform on the board's edge
points and every two at least 10 cm apart, drawn by ``start_draw: spaced`` (the same
distribution as f's joint rejection, without its thousands of redraws). The family
expands to an ordinary scenario mapping named ``ring<n>`` (``ring<n>_board<B>`` on another
board), which is what a run directory's config.yaml records.
"""

from __future__ import annotations

import math

from .errors import ConfigError
from .rules import BODY_DIAMETER_CM

FAMILIES = ("ring",)
KEYS = {"family", "robots", "board_cm"}
ZONE_POINTS = 7              # the paper's zone: lattice points 12..18 on a 30 cm board
START_SPACING_CM = 10.0      # scenario f's start spacing
PAPER_BOARD_CM = 30


def ring(x0: int, x1: int, y0: int, y1: int, k: int) -> list[tuple[int, int]]:
    """The lattice points at Chebyshev distance k outside the rectangle [x0, x1] x [y0, y1],
    counter-clockwise from the one below its centre."""
    lo_x, hi_x, lo_y, hi_y = x0 - k, x1 + k, y0 - k, y1 + k
    cx = (x0 + x1) // 2
    points = [(x, lo_y) for x in range(cx, hi_x)]
    points += [(hi_x, y) for y in range(lo_y, hi_y)]
    points += [(x, hi_y) for x in range(hi_x, lo_x, -1)]
    points += [(lo_x, y) for y in range(hi_y, lo_y, -1)]
    points += [(x, lo_y) for x in range(lo_x, cx)]
    return points


def zone_bounds(board_cm: int) -> tuple[int, int]:
    """The lattice range of the centred zone on both axes."""
    lo = (board_cm - (ZONE_POINTS - 1)) // 2
    return lo, lo + ZONE_POINTS - 1


def ring_goals(robots: int, board_cm: int) -> list[list[int]] | None:
    """The ring family's goals, or None when no ring inside the board's edge holds them."""
    lo, hi = zone_bounds(board_cm)
    for k in range(1, lo):           # rings strictly inside the board's edge points
        points = ring(lo, hi, lo, hi, k)
        step = len(points) / robots
        goals = [points[math.floor(j * step + 0.5) % len(points)] for j in range(robots)]
        if len(set(goals)) == robots and all(
                (ax - bx) ** 2 + (ay - by) ** 2 > BODY_DIAMETER_CM ** 2
                for i, (ax, ay) in enumerate(goals) for bx, by in goals[:i]):
            return [list(g) for g in goals]
    return None


def starts_fit(robots: int, board_cm: int) -> bool:
    """Whether the start rule can place ``robots`` on the board's edge, START_SPACING_CM
    apart (as the kernel's draws would: world.satisfiable)."""
    from .world import edge_ring, satisfiable

    points = edge_ring(board_cm + 1)
    return satisfiable([points] * robots, math.ceil(START_SPACING_CM ** 2), points)


def max_robots(board_cm: int) -> int:
    """The largest robot count the ring family places on this board (goals and starts)."""
    n = 1
    while ring_goals(n + 1, board_cm) is not None and starts_fit(n + 1, board_cm):
        n += 1
    return n


def expand(spec: dict) -> dict:
    """The scenario mapping of a family spec; ConfigError for a bad family, count or board."""
    extra = set(spec) - KEYS
    if extra:
        raise ConfigError(f"scenario: a family scenario takes {', '.join(sorted(KEYS))}; "
                          f"unknown {', '.join(sorted(extra))}")
    family = spec["family"]
    if family not in FAMILIES:
        raise ConfigError(f"scenario.family = {family!r}: expected one of {', '.join(FAMILIES)}")
    board = spec.get("board_cm", PAPER_BOARD_CM)
    if isinstance(board, bool) or not isinstance(board, int) or board < ZONE_POINTS + 3:
        raise ConfigError(f"scenario.board_cm = {board!r}: expected an integer of at least "
                          f"{ZONE_POINTS + 3} (the zone of {ZONE_POINTS} points, a ring of "
                          f"goals and the edge)")
    robots = spec.get("robots")
    if isinstance(robots, bool) or not isinstance(robots, int) or robots < 1:
        raise ConfigError(f"scenario.robots = {robots!r}: expected an integer >= 1")
    goals = ring_goals(robots, board)
    if goals is None or not starts_fit(robots, board):
        raise ConfigError(f"scenario.robots = {robots}: the ring family fits at most "
                          f"{max_robots(board)} robots on a {board} cm board (goals more "
                          f"than {BODY_DIAMETER_CM} cm apart on a ring around the zone "
                          f"inside the board's edge; starts on the edge "
                          f"{START_SPACING_CM:g} cm apart)")
    lo, hi = zone_bounds(board)
    name = f"ring{robots}" if board == PAPER_BOARD_CM else f"ring{robots}_board{board}"
    return {"name": name, "board_cm": board, "zone": {"x": [lo, hi], "y": [lo, hi]},
            "goals": goals, "starts": "perimeter", "min_spacing_cm": START_SPACING_CM,
            "start_draw": "spaced"}
