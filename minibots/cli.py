"""The ``minibots`` command line: thin Typer wrappers over library functions.

Nothing heavy is imported at module level, so ``minibots --help`` answers at once; each
command imports what it needs, validates everything before it writes anything, and turns
MinibotsError into one line on stderr with exit code 2.
"""

from __future__ import annotations

from pathlib import Path
from typing import Optional

import typer

app = typer.Typer(
    help="Collaborative tabular (double) Q-learning for vibration-driven mini-robots.",
    no_args_is_help=True, add_completion=False, pretty_exceptions_enable=False)

SET_HELP = ("Override a config key, KEY=VALUE with the value parsed as YAML "
            "(e.g. --set reward.k=5 --set scenario=f). Repeatable.")


def _fail(message: str) -> None:
    typer.echo(f"error: {message}", err=True)
    raise typer.Exit(2)


def _set_threads(threads: int) -> None:
    import numba

    if threads < 0 or threads > numba.config.NUMBA_NUM_THREADS:
        _fail(f"--threads = {threads}: expected 0 (all) to {numba.config.NUMBA_NUM_THREADS}")
    if threads:
        numba.set_num_threads(threads)


@app.command()
def train(
    config: Path = typer.Option(..., "--config", "-c", help="YAML config file (see configs/)."),
    out: Path = typer.Option(..., "--out", "-o", help="Run directory to create."),
    set_: Optional[list[str]] = typer.Option(None, "--set", help=SET_HELP),
    overwrite: bool = typer.Option(False, "--overwrite", help="Replace --out if it exists."),
    threads: int = typer.Option(0, help="Numba threads (0 = all cores)."),
    quiet: bool = typer.Option(False, "--quiet", "-q", help="No progress bar."),
) -> None:
    """Train every run of a config and write a run directory (tables, curve, summary)."""
    from .config import load_config
    from .errors import MinibotsError
    from .report import result_table
    from .rundir import check_destination, write_run
    from .train import train as run_training

    try:
        cfg = load_config(config, set_ or [])
        check_destination(out, overwrite)
        _set_threads(threads)
        with _ProgressBar(cfg.train.episodes, quiet) as progress:
            result = run_training(cfg, progress=progress)
        doc = write_run(out, result, overwrite=overwrite)
    except MinibotsError as exc:
        _fail(str(exc))
    except KeyboardInterrupt:  # before training started or while writing: nothing kept
        typer.echo("interrupted; nothing written", err=True)
        raise typer.Exit(130)
    if result.interrupted:
        typer.echo(f"interrupted after {result.episodes_done} of {cfg.train.episodes} "
                   f"episodes; partial tables written to {out} (status: interrupted)", err=True)
        raise typer.Exit(130)
    typer.echo(result_table(doc))
    typer.echo(f"wrote {out}")


@app.command("config")
def show_config(
    config: Optional[Path] = typer.Option(None, "--config", "-c", help="YAML config file."),
    set_: Optional[list[str]] = typer.Option(None, "--set", help=SET_HELP),
    defaults: bool = typer.Option(False, help="Print every key with its default and meaning."),
) -> None:
    """Print the fully resolved config (file + overrides), validated, as YAML."""
    from .config import documented_defaults, dump_yaml, load_config
    from .errors import MinibotsError

    if defaults:
        typer.echo(documented_defaults(), nl=False)
        return
    try:
        typer.echo(dump_yaml(load_config(config, set_ or [])), nl=False)
    except MinibotsError as exc:
        _fail(str(exc))


@app.command()
def bench(
    scenario: str = typer.Option("f", help="Built-in scenario to train."),
    algorithm: str = typer.Option("double", help="single, double or double_paper."),
    runs: int = typer.Option(20, help="Runs trained in parallel on all cores."),
    episodes: int = typer.Option(2_000_000, help="Training episodes per run."),
    every: int = typer.Option(200, help="Episodes between epsilon decays (train.epsilon.every)."),
    single_episodes: int = typer.Option(200_000, help="Episodes of the one-thread, one-run "
                                        "measurement (0 skips it)."),
) -> None:
    """Measure training throughput: episodes/s and robot-steps/s, all cores and one thread."""
    from .bench import run_bench
    from .errors import MinibotsError

    try:
        for line in run_bench(scenario, algorithm, runs, episodes, every, single_episodes):
            typer.echo(line)
    except MinibotsError as exc:
        _fail(str(exc))


class _ProgressBar:
    """A rich progress bar over training episodes (silent when quiet)."""

    def __init__(self, total: int, quiet: bool):
        self.total, self.quiet = total, quiet

    def __enter__(self):
        if self.quiet:
            return None
        from rich.progress import (BarColumn, MofNCompleteColumn, Progress, TextColumn,
                                   TimeElapsedColumn, TimeRemainingColumn)

        self.bar = Progress(TextColumn("training"), BarColumn(), MofNCompleteColumn(),
                            TextColumn("{task.fields[rate]}"), TimeElapsedColumn(),
                            TextColumn("ETA"), TimeRemainingColumn(), transient=False)
        self.bar.start()
        self.task = self.bar.add_task("train", total=self.total, rate="")

        def update(p):
            rate = p.episodes_done / max(p.seconds, 1e-9)
            self.bar.update(self.task, completed=p.episodes_done,
                            rate=f"{rate:,.0f} ep/s/run  train success {p.train_success_rate:.0%}")
        return update

    def __exit__(self, *exc):
        if not self.quiet:
            self.bar.stop()
        return False
