"""The plot commands: one per figure of the paper, and the animation of a test episode."""

from __future__ import annotations

from pathlib import Path
from typing import Optional

import typer

from ..models import GRID, check_model
from .main import app, command

plot_app = typer.Typer(
    help="The paper's figures from run directories and CSVs (PNG, or PDF/SVG by the "
         "extension of --out). Plots only read files; they never train or test.",
    no_args_is_help=True)
app.add_typer(plot_app, name="plot")
OUT_IMAGE_HELP = "Image to write: .png, .pdf or .svg."
PLOT_METRICS_HELP = ("strict (success rate, path in cm) or paper (no-failure rate, path "
                     "in moves).")


def _plot(draw, *args, **kwargs) -> None:
    """Draw one figure and say where it went."""
    path = draw(*args, **kwargs)
    typer.echo(f"wrote {path}")


@command(plot_app, "curves")
def plot_curves(
    run_dirs: list[Path] = typer.Argument(..., metavar="DIR...", help="Run directories "
                                          "(their curve.csv), one colour each."),
    out: Path = typer.Option(..., "--out", "-o", help=OUT_IMAGE_HELP),
    metrics: str = typer.Option("strict", help=PLOT_METRICS_HELP),
    label: Optional[list[str]] = typer.Option(None, help="Legend label per DIR, in order "
                                              "(default: algorithm, scenario, directory)."),
) -> None:
    """Learning curves (Figs 5, 8, 9): success rate and path length against episodes."""
    from ..plots import plot_curves as draw

    _plot(draw, run_dirs, out, metrics, label or None)


@command(plot_app, "trajectories")
def plot_trajectories(
    run_dir: Path = typer.Argument(..., metavar="DIR", help="Run directory evaluated by "
                                   "`minibots evaluate` (its test_episodes.npz)."),
    out: Path = typer.Option(..., "--out", "-o", help=OUT_IMAGE_HELP),
    episodes: int = typer.Option(4, help="Recorded test episodes to draw."),
    run_index: int = typer.Option(0, "--run-index", help="Which run's episodes to draw."),
    motion: str = typer.Option(GRID, help="Which recording: grid (test_episodes.npz), or "
                               "surrogate / ode (test_episodes_<motion>.npz of `minibots "
                               "evaluate --motion M --record N`; the robots are also drawn "
                               "as 5 cm discs at a few instants)."),
) -> None:
    """Robot paths of greedy test episodes on the board (Figs 6, 10)."""
    from ..plots import plot_trajectories as draw

    check_model(motion)
    _plot(draw, run_dir, out, episodes, run_index, motion)


@command(plot_app, "neighbours")
def plot_neighbours(
    run_dirs: list[Path] = typer.Argument(..., metavar="DIR...", help="Run directories "
                                          "evaluated by `minibots evaluate`, one panel each."),
    out: Path = typer.Option(..., "--out", "-o", help=OUT_IMAGE_HELP),
) -> None:
    """Distance to the nearest robot along the path of successful episodes (Fig 11)."""
    from ..plots import plot_neighbours as draw

    _plot(draw, run_dirs, out)


@command(plot_app, "sweep")
def plot_sweep(
    csv_file: Path = typer.Argument(..., metavar="FILE.csv", help="A sweep's CSV: the "
                                    "`minibots evaluate` columns plus the swept keys."),
    out: Path = typer.Option(..., "--out", "-o", help=OUT_IMAGE_HELP),
    x: str = typer.Option("reward.c", help="Column on the x axis (falls back to its last "
                          "dotted part, e.g. c)."),
    line: str = typer.Option("reward.k", help="Column with one line per value (falls back "
                             "to its last dotted part, e.g. k)."),
    metrics: str = typer.Option("strict", help=PLOT_METRICS_HELP),
) -> None:
    """Success rate and path length against c, one line per k, and heatmaps (Fig 7)."""
    from ..plots import plot_sweep as draw

    _plot(draw, csv_file, out, x, line, metrics)


@command(plot_app, "animate")
def plot_animate(
    run_dir: Path = typer.Argument(..., metavar="DIR", help="Run directory evaluated by "
                                   "`minibots evaluate` (its test_episodes.npz, or "
                                   "test_episodes_<motion>.npz)."),
    out: Optional[Path] = typer.Option(None, "--out", "-o", help="Animation to write: "
                                       ".gif, or .mp4 (needs ffmpeg)."),
    episode: str = typer.Option("0", help="Recorded test episode: its index in --run, "
                                "or first-success / first-failure (the first such of "
                                "--run, else of the next runs, else episode 0)."),
    run: int = typer.Option(0, "--run", "--run-index", help="Which run's episodes."),
    motion: str = typer.Option(GRID, help="Which recording: grid (test_episodes.npz, "
                               "one lattice move per frame), or surrogate / ode "
                               "(test_episodes_<motion>.npz of `minibots evaluate --motion "
                               "M --record N`: one frame per decision, the robots at their "
                               "continuous centres, the time in s)."),
    frames: Optional[Path] = typer.Option(None, "--frames", help="Also (or instead) write "
                                          "one PNG per frame into this directory."),
    fps: float = typer.Option(5.0, help="Frames (steps or decisions) per second."),
) -> None:
    """Animate a recorded greedy test episode: robots, trails, states and rewards."""
    from ..animation import animate

    result = animate(run_dir, out, episode, run, motion, frames, fps)
    if result.note:
        typer.echo(f"note: {result.note}", err=True)
    typer.echo(f"run {result.run}, episode {result.episode}, {result.frames} frames: "
               f"{result.outcome}")
    typer.echo("wrote " + ", ".join(map(str, result.paths)))
