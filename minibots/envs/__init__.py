"""Standard environment interfaces over the training rules (``pip install 'minibots[envs]'``).

``MiniBotsParallelEnv`` (PettingZoo ParallelEnv, every robot of any config) and
``MiniBotGymEnv`` (Gymnasium, one-robot configs) share the engine ``engine.make_game`` picks
for ``motion.model``: ``game.Game`` (grid) or ``motion_game.MotionGame`` (surrogate, ode),
each stepping the training kernels' own rule code. Imported lazily: the core package needs
neither library.
"""

_CLASSES = {"MiniBotsParallelEnv": "pettingzoo_env", "MiniBotGymEnv": "gymnasium_env"}
__all__ = list(_CLASSES)


def __getattr__(name: str):
    if name not in _CLASSES:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    from importlib import import_module

    try:
        module = import_module(f"{__name__}.{_CLASSES[name]}")
    except ModuleNotFoundError as exc:
        raise ModuleNotFoundError(f"{name} needs {exc.name}: pip install 'minibots[envs]'") from exc
    return getattr(module, name)
