"""Scenario f at the paper's budget, reading by reading, and the metric readings of all 12
Table 2 cells, from the committed compact results alone.

    python experiments/readings_paper_table.py [--readme]

Writes experiments/results/paper/readings.md (with --readme also the README's block
between its markers). The readings: Table 2's f cells (defaults, and parked robots ignored:
table2_unparked), then every cell of experiments/results/paper/readings (readings_paper.yaml).
Each is shown in the paper's metrics (no failure %, path in moves) beside the paper's f
numbers, with the strict success and the failures that make the gap. The metric readings
(experiments/results/paper/metric_readings, from metric_readings.py) count success per robot
and the path as joint steps or over every robot of every episode; for each, the distance to
the paper over the 12 cells.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np
import yaml

from paper_table import PAPER

HERE = Path(__file__).resolve().parent
RESULTS = HERE / "results" / "paper"
OUT = RESULTS / "readings.md"
README = HERE.parent / "README.md"
BEGIN, END = ("<!-- readings-paper (experiments/readings_paper_table.py) -->\n",
              "<!-- /readings-paper -->")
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


def reading_name(cell: Path) -> tuple[str, str]:
    """(reading, algorithm) of a readings cell, from its id."""
    parts = cell.name.split(",")
    algorithm = next(p for p in parts if p.startswith("algorithm=")).split("=")[1]
    reading = ", ".join(p.replace("=", ": ") for p in parts if not p.startswith("algorithm="))
    return reading, algorithm


def reading_cells() -> list[tuple[str, str, Path]]:
    cells = [("defaults (Table 2)", a, RESULTS / "table2" / "cells" /
              f"algorithm={a},scenario=f" / "runs") for a in RUNS]
    cells += [("env.parked_obstacles: false (Table 2, unparked)", a,
               RESULTS / "table2_unparked" / "cells" / f"algorithm={a},scenario=f" / "runs")
              for a in RUNS]
    root = RESULTS / "readings" / "cells"
    if root.is_dir():
        for cell in sorted(root.iterdir()):
            reading, algorithm = reading_name(cell)
            cells.append((reading, algorithm, cell / "runs"))
    return cells


def readings_table(only_done: bool = False) -> str:
    """One row per reading and algorithm (only those with runs, if ``only_done``)."""
    lines = ["| reading | algorithm | runs | no failure (%) | path (moves) | distance to the "
             "paper: points / % | success (%) | step limit (%) | collision (%) |",
             "|---|---|---|---|---|---|---|---|---|"]
    for reading, algorithm, runs_dir in reading_cells():
        rows = tests(runs_dir)
        want = 20 if "Table 2" in reading else RUNS[algorithm]
        if not rows:
            if not only_done:
                lines.append(f"| {reading} | {LABELS[algorithm]} | 0 of {want} | | | | | | |")
            continue
        ok, path = mean(rows, "no_failure_rate", 100), mean(rows, "path_steps")
        p_ok, p_path = paper("f", algorithm)
        count = str(len(rows)) if len(rows) >= want else f"**{len(rows)} of {want}**"
        lines.append(
            f"| {reading} | {LABELS[algorithm]} | {count} | {ok:.1f} | {path:.2f} | "
            f"{ok - p_ok:+.1f} / {100 * (path - p_path) / p_path:+.1f} % | "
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


def document() -> str:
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
            f"distance to the paper's 12 cells.\n\n{metric_table()}")


def main(args: list[str]) -> None:
    text = document()
    OUT.write_text(text)
    if "--readme" in args:
        doc = README.read_text()
        head, rest = doc.split(BEGIN)
        README.write_text(head + BEGIN + readings_table(only_done=True) + END
                          + rest.split(END, 1)[1])
    print(f"wrote {OUT}")


if __name__ == "__main__":
    main(sys.argv[1:])
