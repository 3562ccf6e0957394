"""minibots: collaborative tabular (double) Q-learning for vibration-driven mini-robots."""

__version__ = "0.1.0"
