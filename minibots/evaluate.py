"""Greedy tests of trained run directories, aggregated into the paper's Table 2.

``load_run`` checks a run directory and rebuilds what the kernels need; ``evaluate_run``
tests every run's tables greedily (epsilon 0, no learning) on fresh episodes and, if
asked, records some of them (``minibots.trajectories``); ``table_row`` / ``per_run_rows``
turn the results into CSV rows, ``table2`` / ``failure_table`` into the terminal and
Markdown tables. No printing here: the CLI prints.

Conventions:

- Test episodes come from the TEST streams of ``minibots.seeding`` (purpose key 1, one
  stream per run, apart from the TRAIN and CURVE streams). The master seed is ``--seed``
  if given, else the run's ``eval.seed``, else its ``train.seed``: by default an
  evaluation on ``eval.episodes`` episodes replays the training's own final test, so
  it reproduces summary.json.
- Rates are percent of test episodes, ``path_length`` is cm, ``path_steps`` moves; the
  path of a run is the mean over its successful episodes of the mean over robots.
- ``_mean`` / ``_std`` are over runs, the std the population one (ddof = 0, as
  summary.json); path statistics are over the runs with at least one success
  (``runs_with_success``), empty when there is none.
"""

from __future__ import annotations

import csv
import io
import math
import os
import zipfile
import zlib
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from . import seeding
from .atomic import check_writable, write_file
from .config import Config, decision_seconds, load_config
from .errors import MinibotsError
from .rules import MOVE_CAUSES
from .rules import REPORTED_CAUSES as CAUSES

REQUIRED_FILES = ("config.yaml", "tables.npz", "summary.json")
RECORDING_FILE = "test_episodes.npz"
RECORDING_VERSION = 1
CAUSE_LABELS = {"collision": "collision", "zone": "zone", "off_board": "off board",
                "other_goal": "other's goal", "step_limit": "step limit"}
# Per-run quantity -> (CSV column stem, scale): rates to percent, paths as they are.
MEASURES = {"success_rate": ("success_rate", 100.0),
            "path_length_cm": ("path_length", 1.0),
            "no_failure_rate": ("no_failure_rate", 100.0),
            "path_steps": ("path_steps", 1.0),
            "truncation_rate": ("truncation_rate", 100.0),
            **{f"{c}_rate": (f"{c}_rate", 100.0) for c in CAUSES}}
PATH_MEASURES = ("path_length_cm", "path_steps")
# The reading switches of spec section 7 (algorithm has its own column).
READINGS = ("reward.step_cost", "train.truncation", "env.move_order", "reward.gradient",
            "env.goal_obstacles", "env.parked_obstacles", "train.discount")
TABLE_COLUMNS = ("scenario", "algorithm", "runs", "test_episodes", "test_seed",
                 *(f"{stem}_{s}" for stem, _ in MEASURES.values() for s in ("mean", "std")),
                 "runs_with_success", "k", "c", "train_episodes")
# Physical motion models (--motion surrogate / ode): over successful episodes, the mean
# over robots of the time to reach the goal (s), and the decisions the episode took (joint
# steps under cell moves); over all episodes, the rates of the failures only cell moves
# have (percent).
MOVE_RATES = tuple(f"{name}_rate" for name, _ in MOVE_CAUSES)
MOTION_MEASURES = ("time_to_goal_s", "decisions") + MOVE_RATES
MOTION_TABLE_COLUMNS = TABLE_COLUMNS + ("motion", "motion_action") + tuple(
    f"{key}_{s}" for key in MOTION_MEASURES for s in ("mean", "std"))
# test_seed is the master seed (--seed) of every run's test, run_test_seed the seed of the
# run's own test stream (summary.json's train_seed is that of its training stream).
PER_RUN_COLUMNS = ("scenario", "algorithm", "run", "test_seed", "run_test_seed",
                   "test_episodes", *(f"{stem}" for stem, _ in MEASURES.values()), "k", "c",
                   "train_episodes")
