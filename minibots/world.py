"""Scenario geometry: validate a Scenario and turn it into the kernels' World arrays."""

from __future__ import annotations

import math
import re
from typing import TYPE_CHECKING

import numpy as np

from .errors import ConfigError
from .kernels.grid import (ARRIVED, DOUBLE, DOUBLE_PAPER, FREE, MAX_START_DRAWS, OTHER_GOAL,
                           OWN_GOAL, SINGLE, ZONE, Rules, World)
from .rules import (ACTION_DX, ACTION_DY, BODY_DIAMETER_CM, IN_ZONE, N_ACTIONS, OFF_BOARD,
                    ON_OTHER_GOAL, distance_class)

if TYPE_CHECKING:   # types only: config.load_config checks geometry with this module
    from .config import Config, Scenario

MAX_BOARD_CM = 1000
_RANGE = re.compile(r"^\s*(-?\d+(?:\.\d+)?)\s*(?:(?:\+-|±|\+/-)\s*(\d+(?:\.\d+)?))?\s*$")
ALGORITHMS = {"single": SINGLE, "double": DOUBLE, "double_paper": DOUBLE_PAPER}


def parse_range(key: str, spec) -> tuple[int, int]:
    """Integer range [lo, hi] of a start coordinate: a number or 'c +- r'."""
    if isinstance(spec, bool):
        match = None
    elif isinstance(spec, (int, float)):
        match = _RANGE.match(str(spec))
    else:
        match = _RANGE.match(str(spec)) if isinstance(spec, str) else None
    if not match:
        raise ConfigError(f"{key} = {spec!r}: expected a number or 'c +- r' (e.g. '15 +- 2.5')")
    c, r = float(match.group(1)), float(match.group(2) or 0)
    lo, hi = math.ceil(c - r), math.floor(c + r)
    if lo > hi:
        raise ConfigError(f"{key} = {spec!r}: contains no integer lattice point")
    return lo, hi


def _point(key: str, value, size: int) -> tuple[int, int]:
    if (not isinstance(value, (list, tuple)) or len(value) != 2
            or not all(isinstance(v, int) and not isinstance(v, bool) for v in value)):
        raise ConfigError(f"{key} = {value!r}: expected an integer point [x, y]")
    x, y = value
    if not (0 <= x < size and 0 <= y < size):
        raise ConfigError(f"{key} = {value!r}: off the board (expected 0..{size - 1})")
    return x, y


def _zone_mask(scenario: Scenario, size: int) -> np.ndarray:
    zone = scenario.zone
    if not isinstance(zone, dict) or set(zone) != {"x", "y"}:
        raise ConfigError(f"scenario.zone = {zone!r}: expected {{x: [lo, hi], y: [lo, hi]}}")
    mask = np.zeros((size, size), bool)
    bounds = []
    for axis in ("x", "y"):
        v = zone[axis]
        if (not isinstance(v, (list, tuple)) or len(v) != 2
                or not all(isinstance(b, int) and not isinstance(b, bool) for b in v)
                or not 0 <= v[0] <= v[1] < size):
            raise ConfigError(f"scenario.zone.{axis} = {v!r}: expected integers [lo, hi] "
                              f"with 0 <= lo <= hi <= {size - 1}")
        bounds.append(v)
    (x0, x1), (y0, y1) = bounds
    mask[x0:x1 + 1, y0:y1 + 1] = True
    return mask


def perimeter(size: int) -> list[tuple[int, int]]:
    """The board's edge points (the start rule 'perimeter') in x-then-y order, the order
    the joint rejection draw indexes: another order would change every f episode."""
    return [(x, y) for x in range(size) for y in range(size)
            if x in (0, size - 1) or y in (0, size - 1)]


def edge_ring(size: int) -> list[tuple[int, int]]:
    """The board's edge points in order around it, one step (1 cm) apart, from (0, 0)."""
    top = size - 1
    return ([(x, 0) for x in range(top)] + [(top, y) for y in range(top)]
            + [(x, top) for x in range(top, 0, -1)] + [(0, y) for y in range(top, 0, -1)])


