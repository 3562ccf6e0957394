"""The ``minibots`` command line: thin Typer wrappers over library functions.

Nothing heavy is imported at module level, so ``minibots --help`` answers at once; each
command imports what it needs and validates everything before it writes anything. Commands
are registered with ``_command``, the one place that turns a MinibotsError into one line
on stderr with exit code 2.
"""

from __future__ import annotations

import functools
import sys
import time
from pathlib import Path
from typing import Optional

import typer

from .errors import MinibotsError

app = typer.Typer(
    help="Collaborative tabular (double) Q-learning for vibration-driven mini-robots.",
    no_args_is_help=True, add_completion=False, pretty_exceptions_enable=False)

SET_HELP = ("Override a config key, KEY=VALUE with the value parsed as YAML "
            "(e.g. --set reward.k=5 --set scenario=f). Repeatable.")


def _fail(message: str) -> None:
    typer.echo(f"error: {message}", err=True)
    raise typer.Exit(2)


def _command(group: typer.Typer, *args, **kwargs):
    """Register a command of ``group`` whose MinibotsError becomes the one-line error."""
    def decorate(function):
        @functools.wraps(function)
        def run(*a, **k):
            try:
                return function(*a, **k)
            except MinibotsError as exc:
                _fail(str(exc))
        group.command(*args, **kwargs)(run)
        return function
    return decorate


def _set_threads(threads: int) -> None:
    import numba

    if threads < 0 or threads > numba.config.NUMBA_NUM_THREADS:
        _fail(f"--threads = {threads}: expected 0 (all) to {numba.config.NUMBA_NUM_THREADS}")
    if threads:
        numba.set_num_threads(threads)


def _run_list(text: str | None) -> list[int] | None:
    """--runs: comma-separated run indices and ranges (0,5-7), or None for all."""

    if text is None:
        return None
    runs = []
    for part in text.split(","):
        lo, _, hi = part.strip().partition("-")
        try:
            runs += list(range(int(lo), int(hi or lo) + 1))
        except ValueError:
            raise MinibotsError(f"--runs = {text!r}: expected run indices such as 3 or "
                                f"0,5-7") from None
    return runs


@_command(app)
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
    from . import rundir
    from .config import load_config
    from .report import result_table
    from .training import start_state
    from .training import train as run_training

    try:
        _set_threads(threads)
        if resume is not None:
            if config is not None or out is not None or set_ or overwrite or runs:
                raise MinibotsError("--resume DIR takes the config and output from DIR: "
                                    "drop --config, --out, --set, --runs and --overwrite")
            out = resume
            state = rundir.load_checkpoint(resume)
            rundir.check_space(out, state.q.nbytes)
        else:
            if config is None or out is None:
                raise MinibotsError("pass --config FILE and --out DIR (or --resume DIR)")
            state = start_state(load_config(config, set_ or []), _run_list(runs))
            rundir.start_run(out, state, overwrite)
        cfg = state.config
        with _Bar("training", quiet, "episodes") as bar:
            result = run_training(cfg, progress=None if bar is None else _training_note(bar),
                                  resume=state,
                                  checkpoint=lambda r: rundir.write_checkpoint(out, r))
        if not result.interrupted:
            doc = rundir.finish_run(out, result)
    except KeyboardInterrupt:  # a second Ctrl-C: stop at once, keep the last checkpoint
        typer.echo(f"interrupted; {out} keeps its last checkpoint, if any "
                   f"(minibots train --resume {out})", err=True)
        raise typer.Exit(130) from None
    if result.interrupted:
        typer.echo(f"interrupted after {result.episodes_done:,} of {cfg.train.episodes:,} "
                   f"episodes; checkpoint saved in {out}. Resume with:\n"
                   f"  minibots train --resume {out}", err=True)
        raise typer.Exit(130) from None
    typer.echo(result_table(doc))
    typer.echo(f"wrote {out}")


