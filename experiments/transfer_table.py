"""transfer.md: Table 2 under the robot's dynamics, from physics_transfer.py's run files.

    python experiments/transfer_table.py [RUNS_DIR] [--readme]   # --readme: README's summary

RUNS_DIR (experiments/results/physics_transfer/runs) holds <scenario>/run-<r>.json, one per
retrained paper-budget run with its tests on the grid, the surrogate (both zone rules)
and ode. Per scenario and model: mean ± std over the runs done (path and time over
successful episodes), the failure causes, and where the success goes.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from minibots.compact import rates
from minibots.report import plus_minus
from minibots.rules import MOVE_CAUSES as MOVE_CAUSE_BITS
from minibots.rules import REPORTED_CAUSES as CAUSES
from minibots.table2 import aggregate, motion_aggregate
from paper_budget import settled_at
from readme_block import write_block
import script_args

HERE = Path(__file__).resolve().parent
RUNS = HERE / "results" / "physics_transfer" / "runs"
MODELS = ("grid", "surrogate", "ode", "surrogate_nearest", "surrogate_synchronous")
LABELS = {"grid": "grid", "surrogate": "surrogate", "ode": "ode",
          "surrogate_nearest": "surrogate, nearest-point zone",
          "surrogate_synchronous": "surrogate, moves in lockstep"}
MOVE_CAUSES = tuple(name for name, _ in MOVE_CAUSE_BITS)
RUNS_PER_CELL = 20

HEADER = """# Table 2 under the robot's dynamics (cell moves)

The paper-budget double-Q policies of [`../paper/table2`](../paper/table2) (20 runs of
25,000,000 episodes), each run trained again alone from its cell's committed config and
checked bit for bit against it (its final grid test equals the committed compact result;
the last column of the first table), then tested greedily from the test starts of its
own stream: on the grid (1000 episodes), under the cell-move `surrogate` (1000) and under
`ode` cell moves (physics.md 9, `motion.action: cell`, at the default
`motion.cell_solver: fast`, dt 1/60 ms; each run file records the step as `ode_dt_s`),
the zone judged as its region (`motion.zone_check: region`, the default). Two more
readings of the surrogate on the same episodes: the earlier zone rule,
`motion.zone_check: nearest_point` (a centre was in the zone when its nearest lattice
point was), which put the zone's corner on the midpoint of diagonals the grid allows
([`nearest_point/`](nearest_point/) keeps the table measured under that rule at da6c9da);
and the moves' timing taken out ("moves in lockstep": every move departs at once and
takes the same time, no stalls, `physics_transfer.synchronous_calibration`), where what
fails in the move is the geometry of the grid's plan, so that what fails only under the
calibrated timing comes from moves that take different times. Mean ± std over runs;
path and time over successful episodes. Written by `python experiments/transfer_table.py
--readme` from the run files of `python experiments/physics_transfer.py`
(`runs/<scenario>/`); a scenario appears with the runs done so far.

