"""Scenario f at the paper's budget, reading by reading, and the metric readings of all 12
Table 2 cells, from the committed compact results alone.

    python experiments/readings_paper_table.py [--readme]
    python experiments/readings_paper_table.py --best-sweep

Writes experiments/results/paper/readings.md (with --readme also the README's blocks
between their markers). The readings: Table 2's f cells (defaults, and parked robots ignored:
table2_unparked), then every cell of experiments/results/paper/readings (readings_paper.yaml).
Each is shown in the paper's metrics (no failure %, path in moves) beside the paper's f
numbers, with the strict success and the failures that make the gap. The metric readings
(experiments/results/paper/metric_readings, from metric_readings.py) count success per robot
and the path as joint steps or over every robot of every episode; for each, the distance to
the paper over the 12 cells. The best reading is the one whose worse f cell is nearest the
paper in units of the target, 1 point of no failure and 5 % of path; once every reading
is complete, --best-sweep writes experiments/table2_best_reading.yaml, Table 2's a-e in
that reading (results in experiments/results/paper/best_reading), and readings.md and the
README compare it with the defaults over all 12 cells.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import yaml

from paper_table import PAPER
from readme_block import write_block
from shortest_paths import table as shortest_table
import script_args

HERE = Path(__file__).resolve().parent
RESULTS = HERE / "results" / "paper"
OUT = RESULTS / "readings.md"
BEST_SWEEP = HERE / "table2_best_reading.yaml"
BEST_CELLS = RESULTS / "best_reading" / "cells"
TARGET = (1.0, 5.0)   # within 1 point of no failure and 5 % of path: "close to the paper"
RUNS = {"double": 10, "single": 20}     # runs per reading cell (readings_paper.yaml)
LABELS = {"double": "Double Q", "single": "Single Q"}
# metric reading -> (success key, path key): the paper's metrics and the alternatives
METRIC_READINGS = {
    "paper (no failure, moves of successful episodes)": ("no_failure_rate", "path_steps"),
    "success per robot, moves of successful episodes": ("robot_success_rate", "path_steps"),
    "no failure, joint steps": ("no_failure_rate", "joint_steps"),
    "success per robot, every robot's moves": ("robot_success_rate", "all_path_steps"),
    "strict success, moves of successful episodes": ("success_rate", "path_steps"),
}


def paper(scenario: str, algorithm: str) -> tuple[float, float]:
    """The paper's (success %, path) of a Table 2 cell."""
    k = 0 if algorithm == "double" else 2
    return PAPER[scenario][k], PAPER[scenario][k + 1]


def tests(runs_dir: Path) -> list[dict]:
    return [json.loads(p.read_text())["test"] for p in sorted(runs_dir.glob("run-*.json"))]


def mean(rows: list[dict], key: str, scale: float = 1.0) -> float:
    values = [r[key] * scale for r in rows if r.get(key) is not None]
    return float(np.mean(values)) if values else float("nan")


def reading_name(cell: Path) -> tuple[str, str, dict]:
    """(reading, algorithm, config keys) of a readings cell, from its id."""
    parts = [p.split("=", 1) for p in cell.name.split(",")]
    algorithm = next(v for k, v in parts if k == "algorithm")
    keys = {k: yaml.safe_load(v) for k, v in parts if k != "algorithm"}
    reading = ", ".join(f"{k}: {v}" for k, v in parts if k != "algorithm")
    return reading, algorithm, keys


def reading_cells() -> list[tuple[str, str, dict, Path]]:
    """(reading, algorithm, config keys, runs directory) of every f reading cell."""
    cells = [("defaults (Table 2)", a, {}, RESULTS / "table2" / "cells" /
              f"algorithm={a},scenario=f" / "runs") for a in RUNS]
    cells += [("env.parked_obstacles: false (Table 2, unparked)", a,
               {"env.parked_obstacles": False},
               RESULTS / "table2_unparked" / "cells" / f"algorithm={a},scenario=f" / "runs")
              for a in RUNS]
    root = RESULTS / "readings" / "cells"
    if root.is_dir():
        for cell in sorted(root.iterdir()):
            reading, algorithm, keys = reading_name(cell)
            cells.append((reading, algorithm, keys, cell / "runs"))
    return cells


def wanted_runs(reading: str, algorithm: str) -> int:
    return 20 if "Table 2" in reading else RUNS[algorithm]


def distance(rows: list[dict], scenario: str, algorithm: str) -> tuple[float, float]:
    """(points of no failure, % of path) from the paper's cell, in the paper's metrics."""
    p_ok, p_path = paper(scenario, algorithm)
    ok, path = mean(rows, "no_failure_rate", 100), mean(rows, "path_steps")
    return ok - p_ok, 100 * (path - p_path) / p_path


def worst_distance(distances: list[tuple[float, float]]) -> float:
    """The largest distance over cells and both metrics, in units of TARGET (<= 1: every
    cell within 1 point and 5 % of the paper)."""
    return max(max(abs(points) / TARGET[0], abs(percent) / TARGET[1])
               for points, percent in distances)