@_command(app, "config")
def show_config(
    config: Optional[Path] = typer.Option(None, "--config", "-c", help="YAML config file."),
    set_: Optional[list[str]] = typer.Option(None, "--set", help=SET_HELP),
    defaults: bool = typer.Option(False, help="Print every key with its default and meaning."),
) -> None:
    """Print the fully resolved config (file + overrides), validated, as YAML."""
    from .config import documented_defaults, dump_yaml, load_config

    if defaults:
        typer.echo(documented_defaults(), nl=False)
        return
    typer.echo(dump_yaml(load_config(config, set_ or [])), nl=False)


@_command(app)
def doctor(
    warm: bool = typer.Option(False, help="Compile (or load) the kernels now, so the next "
                              "training starts at once."),
) -> None:
    """Print versions, numba threading, and the compiled-kernel cache and whether it is warm."""
    from .doctor import report

    for line in report(warm):
        typer.echo(line)


@_command(app)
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
                                   "second (make bench: 256; 0 skips it)."),
) -> None:
    """Measure training throughput: episodes/s and robot-steps/s, all cores and one thread;
    optionally surrogate training, the physics integration's robot-substeps/s and ode cell
    moves' simulated robot-seconds per second."""
    from .bench import run_bench

    if training:
        for line in run_bench(scenario, algorithm, runs, episodes, every, single_episodes,
                              surrogate_episodes):
            typer.echo(line)
    if physics_robots:
        from .physics.bench import run_physics_bench

        for line in run_physics_bench(robots=physics_robots):
            typer.echo(line)
    if ode_robots:
        from .bench import run_ode_moves_bench

        for line in run_ode_moves_bench(ode_robots):
            typer.echo(line)


@_command(app)
def evaluate(
    run: list[Path] = typer.Option(..., "--run", "-r", help="Run directory written by "
                                   "`minibots train`. Repeatable: one table row each."),
    out: Path = typer.Option(..., "--out", "-o", help="Table 2 CSV to write: one row per "
                             "run directory, both readings of success and path, rates in %, "
                             "paths in cm (path_steps in moves), mean and std over runs."),
    episodes: Optional[int] = typer.Option(None, help="Greedy test episodes per run "
                                           "(default 1000 on grid, 100 on surrogate / ode)."),
    motion: str = typer.Option("grid", help="Motion model of the test: grid, surrogate or "
                               "ode (a policy trained on grid tested on the real dynamics; "
                               "ode costs about 0.06 s of CPU per robot and decision at "
                               "dt = 1e-5)."),
    set_: Optional[list[str]] = typer.Option(None, "--set", help="Override a robot.* or "
                                             "motion.* key of the runs' configs for the "
                                             "test, e.g. --set robot.solver.dt_s=5e-5. "
                                             "Repeatable."),
    seed: Optional[int] = typer.Option(None, help="Master seed of the test episodes "
                                       "(default: each run's eval.seed, else train.seed, "
                                       "which replays the training's final test)."),
    per_run: Optional[Path] = typer.Option(None, "--per-run", help="Also write a CSV with "
                                           "one row per run (test_seed: the master seed, "
                                           "run_test_seed: the run's own test stream)."),
    markdown: Optional[Path] = typer.Option(None, help="Also write the printed tables as "
                                            "Markdown to this file."),
    metrics: str = typer.Option("strict", help="Reading the printed table shows: strict "
                                "(success rate, path in cm) or paper (no-failure rate, path "
                                "in moves); the CSV has both."),
    record: Optional[int] = typer.Option(None, help="Test episodes per run whose paths are "
                                         "saved, with the nearest-robot distances of all "
                                         "successful ones, to DIR/test_episodes.npz for "
                                         "`minibots plot trajectories`, `plot animate` and "
                                         "`plot neighbours` (default 10 on grid, 0 on "
                                         "surrogate / "
                                         "ode, whose paths go to "
                                         "DIR/test_episodes_<motion>.npz, one point per "
                                         "decision; 0: write nothing into the run "
                                         "directories)."),
    overwrite: bool = typer.Option(False, "--overwrite", help="Replace existing output "
                                   "files and recordings."),
    threads: int = typer.Option(0, help="Numba threads (0 = all cores)."),
    quiet: bool = typer.Option(False, "--quiet", "-q", help="No progress bar (surrogate / "
                               "ode)."),
) -> None:
    """Test trained tables greedily and write the paper's Table 2 as CSV (and print it)."""
    from . import evaluate as ev
    from .atomic import write_file

    try:
        if metrics not in ev.METRICS:
            raise MinibotsError(f"--metrics = {metrics!r}: expected strict or paper")
        outputs = [(out, "--out"), (per_run, "--per-run"), (markdown, "--markdown")]
        outputs = [(p, o) for p, o in outputs if p is not None]
        names = [p.resolve() for p, _ in outputs]
        if len(set(names)) < len(names):
            raise MinibotsError("--out, --per-run and --markdown must be different files")
        for path, option in outputs:
            ev.check_output(path, option, overwrite)
        _set_threads(threads)
        physical = motion != "grid"
        if episodes is None:
            episodes = 100 if physical else 1000
        if record is None:
            record = 0 if physical else 10
        ev.check_request(run, episodes, seed, record, motion, set_ or [], overwrite)
        with _Bar("testing", quiet or not physical, "episodes") as bar:
            results = ev.run_tests(run, episodes, seed, record, motion, set_ or [],
                                   progress=bar)
        rows = [ev.table_row(r) for r in results]
        text = ev.report(rows, metrics)
        if physical:
            text += "".join(_motion_line(r) for r in rows)
        write_file(out, ev.csv_text(rows, ev.MOTION_TABLE_COLUMNS if physical
                                    else ev.TABLE_COLUMNS))
        if per_run is not None:
            write_file(per_run, ev.csv_text([p for r in results for p in ev.per_run_rows(r)],
                                            ev.PER_RUN_COLUMNS))
        if markdown is not None:
            write_file(markdown, ev.report(rows, metrics, markdown=True))
        recorded = [ev.write_recording(r) for r in results if r.recording is not None]
    except KeyboardInterrupt:  # every file is written whole or not at all
        typer.echo("interrupted", err=True)
        raise typer.Exit(130) from None
    typer.echo(text, nl=False)
    typer.echo("wrote " + ", ".join(str(p) for p, _ in outputs))
    for path in recorded:
        typer.echo(f"recorded {min(record, episodes)} test episodes per run into the run "
                   f"directory: {path}")