def start_gap(min_spacing2: int) -> int:
    """The fewest steps along the edge between two starts at least sqrt(min_spacing2)
    apart in the plane (a path along the edge is never shorter than the straight line)."""
    return math.isqrt(min_spacing2 - 1) + 1


def _start_candidates(scenario: Scenario, size: int, n: int) -> list[list[tuple[int, int]]]:
    starts = scenario.starts
    if starts == "perimeter":
        ring = perimeter(size)
        return [ring] * n
    if not isinstance(starts, list) or len(starts) != n:
        raise ConfigError(f"scenario.starts = {starts!r}: expected 'perimeter' or a list of "
                          f"{n} {{x, y}} ranges (one per goal)")
    out = []
    for i, rule in enumerate(starts):
        key = f"scenario.starts[{i}]"
        if not isinstance(rule, dict) or set(rule) != {"x", "y"}:
            raise ConfigError(f"{key} = {rule!r}: expected {{x: 'c +- r', y: 'c +- r'}}")
        (x0, x1), (y0, y1) = (parse_range(f"{key}.{a}", rule[a]) for a in ("x", "y"))
        if x0 < 0 or y0 < 0 or x1 >= size or y1 >= size:
            raise ConfigError(f"{key} = {rule!r}: reaches off the board "
                              f"(x and y must stay in 0..{size - 1})")
        out.append([(x, y) for x in range(x0, x1 + 1) for y in range(y0, y1 + 1)])
    return out


def build_world(scenario: Scenario) -> World:
    """Validated kernel arrays of a scenario; ConfigError names the offending key."""
    if scenario.board_cm > MAX_BOARD_CM:
        raise ConfigError(f"scenario.board_cm = {scenario.board_cm}: expected at most "
                          f"{MAX_BOARD_CM} (tables grow with the square of the board)")
    size = scenario.board_cm + 1
    zone = _zone_mask(scenario, size)
    if not isinstance(scenario.goals, list) or not scenario.goals:
        raise ConfigError(f"scenario.goals = {scenario.goals!r}: expected a list of [x, y]")
    goals = [_point(f"scenario.goals[{i}]", g, size) for i, g in enumerate(scenario.goals)]
    n = len(goals)
    for i, (gx, gy) in enumerate(goals):
        if zone[gx, gy]:
            raise ConfigError(f"scenario.goals[{i}] = {[gx, gy]}: inside the restricted zone")
        for j in range(i):
            if (gx - goals[j][0]) ** 2 + (gy - goals[j][1]) ** 2 <= BODY_DIAMETER_CM ** 2:
                raise ConfigError(f"scenario.goals[{i}] = {[gx, gy]}: within a body diameter "
                                  f"({BODY_DIAMETER_CM} cm) of goal {j}; parked robots would "
                                  f"collide")
    candidates = _start_candidates(scenario, size, n)
    goal_set = {g: i for i, g in enumerate(goals)}
    for i, cells in enumerate(candidates):
        key = "scenario.starts" if scenario.starts == "perimeter" else f"scenario.starts[{i}]"
        for x, y in cells:
            if zone[x, y]:
                raise ConfigError(f"{key}: start point ({x}, {y}) is inside the restricted zone")
            if (x, y) in goal_set:
                raise ConfigError(f"{key}: start point ({x}, {y}) is the goal of robot "
                                  f"{goal_set[(x, y)]}")
    # The rule's spacing, and always more than a body diameter (no collision at the start).
    min_spacing2 = max(math.ceil(scenario.min_spacing_cm ** 2 - 1e-9),
                       BODY_DIAMETER_CM ** 2 + 1)
    spaced = scenario.start_draw == "spaced"
    if spaced and scenario.starts != "perimeter":
        raise ConfigError(f"scenario.start_draw = spaced: needs starts: perimeter (the robots "
                          f"share the board's edge), not {scenario.starts!r}")
    edge = edge_ring(size) if spaced else None
    _check_satisfiable(candidates, min_spacing2, scenario.min_spacing_cm, edge)
    ring = [x * size + y for x, y in edge] if spaced else []

    cell = np.full((n, size, size), FREE, np.int8)
    for i in range(n):
        cell[i][zone] = ZONE
        for j, (gx, gy) in enumerate(goals):
            cell[i, gx, gy] = OWN_GOAL if i == j else OTHER_GOAL
    width = max(len(c) for c in candidates)
    start_cells = np.zeros((n, width), np.int64)
    for i, cells in enumerate(candidates):
        start_cells[i, :len(cells)] = [x * size + y for x, y in cells]
    # Squared distances reach 2 * (size + 1)^2 when a robot has just left the board.
    no_neighbour = 2 * (size + 1) ** 2 + 1
    d2 = np.arange(no_neighbour + 1)
    diagonal_cm = scenario.board_cm * math.sqrt(2.0)
    closeness = 1.0 - np.sqrt(d2) / diagonal_cm
    closeness[no_neighbour] = 0.0
    dist_class = distance_class(d2)
    stride = state_stride(n)
    return World(
        **padded_layout(cell, start_cells, np.array(ring, np.int64), stride),
        start_gap=start_gap(min_spacing2) if spaced else 0,
        size=size, cell=cell,
        goal_x=np.array([g[0] for g in goals], np.int64),
        goal_y=np.array([g[1] for g in goals], np.int64),
        start_count=np.array([len(c) for c in candidates], np.int64),
        min_spacing2=int(min_spacing2), closeness=closeness,
        dist_class=dist_class.astype(np.int64), no_neighbour=int(no_neighbour),
        state_stride=stride, n_states=size * size * stride)


