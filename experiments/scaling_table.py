"""The scaling study's table and figure from the sweep's compact results alone.

    python experiments/scaling_table.py [SWEEP_DIR] [--readme]
    python experiments/scaling_table.py --extend-sweep FACTOR

SWEEP_DIR (experiments/results/scaling, written by `minibots sweep --config
experiments/scaling.yaml --profile paper`) holds cells/<id>/config.yaml and runs/run-*.json.
For every cell with runs: success in both readings (every robot at its goal; no failure),
the path in moves and in cm, the failure causes, training time per run and robot-steps per
training episode, where its mean learning curve comes within 1 point of the final success
for good, and whether it reached its plateau: the curve's mean over the last fifth of the
budget within PLATEAU_POINTS of the final test's success (a curve still rising by R points
over that fifth lags the final by about R / 2; each curve point is 100 episodes a run, so
a single point's noise of 1-2 points would decide a test on points alone). Writes
SWEEP_DIR/scaling.md and SWEEP_DIR/scaling.png once a cell has finished runs (before, it
only prints); with --readme also the README's summary
between its markers. --extend-sweep FACTOR writes the sweep file of one round of ROUNDS:
the cells of the round before (the study itself before the first) still rising at their
budget, at FACTOR times the paper's, once every cell of that round is complete; the
rounds' results (SWEEP_DIR plus the round's suffix) join the table as rows of their own
budget and the figure as hollow markers.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import yaml

from paper_budget import settled_at
from readme_block import write_block
import script_args

HERE = Path(__file__).resolve().parent
SWEEP = HERE / "results" / "scaling"
# The extension's rounds: the budget factor of each (times the paper's) and the suffix of
# its sweep file (experiments/scaling<suffix>.yaml) and of its results (SWEEP_DIR<suffix>).
ROUNDS = {2: "_extended", 4: "_extended_4x"}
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
    return sorted(rows, key=row_order)


def row_order(row: dict) -> tuple:
    """Rows by board, algorithm, robot count, then budget."""
    return row["board_cm"], row["algorithm"], row["robots"], row["budget"]


def extensions(sweep: Path) -> list[Path]:
    """The results of the study's cells trained longer, one directory per round."""
    return [sweep.with_name(sweep.name + suffix) for suffix in ROUNDS.values()]


def extend_sweep_file(factor: int) -> Path:
    """The sweep file of the round at FACTOR times the paper's budget."""
    return HERE / f"scaling{ROUNDS[factor]}.yaml"


def complete(sweep: Path, cells_wanted: int = 1) -> bool:
    """Whether the sweep has at least CELLS_WANTED cells and every one all the runs its
    config asks for."""
    cells = sorted((sweep / "cells").glob("*"))
    return len(cells) >= cells_wanted and all(
        len(list((c / "runs").glob("run-*.json")))
        >= yaml.safe_load((c / "config.yaml").read_text())["train"]["runs"] for c in cells)


def scaled(profile: dict, factor: int) -> dict:
    """A profile with every train.episodes and train.epsilon.every times FACTOR: the same
    exploration schedule, stretched."""
    def scale(keys: dict) -> dict:
        return {k: v * factor if k in ("train.episodes", "train.epsilon.every") else v
                for k, v in keys.items()}
    return {"set": scale(profile["set"]),
            "when": [{"match": rule["match"], "set": scale(rule["set"])}
                     for rule in profile.get("when", [])]}


def write_extend_sweep(factor: int) -> None:
    """The round at FACTOR times the paper's budget: the cells of the round before that had
    not reached their plateau there, once every cell of that round is complete."""
    if factor not in ROUNDS:
        raise SystemExit(f"--extend-sweep {factor}: expected a budget factor in "
                         f"{', '.join(map(str, ROUNDS))}")
    factors = [1, *ROUNDS]   # 1: the study itself, the round before the first
    before = factors[factors.index(factor) - 1]
    results = SWEEP.with_name(SWEEP.name + ROUNDS.get(before, ""))
    origin = HERE / "scaling.yaml" if before == 1 else extend_sweep_file(before)
    if not origin.is_file():
        raise SystemExit(f"no {before} x round yet ({origin.name}): no {factor} x round")
    wanted = 1 if before == 1 else len(yaml.safe_load(origin.read_text())["cells"])
    if not complete(results, wanted):
        raise SystemExit(f"some cell of {results.name} still lacks runs: no {factor} x "
                         f"round yet")
    rising = [r for r in rows_of(results) if not r["plateau"]]
    if not rising:
        raise SystemExit(f"every cell of {results.name} reached its plateau: nothing to "
                         f"extend to {factor} x")
    study = yaml.safe_load((HERE / "scaling.yaml").read_text())
    sweep = {"base": study["base"], "set": study["set"],
             "cells": [{"algorithm": r["algorithm"], "scenario.board_cm": r["board_cm"],
                        "scenario.robots": r["robots"]} for r in rising],
             "profiles": {"paper": scaled(study["profiles"]["paper"], factor)}}
    path = extend_sweep_file(factor)
    at = "the paper's budget" if before == 1 else f"{before} times the paper's budget"
    path.write_text(
        f"# The cells of experiments/{origin.name} whose learning curve had not reached its\n"
        f"# plateau at {at} (its last fifth more than {PLATEAU_POINTS:g} point\n"
        f"# under the final success), trained at {factor} times the budget, written by\n"
        f"#   python experiments/scaling_table.py --extend-sweep {factor}\n"
        f"#   minibots sweep --config experiments/{path.name} \\\n"
        f"#       --out experiments/results/{path.stem} --profile paper\n"
        + yaml.safe_dump(sweep, sort_keys=False, default_flow_style=None, width=88))
    print(f"wrote {path}: {len(rising)} cells at {factor} x the budget")