# Decimals the CSVs keep of each measurement (rates in % 6, paths and times 4: below any
# test's resolution, above float noise); config values (k, c, ...) are written as given.
CSV_DECIMALS = {**{f"{stem}{s}": 6 if stem.endswith("_rate") else 4
                   for stem, _ in MEASURES.values() for s in ("", "_mean", "_std")},
                **{f"{key}_{s}": 6 if key in MOVE_RATES else 4
                   for key in MOTION_MEASURES for s in ("mean", "std")}}
METRICS = {  # --metrics: which reading of success and path the Table 2 view shows
    "strict": (("success_rate", "success (%)"), ("path_length", "path (cm)")),
    "paper": (("no_failure_rate", "no failure (%)"), ("path_steps", "path (moves)")),
}
METRIC_NOTES = {
    "strict": "success = every robot reached its goal; path in cm over successful episodes",
    "paper": "no failure = success or step-limit truncation; path in moves (1 per step) "
             "over successful episodes",
}
ALGORITHM_LABELS = {"double": "Double Q", "double_paper": "Double Q (paper target)",
                    "single": "Single Q"}


@dataclass
class LoadedRun:
    """A checked run directory and what the kernels need to test its tables."""

    path: Path
    config: Config
    q: np.ndarray | None  # (runs, robots, states, tables, 8), tables: A then B
    summary: dict


@dataclass
class Evaluation:
    """Greedy test results of one run directory."""

    run: LoadedRun
    seed: int
    episodes: int
    rows: list[dict]             # per run, rates as fractions (train.stats_to_rows)
    recording: object = None     # trajectories.Recording, if recorded
    motion: str = "grid"         # the motion model the tables were tested under


# ---------------------------------------------------------------- loading

def _reading(config: Config, key: str):
    node = config
    for part in key.split("."):
        node = getattr(node, part)
    return node


def _load_config(path: Path) -> Config:
    try:
        return load_config(path)
    except MinibotsError as exc:
        message = str(exc)
        raise MinibotsError(message if str(path) in message else f"{path}: {message}") from None


def _load_tables(path: Path, config: Config, n_states: int) -> np.ndarray:
    robots = len(config.scenario.goals)
    keys = ("q",) if config.algorithm == "single" else ("q_a", "q_b")
    shape = (config.train.runs, robots, n_states, 8)
    try:
        with np.load(path, allow_pickle=False) as data:
            if not isinstance(data, np.lib.npyio.NpzFile):
                raise ValueError("not an .npz archive")
            found = sorted(data.files)
            if found != sorted(keys):
                raise MinibotsError(
                    f"{path}: arrays {', '.join(found) or 'none'}, expected "
                    f"{', '.join(keys)} for algorithm {config.algorithm}")
            tables = [data[k] for k in keys]
    except MinibotsError:
        raise
    except (OSError, ValueError, EOFError, KeyError, zipfile.BadZipFile, zlib.error) as exc:
        raise MinibotsError(f"{path} is corrupt: {exc}") from None
    for key, table in zip(keys, tables):
        if table.shape != shape:
            raise MinibotsError(f"{path}: {key} has shape {table.shape}, expected {shape} "
                                f"(runs, robots, states, actions) for its config.yaml")
        if table.dtype.kind != "f":
            raise MinibotsError(f"{path}: {key} has dtype {table.dtype}, expected floats")
        if not np.isfinite(table).all():
            raise MinibotsError(f"{path}: {key} has non-finite values")
    dtype = tables[0].dtype if tables[0].dtype in (np.float32, np.float64) else np.float64
    return np.ascontiguousarray(np.stack(tables, axis=3), dtype=dtype)


