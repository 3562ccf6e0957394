"""Markdown table of the readings sweep: one row per reading, both algorithms side by side.

    python experiments/readings_table.py runs/experiments/readings/sweep.csv > readings.md
"""

import pandas as pd

from minibots.report import plus_minus
import script_args

SHOWN = [("success_rate", "success (%)"), ("no_failure_rate", "no failure (%)"),
         ("path_length", "path (cm)"), ("path_steps", "path (moves)")]
LABELS = {"double": "Double Q", "single": "Single Q"}


def main(path: str) -> None:
    table = pd.read_csv(path)
    # The cell id names the keys a cell sets, e.g. "reward.step_cost=per_step,algorithm=double".
    table["reading"] = [", ".join(part.replace("=", ": ") for part in cell.split(",")
                                  if not part.startswith("algorithm=")) or "defaults"
                        for cell in table["cell"]]
    header = ["reading"] + [f"{LABELS[a]} {name}" for a in LABELS for _, name in SHOWN]
    print(f"Scenario f, {table['runs'].iloc[0]} runs x {table['train_episodes'].iloc[0]:,} "
          f"episodes, {table['test_episodes'].iloc[0]} greedy test episodes per run; "
          f"mean ± std over runs.\n")
    print("| " + " | ".join(header) + " |")
    print("|" + "---|" * len(header))
    for reading, group in table.groupby("reading", sort=False):
        line = [reading]
        for algorithm in LABELS:
            row = group[group["algorithm"] == algorithm]
            for column, _ in SHOWN:
                line.append("-" if row.empty else plus_minus(
                    row[f"{column}_mean"].iloc[0], row[f"{column}_std"].iloc[0]))
        print("| " + " | ".join(line) + " |")


if __name__ == "__main__":
    parser = script_args.parser(__doc__)
    parser.add_argument("sweep_csv", help="the readings sweep's sweep.csv")
    main(parser.parse_args().sweep_csv)
