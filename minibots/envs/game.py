"""A minibots episode stepped from Python: the shared engine of both environments.

``engine.make_game`` picks the engine of ``config.motion.model``: ``Game`` (grid) holds the
scenario's World and Rules and one Board, and calls the jitted ``kernels.game``
functions, which run training's own rule code; ``motion_game.MotionGame`` (surrogate,
ode) plays the episode in the motion models' lockstep kernels, with the same public face.
Agents are robot indices here; the environment classes add names, spaces and dictionaries.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ..config import Config, from_dict, load_config
from ..errors import ConfigError, StartDrawError
from ..kernels.game import make_board, start_game, state_index, step_game
from ..kernels.grid import CAUSES, N_ACTIONS
from ..world import build_rules, build_world_for

EPISODE_OVER = "the episode is over: call reset() first"   # step() after the end (both engines)


def resolve_config(config: Config | dict | str | Path | None, default_scenario: str) -> Config:
    """A Config from a Config, a mapping like a YAML file's, a YAML path, or None."""
    if config is None:
        return from_dict({"scenario": default_scenario})
    if isinstance(config, Config):
        return config
    if isinstance(config, dict):
        return from_dict(config)
    if isinstance(config, (str, Path)):
        return load_config(config)
    raise ConfigError(f"config = {config!r}: expected a minibots Config, a mapping or a "
                      f"YAML path")


@dataclass
class StepResult:
    """What one joint step did, per robot (arrays indexed by robot)."""

    reward: np.ndarray        # float64; meaningful for robots that moved
    terminated: np.ndarray    # bool: episode over for this robot (goal, failure, fail-limit)
    truncated: np.ndarray     # bool: step limit reached with train.truncation = bootstrap
    failure: list[list[str]]  # cause names of each robot's failure (empty if none)


def step_result(rules, steps: int, moving: np.ndarray, reward: np.ndarray,
                arrived: np.ndarray, any_fail: bool, fail: np.ndarray) -> StepResult:
    """What the step just taken (the ``steps``-th) did to the robots that were moving:
    its rewards (in place: -L at the step limit with train.truncation = fail), arrivals
    and failures; both engines' step()."""
    terminated = moving & (arrived | any_fail)
    truncated = np.zeros(len(moving), bool)
    if steps >= rules.max_steps:
        limit = moving & ~terminated
        if rules.truncation_fail:
            reward[limit] = -rules.L
            terminated |= limit
        else:
            truncated = limit
    failure = [[name for name, flag in CAUSES if fail[i] & flag] if moving[i] else []
               for i in range(len(moving))]
    return StepResult(reward, terminated, truncated, failure)


def check_starts(starts: Any, robots: int, size: int) -> np.ndarray:
    """Hand-placed starts as (robots, 2) int64 lattice points, checked."""
    points = np.asarray(starts)
    if (points.shape != (robots, 2) or not np.issubdtype(points.dtype, np.integer)
            or (points < 0).any() or (points >= size).any()):
        raise ValueError(f"options['starts'] = {starts!r}: expected {robots} integer "
                         f"points [x, y] on the board (0..{size - 1})")
    return points.astype(np.int64)


def check_actions(actions: Any, robots: int) -> np.ndarray:
    """A joint action as (robots,) int64 headings 0..7, checked."""
    actions = np.asarray(actions, np.int64)
    if actions.shape != (robots,) or (actions < 0).any() or (actions >= N_ACTIONS).any():
        raise ValueError(f"actions = {actions!r}: expected {robots} headings 0..7")
    return actions


class Game:
    """One episode at a time of a minibots config, with the training kernels' rules."""

    def __init__(self, config: Config):
        self.config = config
        self.world = build_world_for(config)
        self.rules = build_rules(config)
        self.robots = self.world.cell.shape[0]
        self.size = self.world.size
        self.board = make_board(self.robots)
        self.rng = np.ones(4, np.uint64)
        self.steps = 0
        self.done = np.zeros(self.robots, bool)
        self.trails: list[list[tuple[int, int]]] = []

    def reset(self, np_random: np.random.Generator, starts: Any = None) -> None:
        """Start an episode from random starts (seeded by np_random) or given starts."""
        self.rng[:] = np_random.integers(0, 2**64, size=4, dtype=np.uint64, endpoint=False)
        if not self.rng.any():
            self.rng[0] = 1
        if starts is not None:
            points = check_starts(starts, self.robots, self.size)
            self.board.x[:] = points[:, 0]
            self.board.y[:] = points[:, 1]
        if not start_game(self.world, self.rules, self.rng, self.board, starts is None):
            raise StartDrawError
        self.steps = 0
        self.done[:] = False
        self.trails = [[(int(x), int(y))] for x, y in zip(self.board.x, self.board.y)]

    def step(self, actions: np.ndarray) -> StepResult:
        """One joint step; robots already done ignore their action."""
        if self.done.all():
            raise RuntimeError(EPISODE_OVER)
        actions = check_actions(actions, self.robots)
        moving = ~self.done
        any_fail = step_game(self.world, self.rules, self.rng, self.board, actions)
        self.steps += 1
        b = self.board
        result = step_result(self.rules, self.steps, moving, b.reward.copy(), b.arrived,
                             any_fail, b.fail)
        for i in np.flatnonzero(moving):
            self.trails[i].append((int(b.x[i]), int(b.y[i])))
        self.done |= result.terminated | result.truncated
        return result

    def observation(self, i: int) -> np.ndarray:
        """Robot i's tabular state: (x, y) alone, or (x, y, distance class, gradient + 1).

        A robot that failed off the board is shown at the nearest board point.
        """
        x, y = self._on_board(i)
        if self.robots == 1:
            return np.array([x, y], np.int64)
        dist = self.world.dist_class[self.board.d2[i]]
        return np.array([x, y, dist, self.board.g[i] + 1], np.int64)

    def state(self, i: int) -> int:
        """Flat index of robot i's observation (its row in a Q table)."""
        x, y = self._on_board(i)
        return int(state_index(self.world, x, y, self.board.d2[i], self.board.g[i]))

    def positions(self) -> np.ndarray:
        """(robots, 2) lattice positions in cm."""
        return np.stack([self.board.x, self.board.y], axis=1)

    @property
    def parked(self) -> np.ndarray:
        """Robots standing on their goals."""
        return self.board.parked

    def info(self, i: int) -> dict:
        """Robot i's flat state and lattice position, for an environment's infos."""
        return {"state": self.state(i), "position": (int(self.board.x[i]),
                                                     int(self.board.y[i]))}

    def _on_board(self, i: int) -> tuple[int, int]:
        top = self.size - 1
        return min(max(int(self.board.x[i]), 0), top), min(max(int(self.board.y[i]), 0), top)

    @property
    def observation_shape(self) -> list[int]:
        """Sizes of the MultiDiscrete observation."""
        return [self.size, self.size] if self.robots == 1 else [self.size, self.size, 3, 3]
