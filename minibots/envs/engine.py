"""The one place that picks an environment's engine for a config's motion model."""

from __future__ import annotations

from ..config import Config
from ..models import family
from .game import Game
from .motion_game import MotionGame


def make_game(config: Config) -> Game | MotionGame:
    """The engine of config.motion.model: Game (grid) or MotionGame (surrogate, ode)."""
    return MotionGame(config) if family(config.motion.model).continuous else Game(config)
