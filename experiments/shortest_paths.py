"""How long Table 2's paths would be if each robot were alone: the shortest lattice path.

    python experiments/shortest_paths.py   (the bound per scenario; readings.md has the table)

For every robot of scenarios a-f, the fewest moves (the 8 grid actions) from its start to
its goal around the zone and, under env.goal_obstacles (the default), the other robots'
goals, averaged over its start draws: exactly over the start ranges of a-e (their joint
redraw never changes a draw there, method.md section 2), and over 100,000 seeded joint
draws of f's perimeter starts (every pair at least 10 cm apart). The other robots are not
there, so this is a lower bound on an episode's mean path in moves; what a policy's path
exceeds it by is what its robots' detours around each other (and any wasted move) cost.
"""

from __future__ import annotations

import itertools
from collections import deque

import numpy as np

from minibots.config import from_dict
from minibots.kernels.grid import OTHER_GOAL, ZONE
from minibots.rules import ACTION_DX, ACTION_DY
from minibots.world import build_world_for
import script_args

SCENARIOS = "abcdef"
F_DRAWS = 100_000


def lattice_distances(blocked: np.ndarray, goal: tuple[int, int]) -> np.ndarray:
    """Fewest moves from every lattice point to ``goal`` (breadth first; -1: no way)."""
    size = blocked.shape[0]
    dist = np.full(blocked.shape, -1, np.int64)
    dist[goal] = 0
    queue = deque([goal])
    while queue:
        x, y = queue.popleft()
        for dx, dy in zip(ACTION_DX, ACTION_DY):
            nx, ny = x + int(dx), y + int(dy)
            if (0 <= nx < size and 0 <= ny < size and not blocked[nx, ny]
                    and dist[nx, ny] < 0):
                dist[nx, ny] = dist[x, y] + 1
                queue.append((nx, ny))
    return dist


def start_points(world, i: int) -> tuple[np.ndarray, np.ndarray]:
    """Robot i's start candidates (x, y), from the World's padded-board indices."""
    padded = world.start_points[i, :world.start_count[i]].astype(np.int64)
    return padded // world.pad - 1, padded % world.pad - 1


def start_draws(world, rng: np.random.Generator, draws: int) -> list[np.ndarray]:
    """Per robot, the indices into its candidates of ``draws`` joint draws, each redrawn
    until every pair is at least the world's spacing apart."""
    n = len(world.goal_x)
    points = [start_points(world, i) for i in range(n)]
    kept = []
    while sum(len(k) for k in kept) < draws:
        pick = np.stack([rng.integers(world.start_count[i], size=draws) for i in range(n)], 1)
        x = np.stack([points[i][0][pick[:, i]] for i in range(n)], 1)
        y = np.stack([points[i][1][pick[:, i]] for i in range(n)], 1)
        ok = np.ones(draws, bool)
        for i, j in itertools.combinations(range(n), 2):
            ok &= (x[:, i] - x[:, j]) ** 2 + (y[:, i] - y[:, j]) ** 2 >= world.min_spacing2
        kept.append(pick[ok])
    out = np.concatenate(kept)[:draws]
    return [out[:, i] for i in range(n)]


def lone_shortest(scenario: str) -> float:
    """The mean over robots and start draws of the shortest lattice path to the goal."""
    config = from_dict({"scenario": scenario})
    world = build_world_for(config)       # other goals are OTHER_GOAL under goal_obstacles
    draws = start_draws(world, np.random.default_rng(0), F_DRAWS) if scenario == "f" else None
    means = []
    for i in range(len(world.goal_x)):
        blocked = (world.cell[i] == ZONE) | (world.cell[i] == OTHER_GOAL)
        dist = lattice_distances(blocked, (int(world.goal_x[i]), int(world.goal_y[i])))
        x, y = start_points(world, i)
        per_start = dist[x, y]
        means.append(per_start.mean() if draws is None else per_start[draws[i]].mean())
    return float(np.mean(means))


def table(paths: dict[tuple[str, str], float], paper) -> str:
    """Markdown: per cell, the lone-robot bound, the paper's and minibots' paths (moves)
    and what each exceeds the bound by. ``paths``: (scenario, algorithm) -> minibots' mean
    path; ``paper(scenario, algorithm)`` -> (success, path)."""
    lines = ["| cell | one robot alone: shortest path | paper | minibots | over the shortest: "
             "paper / minibots (moves) |", "|---|---|---|---|---|"]
    for scenario in SCENARIOS:
        bound = lone_shortest(scenario)
        for algorithm, label in (("double", "Double Q"), ("single", "Single Q")):
            theirs, ours = paper(scenario, algorithm)[1], paths[(scenario, algorithm)]
            lines.append(f"| {scenario} {label} | {bound:.2f} | {theirs:.2f} | {ours:.2f} | "
                         f"{theirs - bound:+.2f} / {ours - bound:+.2f} |")
    return "\n".join(lines) + "\n"


def main() -> None:
    for scenario in SCENARIOS:
        print(f"{scenario}: {lone_shortest(scenario):.3f} moves")


if __name__ == "__main__":
    script_args.parser(__doc__).parse_args()
    main()