def load_run(path: str | Path) -> LoadedRun:
    """Check a run directory (files present, complete, this format, readable, shapes
    matching its config) and load it; MinibotsError names the offending file."""
    from .world import build_world_for

    path = Path(path)
    if not path.exists():
        raise MinibotsError(f"run directory {path} does not exist")
    if not path.is_dir():
        raise MinibotsError(f"run directory {path} is not a directory")
    from .rundir import load_summary

    summary = load_summary(path, complete=True) if (path / "summary.json").is_file() else {}
    # A sweep cell assembled from compact results whose tables are not on this machine.
    compact = "compact_results" in summary and not (path / "tables.npz").is_file()
    for name in REQUIRED_FILES:
        if compact and name == "tables.npz":
            continue
        if not (path / name).is_file():
            raise MinibotsError(f"{path / name} is missing: {path} is not a complete run "
                                f"directory (expected {', '.join(REQUIRED_FILES)})")
    config = _load_config(path / "config.yaml")
    try:
        world = build_world_for(config)
    except MinibotsError as exc:
        raise MinibotsError(f"{path / 'config.yaml'}: {exc}") from None
    q = None if compact else _load_tables(path / "tables.npz", config, world.n_states)
    return LoadedRun(path=path, config=config, q=q, summary=summary)


# ---------------------------------------------------------------- testing

def master_test_seed(config: Config, seed: int | None = None) -> int:
    """Master seed of a run directory's test episodes (see the module docstring)."""
    return seeding.final_test_seed(config) if seed is None else seed


def motion_config(config: Config, overrides: list[str] | None) -> Config:
    """A run's config with ``--set`` overrides of its robot: and motion: sections (and
    train.parallel_episodes): how a trained policy is tested, not what it learned."""
    from .config import apply_overrides, from_dict, to_dict

    if not overrides:
        return config
    for text in overrides:
        key = text.partition("=")[0].strip()
        if not (key.startswith(("robot.", "motion.")) or key == "train.parallel_episodes"):
            raise MinibotsError(f"--set {key}: evaluate may change only robot.*, motion.* "
                                f"and train.parallel_episodes (the rest is the trained run's)")
    return from_dict(apply_overrides(to_dict(config), overrides))


def evaluate_run(run: LoadedRun, episodes: int, seed: int | None = None,
                 record: int = 0, motion: str = "grid", progress=None) -> Evaluation:
    """Greedy test of every run of a loaded run directory on ``episodes`` episodes; with
    ``record`` > 0 the same episodes are replayed and the first ``record`` per run kept.
    ``motion`` surrogate / ode tests under that motion model (run.config's robot: and
    motion: sections; no recording), ``progress(done, total[, note])`` after every decision."""
    from .kernels.learning import STAT_COLUMNS
    from .training.grid import evaluate_tables
    from .world import build_rules, build_world_for

    if episodes < 1:
        raise MinibotsError(f"--episodes = {episodes}: expected an integer > 0")
    if record < 0:
        raise MinibotsError(f"--record = {record}: expected an integer >= 0")
    config = run.config
    master = master_test_seed(config, seed)
    if run.q is None:
        return _stored_test(run, episodes, master, motion)
    world, rules = build_world_for(config), build_rules(config)
    runs = run.q.shape[0]
    rng = seeding.states(master, runs, seeding.TEST)
    if motion != "grid":
        from .motion.lockstep import Recorder, evaluate_motion

        recorder = Recorder(runs, run.q.shape[1], min(record, episodes)) if record else None
        rows = evaluate_motion(run.q, config, motion, episodes, rng.copy(), master, progress,
                               recorder)
        return Evaluation(run=run, seed=master, episodes=episodes, rows=rows, motion=motion,
                          recording=None if recorder is None else recorder.arrays())
    rows = evaluate_tables(run.q, world, rules, episodes, rng.copy())
    recording = None
    if record:
        from .trajectories import record_runs

        recording = record_runs(run.q, rng.copy(), world, rules, episodes, record)
        n = recording.stats[:, STAT_COLUMNS.index("episodes")]
        got = [recording.stats[:, STAT_COLUMNS.index(k)] / n for k in ("success", "no_failure")]
        expected = [[r[f"{k}_rate"] for r in rows] for k in ("success", "no_failure")]
        if not np.array_equal(np.array(expected), np.array(got)):
            raise MinibotsError("internal error: the recorded test episodes differ from the "
                                "evaluated ones (minibots.trajectories is out of step with "
                                "the kernels); pass --record 0 to skip recording")
    return Evaluation(run=run, seed=master, episodes=episodes, rows=rows,
                      recording=recording)


