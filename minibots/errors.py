"""Errors the user can act on: the CLI prints them on one line and exits with code 2."""


class MinibotsError(RuntimeError):
    """A failure with a message meant for the user (no traceback)."""


class ConfigError(MinibotsError, ValueError):
    """A bad configuration value: the message names the key, the value and what was expected."""


class StartDrawError(ConfigError):
    """No start positions satisfying scenario.starts were drawn (the kernels give up after
    world.MAX_START_DRAWS joint draws)."""

    def __init__(self):
        super().__init__("could not draw start positions satisfying scenario.starts")


class OutputError(MinibotsError):
    """An output that could not be written (a full disk, say): the command says what its
    output directory keeps."""
