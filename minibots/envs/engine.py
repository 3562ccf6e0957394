"""The one place that picks an environment's engine for a config's motion model."""

from __future__ import annotations

from ..config import Config
from .game import Game
from .motion_game import MotionGame


def make_game(config: Config) -> Game | MotionGame:
    """The engine of config.motion.model: Game (grid) or MotionGame (surrogate, ode)."""
    return Game(config) if config.motion.model == "grid" else MotionGame(config)