def other(row: dict) -> float:
    """The share of episodes failed otherwise than by collision or the step limit (%)."""
    return row["zone"] + row["off_board"] + row["other_goal"]


def num(value: float, digits: int) -> str:
    """value rounded, '-' for NaN (a path without any successful episode)."""
    return "-" if value != value else f"{value:.{digits}f}"


def table(rows: list[dict]) -> str:
    lines = ["| board (cm) | algorithm | robots | episodes per run | runs | success (%) | "
             "no failure (%) | "
             "path (moves) | path (cm) | collision (%) | step limit (%) | other failures (%) "
             "| training per run (s) | robot-steps per episode | within 1 point of the final "
             "success after | last fifth of the curve under the final (points) |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        settled = ("-" if r["settled"] is None else
                   f"{r['settled'] / 1e6:.1f} M ({100 * r['settled'] / r['budget']:.0f} %)")
        lines.append(f"| {r['board_cm']} | {r['algorithm']} | {r['robots']} | "
                     f"{r['budget'] / 1e6:g} M | {r['runs']} | "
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
    least = {line: min(r["budget"] for r in rows if (r["board_cm"], r["algorithm"]) == line)
             for line in lines}

    def value(r, key):
        return other(r) if key == "other" else r[key]
    for ax, (key, label) in zip(axes.flat, panels):
        for line in lines:
            board, algorithm = line
            pts = [r for r in rows if (r["board_cm"], r["algorithm"]) == line]
            marker = "o" if algorithm == "double" else "s"
            base = [r for r in pts if r["budget"] == least[line]]
            drawn = ax.plot([r["robots"] for r in base], [value(r, key) for r in base],
                            marker + ("-" if algorithm == "double" else "--"),
                            label=f"{board} cm, {algorithm} Q")[0]
            for factor in sorted({r["budget"] // least[line] for r in pts} - {1}):
                longer = [r for r in pts if r["budget"] == factor * least[line]]
                ax.plot([r["robots"] for r in longer], [value(r, key) for r in longer], marker,
                        mfc="none", ms=4 + 2 * factor, color=drawn.get_color(),
                        label=f"{board} cm, {algorithm} Q, {factor} x the budget")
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
    if rows:
        rows = sorted(rows + [r for d in extensions(sweep) if d.is_dir() for r in rows_of(d)],
                      key=row_order)
    text = table(rows) if rows else "(no cell finished yet)\n"
    if rows:   # into the sweep's directory, which only minibots sweep may start
        (sweep / "scaling.md").write_text(
            "# Scaling: the ring family against the robot count and the board\n\n"
            "Written by `python experiments/scaling_table.py` from the compact results of "
            "`minibots sweep --config experiments/scaling.yaml --profile paper`; means over "
            "runs, path over successful episodes.\n\n" + text
            + "\n![success, path, failures and cost against n](scaling.png)\n")
        figure(rows, sweep / "scaling.png")
    print(text, end="")
    if readme:
        write_block("scaling", text)


if __name__ == "__main__":
    parser = script_args.parser(__doc__)
    parser.add_argument("sweep_dir", nargs="?", type=Path, default=SWEEP,
                        help="the study's results (default results/scaling)")
    parser.add_argument("--readme", action="store_true",
                        help="also rewrite the README's scaling summary")
    parser.add_argument("--extend-sweep", type=int, metavar="FACTOR", choices=list(ROUNDS),
                        help="instead: write the sweep file of the round at FACTOR x the "
                             f"paper's budget ({', '.join(map(str, ROUNDS))})")
    args = parser.parse_args()
    if args.extend_sweep is not None:
        write_extend_sweep(args.extend_sweep)
    else:
        main(args.sweep_dir, args.readme)