def state_stride(robots: int) -> int:
    """States per lattice point: 3 distance classes x 3 gradient signs when a robot has
    neighbours, else 1."""
    return 9 if robots > 1 else 1


def table_shape(config: Config, runs: int) -> tuple[int, int, int, int, int]:
    """Shape of the Q tables of ``runs`` runs of a config: (runs, robots, states, tables,
    actions), tables 1 (single Q) or 2 (A then B)."""
    robots, size = len(config.scenario.goals), config.scenario.board_cm + 1
    tables = 1 if config.algorithm == "single" else 2
    return (runs, robots, size * size * state_stride(robots), tables, N_ACTIONS)


def padded_outcome(cell: np.ndarray) -> np.ndarray:
    """World.outcome of the per-robot cell codes: OFF_BOARD around the board, IN_ZONE,
    ON_OTHER_GOAL, ARRIVED on the robot's own goal, 0 on a free point."""
    n, size, _ = cell.shape
    flags = np.zeros(OWN_GOAL + 1, np.uint8)
    flags[ZONE], flags[OTHER_GOAL], flags[OWN_GOAL] = IN_ZONE, ON_OTHER_GOAL, ARRIVED
    out = np.full((n, size + 2, size + 2), OFF_BOARD, np.uint8)
    out[:, 1:-1, 1:-1] = flags[cell]
    return out.reshape(n, -1)