def _stored_test(run: LoadedRun, episodes: int, master: int, motion: str) -> Evaluation:
    """The final test a directory without tables (compact results) recorded, when it is
    the test asked for; else why it cannot be run, and how to get the tables back."""
    stored = run.summary["test_episodes"], master_test_seed(run.config)
    if motion != "grid" or (episodes, master) != stored:
        raise MinibotsError(
            f"{run.path} holds compact results without Q tables: it can report only its "
            f"own final test (--episodes {stored[0]}, --seed {stored[1]}, grid motion); "
            f"train a run's tables again with minibots train --config "
            f"{run.path / 'config.yaml'} --runs R --out DIR")
    from .compact import rates

    rows = [rates({k: v for k, v in row.items() if k != "train_seed"})
            for row in run.summary["runs"]]
    return Evaluation(run=run, seed=master, episodes=episodes, rows=rows)


# ---------------------------------------------------------------- aggregation

def _finite(values) -> list[float]:
    return [float(v) for v in values if v is not None and not math.isnan(v)]


def aggregate(rows: list[dict]) -> dict:
    """Mean and population std over runs of every measure, in percent / cm / moves.

    ``rows`` hold per-run fractions and paths as ``train.stats_to_rows`` gives them; a
    path of NaN (a run without success) is left out of the path statistics.
    """
    out = {}
    for key, (stem, scale) in MEASURES.items():
        values = _finite(row[key] * scale for row in rows)
        out[f"{stem}_mean"] = float(np.mean(values)) if values else math.nan
        out[f"{stem}_std"] = float(np.std(values)) if values else math.nan
    out["runs_with_success"] = sum(1 for row in rows if row["success_rate"] > 0)
    return out


def _reading_value(value):
    return str(value).lower() if isinstance(value, bool) else value


def _settings(config: Config) -> dict:
    return {"k": config.reward.k, "c": config.reward.c,
            "train_episodes": config.train.episodes,
            **{key: _reading_value(_reading(config, key)) for key in READINGS}}


def _motion_aggregate(ev: Evaluation) -> dict:
    """motion, its action and the mean / std over runs of the MOTION_MEASURES (physical
    models)."""
    if ev.motion == "grid":
        return {}
    out = {"motion": ev.motion, "motion_action": ev.run.config.motion.action}
    for key in MOTION_MEASURES:
        scale = 100.0 if key in MOVE_RATES else 1.0
        values = _finite(row[key] * scale for row in ev.rows)
        out[f"{key}_mean"] = float(np.mean(values)) if values else math.nan
        out[f"{key}_std"] = float(np.std(values)) if values else math.nan
    return out


def table_row(ev: Evaluation) -> dict:
    """The Table 2 CSV row of one run directory (every reading switch included)."""
    c = ev.run.config
    return {"scenario": c.scenario.name, "algorithm": c.algorithm, "runs": len(ev.rows),
            "test_episodes": ev.episodes, "test_seed": ev.seed, **aggregate(ev.rows),
            **_motion_aggregate(ev), **_settings(c), "run_dir": str(ev.run.path)}


def per_run_rows(ev: Evaluation) -> list[dict]:
    """One CSV row per run of a run directory, in percent / cm / moves."""
    c = ev.run.config
    out = []
    for row in ev.rows:
        out.append({"scenario": c.scenario.name, "algorithm": c.algorithm, "run": row["run"],
                    "test_seed": ev.seed,
                    "run_test_seed": seeding.run_seed(ev.seed, row["run"], seeding.TEST),
                    "test_episodes": ev.episodes,
                    **{stem: row[key] * scale for key, (stem, scale) in MEASURES.items()},
                    **_settings(c), "run_dir": str(ev.run.path)})
    return out


def columns(rows: list[dict], fixed: tuple[str, ...]) -> list[str]:
    """CSV columns: the fixed ones, the reading switches that differ from their defaults
    in some row, then run_dir."""
    defaults = Config()
    differing = [key for key in READINGS
                 if any(row[key] != _reading_value(_reading(defaults, key)) for row in rows)]
    return [*fixed, *differing, "run_dir"]


