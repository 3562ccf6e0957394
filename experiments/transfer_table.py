"""transfer.md: Table 2 under the robot's dynamics from physics_transfer.sh's CSVs.

    python experiments/transfer_table.py OUT_DIR [--readme]   # --readme: README's summary too

For every scenario with grid_<s>.csv, surrogate_<s>.csv and ode_<s>.csv in OUT_DIR: success,
no failure, path, time to goal, moves per robot, joint steps and failure causes side by
side. The grid test of a retrained paper run reproduces its committed final test (the same
seeds and 1,000 episodes); the table says so, comparing each run with its compact result.
"""

from __future__ import annotations

import csv
import json
import math
import sys
from pathlib import Path

from minibots.report import plus_minus
from minibots.rules import MOVE_CAUSES as MOVE_CAUSE_BITS
from minibots.rules import REPORTED_CAUSES as CAUSES

PAPER = Path(__file__).parent / "results" / "paper" / "table2" / "cells"
MODELS = ("grid", "surrogate", "ode")
MOVE_CAUSES = tuple(name for name, _ in MOVE_CAUSE_BITS)


HEADER = """# Table 2 under the robot's dynamics (cell moves)

The paper-budget double-Q policies of [`../paper/table2`](../paper/table2) (20 runs of
25,000,000 episodes: the sweep's run directories, or retrained bit for bit from the
committed cell configs, as the last column checks), each tested
greedily on the grid, under the `surrogate` and under `ode` with cell moves
(physics.md 9, `motion.action: cell`; ode at `robot.solver.dt_s` 2.5e-5). Mean ± std over
runs; path and time over successful episodes. Written by
`bash experiments/physics_transfer.sh` (`experiments/transfer_table.py`); a scenario
appears once its three tests are done.

"""
MOVES_NOTE = """The moves per robot (its path in lattice moves, over successful episodes) are the
same quantity on all three models: physics.md 9 expects them equal, as the targets are
lattice points. The joint steps of an episode are its slowest robot's moves (the grid's
evaluation does not count them)."""
GAPS_HEAD = """Where the success goes (mean rates): the episodes a model loses to failures that only
continuous motion sees (collision_in_move + zone_in_move + stalled; an episode rarely has
two) beside the success gap, so a gap the in-move failures account for shows as two
similar numbers."""
HOLD_NOTE = """
Before cell moves (`motion.action: hold`, a heading held for one 2-s decision, 2026-12-13,
quick-profile policies of 4 runs): scenario a carried over (100 % on all three models),
b-f did not (0-2 % under surrogate and ode, the episodes running into the decision cap):
a decision moves the robot a third of a cell, so the tabular state stays put for several
decisions and the grid policy meets another problem.
"""


def pm(row: dict, key: str, digits: int = 1) -> str:
    m, s = row.get(f"{key}_mean", ""), row.get(f"{key}_std", "")
    return "-" if m in ("", "nan") else plus_minus(float(m), float(s), digits)


def reproduced(scenario: str, grid: dict) -> str:
    """Whether the retrained runs' grid test equals the committed compact results."""
    runs = sorted((PAPER / f"algorithm=double,scenario={scenario}" / "runs").glob("run-*.json"))
    tests = [json.loads(p.read_text())["test"] for p in runs]
    if len(tests) != int(grid["runs"]):
        return f"{len(tests)} of {grid['runs']} runs committed"
    mean = 100.0 * sum(t["success_rate"] for t in tests) / len(tests)
    paths = [t["path_length_cm"] for t in tests if t["path_length_cm"] is not None]
    path = sum(paths) / len(paths) if paths else math.nan
    same = (abs(mean - float(grid["success_rate_mean"])) < 1e-6
            and (not paths or abs(path - float(grid["path_length_mean"])) < 1e-3))
    return "yes" if same else f"NO (committed {mean:.2f} %, {path:.3f} cm)"


README = Path(__file__).resolve().parent.parent / "README.md"
BEGIN, END = "<!-- transfer (experiments/results/physics_transfer/transfer.md) -->\n", \
    "<!-- /transfer -->"