def padded_layout(cell: np.ndarray, start_cells: np.ndarray, ring: np.ndarray,
                  stride: int) -> dict:
    """The World fields of the padded board (pad, outcome, cell_x, cell_y, state_base,
    delta, start_points, start_ring) from the cell codes and the start points and ring
    as x * size + y."""
    size = cell.shape[1]
    pad = size + 2
    xs, ys = np.meshgrid(np.arange(-1, size + 1), np.arange(-1, size + 1), indexing="ij")
    inside = (xs >= 0) & (ys >= 0) & (xs < size) & (ys < size)
    base = np.where(inside, (xs * size + ys) * stride, 0)

    def padded(points):
        return ((points // size + 1) * pad + points % size + 1).astype(np.int32)

    return dict(pad=pad, outcome=padded_outcome(cell), cell_x=xs.ravel().astype(np.int32),
                cell_y=ys.ravel().astype(np.int32), state_base=base.ravel().astype(np.int32),
                delta=(ACTION_DX * pad + ACTION_DY).astype(np.int32),
                start_points=padded(start_cells), start_ring=padded(ring))


def satisfiable(candidates, min_spacing2: int, ring=None) -> bool:
    """Whether a draw of start points, one from each robot's candidates, keeps every pair
    at least sqrt(min_spacing2) apart within MAX_START_DRAWS random draws: joint draws,
    or with ring (the edge in order, start_draw spaced) placements spaced along it."""
    n = len(candidates)
    if n == 1:
        return True
    rng = np.random.default_rng(0)
    pools = [np.array(c) for c in candidates]
    edge, gap = (None, 0) if ring is None else (np.array(ring), start_gap(min_spacing2))
    # Batches of 256, 1024, ... placements: a satisfiable rule passes in the first.
    left, batch = MAX_START_DRAWS, 64
    while left > 0:
        batch = min(left, batch * 4)
        if edge is None:
            pts = np.stack([p[rng.integers(len(p), size=batch)] for p in pools], axis=1)
        else:
            pts = _spaced_placements(rng, edge, n, gap, batch)
        ok = np.ones(len(pts), bool)
        for i in range(n):
            for j in range(i + 1, n):
                ok &= ((pts[:, i] - pts[:, j]) ** 2).sum(axis=1) >= min_spacing2
        if ok.any():
            return True
        left -= batch
    return False


def _spaced_placements(rng, ring: np.ndarray, n: int, gap: int, batch: int) -> np.ndarray:
    """``batch`` placements of n points on the ring, neighbours at least ``gap`` steps
    apart (as kernels.grid._draw_spaced, robots unordered): (batch, n, 2)."""
    points, bars = len(ring), n - 1
    places = points - n * gap + bars
    if places < bars:
        return np.zeros((0, n, 2), np.int64)
    first = rng.integers(points, size=(batch, 1))
    cuts = np.sort(rng.random((batch, places)).argsort(axis=1)[:, :bars], axis=1)
    k = np.arange(1, n)
    return ring[np.concatenate([first, first + k * gap + cuts - (k - 1)], axis=1) % points]


def _check_satisfiable(candidates, min_spacing2: int, min_spacing_cm: float, ring) -> None:
    """Fail fast, as the kernel would after MAX_START_DRAWS draws, on an impossible rule."""
    if not satisfiable(candidates, min_spacing2, ring):
        raise ConfigError(
            f"scenario.starts: no placement of {len(candidates)} robots with every pair at "
            f"least {max(min_spacing_cm, BODY_DIAMETER_CM)} cm apart in {MAX_START_DRAWS} "
            f"random draws; widen the start ranges or lower scenario.min_spacing_cm")


def build_rules(config: Config) -> Rules:
    """Kernel scalars of a config."""
    t, r, e = config.train, config.reward, config.train.epsilon
    return Rules(
        k=float(r.k), c=float(r.c), L=float(r.L), gamma=float(t.gamma), eta=float(t.eta),
        algorithm=ALGORITHMS[config.algorithm], max_steps=int(t.max_steps),
        collision_d2=BODY_DIAMETER_CM ** 2,
        step_cost_per_cm=r.step_cost == "per_cm", gradient_new=r.gradient == "new",
        sequential=config.env.move_order == "sequential",
        parked_obstacles=bool(config.env.parked_obstacles),
        truncation_fail=t.truncation == "fail", discount_per_cm=t.discount == "per_cm",
        eps_start=float(e.start), eps_decay=float(e.decay), eps_every=int(e.every),
        explore_end=int(math.floor(e.explore_fraction * t.episodes)))


def build_world_for(config: Config) -> World:
    """The World of a config, honouring env.goal_obstacles."""
    world = build_world(config.scenario)
    if not config.env.goal_obstacles:
        cell = world.cell.copy()
        cell[cell == OTHER_GOAL] = FREE
        world = world._replace(cell=cell, outcome=padded_outcome(cell))
    return world
