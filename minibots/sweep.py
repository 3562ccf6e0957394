"""Parameter sweeps: a grid of configs, each cell trained and tested, on local processes
or a Dask cluster, resumable.

A sweep file names a ``base`` config and the cells: a ``grid`` of dotted keys (cartesian
product) and/or an explicit list of ``cells``, plus optional ``set`` overrides for every
cell and named ``profiles`` (budgets). Cells run as ``run_cell`` tasks, a plain importable
function that trains and returns the tables and the test rows; only the client writes
``DIR``:

    DIR/sweep.yaml            the sweep file as given, and the profile used
    DIR/cells/<id>/run/       the cell's run directory (minibots.rundir)
    DIR/cells/<id>/row.json   its Table 2 row: written last, it marks the cell complete
    DIR/cells/<id>/error.txt  why the cell failed (removed when it succeeds)
    DIR/sweep.csv             one row per complete cell: cell, swept keys, Table 2 columns

Every file is written atomically, so a sweep killed at any moment and started again with
the same command skips complete cells and ends with each cell present exactly once.
"""

from __future__ import annotations

import hashlib
import itertools
import json
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Iterator

from .atomic import remove_partials, write_file
from .config import Config, ConfigError, dump_yaml, from_dict, read_yaml, set_keys
from .errors import MinibotsError

SWEEP_KEYS = ("base", "set", "grid", "cells", "profiles")
SWEEP_FILE = "sweep.yaml"   # written first into DIR: marks a sweep directory
INTERRUPTED = "interrupted"
PROFILE_KEYS = ("set", "when")


@dataclass
class Cell:
    """One grid point: its id, the dotted keys it sets, and its resolved config."""

    id: str
    keys: dict[str, Any]
    config: Config


@dataclass
class Sweep:
    """A parsed sweep file with its cells resolved under one profile."""

    path: Path
    text: str
    profile: str | None
    swept: list[str]
    overrides: list[str] = field(default_factory=list)   # --set, for every cell
    cells: list[Cell] = field(default_factory=list)


# ---------------------------------------------------------------- the sweep file

def _mapping(value: Any, where: str) -> dict:
    if value is None:
        return {}
    if not isinstance(value, dict) or not all(isinstance(k, str) for k in value):
        raise ConfigError(f"{where} = {value!r}: expected a mapping of dotted config keys")
    return value


def _profile_keys(profiles: dict, profile: str | None, path: Path) -> tuple[str | None, dict,
                                                                             list[dict]]:
    """The chosen profile's overrides and conditional rules (quick by default)."""
    if not profiles:
        if profile is not None:
            raise ConfigError(f"--profile {profile}: {path} defines no profiles")
        return None, {}, []
    if profile is None:
        profile = "quick" if "quick" in profiles else next(iter(profiles))
    if profile not in profiles:
        raise ConfigError(f"--profile {profile}: {path} defines {', '.join(profiles)}")
    spec = _mapping(profiles[profile], f"profiles.{profile}")
    unknown = set(spec) - set(PROFILE_KEYS)
    if unknown:
        raise ConfigError(f"profiles.{profile}.{sorted(unknown)[0]}: unknown key (expected "
                          f"{', '.join(PROFILE_KEYS)})")
    rules = spec.get("when") or []
    if not isinstance(rules, list):
        raise ConfigError(f"profiles.{profile}.when = {rules!r}: expected a list of "
                          f"{{match: {{...}}, set: {{...}}}}")
    for n, rule in enumerate(rules):
        if not isinstance(rule, dict) or set(rule) != {"match", "set"}:
            raise ConfigError(f"profiles.{profile}.when[{n}] = {rule!r}: expected "
                              f"{{match: {{KEY: VALUE}}, set: {{KEY: VALUE}}}}")
        _mapping(rule["match"], f"profiles.{profile}.when[{n}].match")
        _mapping(rule["set"], f"profiles.{profile}.when[{n}].set")
    return profile, _mapping(spec.get("set"), f"profiles.{profile}.set"), rules