@_command(app)
def sweep(
    config: Path = typer.Option(..., "--config", "-c", help="Sweep file (see experiments/): "
                                "base config, grid / cells, set, profiles."),
    out: Path = typer.Option(..., "--out", "-o", help="Sweep directory; rerunning the same "
                             "command resumes it, skipping complete cells."),
    profile: Optional[str] = typer.Option(None, help="Budget profile of the sweep file "
                                          "(e.g. quick or paper; default quick)."),
    set_: Optional[list[str]] = typer.Option(None, "--set", help="Override a config key in "
                                             "every cell, KEY=VALUE (after the profile, "
                                             "before the cell's own keys). Repeatable."),
    workers: int = typer.Option(0, help="Local worker processes, one cell and one numba "
                                "thread each (0 = one per core)."),
    scheduler: Optional[str] = typer.Option(None, help="Run the cells on a Dask cluster "
                                            "instead, e.g. tcp://HOST:8786 (pip install "
                                            "'minibots\\[dist]')."),   # \[: rich markup
    dry_run: bool = typer.Option(False, "--dry-run", help="List the cells and stop."),
    tables: bool = typer.Option(True, "--tables/--no-tables",
                                help="Keep every run's Q tables on this machine (each "
                                     "cell's run/tables.npz); --no-tables keeps only the "
                                     "compact results, which the tables, figures and "
                                     "evaluate need."),
    quiet: bool = typer.Option(False, "--quiet", "-q", help="No progress bar."),
) -> None:
    """Train and test every run of every cell of a parameter grid; write DIR/sweep.csv (one
    row per cell). A rerun of the same command trains only the runs not finished yet."""
    import os

    from .sweep import describe, load_sweep
    from .sweep_runs import run_sweep

    try:
        if workers < 0:
            raise MinibotsError(f"--workers = {workers}: expected 0 (one per core) or more")
        spec = load_sweep(config, profile, set_ or [])
        if dry_run:
            typer.echo(describe(spec))
            return
        with _Bar("sweep", quiet, "runs") as progress:
            report = run_sweep(spec, out, workers or os.cpu_count() or 1, scheduler,
                               progress=None if progress is None else
                               lambda cell, done, total: progress(done, total, cell),
                               keep_tables=tables)
    except KeyboardInterrupt:
        typer.echo(f"interrupted; finished runs are kept in {out}: rerun the same command "
                   f"to train the others", err=True)
        raise typer.Exit(130) from None
    typer.echo(f"{report.runs_trained} runs trained; {len(report.done)} cells completed now, "
               f"{len(report.skipped)} were complete, {len(report.failed)} failed; wrote "
               f"{out / 'sweep.csv'}")
    for cell, error in report.failed.items():
        typer.echo(f"failed: cell {cell}: {error}", err=True)
    if report.failed:
        raise typer.Exit(1)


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


