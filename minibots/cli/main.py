"""The Typer app, the one place a MinibotsError becomes the one-line error (exit 2), and
what several commands share: the --set help text and the --threads setting."""

from __future__ import annotations

import functools

import typer

from ..errors import MinibotsError

app = typer.Typer(
    help="Collaborative tabular (double) Q-learning for vibration-driven mini-robots.",
    no_args_is_help=True, add_completion=False, pretty_exceptions_enable=False)

def _print_version(value: bool) -> None:
    if value:
        from .. import __version__

        typer.echo(f"minibots {__version__}")
        raise typer.Exit()


@app.callback()
def main(version: bool = typer.Option(False, "--version", callback=_print_version,
                                      is_eager=True, help="Print the version and exit.")
         ) -> None:
    """Collaborative tabular (double) Q-learning for vibration-driven mini-robots."""


SET_HELP = ("Override a config key, KEY=VALUE with the value parsed as YAML "
            "(e.g. --set reward.k=5 --set scenario=f). Repeatable.")


def fail(message: str) -> None:
    """Print ``message`` as the one-line error on stderr and exit with code 2."""
    typer.echo(f"error: {message}", err=True)
    raise typer.Exit(2)


def failure_text(exc: BaseException) -> str:
    """A MinibotsError's message, or what an OSError (a full disk, a read-only place) did
    to which file."""
    if isinstance(exc, OSError) and exc.filename:
        return f"{exc.filename}: {exc.strerror or exc}"
    return str(exc)


def command(group: typer.Typer, *args, **kwargs):
    """Register a command of ``group`` whose MinibotsError or OSError becomes the one-line
    error."""
    def decorate(function):
        @functools.wraps(function)
        def run(*a, **k):
            try:
                return function(*a, **k)
            except (MinibotsError, OSError) as exc:
                fail(failure_text(exc))
        group.command(*args, **kwargs)(run)
        return function
    return decorate


def set_threads(threads: int) -> None:
    """--threads: numba's thread count for this command (0 keeps all cores)."""
    import numba

    if threads < 0 or threads > numba.config.NUMBA_NUM_THREADS:
        fail(f"--threads = {threads}: expected 0 (all) to {numba.config.NUMBA_NUM_THREADS}")
    if threads:
        numba.set_num_threads(threads)
