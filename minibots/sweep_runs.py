"""Running a sweep: its runs as tasks, on local processes or a Dask cluster, resumable.

A task trains some runs of one cell: for the grid motion model a single run, trained with
exactly the streams it has inside a ``minibots train`` of the whole cell (so results do not
depend on how runs are grouped); under a physical motion model every run of the cell at
once (their motion model's streams are shared). Only the client writes ``DIR``:

    DIR/sweep.yaml                 the sweep file as given, below two lines naming the
                                   profile and --set (what marks DIR as a sweep's)
    DIR/cells/<id>/config.yaml     the cell's resolved config (checked on a rerun)
    DIR/cells/<id>/runs/           one compact result per finished run (minibots.compact)
    DIR/cells/<id>/run/            the cell's run directory, assembled from its runs when
                                   the last is done (tables.npz only if every run's tables
                                   are still on this machine)
    DIR/cells/<id>/row.json        its Table 2 row: written last, it marks the cell complete
    DIR/cells/<id>/error.txt       why a task of the cell failed (removed when it succeeds)
    DIR/sweep.csv                  one row per complete cell: cell, swept keys, Table 2 columns
    DIR/writer.lock                while a sweep writes DIR: its PID and command

Every file is written atomically, so a sweep killed at any moment and started again with
the same command trains only the runs that had not finished.
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any
from collections.abc import Callable, Iterator

import numpy as np

from . import compact, dirlock
from .atomic import check_writable, remove_partials, write_file
from .config import dump_yaml, from_dict, to_dict
from .errors import MinibotsError
from .models import family
from .sweep import SWEEP_FILE, Cell, Sweep, is_sweep_dir, sweep_header

INTERRUPTED = "interrupted"


@dataclass
class RunsResult:
    """What a task sends back: its runs' compact documents, recorded test episodes and
    tables, or why it failed."""

    cell: str
    runs: list[int] | None
    docs: list[dict] | None = None
    recording: Any = None
    q: Any = None
    error: str | None = None


def run_task(cell_id: str, config_data: dict, runs: list[int] | None,
             threads: int = 1) -> RunsResult:
    """Train runs ``runs`` (None: all) of one cell on ``threads`` numba threads.

    A plain, importable function taking plain data: Dask pickles it by reference, and
    the jitted kernels load from the worker's own disk cache.
    """
    import numba

    from .training import train

    numba.set_num_threads(min(threads, numba.config.NUMBA_NUM_THREADS))
    try:
        result = train(from_dict(config_data), runs=runs)
        if result.interrupted:  # Ctrl-C reached the worker too: nothing to keep
            return RunsResult(cell_id, runs, error=INTERRUPTED)
        recording = (compact.record_test(result)
                     if family(result.config.motion.model).independent_runs else None)
    except MinibotsError as exc:
        return RunsResult(cell_id, runs, error=str(exc))
    return RunsResult(cell_id, result.runs, compact.documents(result), recording, result.q)


# ---------------------------------------------------------------- the sweep directory

def cell_dir(out: Path, cell: Cell) -> Path:
    return Path(out) / "cells" / cell.id


def is_complete(out: Path, cell: Cell) -> bool:
    return (cell_dir(out, cell) / "row.json").is_file()


def finished_runs(out: Path, cell: Cell) -> dict[int, dict]:
    """The compact documents of the cell's runs that are done (for its current config)."""
    digest = compact.config_sha256(cell.config)
    where = cell_dir(out, cell) / "runs"
    docs = {r: compact.read(where, r, digest) for r in range(cell.config.train.runs)}
    return {r: doc for r, doc in docs.items() if doc is not None}


def check_resume(out: Path, sweep: Sweep) -> None:
    """Refuse to mix cells of a different sweep (or profile) into an existing DIR."""
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise MinibotsError(f"--out {out} exists and is not a directory")
    if out.exists() and any(out.iterdir()) and not is_sweep_dir(out):
        raise MinibotsError(f"--out {out} holds files but is not a sweep directory (no "
                            f"{SWEEP_FILE} that minibots sweep wrote): pass a new or empty "
                            f"directory")
    for cell in sweep.cells:
        saved = cell_dir(out, cell) / "config.yaml"
        if saved.is_file() and saved.read_text() != dump_yaml(cell.config):
            raise MinibotsError(f"{saved} was trained with another config than the sweep now "
                                f"asks for (sweep file or --profile changed): pass a new --out")


def record_runs(out: Path, cell: Cell, outcome: RunsResult, keep_tables: bool) -> None:
    """Write a task's finished runs (compact results) or its error."""
    where = cell_dir(out, cell)
    if outcome.error is not None:
        if outcome.error != INTERRUPTED:
            write_file(where / "error.txt", outcome.error + "\n")
        return
    for k, doc in enumerate(outcome.docs):
        compact.write(where / "runs", doc, outcome.recording, k,
                      outcome.q[k] if keep_tables else None)
    (where / "error.txt").unlink(missing_ok=True)