def _cell(column: str, value):
    if isinstance(value, (float, np.floating)):
        if math.isnan(value):
            return ""
        digits = CSV_DECIMALS.get(column)
        return repr(float(value) if digits is None else round(float(value), digits))
    if isinstance(value, np.integer):
        return int(value)
    return value


def csv_text(rows: list[dict], fixed: tuple[str, ...] = TABLE_COLUMNS) -> str:
    """Rows as CSV text (NaN as an empty cell, measurements rounded to CSV_DECIMALS)."""
    fields = columns(rows, fixed)
    buffer = io.StringIO()
    writer = csv.DictWriter(buffer, fieldnames=fields, extrasaction="ignore",
                            lineterminator="\n")
    writer.writeheader()
    for row in rows:
        writer.writerow({k: _cell(k, v) for k, v in row.items()})
    return buffer.getvalue()


# ---------------------------------------------------------------- the Table 2 view

def _pm(mean: float, std: float, digits: int) -> str:
    if mean is None or math.isnan(mean):
        return "-"
    return f"{mean:.{digits}f} ± {std:.{digits}f}"


def _labels(rows: list[dict]) -> list[str]:
    """Row label per table row: the scenario; where a scenario has two rows of one
    algorithm, each of its rows adds its training budget, or its run directory if the
    budgets do not tell them apart."""
    by_scenario: dict[str, list[dict]] = {}
    for row in rows:
        by_scenario.setdefault(row["scenario"], []).append(row)
    labels = []
    for row in rows:
        same = by_scenario[row["scenario"]]
        if len({r["algorithm"] for r in same}) == len(same):
            labels.append(row["scenario"])
        elif len({(r["algorithm"], r["train_episodes"]) for r in same}) == len(same):
            labels.append(f"{row['scenario']} ({row['train_episodes']:,} episodes)")
        else:
            labels.append(f"{row['scenario']} ({row['run_dir']})")
    return labels


def table2(rows: list[dict], metrics: str = "strict") -> tuple[list[str], list[list[str]]]:
    """Header and body of the Table 2 view: one row per scenario, for each algorithm
    given (Double Q first, Single Q last) the chosen reading of success and path."""
    if metrics not in METRICS:
        raise MinibotsError(f"--metrics = {metrics!r}: expected strict or paper")
    algorithms = [a for a in ALGORITHM_LABELS if any(r["algorithm"] == a for r in rows)]
    labels = _labels(rows)
    order: list[str] = []
    cells: dict[tuple[str, str], dict] = {}
    for label, row in zip(labels, rows):
        if label not in order:
            order.append(label)
        cells[(label, row["algorithm"])] = row
    (rate, rate_label), (path, path_label) = METRICS[metrics]
    header = ["scenario"] + [f"{ALGORITHM_LABELS[a]} {name}" for a in algorithms
                             for name in (rate_label, path_label)]
    body = []
    for label in order:
        line = [label]
        for a in algorithms:
            row = cells.get((label, a))
            if row is None:
                line += ["", ""]
            else:
                line += [_pm(row[f"{rate}_mean"], row[f"{rate}_std"], 1),
                         _pm(row[f"{path}_mean"], row[f"{path}_std"], 2)]
        body.append(line)
    return header, body


def failure_table(rows: list[dict]) -> tuple[list[str], list[list[str]]]:
    """Header and body of the failure breakdown: per run directory its budget and the mean
    over runs of each cause's share of test episodes (%)."""
    header = ["scenario", "algorithm", "runs", "train episodes", "test episodes", "success",
              *(CAUSE_LABELS[c] for c in CAUSES)]
    body = []
    for label, row in zip(_labels(rows), rows):
        body.append([label, row["algorithm"], str(row["runs"]),
                     f"{row['train_episodes']:,}", str(row["test_episodes"]),
                     f"{row['success_rate_mean']:.1f}",
                     *(f"{row[f'{c}_rate_mean']:.1f}" for c in CAUSES)])
    return header, body


