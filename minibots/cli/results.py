"""The commands that test and tabulate: evaluate (Table 2 of run directories) and sweep
(train and test every cell of a parameter grid)."""

from __future__ import annotations

from pathlib import Path
from typing import Optional

import typer

from ..errors import MinibotsError, OutputError
from ..models import GRID, family
from .main import app, command, failure_text, set_threads
from .progress import Bar



@command(app)
def evaluate(
    run: list[Path] = typer.Option(..., "--run", "-r", help="Run directory written by "
                                   "`minibots train`. Repeatable: one table row each."),
    out: Path = typer.Option(..., "--out", "-o", help="Table 2 CSV to write: one row per "
                             "run directory, both readings of success and path, rates in %, "
                             "paths in cm (path_steps in moves), mean and std over runs."),
    episodes: Optional[int] = typer.Option(None, help="Greedy test episodes per run "
                                           "(default 1000 on grid, 100 on surrogate / ode)."),
    motion: str = typer.Option(GRID, help="Motion model of the test: grid, surrogate or "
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
                                "(success rate, path in cm), paper (no-failure rate, path "
                                "in moves), robots (share of robots at their goal, moves "
                                "of every robot of every episode) or joint (no-failure "
                                "rate, the episode's joint steps); the CSV has them all."),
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
    quiet: bool = typer.Option(False, "--quiet", "-q", help="No progress bar (shown for "
                               "surrogate / ode, and for grid tests of 100,000 episodes or "
                               "more)."),
) -> None:
    """Test trained tables greedily and write the paper's Table 2 as CSV (and print it)."""
    from .. import evaluate as ev
    from .. import table2
    from ..atomic import check_output, write_file
    from ..recording import write_recording

    try:
        table2.check_metrics(metrics)
        outputs = [(out, "--out"), (per_run, "--per-run"), (markdown, "--markdown")]
        outputs = [(p, o) for p, o in outputs if p is not None]
        names = [p.resolve() for p, _ in outputs]
        if len(set(names)) < len(names):
            raise MinibotsError("--out, --per-run and --markdown must be different files")
        for path, option in outputs:
            check_output(path, option, overwrite)
        set_threads(threads)
        fam = family(motion)
        episodes = fam.test_episodes if episodes is None else episodes
        record = fam.record if record is None else record
        ev.check_request(run, episodes, seed, record, motion, set_ or [], overwrite)
        shown = episodes >= fam.progress_episodes
        with Bar("testing", quiet or not shown, "episodes") as bar:
            results = ev.run_tests(run, episodes, seed, record, motion, set_ or [],
                                   progress=bar)
        rows = [table2.table_row(r) for r in results]
        text = table2.report(rows, metrics)
        if fam.motion_measures:
            text += "".join(table2.motion_line(r) for r in rows)
        write_file(out, table2.csv_text(rows, table2.MOTION_TABLE_COLUMNS
                                        if fam.motion_measures else table2.TABLE_COLUMNS))
        if per_run is not None:
            write_file(per_run, table2.csv_text(
                [p for r in results for p in table2.per_run_rows(r)], table2.PER_RUN_COLUMNS))
        if markdown is not None:
            write_file(markdown, table2.report(rows, metrics, markdown=True))
        recorded = [write_recording(r) for r in results if r.recording is not None]
    except KeyboardInterrupt:  # every file is written whole or not at all
        typer.echo("interrupted", err=True)
        raise typer.Exit(130) from None
    typer.echo(text, nl=False)
    typer.echo("wrote " + ", ".join(str(p) for p, _ in outputs))
    for path in recorded:
        typer.echo(f"recorded {min(record, episodes)} test episodes per run into the run "
                   f"directory: {path}")


@command(app)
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
    """Train and test every run of every cell of a parameter grid (DIR/sweep.csv).

    DIR/sweep.csv has one row per cell. A rerun of the same command trains only the runs
    not finished yet."""
    import os

    from ..sweep import describe, load_sweep
    from ..sweep_runs import run_sweep

    try:
        if workers < 0:
            raise MinibotsError(f"--workers = {workers}: expected 0 (one per core) or more")
        spec = load_sweep(config, profile, set_ or [])
        if dry_run:
            typer.echo(describe(spec))
            return
        with Bar("sweep", quiet, "runs") as progress:
            report = run_sweep(spec, out, workers or os.cpu_count() or 1, scheduler,
                               progress=None if progress is None else
                               lambda cell, done, total, share: progress(done, total, cell, share),
                               keep_tables=tables)
    except KeyboardInterrupt:
        typer.echo(f"interrupted; finished runs are kept in {out}: rerun the same command "
                   f"to train the others", err=True)
        raise typer.Exit(130) from None
    except (OutputError, OSError) as exc:   # a full disk, say, while the sweep writes
        raise MinibotsError(f"{failure_text(exc)}; the runs finished before are kept in "
                            f"{out}: rerun the same command to train the others") from None
    typer.echo(f"{report.runs_trained} runs trained; {len(report.done)} cells completed now, "
               f"{len(report.skipped)} were complete, {len(report.failed)} failed; wrote "
               f"{out / 'sweep.csv'}")
    for cell, error in report.failed.items():
        typer.echo(f"failed: cell {cell}: {error}", err=True)
    if report.failed:
        raise typer.Exit(1)