def assemble_cell(out: Path, cell: Cell, docs: dict[int, dict]) -> dict:
    """Build a complete cell's run directory from its runs' compact results, then its
    row.json; returns the row."""
    from .evaluate import Evaluation, LoadedRun, master_test_seed
    from .kernels.learning import COUNTER_COLUMNS, ROBOT_STEPS
    from .recording import write_recording
    from .rundir import load_summary, write_run
    from .table2 import table_row
    from .training import TrainResult

    where = cell_dir(out, cell)
    runs = sorted(docs)
    config = cell.config
    q = compact.read_tables(where / "runs", runs)
    counters = np.zeros((len(runs), len(COUNTER_COLUMNS)), np.int64)
    counters[:, ROBOT_STEPS] = [docs[r]["robot_steps"] for r in runs]
    result = TrainResult(
        config=config, runs=runs, q=q, rng=np.zeros((0, 4), np.uint64),
        curve_rng=np.zeros((0, 4), np.uint64),
        counters=counters,
        curve=[row for r in runs for row in docs[r]["curve"]],
        test=[compact.rates(docs[r]["test"]) for r in runs],
        episodes_done=config.train.episodes,
        train_seconds=sum(docs[r]["train_seconds"] for r in runs))
    run_path = where / "run"
    write_run(run_path, result, overwrite=True, compact_results="../runs")
    loaded = LoadedRun(path=run_path, config=config, q=None, summary=load_summary(run_path))
    ev = Evaluation(run=loaded, seed=master_test_seed(config), episodes=config.eval.episodes,
                    rows=result.test)
    if family(config.motion.model).independent_runs:
        ev.recording = compact.read_recording(where / "runs", runs)
        write_recording(ev)
    ev.run.path = Path("cells") / cell.id / "run"
    row = {"cell": cell.id, **cell.keys, **table_row(ev)}
    write_file(where / "row.json", json.dumps(row, indent=1) + "\n")
    if q is not None:
        compact.drop_tables(where / "runs", runs)
    return row


def write_table(out: Path, sweep: Sweep) -> list[dict]:
    """(Re)write DIR/sweep.csv from the complete cells, in sweep order."""
    from .table2 import TABLE_COLUMNS, csv_text

    rows = [json.loads((cell_dir(out, c) / "row.json").read_text())
            for c in sweep.cells if is_complete(out, c)]
    write_file(Path(out) / "sweep.csv",
               csv_text(rows, ("cell", *sweep.swept, *TABLE_COLUMNS)))
    return rows


# ---------------------------------------------------------------- executors

Task = tuple[Cell, dict, "list[int] | None"]


def _die_with_parent() -> None:
    """Worker initializer: on Linux a worker is killed when its sweep process dies, so a
    killed sweep leaves no orphan still computing a run."""
    import os
    import sys

    if sys.platform.startswith("linux"):
        import ctypes
        import signal

        PR_SET_PDEATHSIG = 1
        ctypes.CDLL(None, use_errno=True).prctl(PR_SET_PDEATHSIG, signal.SIGKILL)
        if os.getppid() == 1:   # the sweep died before prctl took effect
            os._exit(1)


def _local(tasks: list[Task], workers: int) -> Iterator[RunsResult]:
    """Tasks on ``workers`` local processes, one numba thread each, as they finish."""
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor, as_completed

    context = multiprocessing.get_context("spawn")  # no fork of numba's thread pool
    with ProcessPoolExecutor(max_workers=workers, mp_context=context,
                             initializer=_die_with_parent) as pool:
        futures = [pool.submit(run_task, cell.id, data, runs, 1) for cell, data, runs in tasks]
        try:
            for future in as_completed(futures):
                yield future.result()
        except BaseException:
            pool.shutdown(wait=False, cancel_futures=True)
            raise


def check_scheduler(scheduler: str) -> None:
    """Refuse --scheduler before anything is written: Dask missing, or a refused address."""
    try:
        import distributed  # noqa: F401
    except ImportError:
        raise MinibotsError("--scheduler needs Dask: pip install 'minibots[dist]'") from None
    _check_reachable(scheduler)


def _dask(tasks: list[Task], scheduler: str) -> Iterator[RunsResult]:
    """Tasks on a Dask distributed cluster (check_scheduler first); results come back to
    this client."""
    from distributed import Client, as_completed

    try:
        client = Client(scheduler, timeout=20)
    except (OSError, TimeoutError) as exc:
        raise MinibotsError(f"--scheduler {scheduler}: cannot connect ({exc})") from None
    with client:
        futures = {client.submit(run_task, cell.id, data, runs, 1, pure=False,
                                 key=f"minibots-{cell.id}-runs{runs}-{_digest(data)}"):
                   (cell, runs) for cell, data, runs in tasks}
        for future in as_completed(futures):
            try:
                yield future.result()
            except Exception as exc:  # a task that raised or whose workers all died
                cell, runs = futures[future]
                yield RunsResult(cell.id, runs, error=f"{type(exc).__name__}: {exc}")