@_command(plot_app, "curves")
def plot_curves(
    run_dirs: list[Path] = typer.Argument(..., metavar="DIR...", help="Run directories "
                                          "(their curve.csv), one colour each."),
    out: Path = typer.Option(..., "--out", "-o", help=OUT_IMAGE_HELP),
    metrics: str = typer.Option("strict", help=PLOT_METRICS_HELP),
    label: Optional[list[str]] = typer.Option(None, help="Legend label per DIR, in order "
                                              "(default: algorithm, scenario, directory)."),
) -> None:
    """Learning curves (Figs 5, 8, 9): success rate and path length against episodes."""
    from .plots import plot_curves as draw

    _plot(draw, run_dirs, out, metrics, label or None)


@_command(plot_app, "trajectories")
def plot_trajectories(
    run_dir: Path = typer.Argument(..., metavar="DIR", help="Run directory evaluated by "
                                   "`minibots evaluate` (its test_episodes.npz)."),
    out: Path = typer.Option(..., "--out", "-o", help=OUT_IMAGE_HELP),
    episodes: int = typer.Option(4, help="Recorded test episodes to draw."),
    run_index: int = typer.Option(0, "--run-index", help="Which run's episodes to draw."),
    motion: str = typer.Option("grid", help="Which recording: grid (test_episodes.npz), or "
                               "surrogate / ode (test_episodes_<motion>.npz of `minibots "
                               "evaluate --motion M --record N`; the robots are also drawn "
                               "as 5 cm discs at a few instants)."),
) -> None:
    """Robot paths of greedy test episodes on the board (Figs 6, 10)."""
    from .plots import plot_trajectories as draw

    if motion not in ("grid", "surrogate", "ode"):
        _fail(f"--motion = {motion!r}: expected grid, surrogate or ode")
    _plot(draw, run_dir, out, episodes, run_index, motion)


@_command(plot_app, "neighbours")
def plot_neighbours(
    run_dirs: list[Path] = typer.Argument(..., metavar="DIR...", help="Run directories "
                                          "evaluated by `minibots evaluate`, one panel each."),
    out: Path = typer.Option(..., "--out", "-o", help=OUT_IMAGE_HELP),
) -> None:
    """Distance to the nearest robot along the path of successful episodes (Fig 11)."""
    from .plots import plot_neighbours as draw

    _plot(draw, run_dirs, out)


@_command(plot_app, "sweep")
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
    from .plots import plot_sweep as draw

    _plot(draw, csv_file, out, x, line, metrics)


@_command(plot_app, "animate")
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
    motion: str = typer.Option("grid", help="Which recording: grid (test_episodes.npz, "
                               "one lattice move per frame), or surrogate / ode "
                               "(test_episodes_<motion>.npz of `minibots evaluate --motion "
                               "M --record N`: one frame per decision, the robots at their "
                               "continuous centres, the time in s)."),
    frames: Optional[Path] = typer.Option(None, "--frames", help="Also (or instead) write "
                                          "one PNG per frame into this directory."),
    fps: float = typer.Option(5.0, help="Frames (steps or decisions) per second."),
) -> None:
    """Animate a recorded greedy test episode: robots, trails, states and rewards."""
    from .animate import animate

    result = animate(run_dir, out, episode, run, motion, frames, fps)
    if result.note:
        typer.echo(f"note: {result.note}", err=True)
    typer.echo(f"run {result.run}, episode {result.episode}, {result.frames} frames: "
               f"{result.outcome}")
    typer.echo("wrote " + ", ".join(map(str, result.paths)))