def _grid_points(data: dict) -> list[dict]:
    """Cartesian product of ``grid`` times the explicit ``cells`` list."""
    grid = _mapping(data.get("grid"), "grid")
    for key, values in grid.items():
        if not isinstance(values, list) or not values:
            raise ConfigError(f"grid.{key} = {values!r}: expected a non-empty list of values")
    cells = data.get("cells")
    if cells is None:
        cells = [{}]
    if not isinstance(cells, list) or not cells:
        raise ConfigError(f"cells = {cells!r}: expected a non-empty list of mappings")
    explicit = [_mapping(c, f"cells[{n}]") for n, c in enumerate(cells)]
    if not grid and explicit == [{}]:
        raise ConfigError("the sweep defines no cells: add a grid or a cells list")
    product = [dict(zip(grid, values)) for values in itertools.product(*grid.values())]
    return [{**c, **g} for c in explicit for g in product]


def cell_id(keys: dict[str, Any]) -> str:
    """A readable, filesystem-safe id naming a cell's swept values."""
    parts = [f"{key}={_text(value)}" for key, value in keys.items()]
    slug = re.sub(r"[^A-Za-z0-9._=,+-]", "_", ",".join(parts)) or "base"
    if len(slug) > 120:
        slug = slug[:100] + "-" + hashlib.sha256(slug.encode()).hexdigest()[:12]
    return slug


def _text(value: Any) -> str:
    if isinstance(value, (dict, list)):
        return hashlib.sha256(json.dumps(value, sort_keys=True).encode()).hexdigest()[:8]
    return str(value).lower() if isinstance(value, bool) else str(value)


def _matches(config_data: dict, match: dict) -> bool:
    """Whether a cell's resolved config has every value a ``when`` rule asks for."""
    for key, want in match.items():
        node: Any = config_data
        for part in key.split("."):
            node = node.get(part) if isinstance(node, dict) else None
        if isinstance(node, dict) and "name" in node:   # a scenario matched by name
            node = node["name"]
        if node != want:
            return False
    return True


def load_sweep(path: str | Path, profile: str | None = None,
               overrides: list[str] | None = None) -> Sweep:
    """Parse and validate a sweep file and resolve every cell's config, checked (a bad
    cell fails the whole sweep before anything runs).

    Precedence: base, the file's ``set``, the profile, ``overrides`` (``--set``), the
    cell's own keys, and last the profile's ``when`` rules for matching cells (which the
    cell's keys still win over).
    """
    from .config import parse_override, to_dict
    from .world import build_world

    path = Path(path)
    data = read_yaml(path)
    unknown = set(data) - set(SWEEP_KEYS)
    if unknown:
        raise ConfigError(f"{path}: unknown key {sorted(unknown)[0]!r} (expected "
                          f"{', '.join(SWEEP_KEYS)})")
    if "base" not in data or not isinstance(data["base"], str):
        raise ConfigError(f"{path}: base = {data.get('base')!r}: expected the path of a "
                          f"config file, relative to the sweep file")
    base_path = (path.parent / data["base"]).resolve()
    base = read_yaml(base_path)
    common = _mapping(data.get("set"), "set")
    profile, profile_set, rules = _profile_keys(_mapping(data.get("profiles"), "profiles"),
                                                profile, path)
    command_line = [parse_override(text) for text in overrides or []]
    points = _grid_points(data)
    swept = list(dict.fromkeys(k for p in points for k in p))
    sweep = Sweep(path=path, text=path.read_text(), profile=profile, swept=swept,
                  overrides=list(overrides or []))
    ids = set()
    for point in points:
        id_ = cell_id(point)
        if id_ in ids:
            raise ConfigError(f"{path}: two cells set the same values {point}")
        ids.add(id_)
        try:
            resolved = set_keys(base, common.items(), "set")
            resolved = set_keys(resolved, profile_set.items(), "profile")
            resolved = set_keys(set_keys(resolved, command_line), point.items(), "cell")
            extra = {}
            for rule in rules:
                if _matches(to_dict(from_dict(resolved)), rule["match"]):
                    extra.update(rule["set"])
            config = from_dict(set_keys(set_keys(resolved, extra.items(), "profile"),
                                        point.items(), "cell"))
            build_world(config.scenario)
        except MinibotsError as exc:
            raise ConfigError(f"{path}: cell {id_}: {exc}") from None
        sweep.cells.append(Cell(id=id_, keys=point, config=config))
    return sweep