def render_text(header: list[str], body: list[list[str]]) -> str:
    widths = [max(len(r[i]) for r in [header] + body) for i in range(len(header))]
    lines = ["  ".join(cell.ljust(w) for cell, w in zip(r, widths)).rstrip()
             for r in [header] + body]
    return "\n".join(lines)


def render_markdown(header: list[str], body: list[list[str]]) -> str:
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(cell or " " for cell in r) + " |" for r in body]
    return "\n".join(lines)


def report(rows: list[dict], metrics: str = "strict", markdown: bool = False) -> str:
    """Both tables with their captions, as plain text or Markdown."""
    render = render_markdown if markdown else render_text
    episodes = sorted({r["test_episodes"] for r in rows})
    caption = (f"Table 2 ({metrics} reading: {METRIC_NOTES[metrics]}); mean ± std "
               f"(population) over runs, {'/'.join(map(str, episodes))} greedy test "
               f"episodes per run")
    failures = ("Test episodes by outcome (% of episodes, mean over runs; step limit = "
                "truncated; an episode can fail for several causes at once)")
    if markdown:
        caption, failures = f"**{caption}**", f"**{failures}**"
    return "\n\n".join([caption, render(*table2(rows, metrics)), failures,
                        render(*failure_table(rows))]) + "\n"


# ---------------------------------------------------------------- writing

def check_output(path: Path, option: str, overwrite: bool) -> None:
    """A file path that can be written: not a directory, not an existing file unless
    overwrite, below a writable directory (missing parents are created when writing)."""
    path = Path(path)
    if path.is_dir():
        raise MinibotsError(f"{option} {path} is a directory; expected a file name")
    if path.exists() and not overwrite:
        raise MinibotsError(f"{option} {path} exists; pass --overwrite to replace it")
    check_writable(path)


def recording_file(motion: str = "grid") -> str:
    """Name of the recorded test episodes in a run directory: test_episodes.npz on grid,
    test_episodes_<motion>.npz under a physical motion model."""
    return RECORDING_FILE if motion == "grid" else f"test_episodes_{motion}.npz"