@_command(app)
def simulate(
    config: Path = typer.Option(..., "--config", "-c",
                                help="YAML config file; its robot: section is simulated "
                                     "(see configs/physics.yaml)."),
    out: Path = typer.Option(..., "--out", "-o", help="Simulation directory to create."),
    set_: Optional[list[str]] = typer.Option(None, "--set", help=SET_HELP),
    pattern: Optional[list[str]] = typer.Option(
        None, help="Motion pattern(s): fwd, back, cw, ccw, D+, D-, E+, E-, stop, or a "
                   "sequence such as 'D+>E+' (equal shares of --seconds). Comma-separated "
                   "or repeated; each pattern is a case of its own. Default fwd."),
    heading: Optional[list[str]] = typer.Option(
        None, help="Instead of patterns: commanded world headings chi in degrees, one per "
                   "decision (robot.control.decision_s), the last one held; steered by "
                   "the rotate-then-translate logic."),
    omega: Optional[list[str]] = typer.Option(
        None, help="Motor speed(s) in rad/s, comma-separated or repeated; every pattern "
                   "runs at every speed (with --heading: the translation speed). Default "
                   "robot.control.omega_nom_rad_s."),
    seconds: Optional[float] = typer.Option(
        None, help="Simulated time in s (default one decision, or one per --heading)."),
    robots: int = typer.Option(1, help="Copies of every case, each with its own noise "
                                       "stream (copy k uses the stream of --seed, k)."),
    noise: Optional[bool] = typer.Option(
        None, "--noise/--no-noise", help="Speed noise on (robot.control.noise, the "
                                          "default) or off."),
    dt: Optional[float] = typer.Option(None, help="Integration step in s (sets "
                                                  "robot.solver.dt_s)."),
    seed: int = typer.Option(0, help="Seed of the noise streams."),
    sample_hz: float = typer.Option(1000.0, help="Trajectory samples per second in "
                                                 "trajectory.csv."),
    csv_robots: Optional[int] = typer.Option(None, help="Copies per case written to "
                                                        "trajectory.csv (default all)."),
    settle: float = typer.Option(0.5, help="Speeds and yaw rates are averaged from this "
                                           "time (s) to the end."),
    phase_deg: float = typer.Option(0.0, help="Initial phase offset theta_E(0) in degrees "
                                              "(free phase only)."),
    overwrite: bool = typer.Option(False, "--overwrite", help="Replace --out if it exists "
                                   "and minibots wrote it (or it is empty)."),
    threads: int = typer.Option(0, help="Numba threads (0 = all cores)."),
    quiet: bool = typer.Option(False, "--quiet", "-q", help="No progress bar."),
) -> None:
    """Integrate the robot's dynamics for motion patterns or heading commands and write a
    simulation directory (trajectory, summary, motion-vs-speed table, figure)."""
    from .config import load_config
    from .physics.output import motion_table, write_sim
    from .physics.simulate import build_spec, robot_for
    from .physics.simulate import simulate as run_simulation
    from .rundir import check_destination

    overrides = list(set_ or []) + ([f"robot.solver.dt_s={dt!r}"] if dt is not None else [])
    try:
        cfg = robot_for(load_config(config, overrides), noise)
        check_destination(out, overwrite)
        _set_threads(threads)
        spec = build_spec(cfg.robot, pattern, omega, heading, seconds, robots, seed,
                          sample_hz, settle, phase_deg, csv_robots)
        with _Bar("integration steps", quiet) as bar:
            result = run_simulation(cfg, spec, progress=None if bar is None else _rate(bar))
        options = {"config": str(config), "set": overrides, "pattern": pattern,
                   "heading": heading, "omega": omega, "seconds": seconds, "robots": robots,
                   "noise": noise, "seed": seed, "sample_hz": sample_hz,
                   "csv_robots": csv_robots, "settle": settle, "phase_deg": phase_deg}
        write_sim(out, result, overwrite=overwrite, options=options)
    except KeyboardInterrupt:
        typer.echo("interrupted; nothing written", err=True)
        raise typer.Exit(130) from None
    typer.echo(motion_table(result))
    rate = result.substeps / max(result.wall_seconds, 1e-9)
    typer.echo(f"{rate / 1e6:.1f} M robot-substeps/s; wrote {out}")