# ---------------------------------------------------------------- running one cell

@dataclass
class CellResult:
    """What a cell task sends back: the training (tables included) or an error."""

    id: str
    result: Any = None
    error: str | None = None


def run_cell(cell_id: str, config_data: dict, threads: int = 1) -> CellResult:
    """Train one cell on ``threads`` numba threads (a task for a process pool or Dask).

    A plain, importable function taking plain data: Dask pickles it by reference, and
    the jitted kernels load from the worker's own disk cache.
    """
    import numba

    from .train import train

    numba.set_num_threads(min(threads, numba.config.NUMBA_NUM_THREADS))
    try:
        result = train(from_dict(config_data))
    except MinibotsError as exc:
        return CellResult(cell_id, error=str(exc))
    if result.interrupted:  # Ctrl-C reached the worker too: nothing to keep
        return CellResult(cell_id, error=INTERRUPTED)
    return CellResult(cell_id, result=result)


# ---------------------------------------------------------------- the sweep directory

def cell_dir(out: Path, cell: Cell) -> Path:
    return Path(out) / "cells" / cell.id


def is_complete(out: Path, cell: Cell) -> bool:
    return (cell_dir(out, cell) / "row.json").is_file()


def check_resume(out: Path, sweep: Sweep) -> None:
    """Refuse to mix cells of a different sweep (or profile) into an existing DIR."""
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise MinibotsError(f"--out {out} exists and is not a directory")
    if out.exists() and any(out.iterdir()) and not (out / SWEEP_FILE).is_file():
        raise MinibotsError(f"--out {out} holds files but is not a sweep directory (no "
                            f"{SWEEP_FILE}): pass a new or empty directory")
    for cell in sweep.cells:
        saved = cell_dir(out, cell) / "run" / "config.yaml"
        if saved.is_file() and saved.read_text() != dump_yaml(cell.config):
            raise MinibotsError(f"{saved} was trained with another config than the sweep now "
                                f"asks for (sweep file or --profile changed): pass a new --out")


def record_cell(out: Path, sweep: Sweep, cell: Cell, outcome: CellResult) -> dict | None:
    """Write a finished cell (run directory, then row.json) or its error; returns the row."""
    from .evaluate import Evaluation, LoadedRun, master_test_seed, table_row
    from .rundir import load_summary, write_run

    where = cell_dir(out, cell)
    if outcome.error == INTERRUPTED:
        return None
    if outcome.error is not None:
        write_file(where / "error.txt", outcome.error + "\n")
        return None
    run_path = where / "run"
    write_run(run_path, outcome.result, overwrite=True)
    test_seed = master_test_seed(cell.config)
    loaded = LoadedRun(path=Path("cells") / cell.id / "run", config=cell.config, q=None,
                       summary=load_summary(run_path))
    row = {"cell": cell.id, **cell.keys,
           **table_row(Evaluation(run=loaded, seed=test_seed,
                                  episodes=cell.config.eval.episodes,
                                  rows=outcome.result.test))}
    write_file(where / "row.json", json.dumps(row, indent=1) + "\n")
    (where / "error.txt").unlink(missing_ok=True)
    return row


def write_table(out: Path, sweep: Sweep) -> list[dict]:
    """(Re)write DIR/sweep.csv from the complete cells, in sweep order."""
    from .evaluate import TABLE_COLUMNS, csv_text

    rows = [json.loads((cell_dir(out, c) / "row.json").read_text())
            for c in sweep.cells if is_complete(out, c)]
    write_file(Path(out) / "sweep.csv",
               csv_text(rows, ("cell", *sweep.swept, *TABLE_COLUMNS)))
    return rows


# ---------------------------------------------------------------- executors

Task = tuple[Cell, dict]