"""
MOVES_NOTE = """The moves per robot (its path in lattice moves, over successful episodes) are the
same quantity on every model: physics.md 9 expects them equal, as the targets are lattice
points. The joint steps of an episode are its slowest robot's moves (the grid's
evaluation does not count them)."""
GAPS_HEAD = """Where the success goes (mean rates): the episodes a model loses to failures that only
continuous motion sees (collision, zone and off board in the move, and stalled; an episode
rarely has two) beside its success gap to the grid, so a gap the in-move failures account
for shows as two similar numbers."""


def pm(row: dict | None, key: str, digits: int = 1) -> str:
    if not row:
        return "-"
    return plus_minus(row.get(f"{key}_mean"), row.get(f"{key}_std", 0.0), digits)


def load(runs_dir: Path) -> dict[str, list[dict]]:
    """The run files of every scenario, in run order."""
    return {d.name: [json.loads(p.read_text()) for p in sorted(d.glob("run-*.json"))]
            for d in sorted(runs_dir.iterdir()) if d.is_dir() and any(d.glob("run-*.json"))}


def summarise(docs: list[dict]) -> dict[str, dict]:
    """Per model: mean / std over the runs that have it, its runs and test episodes per run
    (a range where runs differ)."""
    out = {}
    for model in MODELS:
        rows = [rates(doc[model]) for doc in docs if model in doc]
        if not rows:
            continue
        agg = aggregate(rows)
        if model != "grid":
            agg |= motion_aggregate(rows)
        agg["runs"] = len(rows)
        counts = sorted({row.get("test_episodes", 1000) for row in rows})
        agg["episodes"] = "-".join(str(c) for c in (counts[0], counts[-1])[:len(counts)])
        out[model] = agg
    return out


def in_move(row: dict) -> float:
    """Mean % of episodes that failed in a move (the in-move causes summed)."""
    return sum(row[f"{c}_rate_mean"] for c in MOVE_CAUSES)


def success_table(summary: dict, docs: dict) -> list[str]:
    lines = ["| scenario | runs | success (%) grid | surrogate | ode | surrogate, "
             "nearest-point zone | path (moves) grid | surrogate | ode | test episodes per "
             "run grid / surrogate / ode | grid test = committed |",
             "|---|---|---|---|---|---|---|---|---|---|---|"]
    for s, r in summary.items():
        same = all(doc["grid_equals_committed"] for doc in docs[s])
        episodes = " / ".join(str(r[m]["episodes"]) if m in r else "-"
                              for m in ("grid", "surrogate", "ode"))
        ode_runs = f" ({runs_text(r['ode']['runs'])})" if "ode" in r and \
            r["ode"]["runs"] != r["grid"]["runs"] else ""
        lines.append(
            f"| {s} | {r['grid']['runs']} of {RUNS_PER_CELL} | {pm(r['grid'], 'success_rate')} | "
            f"{pm(r.get('surrogate'), 'success_rate')} | "
            f"{pm(r.get('ode'), 'success_rate')}{ode_runs} | "
            f"{pm(r.get('surrogate_nearest'), 'success_rate')} | "
            + " | ".join(pm(r.get(m), "path_steps", 2) for m in ("grid", "surrogate", "ode"))
            + f" | {episodes} | {'yes' if same else 'NO'} |")
    return lines


def detail_table(summary: dict) -> list[str]:
    names = CAUSES + MOVE_CAUSES
    lines = ["| scenario | model | time to goal (s) | moves per robot | joint steps | "
             + " | ".join(c.replace("_", " ") + " (%)" for c in names) + " |",
             "|---|---|---|---|---|" + "---|" * len(names)]
    for s, r in summary.items():
        for m, row in r.items():
            causes = [pm(row, f"{c}_rate") for c in CAUSES]
            causes += ["-" if m == "grid" else pm(row, f"{c}_rate") for c in MOVE_CAUSES]
            lines.append(f"| {s} | {LABELS[m]} | {pm(row, 'time_to_goal_s')} | "
                         f"{pm(row, 'path_steps')} | {pm(row, 'decisions')} | "
                         + " | ".join(causes) + " |")
    return lines


def gaps_table(summary: dict) -> list[str]:
    lines = ["| scenario | model | grid - model (points) | episodes failed in a move (%) |",
             "|---|---|---|---|"]
    for s, r in summary.items():
        g = r["grid"]["success_rate_mean"]
        for m in MODELS[1:]:
            if m in r:
                lines.append(f"| {s} | {LABELS[m]} | {g - r[m]['success_rate_mean']:.1f} | "
                             f"{in_move(r[m]):.1f} |")
    return lines


DYNAMICS_HEAD = """## Learning on the dynamics