def readme_table(rows: dict) -> str:
    """The README's summary: success per model, and the ode episodes' in-move failures."""
    lines = ["| scenario | success (%) grid | surrogate | ode | failed in the move under ode "
             "(% of episodes): collision / zone / stalled |", "|---|---|---|---|---|"]
    for s, r in rows.items():
        o = r["ode"]
        lines.append(f"| {s} | {pm(r['grid'], 'success_rate')} | "
                     f"{pm(r['surrogate'], 'success_rate')} | {pm(o, 'success_rate')} | "
                     + " / ".join(pm(o, f"{c}_rate") for c in MOVE_CAUSES) + " |")
    return "\n".join(lines) + "\n"


def write_readme(rows: dict) -> None:
    doc = README.read_text()
    head, rest = doc.split(BEGIN)
    README.write_text(head + BEGIN + readme_table(rows) + END + rest.split(END, 1)[1])


def in_move(row: dict) -> float:
    """Mean % of episodes that failed in a move (the in-move causes summed)."""
    return sum(float(row[f"{c}_rate_mean"]) for c in MOVE_CAUSES)


def main(out: Path, readme: bool = False) -> None:
    rows = {}
    for path in sorted(out.glob("ode_*.csv")):
        s = path.stem.split("_", 1)[1]
        if all((out / f"{m}_{s}.csv").exists() for m in MODELS):
            rows[s] = {m: next(csv.DictReader(open(out / f"{m}_{s}.csv"))) for m in MODELS}
    lines = ["| scenario | success (%) grid | surrogate | ode | no failure (%) grid | "
             "surrogate | ode | path (cm) grid | surrogate | ode | runs x test episodes "
             "grid / surrogate / ode | grid test = committed |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for s, r in rows.items():
        g, u, o = (r[m] for m in MODELS)
        lines.append(
            f"| {s} | {pm(g, 'success_rate')} | {pm(u, 'success_rate')} | "
            f"{pm(o, 'success_rate')} | {pm(g, 'no_failure_rate')} | "
            f"{pm(u, 'no_failure_rate')} | {pm(o, 'no_failure_rate')} | "
            f"{pm(g, 'path_length', 2)} | {pm(u, 'path_length', 2)} | "
            f"{pm(o, 'path_length', 2)} | "
            + " / ".join(f"{r[m]['runs']} x {r[m]['test_episodes']}" for m in MODELS)
            + f" | {reproduced(s, g)} |")
    lines += ["", MOVES_NOTE, "", "| scenario | model | time to goal (s) | moves per robot | "
              "joint steps | "
              + " | ".join(c.replace("_", " ") + " (%)" for c in CAUSES + MOVE_CAUSES) + " |",
              "|---|---|---|---|---|" + "---|" * (len(CAUSES) + len(MOVE_CAUSES))]
    for s, r in rows.items():
        for m in MODELS:
            row = r[m]
            causes = [pm(row, f"{c}_rate") for c in CAUSES]
            causes += ["-" if m == "grid" else pm(row, f"{c}_rate") for c in MOVE_CAUSES]
            lines.append(f"| {s} | {m} | {pm(row, 'time_to_goal_s')} | "
                         f"{pm(row, 'path_steps')} | {pm(row, 'decisions')} | "
                         + " | ".join(causes) + " |")
    lines += ["", GAPS_HEAD, "", "| scenario | grid - ode (points) | ode episodes failed in "
              "a move (%) | surrogate - ode (points) | surrogate episodes failed in a move (%) "
              "|", "|---|---|---|---|---|"]
    for s, r in rows.items():
        g, u, o = (float(r[m]["success_rate_mean"]) for m in MODELS)
        lines.append(f"| {s} | {g - o:.1f} | {in_move(r['ode']):.1f} | {u - o:.1f} | "
                     f"{in_move(r['surrogate']):.1f} |")
    text = HEADER + "\n".join(lines) + "\n" + HOLD_NOTE
    (out / "transfer.md").write_text(text)
    print(text)
    if readme:
        write_readme(rows)


if __name__ == "__main__":
    main(Path(sys.argv[1]), "--readme" in sys.argv[2:])