def best_reading() -> tuple[str, dict, dict[str, list[dict]], float] | None:
    """(reading, config keys, f's final tests by algorithm, worst distance) of the reading
    nearest the paper on f; None while some reading lacks runs."""
    readings: dict[str, tuple[dict, dict[str, list[dict]]]] = {}
    for reading, algorithm, keys, runs_dir in reading_cells():
        rows = tests(runs_dir)
        if len(rows) < wanted_runs(reading, algorithm):
            return None
        readings.setdefault(reading, (keys, {}))[1][algorithm] = rows
    scored = {reading: worst_distance([distance(rows[a], "f", a) for a in RUNS])
              for reading, (_, rows) in readings.items()}
    reading = min(scored, key=scored.get)
    return reading, readings[reading][0], readings[reading][1], scored[reading]


def readings_table(only_done: bool = False) -> str:
    """One row per reading and algorithm (only those with runs, if ``only_done``)."""
    lines = ["| reading | algorithm | runs | no failure (%) | path (moves) | distance to the "
             "paper: points / % | success (%) | step limit (%) | collision (%) |",
             "|---|---|---|---|---|---|---|---|---|"]
    for reading, algorithm, _, runs_dir in reading_cells():
        rows = tests(runs_dir)
        want = wanted_runs(reading, algorithm)
        if not rows:
            if not only_done:
                lines.append(f"| {reading} | {LABELS[algorithm]} | 0 of {want} | | | | | | |")
            continue
        ok, path = mean(rows, "no_failure_rate", 100), mean(rows, "path_steps")
        points, percent = distance(rows, "f", algorithm)
        count = str(len(rows)) if len(rows) >= want else f"**{len(rows)} of {want}**"
        lines.append(
            f"| {reading} | {LABELS[algorithm]} | {count} | {ok:.1f} | {path:.2f} | "
            f"{points:+.1f} / {percent:+.1f} % | "
            f"{mean(rows, 'success_rate', 100):.1f} | {mean(rows, 'step_limit_rate', 100):.1f} | "
            f"{mean(rows, 'collision_rate', 100):.1f} |")
    return "\n".join(lines) + "\n"


def metric_table() -> str:
    """Per metric reading: f's two cells and the mean distance to the paper over the cells
    whose 20 runs carry its keys (the compact Table 2 results carry the paper's and the
    strict metrics; metric_readings.py's files all of them)."""
    cells = {}
    for scenario in PAPER:
        for algorithm in RUNS:
            cell = f"algorithm={algorithm},scenario={scenario}"
            measured = tests(RESULTS / "metric_readings" / cell)
            cells[(scenario, algorithm)] = (measured if len(measured) == 20 else
                                            tests(RESULTS / "table2" / "cells" / cell / "runs"))
    lines = ["| metric reading | f Double Q (paper 97.77 / 32.15) | f Single Q (paper 96.97 / "
             "33.71) | mean distance to the paper: points / % (cells) |", "|---|---|---|---|"]
    for name, keys in METRIC_READINGS.items():
        have = {k: rows for k, rows in cells.items()
                if len(rows) == 20 and all(key in rows[0] for key in keys)}
        line = [name]
        for algorithm in RUNS:
            rows = have.get(("f", algorithm))
            line.append("-" if rows is None else
                        f"{mean(rows, keys[0], 100):.2f} / {mean(rows, keys[1]):.2f}")
        d_ok, d_path = [], []
        for (scenario, algorithm), rows in have.items():
            p_ok, p_path = paper(scenario, algorithm)
            d_ok.append(abs(mean(rows, keys[0], 100) - p_ok))
            d_path.append(abs(mean(rows, keys[1]) - p_path) / p_path * 100)
        line.append(f"{np.mean(d_ok):.2f} / {np.mean(d_path):.1f} % ({len(have)})"
                    if have else "- (0)")
        lines.append("| " + " | ".join(line) + " |")
    return "\n".join(lines) + "\n"


def best_table() -> str:
    """Table 2's 12 cells in the defaults and in the best reading, each with its distance
    to the paper, and the mean absolute distances over the cells."""
    best = best_reading()
    if best is None:
        return "(not yet: some f reading still lacks runs)\n"
    reading, keys, f_rows, score = best
    lines = [f"Best reading on f: **{reading or 'the defaults'}** (worse f cell "
             f"{score:.2f} x the target of 1 point and 5 %).", "",
             "| cell | paper | defaults | distance | best reading | distance |",
             "|---|---|---|---|---|---|"]
    far = {"defaults": [], "best": []}
    for scenario in PAPER:
        for algorithm in RUNS:
            cell = f"algorithm={algorithm},scenario={scenario}"
            default = tests(RESULTS / "table2" / "cells" / cell / "runs")
            rows = (f_rows[algorithm] if scenario == "f" else default if not keys
                    else tests(BEST_CELLS / cell / "runs"))
            p_ok, p_path = paper(scenario, algorithm)
            line = [f"{scenario} {LABELS[algorithm]}", f"{p_ok:.2f} / {p_path:.2f}"]
            want = {"defaults": 20, "best": len(f_rows[algorithm]) if scenario == "f" else 20}
            for name, got in (("defaults", default), ("best", rows)):
                if len(got) < want[name]:
                    line += [f"{len(got)} of {want[name]} runs", ""]
                    continue
                points, percent = distance(got, scenario, algorithm)
                far[name].append((abs(points), abs(percent)))
                line += [f"{mean(got, 'no_failure_rate', 100):.2f} / "
                         f"{mean(got, 'path_steps'):.2f}", f"{points:+.2f} / {percent:+.1f} %"]
            lines.append("| " + " | ".join(line) + " |")
    summary = ["mean absolute distance (cells)", ""]
    for name in far:
        values = np.array(far[name]).reshape(-1, 2)
        summary += ["", f"{values[:, 0].mean():.2f} / {values[:, 1].mean():.1f} % "
                        f"({len(values)})" if len(values) else "-"]
    lines.append("| " + " | ".join(summary) + " |")
    return "\n".join(lines) + "\n"