Each grid policy of these scenarios trained on under the cell-move surrogate (its own
tables, 16 parallel episodes per run updating them, exploring at epsilon 0.05 but in the
last fifth, `experiments/physics_transfer.py` `continue_on_surrogate`), then tested from
the same test starts (and ode noise streams) as the grid policy. The learning curve is the
mean over runs of a greedy surrogate test of 1000 episodes at 20 points of the budget."""


def dynamics_table(docs: dict) -> list[str]:
    """Grid-trained against dynamics-trained policies, and the learning curve's budget."""
    lines = ["| scenario | policy | runs | model | success (%) | collision in move (%) | "
             "stalled (%) | path (moves) | time to goal (s) |",
             "|---|---|---|---|---|---|---|---|---|"]
    curves = []
    for s, runs in docs.items():
        trained = [d for d in runs if "dynamics" in d]
        if not trained:
            continue
        for policy, pick in (("grid-trained", lambda d: d), ("dynamics-trained",
                                                              lambda d: d["dynamics"])):
            for model in ("surrogate", "ode"):
                rows = [rates(pick(d)[model]) for d in trained if model in pick(d)]
                if not rows:
                    continue
                agg = aggregate(rows) | motion_aggregate(rows)
                lines.append(f"| {s} | {policy} | {len(rows)} | {model} | "
                             f"{pm(agg, 'success_rate')} | {pm(agg, 'collision_in_move_rate')} | "
                             f"{pm(agg, 'stalled_rate')} | {pm(agg, 'path_steps', 2)} | "
                             f"{pm(agg, 'time_to_goal_s')} |")
        episodes = [row["episode"] for row in trained[0]["dynamics"]["curve"]]
        mean = [100 * sum(d["dynamics"]["curve"][k]["success_rate"] for d in trained)
                / len(trained) for k in range(len(episodes))]
        final = mean[-1]
        settled = settled_at(np.array(episodes), np.array(mean), final, 1.0)
        points = ", ".join(f"{e // 1000:,}k {m:.0f} %" for e, m in zip(episodes, mean)
                           if e in episodes[1::4] or e == episodes[-1])
        curves.append(f"- {s}: {trained[0]['dynamics']['episodes']:,} episodes per run; the "
                      f"mean curve is within 1 point of its end ({final:.1f} %) from "
                      f"{settled:,} episodes on; {points}.")
    return lines + [""] + curves if curves else []


def runs_text(n: int) -> str:
    return f"{n} run" if n == 1 else f"{n} runs"


def readme_table(summary: dict) -> str:
    """The README's summary: success per model, and the in-move failures of each."""
    lines = ["| scenario | runs | success (%) grid | surrogate | ode | surrogate, nearest-point "
             "zone (the earlier rule) | failed in the move, surrogate (% of episodes): "
             "collision / zone / off board / stalled |", "|---|---|---|---|---|---|---|"]
    for s, r in summary.items():
        u, o = r.get("surrogate"), r.get("ode")
        ode = pm(o, "success_rate") + (f" ({runs_text(o['runs'])} x {o['episodes']})" if o else "")
        lines.append(f"| {s} | {r['grid']['runs']} | {pm(r['grid'], 'success_rate')} | "
                     f"{pm(u, 'success_rate')} | {ode} | "
                     f"{pm(r.get('surrogate_nearest'), 'success_rate')} | "
                     + " / ".join(pm(u, f"{c}_rate") for c in MOVE_CAUSES) + " |")
    return "\n".join(lines) + "\n"




def write_readme(summary: dict) -> None:
    write_block("transfer", readme_table(summary))


def main(runs_dir: Path, readme: bool = False) -> None:
    docs = load(runs_dir)
    summary = {s: summarise(d) for s, d in docs.items()}
    lines = (success_table(summary, docs) + ["", MOVES_NOTE, ""] + detail_table(summary)
             + ["", GAPS_HEAD, ""] + gaps_table(summary))
    dynamics = dynamics_table(docs)
    if dynamics:
        lines += ["", DYNAMICS_HEAD, ""] + dynamics
    text = HEADER + "\n".join(lines) + "\n"
    (runs_dir.parent / "transfer.md").write_text(text)
    print(text)
    if readme:
        write_readme(summary)


if __name__ == "__main__":
    parser = script_args.parser(__doc__)
    parser.add_argument("runs_dir", nargs="?", type=Path, default=RUNS,
                        help="the run files (default results/physics_transfer/runs)")
    parser.add_argument("--readme", action="store_true",
                        help="also rewrite the README's transfer table")
    args = parser.parse_args()
    main(args.runs_dir, args.readme)
