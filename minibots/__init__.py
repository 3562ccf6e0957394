"""minibots: collaborative tabular (double) Q-learning for vibration-driven mini-robots.

Layers, lowest first: ``rules`` (the rules' constants), ``config`` / ``world`` (a typed
config and the scenario as kernel arrays), ``kernels`` (all numba code: the grid rules,
Q-learning, the robot's integration, the rules on continuous poses), ``physics`` and
``motion`` (the robot and the motion models' drivers), ``training`` (one loop over a
back-end), ``evaluate`` / ``table2`` / ``recording`` (tests and their outputs), ``sweep``,
``plots`` / ``animation`` (figures from files), ``envs`` (PettingZoo, Gymnasium) and
``cli`` (the commands). docs/development.md maps every module.
"""

__version__ = "0.1.0"
