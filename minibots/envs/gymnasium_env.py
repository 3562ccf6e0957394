"""Gymnasium env for a one-robot minibots config (the single-robot scenario by default)."""

from __future__ import annotations

from pathlib import Path

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from ..config import Config
from ..errors import ConfigError
from ..kernels.grid import N_ACTIONS
from .engine import make_game
from .game import resolve_config
from .render import Viewer, check_render_mode, render_game


class MiniBotGymEnv(gym.Env):
    """One robot on the board: observation (x, y) as MultiDiscrete, 8 headings.

    ``info["state"]`` is the flat state index (the robot's Q-table row). Rewards,
    termination and the step limit (``truncated``, or a -L termination with
    train.truncation = fail) are the training rules of ``config``. Seeded through
    ``self.np_random`` (``reset(seed=...)``). Under ``motion.model: surrogate | ode`` a
    step is one decision of that model, as in ``MiniBotsParallelEnv``.
    """

    metadata = {"render_modes": ["human", "rgb_array"], "render_fps": 5}

    def __init__(self, config: Config | dict | str | Path | None = None,
                 render_mode: str | None = None):
        check_render_mode(render_mode, self.metadata["render_modes"])
        self.game = make_game(resolve_config(config, "single"))
        if self.game.robots != 1:
            raise ConfigError(f"scenario {self.game.config.scenario.name!r} has "
                              f"{self.game.robots} robots: MiniBotGymEnv takes one-robot "
                              f"configs (use MiniBotsParallelEnv)")
        self.render_mode = render_mode
        self.observation_space = spaces.MultiDiscrete(self.game.observation_shape)
        self.action_space = spaces.Discrete(N_ACTIONS)
        self._viewer = Viewer()

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        """New episode; ``options={"start": [x, y]}`` places the robot by hand."""
        super().reset(seed=seed)
        start = (options or {}).get("start")
        self.game.reset(self.np_random, None if start is None else [start])
        if self.render_mode == "human":
            self.render()
        return self.game.observation(0), self._info([])

    def step(self, action):
        result = self.game.step(np.array([int(action)]))
        if self.render_mode == "human":
            self.render()
        return (self.game.observation(0), float(result.reward[0]), bool(result.terminated[0]),
                bool(result.truncated[0]), self._info(result.failure[0]))

    def _info(self, failure: list[str]) -> dict:
        return {**self.game.info(0), "failure": failure}

    def render(self):
        """An RGB frame (rgb_array), or the frame drawn in a matplotlib window (human)."""
        return render_game(self.game, self.render_mode, self._viewer, self.metadata["render_fps"])

    def close(self):
        self._viewer.close()