@_command(app)
def calibrate(
    config: Path = typer.Option(..., "--config", "-c", help="YAML config file; its robot: "
                                "section (and motion.decision_s) is calibrated (see "
                                "configs/physics.yaml)."),
    out: Path = typer.Option(..., "--out", "-o", help="Calibration YAML to write (for "
                             "motion.calibration)."),
    set_: Optional[list[str]] = typer.Option(None, "--set", help=SET_HELP),
    samples: int = typer.Option(32, help="motion.action cell: noisy moves per situation."),
    robots: int = typer.Option(64, help="motion.action hold: noisy robots per situation."),
    decisions: int = typer.Option(4, help="motion.action hold: steady decisions measured "
                                  "per robot (after one from rest)."),
    seed: int = typer.Option(0, help="Seed of the speed-noise streams."),
    threads: int = typer.Option(0, help="Numba threads (0 = all cores)."),
    quiet: bool = typer.Option(False, "--quiet", "-q", help="No progress bar."),
) -> None:
    """Measure the ode model for motion.model: surrogate, as the config's motion.action
    uses it: cell (the default) the duration, path and side passes of cell moves in every
    (start heading, length) situation; hold the per-decision motion (forward travel,
    lateral drift, rotation; mean and std) of every heading-logic situation."""
    from .atomic import write_file
    from .config import load_config
    from .evaluate import check_output
    from .motion import calibrate as cal
    from .motion import calibrate_moves
    from .motion import move_calibration as mc

    try:
        cfg = load_config(config, set_ or [])
        check_output(out, "--out", overwrite=True)
        if seed < 0:
            raise MinibotsError(f"--seed = {seed}: expected an integer >= 0")
        cells = cfg.motion.action == "cell"
        if cells:
            mc.check_budget(samples)
        else:
            cal.check_budget(robots, decisions)
        _set_threads(threads)
        with _Bar("checks" if cells else "decisions", quiet) as bar:
            doc = (calibrate_moves.calibrate(cfg, samples, seed, progress=bar) if cells
                   else cal.calibrate(cfg, robots, decisions, seed, progress=bar))
        write_file(out, mc.dump(doc) if cells else cal.dump(doc))
    except KeyboardInterrupt:
        typer.echo("interrupted; nothing written", err=True)
        raise typer.Exit(130) from None
    if cells:
        typer.echo("\n".join(mc.summary(doc)))
    else:
        for name, row in doc["situations"].items():
            typer.echo(f"{name:17s} " + "  ".join(
                f"{m} {row[m]['mean']:9.4f} ± {row[m]['std']:.4f}" for m in cal.MEASURES))
    typer.echo(f"wrote {out}")


def _motion_line(row: dict) -> str:
    """What a physical motion model adds to evaluate's report, for one run directory."""
    from .evaluate import MOVE_RATES

    cells = row["motion_action"] == "cell"
    line = (f"{row['scenario']} on {row['motion']} ({'cell moves' if cells else 'held headings'}"
            f"): time to goal {row['time_to_goal_s_mean']:.1f} ± "
            f"{row['time_to_goal_s_std']:.1f} s, {row['decisions_mean']:.1f} ± "
            f"{row['decisions_std']:.1f} {'joint steps' if cells else 'decisions'} "
            f"(successful episodes)")
    if cells:
        line += ("; failed in the move: " + ", ".join(
            f"{key.removesuffix('_rate').replace('_', ' ')} {row[key + '_mean']:.1f} %"
            for key in MOVE_RATES))
    return line + "\n"


