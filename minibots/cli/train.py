"""The commands of training and its setting up: train, config, doctor and bench."""

from __future__ import annotations

from pathlib import Path
from typing import Optional

import typer

from ..errors import MinibotsError
from .main import SET_HELP, app, command, failure_text, set_threads
from .progress import Bar, training_note


def _run_list(text: str | None) -> list[int] | None:
    """--runs: comma-separated run indices and ranges (0,5-7), or None for all."""

    if text is None:
        return None
    runs = []
    for part in text.split(","):
        lo, _, hi = part.strip().partition("-")
        try:
            first, last = int(lo), int(hi or lo)
        except ValueError:
            raise MinibotsError(f"--runs = {text!r}: expected run indices such as 3 or "
                                f"0,5-7") from None
        if last < first:
            raise MinibotsError(f"--runs = {text!r}: the range {part.strip()} is empty "
                                f"(expected LOW-HIGH with LOW <= HIGH, such as 0,5-7)")
        runs += range(first, last + 1)
    return runs


@command(app)
def train(
    config: Optional[Path] = typer.Option(None, "--config", "-c",
                                          help="YAML config file (see configs/)."),
    out: Optional[Path] = typer.Option(None, "--out", "-o", help="Run directory to create."),
    set_: Optional[list[str]] = typer.Option(None, "--set", help=SET_HELP),
    overwrite: bool = typer.Option(False, "--overwrite", help="Replace --out if it exists "
                                   "and minibots wrote it (or it is empty)."),
    resume: Optional[Path] = typer.Option(None, "--resume", help="Continue the interrupted "
                                          "or killed training in this run directory from its "
                                          "last checkpoint (same results as never stopping)."),
    threads: int = typer.Option(0, help="Numba threads (0 = all cores)."),
    runs: Optional[str] = typer.Option(None, "--runs", help="Train only these run indices "
                                       "(e.g. 3 or 0,5-7; of 0 to train.runs - 1), each "
                                       "bit for bit as in a training of all runs: how a "
                                       "sweep run's tables are made again from its seeds."),
    quiet: bool = typer.Option(False, "--quiet", "-q", help="No progress bar."),
) -> None:
    """Train every run of a config and write a run directory (tables, curve, summary).

    Checkpoints go into the run directory every train.checkpoint_every_s seconds and on
    Ctrl-C / SIGTERM; `minibots train --resume DIR` continues from the last one.
    """
    from .. import rundir
    from ..report import result_table
    from .training_writer import TrainingWriter

    if resume is not None:
        if config is not None or out is not None or set_ or overwrite or runs:
            raise MinibotsError("--resume DIR takes the config and output from DIR: "
                                "drop --config, --out, --set, --runs and --overwrite")
        out = resume
    elif config is None or out is None:
        raise MinibotsError("pass --config FILE and --out DIR (or --resume DIR)")
    set_threads(threads)
    writer = TrainingWriter(out)
    try:
        if resume is not None:
            writer.resume()
        else:
            writer.start(config, set_ or [], _run_list(runs), overwrite)
        if not quiet:
            typer.echo("\n".join(writer.plan()), err=True)
        with Bar("training", quiet, "episodes") as bar:
            result = writer.train(None if bar is None else training_note(bar))
        doc = None if result.interrupted else rundir.finish_run(out, result)
    except KeyboardInterrupt:  # a second Ctrl-C: stop at once, keep the last checkpoint
        typer.echo(f"interrupted; {writer.kept() or 'nothing was written'}", err=True)
        raise typer.Exit(130) from None
    except (MinibotsError, OSError) as exc:
        kept = writer.kept(failed=True)
        if kept is None and isinstance(exc, MinibotsError):
            raise
        raise MinibotsError(failure_text(exc) + (f"; {kept}" if kept else "")) from None
    finally:
        writer.release()
    if result.interrupted:
        during = (" during the final test"
                  if result.episodes_done == result.config.train.episodes else "")
        typer.echo(f"interrupted{during}; {writer.kept()}", err=True)
        raise typer.Exit(130) from None
    typer.echo(result_table(doc))
    typer.echo(f"wrote {out}")


@command(app, "config")
def show_config(
    config: Optional[Path] = typer.Option(None, "--config", "-c", help="YAML config file."),
    set_: Optional[list[str]] = typer.Option(None, "--set", help=SET_HELP),
    defaults: bool = typer.Option(False, help="Print every key with its default and meaning."),
) -> None:
    """Print the fully resolved config (file + overrides), validated, as YAML."""
    from ..config import documented_defaults, dump_yaml, load_config

    if defaults:
        typer.echo(documented_defaults(), nl=False)
        return
    typer.echo(dump_yaml(load_config(config, set_ or [])), nl=False)


@command(app)
def doctor(
    warm: bool = typer.Option(False, help="Compile (or load) the kernels now, so the next "
                              "training starts at once."),
) -> None:
    """Print versions, numba threading, and the compiled-kernel cache and whether it is warm."""
    from ..doctor import report

    for line in report(warm):
        typer.echo(line)


@command(app)
def bench(
    scenario: str = typer.Option("f", help="Built-in scenario to train."),
    algorithm: str = typer.Option("double", help="single, double or double_paper."),
    runs: int = typer.Option(20, help="Runs trained in parallel on all cores."),
    episodes: int = typer.Option(2_000_000, help="Training episodes per run."),
    every: int = typer.Option(200, help="Episodes between epsilon decays (train.epsilon.every)."),
    single_episodes: int = typer.Option(200_000, help="Episodes of the one-thread, one-run "
                                        "measurement (0 skips it)."),
    surrogate_episodes: int = typer.Option(0, help="Also train the same runs under "
                                           "motion.model surrogate for this many episodes "
                                           "each and compare robot-steps/s (make bench: "
                                           "5000; 0 skips it)."),
    training: bool = typer.Option(True, "--training/--no-training",
                                  help="Measure training (--no-training: physics only)."),
    physics_robots: int = typer.Option(0, help="Also measure the physics integration with "
                                       "this many robots under heading control (make bench: "
                                       "1000; 0 skips it)."),
    ode_robots: int = typer.Option(0, help="Also measure ode cell moves: this many lone "
                                   "robots, one move each, in simulated robot-seconds per "
                                   "second, under the spec's solver and motion.cell_solver "
                                   "fast side by side (make bench: 256; 0 skips it)."),
) -> None:
    """Measure training throughput, and optionally the physics' and the surrogate's.

    Grid training's episodes/s and robot-steps/s on all cores and on one thread; optionally
    surrogate training, the physics integration's robot-substeps/s and ode cell moves'
    simulated robot-seconds per second."""
    from ..bench import run_bench

    for option, value in (("--single-episodes", single_episodes),
                          ("--surrogate-episodes", surrogate_episodes),
                          ("--physics-robots", physics_robots), ("--ode-robots", ode_robots)):
        if value < 0:
            raise MinibotsError(f"{option} = {value}: expected an integer >= 0 (0 skips it)")
    if training:
        for line in run_bench(scenario, algorithm, runs, episodes, every, single_episodes,
                              surrogate_episodes):
            typer.echo(line)
    if physics_robots:
        from ..physics.bench import run_physics_bench

        for line in run_physics_bench(robots=physics_robots):
            typer.echo(line)
    if ode_robots:
        from ..motion.bench import run_ode_moves_bench

        for line in run_ode_moves_bench(ode_robots):
            typer.echo(line)
