"""The ``minibots`` command line: thin Typer wrappers over library functions.

``app`` (in ``main.py``, with the one place a MinibotsError becomes one line on stderr and
exit code 2) gets its commands by importing one module per group: ``train`` (train,
config, doctor, bench), ``results`` (evaluate, sweep), ``plot`` (the plot subcommands)
and ``physics`` (simulate, calibrate); ``progress`` draws their progress bars. Nothing
heavy is imported at module level, so ``minibots --help`` answers at once; each command
imports what it needs and validates everything before it writes anything.
"""

from .main import app

# Importing a command module registers its commands, in this order in `minibots --help`.
from . import train, results, plot, physics  # noqa: F401

__all__ = ["app"]
