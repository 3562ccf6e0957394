"""How much of the paper's budget each cell needs, and where the compute time goes, from the
committed compact results alone (each run's learning curve and training time).

    .venv/bin/python experiments/paper_budget.py [experiments/results/paper] > budget.md

For every cell with runs: the training episodes after which the mean learning curve over
the runs (100 greedy test episodes per run and point) stays within 1 and within 5 points
of the final test's mean success rate (1000 episodes per run), the final rate, and the
training time (sum over runs, one core each, and the mean per run). A cell whose final
success is 0 has no such budget ("-").
"""

import json
from pathlib import Path

import numpy as np

import script_args

SWEEPS = ("table2", "fig5_single", "table2_unparked", "fig7_kc")


def settled_at(episodes: np.ndarray, curve: np.ndarray, final: float, points: float):
    """First curve episode from which the curve stays within ``points`` percentage points of
    ``final`` (both in %), or None."""
    if final <= 0:
        return None
    inside = np.abs(curve - final) <= points
    for k in range(len(curve)):
        if inside[k:].all():
            return int(episodes[k])
    return None


def cell_budget(runs_dir: Path) -> dict | None:
    """The settling budgets, final success and training time of one cell's finished runs."""
    docs = [json.loads(p.read_text()) for p in sorted(runs_dir.glob("run-*.json"))]
    if not docs:
        return None
    episodes = np.array([row["episode"] for row in docs[0]["curve"]])
    curve = 100 * np.mean([[row["success_rate"] for row in d["curve"]] for d in docs], axis=0)
    final = float(np.mean([100 * d["test"]["success_rate"] for d in docs]))
    seconds = np.array([d["train_seconds"] for d in docs])
    return {"runs": len(docs), "budget": docs[0]["episodes"], "final": final,
            "within_5": settled_at(episodes, curve, final, 5.0),
            "within_1": settled_at(episodes, curve, final, 1.0),
            "cpu_s": float(seconds.sum()), "run_s": float(seconds.mean())}


def _episodes(value, budget) -> str:
    if value is None:
        return "-"
    return f"{value / 1e6:.1f} M ({100 * value / budget:.0f} %)"


def report(root: Path) -> str:
    lines = ["| sweep | cell | runs | final success (%) | within 5 points after | "
             "within 1 point after | training (CPU h, sum) | per run (s) |",
             "|---|---|---|---|---|---|---|---|"]
    total = 0.0
    for sweep in SWEEPS:
        for cell in sorted((root / sweep / "cells").glob("*")):
            b = cell_budget(cell / "runs")
            if b is None:
                continue
            total += b["cpu_s"]
            lines.append(f"| {sweep} | {cell.name} | {b['runs']} | {b['final']:.1f} | "
                         f"{_episodes(b['within_5'], b['budget'])} | "
                         f"{_episodes(b['within_1'], b['budget'])} | "
                         f"{b['cpu_s'] / 3600:.2f} | {b['run_s']:.0f} |")
    lines.append(f"\nTraining time of all finished runs: {total / 3600:.1f} CPU hours "
                 f"(each run on one core; two run at once on this project's 2-core machine).")
    return "\n".join(lines) + "\n"


if __name__ == "__main__":
    parser = script_args.parser(__doc__)
    parser.add_argument("results", nargs="?", type=Path, default=Path("experiments/results/paper"),
                        help="the paper computation's results (default experiments/results/paper)")
    print(report(parser.parse_args().results), end="")