def _check_reachable(scheduler: str) -> None:
    """Fail at once on a refused tcp:// address instead of after Dask's connect retries."""
    import socket
    from urllib.parse import urlsplit

    parts = urlsplit(scheduler)
    if parts.scheme != "tcp" or parts.hostname is None or parts.port is None:
        return
    try:
        socket.create_connection((parts.hostname, parts.port), timeout=10).close()
    except OSError as exc:
        raise MinibotsError(f"--scheduler {scheduler}: cannot connect "
                            f"({exc.strerror or exc})") from None


def _digest(data: dict) -> str:
    return hashlib.sha256(json.dumps(data, sort_keys=True, default=str).encode()).hexdigest()[:12]


@dataclass
class SweepReport:
    """What a sweep run did (cells computed now, already complete, failed)."""

    done: list[str] = field(default_factory=list)
    skipped: list[str] = field(default_factory=list)
    failed: dict[str, str] = field(default_factory=dict)
    rows: list[dict] = field(default_factory=list)
    runs_trained: int = 0


def _tasks(out: Path, sweep: Sweep, report: SweepReport) -> tuple[list[Task], int]:
    """The tasks of every run not done yet, cell by cell, and how many runs are done;
    cells whose runs are all done are assembled now (a sweep killed while assembling)."""
    tasks: list[Task] = []
    done = 0
    for cell in sweep.cells:
        runs = cell.config.train.runs
        if is_complete(out, cell):
            report.skipped.append(cell.id)
            done += runs
            continue
        write_file(cell_dir(out, cell) / "config.yaml", dump_yaml(cell.config))
        finished = finished_runs(out, cell)
        done += len(finished)
        if len(finished) == runs:
            assemble_cell(out, cell, finished)
            report.done.append(cell.id)
        elif family(cell.config.motion.model).independent_runs:
            tasks += [(cell, to_dict(cell.config), [r]) for r in range(runs) if r not in finished]
        else:
            tasks.append((cell, to_dict(cell.config), None))
    return tasks, done


def run_cost(config) -> int:
    """A run's training cost, as the sweep's progress estimates it: episodes x robots
    (a run's robot-steps grow about so; cells of one sweep differ in both)."""
    return config.train.episodes * len(config.scenario.goals)


def run_sweep(sweep: Sweep, out: Path, workers: int = 1, scheduler: str | None = None,
              progress: Callable[[str, int, int, float], None] | None = None,
              keep_tables: bool = True) -> SweepReport:
    """Train every run of ``sweep`` not yet done into ``out``, assemble each cell when its
    last run is done, and write sweep.csv.

    ``progress(cell_id, runs_done, runs_total, share)`` is called as tasks finish, share
    the fraction of the sweep's cost (``run_cost``) done. Without
    ``keep_tables`` no Q tables are written (the compact results only). DIR is locked
    meanwhile: a second sweep into it is refused.
    """
    out = Path(out)
    if scheduler:
        check_scheduler(scheduler)
    check_resume(out, sweep)
    check_writable(out / SWEEP_FILE)
    out.mkdir(parents=True, exist_ok=True)
    lock = dirlock.acquire(out)
    try:
        return _run_locked(sweep, out, workers, scheduler, progress, keep_tables)
    finally:
        lock.release()


def _run_locked(sweep: Sweep, out: Path, workers: int, scheduler: str | None,
                progress: Callable[[str, int, int, float], None] | None,
                keep_tables: bool) -> SweepReport:
    """run_sweep's work, in the sweep directory it has locked."""
    for where in (out, out / "cells", *(cell_dir(out, c) for c in sweep.cells),
                  *(cell_dir(out, c) / "runs" for c in sweep.cells)):
        remove_partials(where)   # temporaries of a sweep killed mid-write
    write_file(out / SWEEP_FILE, sweep_header(sweep) + sweep.text)
    report = SweepReport()
    total = sum(c.config.train.runs for c in sweep.cells)
    cost = sum(run_cost(c.config) * c.config.train.runs for c in sweep.cells)
    try:
        todo, done_runs = _tasks(out, sweep, report)
        cost_done = cost - sum(run_cost(c.config) * (c.config.train.runs if runs is None
                                                     else len(runs)) for c, _, runs in todo)
        if progress:
            progress("", done_runs, total, cost_done / cost)
        by_id = {cell.id: cell for cell, _, _ in todo}
        results = _dask(todo, scheduler) if scheduler else _local(todo, workers)
        for outcome in results if todo else ():
            cell = by_id[outcome.cell]
            record_runs(out, cell, outcome, keep_tables)
            if outcome.error is not None:
                if outcome.error != INTERRUPTED:
                    report.failed[cell.id] = outcome.error
                continue
            report.runs_trained += len(outcome.runs)
            done_runs += len(outcome.runs)
            cost_done += run_cost(cell.config) * len(outcome.runs)
            finished = finished_runs(out, cell)
            if len(finished) == cell.config.train.runs:
                assemble_cell(out, cell, finished)
                report.done.append(cell.id)
                write_table(out, sweep)
            if progress:
                progress(cell.id, done_runs, total, cost_done / cost)
    finally:
        report.rows = write_table(out, sweep)
    return report