def _die_with_parent() -> None:
    """Worker initializer: on Linux a worker is killed when its sweep process dies, so a
    killed sweep leaves no orphan still computing a cell."""
    import os
    import sys

    if sys.platform.startswith("linux"):
        import ctypes
        import signal

        PR_SET_PDEATHSIG = 1
        ctypes.CDLL(None, use_errno=True).prctl(PR_SET_PDEATHSIG, signal.SIGKILL)
        if os.getppid() == 1:   # the sweep died before prctl took effect
            os._exit(1)


def _local(tasks: list[Task], workers: int) -> Iterator[CellResult]:
    """Cells on ``workers`` local processes, one numba thread each, as they finish."""
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor, as_completed

    context = multiprocessing.get_context("spawn")  # no fork of numba's thread pool
    with ProcessPoolExecutor(max_workers=workers, mp_context=context,
                             initializer=_die_with_parent) as pool:
        futures = [pool.submit(run_cell, cell.id, data, 1) for cell, data in tasks]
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


def _dask(tasks: list[Task], scheduler: str) -> Iterator[CellResult]:
    """Cells as tasks on a Dask distributed cluster (check_scheduler first); results come
    back to this client."""
    from distributed import Client, as_completed

    try:
        client = Client(scheduler, timeout=20)
    except (OSError, TimeoutError) as exc:
        raise MinibotsError(f"--scheduler {scheduler}: cannot connect ({exc})") from None
    with client:
        futures = {client.submit(run_cell, cell.id, data, 1, pure=False,
                                 key=f"minibots-cell-{cell.id}-{_digest(data)}"): cell
                   for cell, data in tasks}
        for future in as_completed(futures):
            try:
                yield future.result()
            except Exception as exc:  # a task that raised or whose workers all died
                yield CellResult(futures[future].id, error=f"{type(exc).__name__}: {exc}")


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
    """What a sweep run did."""

    done: list[str] = field(default_factory=list)      # cells computed now
    skipped: list[str] = field(default_factory=list)   # already complete
    failed: dict[str, str] = field(default_factory=dict)
    rows: list[dict] = field(default_factory=list)


def run_sweep(sweep: Sweep, out: Path, workers: int = 1, scheduler: str | None = None,
              progress: Callable[[str, int, int], None] | None = None) -> SweepReport:
    """Compute every incomplete cell of ``sweep`` into ``out`` and write sweep.csv.

    ``progress(cell_id, runs_done, runs_total)`` is called as cells finish.
    """
    from .config import to_dict

    out = Path(out)
    if scheduler:
        check_scheduler(scheduler)
    check_resume(out, sweep)
    for where in (out, out / "cells", *(cell_dir(out, c) for c in sweep.cells)):
        remove_partials(where)   # temporaries of a sweep killed mid-write
    write_file(out / SWEEP_FILE, f"# profile: {sweep.profile}\n# --set: {sweep.overrides}\n"
                                 f"{sweep.text}")
    report = SweepReport()
    todo: list[Task] = []
    total = sum(c.config.train.runs for c in sweep.cells)
    done_runs = 0
    for cell in sweep.cells:
        if is_complete(out, cell):
            report.skipped.append(cell.id)
            done_runs += cell.config.train.runs
        else:
            todo.append((cell, to_dict(cell.config)))
    if progress:
        progress("", done_runs, total)
    by_id = {cell.id: cell for cell, _ in todo}
    results = _dask(todo, scheduler) if scheduler else _local(todo, workers)
    try:
        for outcome in results if todo else ():
            cell = by_id[outcome.id]
            if record_cell(out, sweep, cell, outcome) is None:
                report.failed[cell.id] = outcome.error
            else:
                report.done.append(cell.id)
                write_table(out, sweep)
            done_runs += cell.config.train.runs
            if progress:
                progress(cell.id, done_runs, total)
    finally:
        report.rows = write_table(out, sweep)
    return report


def describe(sweep: Sweep) -> str:
    """One line per cell: id and swept values (for --dry-run)."""
    lines = [f"{len(sweep.cells)} cells, profile {sweep.profile or '-'}"]
    for cell in sweep.cells:
        lines.append(f"  {cell.id}  ({cell.config.train.runs} runs x "
                     f"{cell.config.train.episodes:,} episodes)")
    return "\n".join(lines)