def write_best_sweep() -> None:
    """experiments/table2_best_reading.yaml: Table 2's a-e in the best f reading."""
    best = best_reading()
    if best is None:
        raise SystemExit("some f reading still lacks runs: no best reading yet")
    reading, keys, _, score = best
    if not keys:
        raise SystemExit("the defaults are the best reading: Table 2 is its a-e already")
    table2 = yaml.safe_load((HERE / "table2.yaml").read_text())
    sweep = {"base": table2["base"], "set": keys, "cells": table2["cells"],
             "grid": {"scenario": [s for s in PAPER if s != "f"]},
             "profiles": table2["profiles"]}
    text = (f"# Table 2's scenarios a-e in the f reading nearest the paper:\n"
            f"#   {reading} (worse f cell {score:.2f} x the target of 1 point and 5 %)\n"
            f"# written from the f readings by\n"
            f"#   python experiments/readings_paper_table.py --best-sweep\n"
            f"#   minibots sweep --config experiments/table2_best_reading.yaml \\\n"
            f"#       --out experiments/results/paper/best_reading --profile paper\n"
            + yaml.safe_dump(sweep, sort_keys=False, default_flow_style=None, width=88))
    if BEST_SWEEP.exists() and BEST_SWEEP.read_text() != text:
        raise SystemExit(f"{BEST_SWEEP} exists for another reading; remove it to write "
                         f"the one for {reading}")
    BEST_SWEEP.write_text(text)
    print(f"wrote {BEST_SWEEP}: {reading}")


def paths() -> dict[tuple[str, str], float]:
    """Table 2's mean path in moves per (scenario, algorithm), defaults."""
    return {(scenario, algorithm): mean(tests(RESULTS / "table2" / "cells" /
                                              f"algorithm={algorithm},scenario={scenario}" /
                                              "runs"), "path_steps")
            for scenario in PAPER for algorithm in RUNS}


def document(best: str) -> str:
    """readings.md, with ``best`` (best_table) as its best-reading section."""
    config = yaml.safe_load((HERE / "readings_paper.yaml").read_text())
    profile = config["profiles"]["paper"]["set"]
    return (f"# Scenario f at the paper's budget, reading by reading\n\n"
            f"From the committed compact results: `python experiments/readings_paper_table.py`. "
            f"Double Q {profile['train.runs']} runs x {profile['train.episodes']:,} episodes, "
            f"single Q 20 runs x 5,000,000 (Table 2's cells: 20 runs each), 1000 greedy test "
            f"episodes per run; means over runs. The paper: double Q 97.77 % / 32.15, single "
            f"Q 96.97 % / 33.71 (no failure, path).\n\n## The readings\n\n"
            f"{readings_table()}\n## The metric readings (all 12 cells of Table 2)\n\n"
            f"Success / path of f's cells under each way of counting, and the mean absolute "
            f"distance to the paper's 12 cells.\n\n{metric_table()}\n"
            f"## The best reading on all 12 cells\n\nNo failure (%) / path (moves), means over "
            f"runs, and the distance to the paper in points / %.\n\n{best}\n"
            f"## Table 2's paths against a lone robot's shortest path\n\nThe fewest moves "
            f"from start to goal of a robot alone on the board (around the zone and the "
            f"other goals; experiments/shortest_paths.py), a lower bound, beside the paper's "
            f"and minibots' (defaults) mean path in moves.\n\n{shortest_table(paths(), paper)}")


def main() -> None:
    parser = script_args.parser(__doc__)
    parser.add_argument("--readme", action="store_true",
                        help="also rewrite the README's readings blocks")
    parser.add_argument("--best-sweep", action="store_true",
                        help="instead: write the sweep file of Table 2's a-e in the best f "
                             "reading (experiments/table2_best_reading.yaml)")
    args = parser.parse_args()
    if args.best_sweep:
        write_best_sweep()
        return
    best = best_table()
    OUT.write_text(document(best))
    if args.readme:
        write_block("readings-paper", readings_table(only_done=True))
        write_block("best-reading", best)
    print(f"wrote {OUT}")


if __name__ == "__main__":
    main()
