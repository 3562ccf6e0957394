"""The paper's Table 2 from greedy test results: its CSV rows (one per run directory, or
one per run), their CSV text, and the terminal and Markdown views with their captions.

Conventions:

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
from typing import TYPE_CHECKING

import numpy as np

from . import seeding
from .config import Config
from .errors import MinibotsError
from .models import family
from .report import plus_minus
from .rules import MOVE_CAUSES
from .rules import REPORTED_CAUSES as CAUSES

if TYPE_CHECKING:   # a type here; the rows are built from evaluate's results
    from .evaluate import Evaluation

CAUSE_LABELS = {"collision": "collision", "zone": "zone", "off_board": "off board",
                "other_goal": "other's goal", "step_limit": "step limit"}
# Per-run quantity -> (CSV column stem, scale): rates to percent, paths as they are.
MEASURES = {"success_rate": ("success_rate", 100.0),
            "path_length_cm": ("path_length", 1.0),
            "no_failure_rate": ("no_failure_rate", 100.0),
            "path_steps": ("path_steps", 1.0),
            "truncation_rate": ("truncation_rate", 100.0),
            **{f"{c}_rate": (f"{c}_rate", 100.0) for c in CAUSES},
            **{"robot_success_rate": ("robot_success_rate", 100.0),
               "joint_steps": ("joint_steps", 1.0), "all_path_steps": ("all_path_steps", 1.0)}}
# The metric readings (method.md section 8): tests of this version have them; compact results
# of older ones do not, and a CSV shows their columns only when some row has a value.
METRIC_READINGS = ("robot_success_rate", "joint_steps", "all_path_steps")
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
    "robots": (("robot_success_rate", "robots at goal (%)"),
               ("all_path_steps", "path, all robots (moves)")),
    "joint": (("no_failure_rate", "no failure (%)"), ("joint_steps", "path (joint steps)")),
}
METRIC_NOTES = {
    "strict": "success = every robot reached its goal; path in cm over successful episodes",
    "paper": "no failure = success or step-limit truncation; path in moves (1 per step) "
             "over successful episodes",
    "robots": "robots at goal = share of all robots that reached their goal; path in moves, "
              "the mean over every robot of every episode",
    "joint": "no failure as in the paper reading; path = the episode's joint steps (its "
             "slowest robot's moves) over successful episodes",
}
METRIC_NAMES = ", ".join(METRICS)
ALGORITHM_LABELS = {"double": "Double Q", "double_paper": "Double Q (paper target)",
                    "single": "Single Q"}


# ---------------------------------------------------------------- aggregation

def _reading(config: Config, key: str):
    node = config
    for part in key.split("."):
        node = getattr(node, part)
    return node


def _finite(values) -> list[float]:
    return [float(v) for v in values if v is not None and not math.isnan(v)]


def aggregate(rows: list[dict]) -> dict:
    """Mean and population std over runs of every measure, in percent / cm / moves.

    ``rows`` hold per-run fractions and paths as ``train.stats_to_rows`` gives them; a
    path of NaN (a run without success) is left out of the path statistics, and a metric
    reading that some row lacks (compact results older than it) is NaN.
    """
    out = {}
    for key, (stem, scale) in MEASURES.items():
        if not all(key in row for row in rows):   # a metric reading some runs lack
            out[f"{stem}_mean"] = out[f"{stem}_std"] = math.nan
            continue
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


def motion_aggregate(rows: list[dict]) -> dict:
    """Mean and population std over runs of the MOTION_MEASURES (rates in percent) of a
    physical motion model's test rows."""
    out = {}
    for key in MOTION_MEASURES:
        scale = 100.0 if key in MOVE_RATES else 1.0
        values = _finite(row[key] * scale for row in rows)
        out[f"{key}_mean"] = float(np.mean(values)) if values else math.nan
        out[f"{key}_std"] = float(np.std(values)) if values else math.nan
    return out


def _motion_aggregate(ev: Evaluation) -> dict:
    """motion, its action and motion_aggregate (physical models)."""
    if not family(ev.motion).motion_measures:
        return {}
    return {"motion": ev.motion, "motion_action": ev.run.config.motion.action,
            **motion_aggregate(ev.rows)}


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
                    **{stem: row.get(key, math.nan) * scale
                       for key, (stem, scale) in MEASURES.items()},
                    **_settings(c), "run_dir": str(ev.run.path)})
    return out


# ---------------------------------------------------------------- CSV

def columns(rows: list[dict], fixed: tuple[str, ...]) -> list[str]:
    """CSV columns: the fixed ones (a metric reading's only if some row has a value), the
    reading switches that differ from their defaults in some row, then run_dir."""
    fixed = tuple(c for c in fixed if not c.startswith(METRIC_READINGS) or any(
        not (isinstance(row.get(c), float) and math.isnan(row[c])) for row in rows))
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


def check_metrics(metrics: str) -> None:
    """--metrics: one of the METRICS readings."""
    if metrics not in METRICS:
        raise MinibotsError(f"--metrics = {metrics!r}: expected one of {METRIC_NAMES}")


def table2(rows: list[dict], metrics: str = "strict") -> tuple[list[str], list[list[str]]]:
    """Header and body of the Table 2 view: one row per scenario, for each algorithm
    given (Double Q first, Single Q last) the chosen reading of success and path."""
    check_metrics(metrics)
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
                line += [plus_minus(row[f"{rate}_mean"], row[f"{rate}_std"], 1),
                         plus_minus(row[f"{path}_mean"], row[f"{path}_std"], 2)]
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


def motion_line(row: dict) -> str:
    """What a physical motion model adds to the report, for one run directory's row."""
    cells = row["motion_action"] == "cell"
    line = f"{row['scenario']} on {row['motion']} ({'cell moves' if cells else 'held headings'})"
    if math.isnan(row["time_to_goal_s_mean"]):
        line += ": no successful episode"
    else:
        line += (f": time to goal {row['time_to_goal_s_mean']:.1f} ± "
                 f"{row['time_to_goal_s_std']:.1f} s, {row['decisions_mean']:.1f} ± "
                 f"{row['decisions_std']:.1f} {'joint steps' if cells else 'decisions'} "
                 f"(successful episodes)")
    if cells:
        line += ("; failed in the move: " + ", ".join(
            f"{key.removesuffix('_rate').replace('_', ' ')} {row[key + '_mean']:.1f} %"
            for key in MOVE_RATES))
    return line + "\n"
