"""The scaling study's table and figure from the sweep's compact results alone.

    python experiments/scaling_table.py [SWEEP_DIR] [--readme]

SWEEP_DIR (experiments/results/scaling, written by `minibots sweep --config
experiments/scaling.yaml --profile paper`) holds cells/<id>/config.yaml and runs/run-*.json.
For every cell with runs: success in both readings (every robot at its goal; no failure),
the path in moves and in cm, the failure causes, training time per run and robot-steps per
training episode, where its mean learning curve comes within 1 point of the final success
for good, and whether it reached its plateau: the curve's mean over the last fifth of the
budget within PLATEAU_POINTS of the final test's success (a curve still rising by R points
over that fifth lags the final by about R / 2; each curve point is 100 episodes a run, so
a single point's noise of 1-2 points would decide a test on points alone). Writes
SWEEP_DIR/scaling.md and SWEEP_DIR/scaling.png; with --readme also the README's summary
between its markers.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np
import yaml

from paper_budget import settled_at
from readme_block import write_block

HERE = Path(__file__).resolve().parent
SWEEP = HERE / "results" / "scaling"
CAUSES = ("collision", "step_limit", "zone", "off_board", "other_goal")
PLATEAU_POINTS = 1.0   # the largest lag of the curve's last fifth behind the final success


def cell_row(cell: Path) -> dict | None:
    """One cell's measures (means over its finished runs, percent / moves / cm / s)."""
    docs = [json.loads(p.read_text()) for p in sorted((cell / "runs").glob("run-*.json"))]
    if not docs:
        return None
    config = yaml.safe_load((cell / "config.yaml").read_text())
    tests = [d["test"] for d in docs]

    def mean(key, scale=1.0):
        values = [t[key] * scale for t in tests if t[key] is not None]
        return float(np.mean(values)) if values else float("nan")
    episodes = np.array([row["episode"] for row in docs[0]["curve"]])
    curve = 100 * np.mean([[row["success_rate"] for row in d["curve"]] for d in docs], axis=0)
    final = mean("success_rate", 100)
    settled = settled_at(episodes, curve, final, 1.0) if len(curve) else None
    lag = final - float(curve[len(curve) - max(1, len(curve) // 5):].mean())
    budget = docs[0]["episodes"]
    return {
        "algorithm": config["algorithm"], "board_cm": config["scenario"]["board_cm"],
        "robots": len(config["scenario"]["goals"]), "runs": len(docs), "budget": budget,
        "success": final, "success_std": float(np.std([100 * t["success_rate"]
                                                        for t in tests])),
        "no_failure": mean("no_failure_rate", 100), "path_moves": mean("path_steps"),
        "path_cm": mean("path_length_cm"),
        **{c: mean(f"{c}_rate", 100) for c in CAUSES},
        "run_s": float(np.mean([d["train_seconds"] for d in docs])),
        "steps_per_episode": float(np.mean([d["robot_steps"] / d["episodes"] for d in docs])),
        "settled": settled, "lag": lag, "plateau": lag < PLATEAU_POINTS,
    }


def rows_of(sweep: Path) -> list[dict]:
    rows = [r for c in sorted((sweep / "cells").glob("*")) if (r := cell_row(c))]
    return sorted(rows, key=lambda r: (r["board_cm"], r["algorithm"], r["robots"]))


def other(row: dict) -> float:
    """The share of episodes failed otherwise than by collision or the step limit (%)."""
    return row["zone"] + row["off_board"] + row["other_goal"]


def num(value: float, digits: int) -> str:
    """value rounded, '-' for NaN (a path without any successful episode)."""
    return "-" if value != value else f"{value:.{digits}f}"


def table(rows: list[dict]) -> str:
    lines = ["| board (cm) | algorithm | robots | runs | success (%) | no failure (%) | "
             "path (moves) | path (cm) | collision (%) | step limit (%) | other failures (%) "
             "| training per run (s) | robot-steps per episode | within 1 point of the final "
             "success after | last fifth of the curve under the final (points) |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        settled = ("-" if r["settled"] is None else
                   f"{r['settled'] / 1e6:.1f} M ({100 * r['settled'] / r['budget']:.0f} %)")
        lines.append(f"| {r['board_cm']} | {r['algorithm']} | {r['robots']} | {r['runs']} | "
                     f"{r['success']:.1f} ± {r['success_std']:.1f} | {r['no_failure']:.1f} | "
                     f"{num(r['path_moves'], 2)} | {num(r['path_cm'], 2)} | "
                     f"{r['collision']:.1f} | {r['step_limit']:.1f} | {other(r):.1f} | "
                     f"{r['run_s']:.1f} | "
                     f"{r['steps_per_episode']:.0f} | {settled} | "
                     f"{r['lag']:.1f}{'' if r['plateau'] else ' (rising)'} |")
    return "\n".join(lines) + "\n"


def figure(rows: list[dict], out: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    panels = (("success", "success (%)"), ("no_failure", "no failure (%)"),
              ("path_moves", "path (moves)"), ("steps_per_episode", "robot-steps per episode"),
              ("collision", "collision (% of episodes)"),
              ("step_limit", "step limit (% of episodes)"),
              ("other", "zone, off board, other goal (%)"), ("run_s", "training per run (s)"))
    fig, axes = plt.subplots(2, 4, figsize=(17, 7), constrained_layout=True)
    lines = sorted({(r["board_cm"], r["algorithm"]) for r in rows})
    for ax, (key, label) in zip(axes.flat, panels):
        for board, algorithm in lines:
            pts = [r for r in rows if (r["board_cm"], r["algorithm"]) == (board, algorithm)]
            ax.plot([r["robots"] for r in pts], [other(r) if key == "other" else r[key]
                                                  for r in pts], "o-" if algorithm ==
                    "double" else "s--", label=f"{board} cm, {algorithm} Q")
        ax.set_xticks(sorted({r["robots"] for r in rows}))
        ax.set_xlabel("robots")
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
    axes.flat[0].legend()
    runs = sorted({r["runs"] for r in rows})
    fig.suptitle(f"The ring family: n robots around the zone (means over "
                 f"{'-'.join(map(str, runs[::max(1, len(runs) - 1)]))} runs per point)")
    fig.savefig(out, dpi=110)


def main(sweep: Path, readme: bool = False) -> None:
    rows = rows_of(sweep)
    text = table(rows) if rows else "(no cell finished yet)\n"
    (sweep / "scaling.md").write_text(
        "# Scaling: the ring family against the robot count and the board\n\n"
        "Written by `python experiments/scaling_table.py` from the compact results of "
        "`minibots sweep --config experiments/scaling.yaml --profile paper`; means over "
        "runs, path over successful episodes.\n\n" + text)
    if rows:
        figure(rows, sweep / "scaling.png")
    print(text, end="")
    if readme:
        write_block("scaling", text)


if __name__ == "__main__":
    args = [a for a in sys.argv[1:] if not a.startswith("--")]
    main(Path(args[0]) if args else SWEEP, "--readme" in sys.argv[1:])
