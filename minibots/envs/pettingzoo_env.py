"""PettingZoo ParallelEnv over a minibots scenario (pettingzoo 1.27 API)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from gymnasium import spaces
from gymnasium.utils import seeding
from pettingzoo import ParallelEnv

from ..config import Config
from ..kernels.grid import N_ACTIONS
from .engine import make_game
from .game import resolve_config
from .render import Viewer, check_render_mode, render_game


class MiniBotsParallelEnv(ParallelEnv):
    """All robots of a minibots config act at once; agents are ``robot_0``, ``robot_1``, ...

    Observations are the robot's tabular state as MultiDiscrete (x, y, distance class,
    gradient sign + 1), or (x, y) for a lone robot; infos carry the flat state index
    (``state``, its Q-table row), the position and failure causes. With
    ``observe_positions=True`` an observation is instead every robot's (x, y) in cm, the
    robot's own first. Rewards, terminations and the step limit are the training rules
    of ``config`` (scenario, reward, env switches, train.max_steps, train.truncation).

    Under ``motion.model: surrogate | ode`` a step is one decision of that motion model
    (``motion_game.MotionGame``): positions are continuous centres (the state's x, y
    their nearest lattice point), infos add the pose ``x_cm``, ``y_cm``, ``psi_rad`` and
    the episode time ``time_s``, and the step limit is motion.max_decisions.
    """

    metadata = {"render_modes": ["human", "rgb_array"], "name": "minibots_v0",
                "is_parallelizable": True, "render_fps": 5}

    def __init__(self, config: Config | dict | str | Path | None = None,
                 render_mode: str | None = None, observe_positions: bool = False):
        check_render_mode(render_mode, self.metadata["render_modes"])
        self.game = make_game(resolve_config(config, "f"))
        self.render_mode = render_mode
        self.observe_positions = observe_positions
        self.possible_agents = [f"robot_{i}" for i in range(self.game.robots)]
        self.agents: list[str] = []
        self._index = {agent: i for i, agent in enumerate(self.possible_agents)}
        size, n = self.game.size, self.game.robots
        if observe_positions:
            obs = {a: spaces.Box(-1.0, float(size), shape=(2 * n,), dtype=np.float32)
                   for a in self.possible_agents}
        else:
            obs = {a: spaces.MultiDiscrete(self.game.observation_shape)
                   for a in self.possible_agents}
        self.observation_spaces = obs
        self.action_spaces = {a: spaces.Discrete(N_ACTIONS) for a in self.possible_agents}
        self.np_random, _ = seeding.np_random()
        self._viewer = Viewer()

    def observation_space(self, agent: str) -> spaces.Space:
        return self.observation_spaces[agent]

    def action_space(self, agent: str) -> spaces.Space:
        return self.action_spaces[agent]

    def reset(self, seed: int | None = None, options: dict | None = None):
        """New episode; ``options={"starts": [[x, y], ...]}`` places the robots by hand."""
        if seed is not None:
            self.np_random, _ = seeding.np_random(seed)
            for i, space in enumerate([*self.observation_spaces.values(),
                                       *self.action_spaces.values()]):
                space.seed(seed + 1 + i)
        self.game.reset(self.np_random, (options or {}).get("starts"))
        self.agents = list(self.possible_agents)
        infos = {a: self._info(a, []) for a in self.agents}
        if self.render_mode == "human":
            self.render()
        return {a: self._observe(a) for a in self.agents}, infos

    def step(self, actions: dict):
        """Move every live agent by its action; finished agents leave ``agents``."""
        joint = np.zeros(self.game.robots, np.int64)
        for agent, action in actions.items():
            if agent in self.agents:
                joint[self._index[agent]] = int(action)
        result = self.game.step(joint)
        live = self.agents
        obs = {a: self._observe(a) for a in live}
        rewards = {a: float(result.reward[self._index[a]]) for a in live}
        terminations = {a: bool(result.terminated[self._index[a]]) for a in live}
        truncations = {a: bool(result.truncated[self._index[a]]) for a in live}
        infos = {a: self._info(a, result.failure[self._index[a]]) for a in live}
        self.agents = [a for a in live if not (terminations[a] or truncations[a])]
        if self.render_mode == "human":
            self.render()
        return obs, rewards, terminations, truncations, infos

    def _observe(self, agent: str) -> np.ndarray:
        i = self._index[agent]
        if not self.observe_positions:
            return self.game.observation(i)
        pos = self.game.positions().astype(np.float32)
        return np.concatenate([pos[i], np.delete(pos, i, axis=0).ravel()])

    def _info(self, agent: str, failure: list[str]) -> dict:
        return {**self.game.info(self._index[agent]), "failure": failure}

    def render(self):
        """An RGB frame (rgb_array), or the frame drawn in a matplotlib window (human)."""
        return render_game(self.game, self.render_mode, self._viewer, self.metadata["render_fps"])

    def close(self):
        self._viewer.close()
