"""The README's Table 2 at the paper's budget, from the committed compact results alone.

    .venv/bin/python experiments/paper_table.py [experiments/results/paper] > table.md
    .venv/bin/python experiments/paper_table.py --readme   # rewrite README.md's table

Every cell shows the runs finished so far (of 20): success (%) and path in cm (strict
reading), then no failure (%) and path in moves (the paper's reading), mean ± std over
runs, beside the paper's published Double / Single Q numbers.
"""

import json
from pathlib import Path

import numpy as np

from minibots.report import plus_minus
from readme_block import README, write_block
import script_args

PAPER = {  # scenario: (double success %, double path cm, single success %, single path cm)
    "a": (100, 10.09, 100, 10.09), "b": (100, 15.59, 99.97, 15.94),
    "c": (99.93, 27.94, 99.87, 28.17), "d": (100, 22.24, 99.99, 24.11),
    "e": (100, 28.63, 99.97, 29.41), "f": (97.77, 32.15, 96.97, 33.71)}
ALGORITHMS = {"double": "Double Q", "single": "Single Q"}


def _over_runs(values, scale=1.0, digits=1):
    """Mean ± std of the runs' values ('-' when no run has one)."""
    values = [v * scale for v in values if v is not None]
    return plus_minus(np.mean(values), np.std(values), digits) if values else "-"


def cell_text(runs_dir: Path, total: int = 20) -> str:
    docs = [json.loads(p.read_text()) for p in sorted(runs_dir.glob("run-*.json"))]
    if not docs:
        return "not run yet"
    test = [d["test"] for d in docs]
    count = f"{len(docs)} runs" if len(docs) == total else f"**{len(docs)} of {total} runs**"
    return (f"{_over_runs([t['success_rate'] for t in test], 100)} / "
            f"{_over_runs([t['path_length_cm'] for t in test], digits=2)} cm; "
            f"{_over_runs([t['no_failure_rate'] for t in test], 100)} / "
            f"{_over_runs([t['path_steps'] for t in test], digits=2)} moves ({count})")




def table(root: Path) -> str:
    lines = ["| scenario | algorithm | paper: success % / path cm | minibots: success % / path "
             "cm; no failure % / path moves (runs) | minibots, parked robots ignored |",
             "|---|---|---|---|---|"]
    for scenario, paper in PAPER.items():
        for k, (algorithm, label) in enumerate(ALGORITHMS.items()):
            cell = f"algorithm={algorithm},scenario={scenario}"
            mine = cell_text(root / "table2" / "cells" / cell / "runs")
            unparked = (cell_text(root / "table2_unparked" / "cells" / cell / "runs")
                        if scenario in "cef" else "")
            lines.append(f"| {scenario} | {label} | {paper[2 * k]} / {paper[2 * k + 1]} | "
                         f"{mine} | {unparked} |")
    return "\n".join(lines) + "\n"


def main() -> None:
    parser = script_args.parser(__doc__)
    parser.add_argument("results", nargs="?", type=Path,
                        default=README.parent / "experiments/results/paper",
                        help="the paper computation's results (default experiments/results/paper)")
    parser.add_argument("--readme", action="store_true",
                        help="rewrite README.md's table instead of printing it")
    args = parser.parse_args()
    text = table(args.results)
    if not args.readme:
        print(text, end="")
        return
    write_block("paper-table2", text)


if __name__ == "__main__":
    main()