def recording_arrays(ev: Evaluation) -> dict[str, np.ndarray]:
    """The test_episodes.npz arrays: the recording, the board geometry and provenance."""
    from .rules import BODY_DIAMETER_CM, ZONE
    from .rules import CAUSES as CAUSE_BITS
    from .world import build_world_for

    rec, c = ev.recording, ev.run.config
    if ev.motion != "grid":  # lockstep.Recorder arrays: centres (cm) once per decision
        import types

        runs, recorded, robots = rec["robot_flags"].shape
        successes = ((rec["flags"] == 0) & (rec["arrival"] >= 0).all(axis=2)).sum(axis=1)
        rec = types.SimpleNamespace(**rec, neighbour_sum=np.zeros((runs, robots, 10)),
                                    neighbour_count=np.zeros((runs, robots, 10), np.int64),
                                    stats=np.stack([np.zeros(runs), successes], axis=1))
    world = build_world_for(c)
    robots, size = world.cell.shape[0], world.size
    starts = np.zeros((robots, size, size), bool)
    for i in range(robots):
        cells = world.start_cells[i, :world.start_count[i]]
        starts[i, cells // size, cells % size] = True
    return {
        "format_version": np.int64(RECORDING_VERSION),
        "scenario": np.str_(c.scenario.name), "algorithm": np.str_(c.algorithm),
        "test_seed": np.int64(ev.seed), "test_episodes": np.int64(ev.episodes),
        "board_cm": np.int64(c.scenario.board_cm),
        "body_diameter_cm": np.float64(BODY_DIAMETER_CM),
        "zone": world.cell[0] == ZONE,
        "goals": np.stack([world.goal_x, world.goal_y], axis=1),
        "starts": starts,
        "xs": rec.xs, "ys": rec.ys, "rewards": rec.rewards, "steps": rec.steps,
        "flags": rec.flags, "robot_flags": rec.robot_flags, "arrival": rec.arrival,
        "causes": np.array([name for name, _ in CAUSE_BITS]),
        "cause_bits": np.array([bit for _, bit in CAUSE_BITS], np.int64),
        "neighbour_sum": rec.neighbour_sum, "neighbour_count": rec.neighbour_count,
        "successes": rec.stats[:, 1].astype(np.int64),
        "motion": np.str_(ev.motion),
        **({} if ev.motion == "grid" else {"decision_s": np.float64(decision_seconds(c))}),
    }


def write_recording(ev: Evaluation) -> Path:
    """Write DIR/test_episodes.npz of an evaluation with a recording; returns its path."""
    path = ev.run.path / recording_file(ev.motion)
    buffer = io.BytesIO()
    np.savez_compressed(buffer, **recording_arrays(ev))
    write_file(path, buffer.getvalue())
    return path


def check_request(run_dirs: list[Path], episodes: int = 1000, seed: int | None = None,
                  record: int = 0, motion: str = "grid", overrides: list[str] | None = None,
                  overwrite: bool = True) -> None:
    """Refuse bad options and run directories before any test: every directory complete
    and readable, the overrides allowed, and with ``record`` its recording writable and,
    unless ``overwrite``, not there yet."""
    from .motion.lockstep import PHYSICAL_MODELS

    if motion not in ("grid",) + PHYSICAL_MODELS:
        raise MinibotsError(f"--motion = {motion!r}: expected grid, surrogate or ode")
    if not run_dirs:
        raise MinibotsError("no run directory given: pass --run DIR (repeatable)")
    seen = set()
    for d in run_dirs:
        key = Path(d).resolve()
        if key in seen:
            raise MinibotsError(f"--run {d} is given twice")
        seen.add(key)
    if episodes < 1:
        raise MinibotsError(f"--episodes = {episodes}: expected an integer > 0")
    if record < 0:
        raise MinibotsError(f"--record = {record}: expected an integer >= 0")
    if seed is not None and seed < 0:
        raise MinibotsError(f"--seed = {seed}: expected an integer >= 0")
    for d in run_dirs:  # check them all; keep one directory's tables in memory at a time
        run = load_run(d)
        motion_config(run.config, overrides)
        recording = run.path / recording_file(motion)
        if run.q is None:    # compact results: tested and recorded already, nothing written
            continue
        if record and not os.access(run.path, os.W_OK):
            raise MinibotsError(f"cannot write {recording}: {run.path} is not writable "
                                f"(pass --record 0 to skip recording)")
        if record and recording.exists() and not overwrite:
            raise MinibotsError(f"{recording} exists; pass --overwrite to replace it (or "
                                f"--record 0 to keep it)")
        del run


def run_tests(run_dirs: list[Path], episodes: int = 1000, seed: int | None = None,
              record: int = 0, motion: str = "grid", overrides: list[str] | None = None,
              progress=None) -> list[Evaluation]:
    """Load and test each run directory (checked by check_request) in turn; the results
    keep no tables. progress(done, total) counts the test episodes of all directories."""
    results = []
    for k, d in enumerate(run_dirs):
        run = load_run(d)
        run.config = motion_config(run.config, overrides)
        note = None if progress is None else (
            lambda done, total, *note, k=k: progress(k * total + done, len(run_dirs) * total,
                                                     *note))
        result = evaluate_run(run, episodes, seed, record, motion, note)
        result.run.q = None  # the tables are no longer needed
        results.append(result)
    return results


def evaluate(run_dirs: list[Path], episodes: int = 1000, seed: int | None = None,
             record: int = 0, motion: str = "grid", overrides: list[str] | None = None,
             progress=None) -> list[Evaluation]:
    """Check every run directory first (so a bad one fails before any test), then test
    them: ``motion`` and ``overrides`` (of robot.* / motion.* keys) as in evaluate_run /
    motion_config, ``progress`` as in run_tests."""
    check_request(run_dirs, episodes, seed, record, motion, overrides)
    return run_tests(run_dirs, episodes, seed, record, motion, overrides, progress)