def _rate(bar):
    """A simulate progress callback (steps done, total, robots) feeding a _Bar."""
    start = time.perf_counter()

    def update(done, total, robots):
        rate = done * robots / max(time.perf_counter() - start, 1e-9)
        bar(done, total, f"{rate / 1e6:.1f} M robot-substeps/s")
    return update


def _training_note(bar):
    """A training progress callback feeding a _Bar: episodes per run, training success."""
    def update(p):
        bar(p.episodes_done, p.episodes_total, f"train success {p.train_success_rate:.0%}")
    return update


def _duration(seconds: float) -> str:
    """12 s, 4 min 05 s or 2 h 03 min."""
    s = round(seconds)
    if s < 60:
        return f"{s} s"
    if s < 3600:
        return f"{s // 60} min {s % 60:02d} s"
    return f"{s // 3600} h {s % 3600 // 60:02d} min"


class _Bar:
    """Progress on stderr; yields update(done, total, note) (None when quiet). A rich bar
    on a terminal; elsewhere (logs) a plain line at the first update, at every tenth of
    the total or LINE_EVERY_S seconds, whichever first, and at the end."""

    LINE_EVERY_S = 30.0

    def __init__(self, label: str, quiet: bool, unit: str = ""):
        self.label, self.quiet, self.unit = label, quiet, unit
        self.first = self.printed = self.latest = None   # (time, done[, total, note])

    def __enter__(self):
        if self.quiet:
            return None
        self.entered = time.monotonic()
        self.plain = not sys.stderr.isatty()
        if self.plain:
            return self._update
        from rich.console import Console
        from rich.progress import (BarColumn, MofNCompleteColumn, Progress, TextColumn,
                                   TimeElapsedColumn, TimeRemainingColumn)

        self.bar = Progress(TextColumn(self.label), BarColumn(), MofNCompleteColumn(),
                            TimeElapsedColumn(), TextColumn("ETA"), TimeRemainingColumn(),
                            TextColumn("{task.fields[note]}"), transient=False,
                            console=Console(stderr=True))
        self.bar.start()
        self.task = self.bar.add_task(self.label, total=None, note="")
        return self._update

    def _update(self, done, total, note=""):
        now = time.monotonic()
        self.first = self.first or (now, done)
        self.latest = (now, done, total, note)
        if not self.plain:
            speed = self._speed(self._rate(now, done))
            self.bar.update(self.task, completed=done, total=total,
                            note="  ".join(filter(None, [speed, note])))
        elif total and (self.printed is None or now - self.printed[0] >= self.LINE_EVERY_S
                        or 10 * done // total > 10 * self.printed[1] // total):
            self._line()

    def _rate(self, now: float, done: int) -> float | None:
        """Items per second since the first update (None until there is one to tell)."""
        t0, d0 = self.first
        return (done - d0) / (now - t0) if now > t0 and done > d0 else None

    def _speed(self, rate: float | None) -> str:
        """'81,000 episodes/s' ('' without a rate or a unit)."""
        if rate is None or not self.unit:
            return ""
        return f"{rate:,.0f} {self.unit}/s" if rate >= 10 else f"{rate:.2g} {self.unit}/s"

    def _line(self) -> None:
        """label: done/total unit (percent), speed, ETA (or the time taken), note."""
        now, done, total, note = self.latest
        self.printed = (now, done)
        rate = self._rate(now, done)
        unit = f" {self.unit}" if self.unit else ""
        parts = [f"{self.label}: {done:,}/{total:,}{unit} ({100 * done // total} %)",
                 self._speed(rate)]
        if done >= total:
            parts.append(f"in {_duration(now - self.entered)}")
        elif rate:
            parts.append(f"ETA {_duration((total - done) / rate)}")
        typer.echo(", ".join(filter(None, parts + [note])), err=True)

    def __exit__(self, kind, *exc):
        if self.quiet:
            return False
        if not self.plain:
            self.bar.stop()
        elif kind is None and self.latest and self.latest[2] and (
                self.printed is None or self.printed[1] != self.latest[1]):
            self._line()
        return False
